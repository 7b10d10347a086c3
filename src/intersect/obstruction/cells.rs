//! The grid's voxels (§3.2): a regular grid over the patch's box, each voxel
//! listing the pieces whose surface box touches it, in compressed sparse rows.

use super::constants::VOXEL_SCALE;
use crate::geometry::Aabb;
use glam::DVec3;

/// The voxels of one grid: cubic cells of width ∛(X·Y·Z / Pnum) (scaled by
/// [`VOXEL_SCALE`]), at most 32 per axis.
#[derive(Clone, Debug)]
pub(super) struct Voxels {
    /// Cells per axis.
    pub(super) dims: [usize; 3],
    /// Cell size per axis.
    pub(super) cell: DVec3,
    /// Its reciprocal.
    pub(super) inv_cell: DVec3,
    /// Where each cell's list starts in `items`.
    start: CellStarts,
    /// Piece indices, cell after cell.
    items: Vec<u16>,
}

impl Voxels {
    /// Grid `boxes` (one per piece, surface boxes) over `bounds`: a piece goes
    /// in every voxel its box touches, so a root of the piece lies in one of
    /// them. With `kept` not empty, only pieces `k` with `kept[k]` go in
    /// (the others are trimmed away).
    pub(super) fn new(bounds: &Aabb, boxes: &[Aabb], kept: &[bool]) -> Self {
        // §3.2: cubic voxels of width ∛(X·Y·Z / Pnum), here scaled by
        // VOXEL_SCALE; flat extents get one layer.
        let ext = bounds.extent();
        let diag = ext.length().max(f64::MIN_POSITIVE);
        let e = ext.max(DVec3::splat(1e-6 * diag));
        let vw = VOXEL_SCALE * (e.x * e.y * e.z / boxes.len() as f64).cbrt();
        let dims = [0, 1, 2].map(|k| ((e[k] / vw).ceil() as usize).clamp(1, 32));
        let cell = DVec3::new(
            e.x / dims[0] as f64,
            e.y / dims[1] as f64,
            e.z / dims[2] as f64,
        );
        let ncells = dims[0] * dims[1] * dims[2];
        let index = |p: DVec3, k: usize| -> usize {
            let x = ((p[k] - bounds.min[k]) / cell[k]).floor();
            (x.max(0.0) as usize).min(dims[k] - 1)
        };
        // Counting sort into cells (CSR).
        let mut counts = vec![0u32; ncells + 1];
        let mut ranges = Vec::with_capacity(boxes.len());
        for (k, b) in boxes.iter().enumerate() {
            if kept.get(k) == Some(&false) {
                // An empty range: no voxel lists it.
                ranges.push(([1, 1, 1], [0, 0, 0]));
                continue;
            }
            let lo = [index(b.min, 0), index(b.min, 1), index(b.min, 2)];
            let hi = [index(b.max, 0), index(b.max, 1), index(b.max, 2)];
            ranges.push((lo, hi));
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        counts[(z * dims[1] + y) * dims[0] + x + 1] += 1;
                    }
                }
            }
        }
        for i in 0..ncells {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u16; counts[ncells] as usize];
        for (s, (lo, hi)) in ranges.iter().enumerate() {
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        let c = (z * dims[1] + y) * dims[0] + x;
                        items[fill[c] as usize] = s as u16;
                        fill[c] += 1;
                    }
                }
            }
        }
        Voxels {
            dims,
            cell,
            inv_cell: DVec3::ONE / cell,
            start: CellStarts::new(counts),
            items,
        }
    }

    /// Number of voxels.
    pub(super) fn count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// The pieces listed in voxel `(x, y, z)`.
    #[inline]
    pub(super) fn items(&self, idx: [usize; 3]) -> &[u16] {
        let c = (idx[2] * self.dims[1] + idx[1]) * self.dims[0] + idx[0];
        &self.items[self.start.range(c)]
    }

    /// Bytes held by the lists.
    pub(super) fn memory_bytes(&self) -> usize {
        self.start.memory_bytes() + self.items.len() * 2
    }
}

/// Where each voxel's list starts in the item array (CSR offsets, one more
/// than voxels): 16 bits while the items fit, which they do for all but
/// huge grids.
#[derive(Clone, Debug)]
enum CellStarts {
    Small(Vec<u16>),
    Large(Vec<u32>),
}

impl CellStarts {
    fn new(counts: Vec<u32>) -> Self {
        if counts.last().is_some_and(|&n| n <= u16::MAX as u32) {
            CellStarts::Small(counts.iter().map(|&x| x as u16).collect())
        } else {
            CellStarts::Large(counts)
        }
    }

    /// The items of voxel `c`.
    #[inline]
    fn range(&self, c: usize) -> std::ops::Range<usize> {
        match self {
            CellStarts::Small(v) => v[c] as usize..v[c + 1] as usize,
            CellStarts::Large(v) => v[c] as usize..v[c + 1] as usize,
        }
    }

    fn memory_bytes(&self) -> usize {
        match self {
            CellStarts::Small(v) => v.len() * 2,
            CellStarts::Large(v) => v.len() * 4,
        }
    }
}
