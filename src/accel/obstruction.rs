//! Obstruction detection (the paper's §3): per patch, a regular grid over
//! flat sub-patches bounded by oriented-slab boxes.
//!
//! Built once per patch: adaptive subdivision into flat sub-patches (in the
//! spirit of Barth and Stürzlinger: split the less flat direction until the
//! slab thickness is a small fraction of the width), an oriented-slab box per
//! sub-patch (Fig. 3, Eq. 10), and a regular grid over the patch with voxel
//! width ∛(Xlen·Ylen·Zlen / Pnum) (§3.2).
//!
//! At render time a ray segment walks the grid nearest voxel first. The
//! sub-patch the segment starts on (the origin of a secondary ray) or ends on
//! (a Newton hit) is skipped when Eq. 13 says the ray can cross it only once;
//! every other sub-patch whose slab box the segment enters is clipped. So a
//! Newton hit is either proven the closest on its patch, or clipping returns
//! the true closest (§3.2); and a secondary ray either provably leaves its
//! own patch or the genuine self-hit is found (§5).

use crate::geometry::{Aabb, Ray};
use crate::intersect::{clip_patch_region, ClipScratch, ClipStats, PatchHit, Query};
use crate::surface::RationalBezierPatch;
use glam::DVec3;

/// An oriented-slab box (Yen et al.; the paper's Eq. 10): the intersection of
/// three slabs `lo_k ≤ n_k·x ≤ hi_k` with orthonormal `n_k`, `n₀` along the
/// sub-patch's normal so the box is thin along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlabBox {
    /// Unit slab normals; `n[0]` is close to the surface normal.
    pub n: [DVec3; 3],
    /// Lower ends of the slabs.
    pub lo: [f64; 3],
    /// Upper ends of the slabs.
    pub hi: [f64; 3],
}

impl SlabBox {
    /// The slab box of a patch's control net.
    pub fn of_patch(p: &RationalBezierPatch) -> Self {
        let (n, m) = p.degree();
        let c = |i, j| p.euclidean_point(i, j);
        // Fig. 3: n1 from the net's mean normal, u from the u-edges, then
        // n2 = n1 × u and n3 = n2 × n1.
        let du = (c(n, 0) - c(0, 0)) + (c(n, m) - c(0, m));
        let dv = (c(0, m) - c(0, 0)) + (c(n, m) - c(n, 0));
        let diag = c(n, m) - c(0, 0);
        let anti = c(0, m) - c(n, 0);
        let mut n1 = du.cross(dv);
        if n1.length_squared()
            <= 1e-24 * (du.length_squared() * dv.length_squared()).max(f64::MIN_POSITIVE)
        {
            n1 = diag.cross(anti);
        }
        let n1 = n1.try_normalize().unwrap_or(DVec3::Z);
        let mut u = du - n1 * n1.dot(du);
        if u.length_squared() <= 1e-24 * du.length_squared().max(f64::MIN_POSITIVE) {
            u = n1.any_orthonormal_vector();
        }
        let n2 = n1.cross(u.normalize()).normalize();
        let n3 = n2.cross(n1);
        let ns = [n1, n2, n3];
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for h in p.homogeneous_points() {
            let x = h.truncate() / h.w;
            for k in 0..3 {
                let d = ns[k].dot(x);
                lo[k] = lo[k].min(d);
                hi[k] = hi[k].max(d);
            }
        }
        // Widen by rounding of the dot products so the box contains the net.
        let mag = p.bounds().max_abs();
        let pad = 8.0 * f64::EPSILON * mag;
        for k in 0..3 {
            lo[k] -= pad;
            hi[k] += pad;
        }
        SlabBox { n: ns, lo, hi }
    }

    /// Thickness along `n[0]` (the paper's h).
    pub fn thickness(&self) -> f64 {
        self.hi[0] - self.lo[0]
    }

    /// The smaller lateral width (the paper's w, with h ≪ w ≤ l).
    pub fn width(&self) -> f64 {
        (self.hi[1] - self.lo[1]).min(self.hi[2] - self.lo[2])
    }

    /// Eq. 11–12: the interval of `t` inside the box, within `(t0, t1)`.
    /// A ray parallel to a pair of faces gets an unbounded interval from that
    /// pair when between them, an empty one otherwise.
    #[inline]
    pub fn ray_interval(&self, ray: &Ray, t0: f64, t1: f64) -> Option<(f64, f64)> {
        let (mut a, mut b) = (t0, t1);
        for k in 0..3 {
            let num = self.n[k].dot(ray.o);
            let den = self.n[k].dot(ray.d);
            if den == 0.0 {
                if num < self.lo[k] || num > self.hi[k] {
                    return None;
                }
                continue;
            }
            let inv = 1.0 / den;
            let (x, y) = ((self.lo[k] - num) * inv, (self.hi[k] - num) * inv);
            let (x, y) = if x <= y { (x, y) } else { (y, x) };
            // A few ulps wider, so rounding never loses a grazed box.
            let pad = 4.0 * f64::EPSILON * (x.abs().max(y.abs()));
            a = a.max(x - pad);
            b = b.min(y + pad);
            if a > b {
                return None;
            }
        }
        Some((a, b))
    }

    /// Eq. 13, read the way the geometry demands: with α the angle between
    /// the ray and the box's large faces, a ray with `tan α ≥ k·h/w` crosses
    /// a flat sub-patch at most once (its slopes stay below `h/w` up to the
    /// factor `k`); a shallower ray may cross it twice and must be clipped.
    #[inline]
    pub fn single_crossing(&self, d: DVec3) -> bool {
        let s = self.n[0].dot(d).abs() / d.length();
        let c2 = (1.0 - s * s).max(0.0);
        // tan α ≥ k h / w  ⇔  s·w ≥ k·h·cos α.
        s * self.width() >= SLOPE_SAFETY * self.thickness() * c2.sqrt()
    }

    fn corners_aabb(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for i in 0..8 {
            let pick = |k: usize| {
                if i >> k & 1 == 0 {
                    self.lo[k]
                } else {
                    self.hi[k]
                }
            };
            b = b.including(self.n[0] * pick(0) + self.n[1] * pick(1) + self.n[2] * pick(2));
        }
        b
    }
}

/// Safety factor on Eq. 13: a flat Bézier piece whose net fits a slab of
/// thickness h over width w can still have slopes of a few h/w (a cubic bump
/// peaks at about 2.6 h/w); 4 keeps the single-crossing claim true.
const SLOPE_SAFETY: f64 = 4.0;

/// A sub-patch is flat when its slab is this thin relative to its width.
const FLATNESS: f64 = 0.1;

/// Never split a patch into more than this many sub-patches per direction.
const MAX_SPLIT_DEPTH: u32 = 6;

/// A flat piece of a patch over `[u0, u1] × [v0, v1]`.
#[derive(Clone, Debug)]
pub struct FlatSubPatch {
    /// Parameter box in the patch.
    pub u0: f64,
    /// See `u0`.
    pub u1: f64,
    /// See `u0`.
    pub v0: f64,
    /// See `u0`.
    pub v1: f64,
    /// Its oriented-slab box.
    pub slab: SlabBox,
}

/// Node of the parameter-space tree locating the sub-patch of a `(u, v)`.
#[derive(Clone, Copy, Debug)]
enum Node {
    Leaf(u32),
    SplitU(f64, u32, u32),
    SplitV(f64, u32, u32),
}

/// The per-patch structure of §3: flat sub-patches with slab boxes in a
/// regular grid.
#[derive(Clone, Debug)]
pub struct ObstructionGrid {
    subs: Vec<FlatSubPatch>,
    tree: Vec<Node>,
    bounds: Aabb,
    dims: [usize; 3],
    cell: DVec3,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
}

impl ObstructionGrid {
    /// Subdivide `patch` into flat pieces and grid them.
    pub fn build(patch: &RationalBezierPatch) -> Self {
        let mut subs = Vec::new();
        let mut tree = Vec::new();
        build_tree(patch, (0.0, 1.0, 0.0, 1.0), 0, 0, &mut subs, &mut tree);
        let boxes: Vec<Aabb> = subs.iter().map(|s| s.slab.corners_aabb()).collect();
        let bounds = boxes.iter().fold(Aabb::EMPTY, |a, b| a.union(*b));
        // §3.2: at least as many voxels as patches, cubic voxels of width
        // ∛(X·Y·Z / Pnum); flat extents get one layer.
        let ext = bounds.extent();
        let diag = ext.length().max(f64::MIN_POSITIVE);
        let e = ext.max(DVec3::splat(1e-6 * diag));
        let vw = (e.x * e.y * e.z / subs.len() as f64).cbrt();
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
        for b in &boxes {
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
        let mut items = vec![0u32; counts[ncells] as usize];
        for (s, (lo, hi)) in ranges.iter().enumerate() {
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        let c = (z * dims[1] + y) * dims[0] + x;
                        items[fill[c] as usize] = s as u32;
                        fill[c] += 1;
                    }
                }
            }
        }
        ObstructionGrid {
            subs,
            tree,
            bounds,
            dims,
            cell,
            cell_start: counts,
            cell_items: items,
        }
    }

    /// The flat sub-patches.
    pub fn sub_patches(&self) -> &[FlatSubPatch] {
        &self.subs
    }

    /// Voxels of the grid.
    pub fn voxel_count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        self.subs.len() * std::mem::size_of::<FlatSubPatch>()
            + self.tree.len() * std::mem::size_of::<Node>()
            + (self.cell_start.len() + self.cell_items.len()) * 4
    }

    /// The sub-patch holding patch parameters `(u, v)`.
    pub fn locate(&self, u: f64, v: f64) -> usize {
        let mut n = 0usize;
        loop {
            match self.tree[n] {
                Node::Leaf(s) => return s as usize,
                Node::SplitU(x, a, b) => n = if u < x { a } else { b } as usize,
                Node::SplitV(x, a, b) => n = if v < x { a } else { b } as usize,
            }
        }
    }

    /// The closest root of the patch on `ray` within `(t0, t1)`, found by
    /// walking the grid and clipping only sub-patches whose slab boxes the
    /// segment enters. `own`, when given, is a sub-patch the segment starts or
    /// ends on; it is skipped when Eq. 13 proves a single crossing (the one
    /// already known). Returns the root in patch parameters.
    #[allow(clippy::too_many_arguments)]
    pub fn closest_on_segment(
        &self,
        patch: &RationalBezierPatch,
        ray: &Ray,
        t0: f64,
        t1: f64,
        own: Option<usize>,
        tolerance: f64,
        scratch: &mut ClipScratch,
        stats: &mut ClipStats,
        counters: &mut GridCounters,
    ) -> Option<PatchHit> {
        let inv_d = DVec3::ONE / ray.d;
        let r = Ray {
            tmin: t0,
            tmax: t1,
            ..*ray
        };
        let (ta, tb) = self.bounds.ray_interval(&r, inv_d)?;
        // Voxel walk (Amanatides–Woo) from the entry point.
        let p = ray.at(ta);
        let mut idx = [0usize; 3];
        let mut step = [0isize; 3];
        let mut next = [f64::INFINITY; 3];
        let mut delta = [f64::INFINITY; 3];
        for k in 0..3 {
            let x = ((p[k] - self.bounds.min[k]) / self.cell[k]).floor();
            idx[k] = (x.max(0.0) as usize).min(self.dims[k] - 1);
            if ray.d[k] > 0.0 {
                step[k] = 1;
                let edge = self.bounds.min[k] + (idx[k] + 1) as f64 * self.cell[k];
                next[k] = (edge - ray.o[k]) * inv_d[k];
                delta[k] = self.cell[k] * inv_d[k];
            } else if ray.d[k] < 0.0 {
                step[k] = -1;
                let edge = self.bounds.min[k] + idx[k] as f64 * self.cell[k];
                next[k] = (edge - ray.o[k]) * inv_d[k];
                delta[k] = -self.cell[k] * inv_d[k];
            }
        }
        let own_skip = own.filter(|&s| self.subs[s].slab.single_crossing(ray.d));
        if own.is_some() {
            if own_skip.is_some() {
                counters.own_skipped += 1;
            } else {
                counters.own_clipped += 1;
            }
        }
        let mut best: Option<PatchHit> = None;
        let mut tmax = t1;
        let mut tested: [u32; 48] = [u32::MAX; 48];
        let mut ntested = 0usize;
        loop {
            counters.voxels += 1;
            let c = (idx[2] * self.dims[1] + idx[1]) * self.dims[0] + idx[0];
            let cell_exit = next[0].min(next[1]).min(next[2]);
            for &s in &self.cell_items[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
            {
                if Some(s as usize) == own_skip || tested[..ntested.min(48)].contains(&s) {
                    continue;
                }
                if ntested < 48 {
                    tested[ntested] = s;
                }
                ntested += 1;
                counters.slab_tests += 1;
                if self.subs[s as usize]
                    .slab
                    .ray_interval(ray, t0, tmax)
                    .is_none()
                {
                    continue;
                }
                let sub = &self.subs[s as usize];
                counters.sub_clips += 1;
                let rr = Ray {
                    tmin: t0,
                    tmax,
                    ..*ray
                };
                let region = (sub.u0, sub.u1, sub.v0, sub.v1);
                if let Some(h) = clip_patch_region(
                    patch,
                    region,
                    &rr,
                    tolerance,
                    Query::Closest,
                    scratch,
                    stats,
                ) {
                    tmax = h.t;
                    best = Some(PatchHit {
                        t: h.t,
                        u: sub.u0 + h.u * (sub.u1 - sub.u0),
                        v: sub.v0 + h.v * (sub.v1 - sub.v0),
                    });
                }
            }
            // Stop once the best root lies before this voxel's exit.
            if tmax <= cell_exit || cell_exit > tb {
                break;
            }
            let k = if next[0] <= next[1] && next[0] <= next[2] {
                0
            } else if next[1] <= next[2] {
                1
            } else {
                2
            };
            let ni = idx[k] as isize + step[k];
            if ni < 0 || ni >= self.dims[k] as isize {
                break;
            }
            idx[k] = ni as usize;
            next[k] += delta[k];
        }
        best
    }
}

/// Work counters of grid walks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GridCounters {
    /// Voxels visited.
    pub voxels: u64,
    /// Slab-box tests.
    pub slab_tests: u64,
    /// Sub-patches clipped.
    pub sub_clips: u64,
    /// Own sub-patch skipped by Eq. 13.
    pub own_skipped: u64,
    /// Own sub-patch clipped (Eq. 13 could not prove a single crossing).
    pub own_clipped: u64,
}

impl GridCounters {
    /// Add another set.
    pub fn add(&mut self, o: &GridCounters) {
        self.voxels += o.voxels;
        self.slab_tests += o.slab_tests;
        self.sub_clips += o.sub_clips;
        self.own_skipped += o.own_skipped;
        self.own_clipped += o.own_clipped;
    }
}

fn build_tree(
    p: &RationalBezierPatch,
    bx: (f64, f64, f64, f64),
    du: u32,
    dv: u32,
    subs: &mut Vec<FlatSubPatch>,
    tree: &mut Vec<Node>,
) -> u32 {
    let me = tree.len() as u32;
    tree.push(Node::Leaf(0));
    let sub = p.sub_patch(bx.0, bx.1, bx.2, bx.3);
    let slab = SlabBox::of_patch(&sub);
    let flat = slab.thickness() <= FLATNESS * slab.width();
    let (n, m) = sub.degree();
    let c = |i, j| sub.euclidean_point(i, j);
    let len_u = (c(n, 0) - c(0, 0)).length() + (c(n, m) - c(0, m)).length();
    let len_v = (c(0, m) - c(0, 0)).length() + (c(n, m) - c(n, 0)).length();
    let can_u = du < MAX_SPLIT_DEPTH;
    let can_v = dv < MAX_SPLIT_DEPTH;
    if flat || !(can_u || can_v) {
        tree[me as usize] = Node::Leaf(subs.len() as u32);
        subs.push(FlatSubPatch {
            u0: bx.0,
            u1: bx.1,
            v0: bx.2,
            v1: bx.3,
            slab,
        });
        return me;
    }
    // Split the less flat direction: the one whose rows of control points
    // bend further from their chords. Splitting the longer one instead would
    // keep halving a straight direction while a curved one stays thick (a
    // torus tube). Twist alone (a saddle) bends no row: split the longer.
    let (dev_u, dev_v) = row_deviations(&sub);
    let bent = dev_u.max(dev_v) > 0.25 * slab.thickness();
    let prefer_u = if bent { dev_u >= dev_v } else { len_u >= len_v };
    let split_u = can_u && (prefer_u || !can_v);
    let node = if split_u {
        let mid = 0.5 * (bx.0 + bx.1);
        let a = build_tree(p, (bx.0, mid, bx.2, bx.3), du + 1, dv, subs, tree);
        let b = build_tree(p, (mid, bx.1, bx.2, bx.3), du + 1, dv, subs, tree);
        Node::SplitU(mid, a, b)
    } else {
        let mid = 0.5 * (bx.2 + bx.3);
        let a = build_tree(p, (bx.0, bx.1, bx.2, mid), du, dv + 1, subs, tree);
        let b = build_tree(p, (bx.0, bx.1, mid, bx.3), du, dv + 1, subs, tree);
        Node::SplitV(mid, a, b)
    };
    tree[me as usize] = node;
    me
}

/// How far the rows of a net bend from their chords: the largest distance of
/// a control point from the line through its row's end points, for rows along
/// `u` and along `v`.
fn row_deviations(p: &RationalBezierPatch) -> (f64, f64) {
    let (n, m) = p.degree();
    let c = |i, j| p.euclidean_point(i, j);
    let off_chord = |a: DVec3, b: DVec3, x: DVec3| {
        let ab = b - a;
        let l2 = ab.length_squared();
        let ax = x - a;
        if l2 > 0.0 {
            (ax - ab * (ax.dot(ab) / l2)).length()
        } else {
            ax.length()
        }
    };
    let mut du: f64 = 0.0;
    for j in 0..=m {
        for i in 1..n {
            du = du.max(off_chord(c(0, j), c(n, j), c(i, j)));
        }
    }
    let mut dv: f64 = 0.0;
    for i in 0..=n {
        for j in 1..m {
            dv = dv.max(off_chord(c(i, 0), c(i, m), c(i, j)));
        }
    }
    (du, dv)
}
