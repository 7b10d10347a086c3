//! Coarse slab boxes (beyond the paper): the slab boxes of the subdivision
//! tree's nodes at [`COARSE_DEPTH`], tested side by side, lane by lane, to cut
//! a walk's segment to where a root can be before any voxel is visited.

use super::constants::COARSE_DEPTH;
use super::slab::{slab_axis, StoredSlab};
use super::SlabBox;
use crate::geometry::{max_num, min_num};
use glam::DVec3;

/// The slab boxes of up to [`COARSE_LANES`] tree nodes (those at
/// [`COARSE_DEPTH`]), stored lane by lane so that their tests run side by
/// side, with the range of pieces each holds.
#[derive(Clone, Debug)]
pub(super) struct CoarseSlabs {
    /// `n[k][c][lane]`: component `c` of slab normal `k`.
    n: [[[f32; COARSE_LANES]; 3]; 3],
    lo: [[f32; COARSE_LANES]; 3],
    hi: [[f32; COARSE_LANES]; 3],
    first: [u16; COARSE_LANES],
    end: [u16; COARSE_LANES],
    pub(super) count: usize,
}

/// Tree nodes at [`COARSE_DEPTH`]: at most 2^depth.
pub(super) const COARSE_LANES: usize = 1 << COARSE_DEPTH;

impl CoarseSlabs {
    /// Store `nodes` (slab box, first and end piece) relative to `origin`.
    ///
    /// # Panics
    /// If there are more than [`COARSE_LANES`] nodes.
    pub(super) fn new(nodes: &[(SlabBox, u16, u16)], origin: DVec3) -> Self {
        assert!(nodes.len() <= COARSE_LANES, "more coarse nodes than lanes");
        let mut c = CoarseSlabs {
            n: [[[0.0; COARSE_LANES]; 3]; 3],
            lo: [[0.0; COARSE_LANES]; 3],
            hi: [[0.0; COARSE_LANES]; 3],
            first: [0; COARSE_LANES],
            end: [0; COARSE_LANES],
            count: nodes.len(),
        };
        for (l, (slab, first, end)) in nodes.iter().enumerate() {
            let s = StoredSlab::new(slab, origin);
            for k in 0..3 {
                for comp in 0..3 {
                    c.n[k][comp][l] = s.n[k][comp];
                }
                c.lo[k][l] = s.lo[k];
                c.hi[k][l] = s.hi[k];
            }
            c.first[l] = *first;
            c.end[l] = *end;
        }
        c
    }

    /// Lane `l` as a stored slab with its pieces (for tests).
    #[cfg(test)]
    pub(super) fn lane(&self, l: usize) -> (StoredSlab, u16, u16) {
        let slab = StoredSlab {
            n: [0, 1, 2].map(|k| [0, 1, 2].map(|c| self.n[k][c][l])),
            lo: [0, 1, 2].map(|k| self.lo[k][l]),
            hi: [0, 1, 2].map(|k| self.hi[k][l]),
        };
        (slab, self.first[l], self.end[l])
    }

    /// The span of `t` over the boxes the ray enters within `(t0, t1)`,
    /// leaving out those whose pieces all lie in `skip_lo..skip_hi`: the
    /// arithmetic of [`StoredSlab::ray_interval`], lane by lane.
    #[inline(always)]
    pub(super) fn span(
        &self,
        o_rel: DVec3,
        d: DVec3,
        t0: f64,
        t1: f64,
        skip_lo: usize,
        skip_hi: usize,
    ) -> Option<(f64, f64)> {
        let mut a = [t0; COARSE_LANES];
        let mut b = [t1; COARSE_LANES];
        for k in 0..3 {
            let n = &self.n[k];
            for l in 0..COARSE_LANES {
                let normal = [n[0][l], n[1][l], n[2][l]];
                let (x, y) = slab_axis(normal, self.lo[k][l], self.hi[k][l], o_rel, d);
                a[l] = max_num(a[l], x);
                b[l] = min_num(b[l], y);
            }
            // The thin axis (each node's normal) comes first and decides
            // most misses: the other two cannot reopen an empty interval.
            if k == 0 && (0..self.count).all(|l| !(a[l] <= b[l])) {
                return None;
            }
        }
        let (mut ca, mut cb) = (f64::INFINITY, f64::NEG_INFINITY);
        for l in 0..self.count {
            let skipped = skip_lo <= self.first[l] as usize && self.end[l] as usize <= skip_hi;
            if a[l] <= b[l] && !skipped {
                ca = min_num(ca, a[l]);
                cb = max_num(cb, b[l]);
            }
        }
        (ca <= cb).then_some((ca, cb))
    }
}
