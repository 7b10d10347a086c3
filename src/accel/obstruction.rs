//! Obstruction detection (the paper's §3): per patch, a regular grid over
//! flat sub-patches bounded by oriented-slab boxes.
//!
//! Built once per patch: adaptive subdivision into flat sub-patches (in the
//! spirit of Barth and Stürzlinger: split the less flat direction until the
//! slab thickness is a small fraction of the width and the piece's normals
//! stay within a cone), an oriented-slab box per sub-patch (Fig. 3, Eq. 10),
//! and a regular grid over the patch with voxel width ∛(Xlen·Ylen·Zlen / Pnum)
//! (§3.2).
//!
//! At render time a ray segment walks the grid nearest voxel first. Every
//! sub-patch whose slab box the segment enters is clipped, except those the
//! segment is known to cross only at its start (the origin of a secondary
//! ray) or its end (a Newton hit). The paper decides that by Eq. 13, which is
//! a heuristic and fails on real data (see [`CrossingCone`]); here a cone of
//! the net's derivative cross products proves it, for the sub-patch holding
//! the point or, better, for the largest node of the subdivision tree around
//! it, so neighbours of the point are skipped too (and a whole patch when it
//! qualifies). So a Newton hit is either proven the closest on its patch, or
//! clipping returns the true closest (§3.2); and a secondary ray either
//! provably leaves its own patch or the genuine self-hit is found (§5).
//!
//! Storage is compact (the §3 structure is the exact tracer's main memory):
//! slab normals and ends in `f32` rounded outwards, ends relative to the
//! grid's corner so they keep the patch's own precision, dyadic parameter
//! boxes as bytes, tree nodes of 16 bytes (crossing cones in fixed point),
//! voxel lists of `u16`.

use crate::geometry::{max_num, min_num, Aabb, BoxRay, Ray};
use crate::intersect::{
    clip_patch_region, newton, ClipScratch, ClipStats, NewtonOptions, NewtonOutcome, NewtonVariant,
    PatchHit, Query, RayFrame,
};
use crate::surface::{restrict_strided, RationalBezierPatch};
use glam::{DVec3, DVec4};

/// An oriented-slab box (Yen et al.; the paper's Eq. 10): the intersection of
/// three slabs `lo_k ≤ n_k·x ≤ hi_k` with orthonormal `n_k`, `n₀` along the
/// sub-patch's normal so the box is thin along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlabBox {
    /// Slab normals (unit to f32 precision, and exactly representable in
    /// f32); `n[0]` is close to the surface normal.
    pub n: [DVec3; 3],
    /// Lower ends of the slabs.
    pub lo: [f64; 3],
    /// Upper ends of the slabs.
    pub hi: [f64; 3],
}

impl SlabBox {
    /// The slab box of a patch's control net.
    pub fn of_patch(p: &RationalBezierPatch) -> Self {
        let mut pts = Vec::new();
        refined_points(p, &mut pts);
        Self::of_patch_with(p, &pts)
    }

    /// [`SlabBox::of_patch`] given the points of `p`'s refined nets.
    fn of_patch_with(p: &RationalBezierPatch, refined: &[DVec3]) -> Self {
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
        // Normals rounded to f32 before the ends are measured along them, so
        // the compact copy the grid stores is the same box.
        let ns = [n1, n2, n3].map(|v| v.as_vec3().as_dvec3());
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        // The slabs' ends from the nets of a 4 × 4 split: the surface lies in
        // the union of their hulls, and refined nets hug it about 16 times
        // closer than the piece's own net, so neighbouring boxes overlap
        // less and the box is thinner.
        for x in refined {
            for k in 0..3 {
                let d = ns[k].dot(*x);
                lo[k] = min_num(lo[k], d);
                hi[k] = max_num(hi[k], d);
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
        slab_interval(&self.n, &self.lo, &self.hi, ray.o, ray.d, t0, t1)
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
}

/// A cone holding every direction of `∂P/∂u × ∂P/∂v` over a piece of a
/// patch, bounded from its control net: the rigorous form of Eq. 13.
///
/// The paper's Eq. 13 (`tan α ≥ h/w`) assumes the slopes of a flat piece stay
/// near `h/w`; they need not (the teapot's bottom is flat by that measure, yet
/// its rim rises at 45°, and a camera ray crosses it twice). What Eq. 13 is
/// after is this: the ray's frame map `G = (n₁·P, n₂·P)` (the two planes
/// through the ray) is injective on the piece, so the ray meets it at most
/// once. For parameters `a ≠ b`, `G(b) − G(a) = Δu·Ā + Δv·B̄`, with `Ā` a
/// positive combination of values of `∂P/∂u` and `B̄` of `∂P/∂v` along the
/// segment, projected. The hodograph of a Bézier net lies in the cone of the
/// differences of consecutive control points (all pairs `P_kl − P_ij`,
/// `i < k`, for a rational net: Floater's form of the rational derivative
/// has non-negative coefficients); when every generator pair has
/// `(A × B)·d` of one strict sign, `det(ΠĀ, ΠB̄) ≠ 0` and `G(a) = G(b)`
/// forces `a = b`. The cone bounds all those cross products, so one dot
/// product per ray decides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossingCone {
    /// Unit axis.
    pub axis: DVec3,
    /// Sine of the half-angle (above 1: no direction qualifies).
    pub sin_half: f64,
}

impl CrossingCone {
    /// The cone of a net's derivative cross products.
    pub fn of_patch(p: &RationalBezierPatch) -> Self {
        Self::of_patch_with(p, &mut ConeScratch::default())
    }

    /// [`CrossingCone::of_patch`] with working buffers from the caller.
    fn of_patch_with(p: &RationalBezierPatch, scratch: &mut ConeScratch) -> Self {
        let (n, m) = p.degree();
        // The Euclidean points, once (each costs a division).
        let ConeScratch {
            points,
            gu,
            gv,
            crosses,
        } = scratch;
        points.clear();
        points.extend(p.homogeneous_points().iter().map(|h| h.truncate() / h.w));
        let points = &*points;
        let c = |i: usize, j: usize| points[j * (n + 1) + i];
        let w0 = p.control_point(0, 0).w;
        let polynomial = p
            .homogeneous_points()
            .iter()
            .all(|h| (h.w - w0).abs() <= 1e-12 * w0.abs());
        // Rational nets: every pair i < k along a direction. With separable
        // weights (w_ij = a_i b_j: surfaces of revolution, tori, spheres) the
        // u-curve at any v has control points that mix each column with the
        // same coefficients, so pairs stay in one row j; otherwise any two
        // rows mix (and likewise along v).
        let w = |i: usize, j: usize| p.control_point(i, j).w;
        let separable = !polynomial
            && (0..=n).all(|i| {
                (0..=m).all(|j| {
                    let x = w(i, 0) * w(0, j) / w0;
                    (w(i, j) - x).abs() <= 1e-12 * w(i, j).abs()
                })
            });
        let kind = match (polynomial, separable) {
            (true, _) => Generators::Consecutive,
            (false, true) => Generators::SameRow,
            (false, false) => Generators::AnyRows,
        };
        derivative_generators(n, m, kind, c, gu);
        derivative_generators(m, n, kind, |j, i| c(i, j), gv);
        // A zero generator adds nothing to a positive combination.
        gu.retain(|a| *a != DVec3::ZERO);
        gv.retain(|b| *b != DVec3::ZERO);
        crosses.clear();
        let mut sum = DVec3::ZERO;
        for a in gu.iter() {
            for b in gv.iter() {
                let x = a.cross(*b);
                let len = x.length();
                if !(len > 0.0) {
                    // Parallel generators: no strict sign for any direction.
                    return CrossingCone::NONE;
                }
                let u = x / len;
                sum += u;
                crosses.push(u);
            }
        }
        let Some(axis) = sum.try_normalize() else {
            return CrossingCone::NONE;
        };
        if crosses.is_empty() {
            return CrossingCone::NONE;
        }
        // Half-angle from the widest generator; its sine, or beyond 1 when
        // the cone opens past a hemisphere.
        let cos_min = crosses
            .iter()
            .map(|u| u.dot(axis))
            .fold(f64::INFINITY, min_num);
        let sin_half = if cos_min <= 0.0 {
            2.0
        } else {
            (1.0 - cos_min * cos_min).max(0.0).sqrt()
        };
        // Rounding of the generators and products: a few ulps of slack.
        CrossingCone {
            axis,
            sin_half: sin_half + 1e-12,
        }
    }

    /// The cone that admits no direction.
    pub const NONE: CrossingCone = CrossingCone {
        axis: DVec3::Z,
        sin_half: 2.0,
    };

    /// Whether a ray along `d` meets the piece at most once: `(A × B)·d` of
    /// one strict sign over the whole cone.
    #[inline]
    pub fn single_crossing(&self, d: DVec3) -> bool {
        self.axis.dot(d).abs() > self.sin_half * d.length()
    }
}

/// Which control-point differences span a net's derivative along one
/// direction (see [`CrossingCone`]).
#[derive(Clone, Copy)]
enum Generators {
    /// Polynomial: consecutive points of each row (the hodograph).
    Consecutive,
    /// Rational with separable weights: every pair `i < k` within a row.
    SameRow,
    /// Rational: every pair `i < k`, from any two rows.
    AnyRows,
}

/// Working buffers of [`CrossingCone::of_patch`], reused across the nodes
/// of a grid's build.
#[derive(Default)]
struct ConeScratch {
    points: Vec<DVec3>,
    gu: Vec<DVec3>,
    gv: Vec<DVec3>,
    crosses: Vec<DVec3>,
}

/// The generators of the derivative along a direction with `along + 1`
/// points, of nets with `across + 1` rows, into `g` (cleared first);
/// `at(i, j)` is point `i` along row `j`.
fn derivative_generators(
    along: usize,
    across: usize,
    kind: Generators,
    at: impl Fn(usize, usize) -> DVec3,
    g: &mut Vec<DVec3>,
) {
    g.clear();
    match kind {
        Generators::Consecutive => {
            for j in 0..=across {
                for i in 0..along {
                    g.push(at(i + 1, j) - at(i, j));
                }
            }
        }
        Generators::SameRow | Generators::AnyRows => {
            for i in 0..along {
                for k in i + 1..=along {
                    for j in 0..=across {
                        if let Generators::SameRow = kind {
                            g.push(at(k, j) - at(i, j));
                        } else {
                            for l in 0..=across {
                                g.push(at(k, l) - at(i, j));
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Safety factor of [`SlabBox::single_crossing`], Eq. 13 as published: a flat
/// Bézier piece whose net fits a slab of thickness h over width w usually has
/// slopes of a few h/w (a cubic bump peaks at about 2.6 h/w). Not used by the
/// grid, which relies on [`CrossingCone`].
const SLOPE_SAFETY: f64 = 4.0;

/// A sub-patch is flat when its slab is this thin relative to its width...
const FLATNESS: f64 = 0.2;

/// ... and the sine of its crossing cone's half-angle (about 17.5°) is at
/// most this, so rays steeper than that to the surface pass the
/// single-crossing test. Together they trade memory against clipping work.
/// Measured by instructions per primary ray at 0.45 / 0.3 / 0.2: teapot 269M
/// / 229M / 214M for grids of 0.16 / 0.33 / 0.58 MB; rings 234M / 226M /
/// 226M for 0.63 / 1.31 / 3.55 MB.
const MAX_CONE_SINE: f64 = 0.3;

/// Slab ends are measured on the nets of a `REFINE × REFINE` split.
const REFINE: usize = 4;

/// Never split a patch into more than `2^MAX_SPLIT_DEPTH` sub-patches per
/// direction (parameter boxes are then multiples of 1/64, stored as bytes).
const MAX_SPLIT_DEPTH: u32 = 6;

/// Parameter boxes are stored as multiples of `1 / DYADIC`.
const DYADIC: f64 = (1u32 << MAX_SPLIT_DEPTH) as f64;

/// The largest `f32` not above `x`.
fn f32_down(x: f64) -> f32 {
    let y = x as f32;
    if y as f64 > x {
        y.next_down()
    } else {
        y
    }
}

/// The smallest `f32` not below `x`.
fn f32_up(x: f64) -> f32 {
    let y = x as f32;
    if (y as f64) < x {
        y.next_up()
    } else {
        y
    }
}

/// A slab box as stored: normals exactly as built (f32-representable), ends
/// relative to the grid's corner rounded outwards to f32.
#[derive(Clone, Copy, Debug)]
struct StoredSlab {
    n: [[f32; 3]; 3],
    lo: [f32; 3],
    hi: [f32; 3],
}

impl StoredSlab {
    fn new(b: &SlabBox, origin: DVec3) -> Self {
        let mut lo = [0.0f32; 3];
        let mut hi = [0.0f32; 3];
        for k in 0..3 {
            let shift = b.n[k].dot(origin);
            // Rounding of the shift and of the subtraction.
            let pad = 4.0 * f64::EPSILON * (b.lo[k].abs().max(b.hi[k].abs()) + shift.abs());
            lo[k] = f32_down(b.lo[k] - shift - pad);
            hi[k] = f32_up(b.hi[k] - shift + pad);
        }
        StoredSlab {
            n: b.n.map(|v| v.as_vec3().to_array()),
            lo,
            hi,
        }
    }

    /// Eq. 11–12 for a ray whose origin relative to the grid's corner is
    /// `o_rel`: the interval of `t` inside the box, within `(t0, t1)`.
    ///
    /// The same arithmetic as [`slab_interval`], written out without
    /// branches so the three axes' products and divisions overlap: this is
    /// the inner loop of every grid walk. A ray parallel to a pair of faces
    /// (see [`slab_axis`]) is rejected when outside the pair and unbounded
    /// inside, as the reference routine decides.
    #[inline(always)]
    fn ray_interval(&self, o_rel: DVec3, d: DVec3, t0: f64, t1: f64) -> Option<(f64, f64)> {
        let axis = |k: usize| slab_axis(self.n[k], self.lo[k], self.hi[k], o_rel, d);
        let (a0, b0) = axis(0);
        let (a1, b1) = axis(1);
        let (a2, b2) = axis(2);
        let a = max_num(max_num(max_num(t0, a0), a1), a2);
        let b = min_num(min_num(min_num(t1, b0), b1), b2);
        (a <= b).then_some((a, b))
    }
}

/// One slab `lo ≤ n·x ≤ hi` of a stored box against the ray `o_rel + t·d`:
/// the interval of `t` between its faces, padded by a few ulps. For a ray
/// parallel to the faces the reciprocal is clamped to `±f64::MAX` instead of
/// `±∞`: the ends come out infinite on the far side of a face and 0, not
/// NaN, for a ray in a face's plane.
#[inline(always)]
fn slab_axis(n: [f32; 3], lo: f32, hi: f32, o_rel: DVec3, d: DVec3) -> (f64, f64) {
    let (x, y, z) = (n[0] as f64, n[1] as f64, n[2] as f64);
    let num = x * o_rel.x + y * o_rel.y + z * o_rel.z;
    let inv = 1.0 / (x * d.x + y * d.y + z * d.z);
    let inv = min_num(f64::MAX, max_num(-f64::MAX, inv));
    let p = (lo as f64 - num) * inv;
    let q = (hi as f64 - num) * inv;
    let (x, y) = (min_num(p, q), max_num(p, q));
    // max(|x|, |y|) for x ≤ y, kept finite so that infinite ends stay
    // infinite.
    let pad = 4.0 * f64::EPSILON * min_num(f64::MAX, max_num(-x, y));
    (x - pad, y + pad)
}

/// The slab boxes of up to [`COARSE_LANES`] tree nodes (those at
/// [`COARSE_DEPTH`]), stored lane by lane so that their tests run side by
/// side, with the range of pieces each holds.
#[derive(Clone, Debug)]
struct CoarseSlabs {
    /// `n[k][c][lane]`: component `c` of slab normal `k`.
    n: [[[f32; COARSE_LANES]; 3]; 3],
    lo: [[f32; COARSE_LANES]; 3],
    hi: [[f32; COARSE_LANES]; 3],
    first: [u16; COARSE_LANES],
    end: [u16; COARSE_LANES],
    count: usize,
}

/// Tree nodes at [`COARSE_DEPTH`]: at most 2^depth.
const COARSE_LANES: usize = 1 << COARSE_DEPTH;

impl CoarseSlabs {
    /// Store `nodes` (slab box, first and end piece) relative to `origin`.
    ///
    /// # Panics
    /// If there are more than [`COARSE_LANES`] nodes.
    fn new(nodes: &[(SlabBox, u16, u16)], origin: DVec3) -> Self {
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
    fn lane(&self, l: usize) -> (StoredSlab, u16, u16) {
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
    fn span(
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

/// Eq. 11–12 for the slabs `lo_k ≤ n_k·x ≤ hi_k` and the ray `o + t·d`: the
/// interval of `t` inside all three, within `(t0, t1)`. A ray parallel to a
/// pair of faces gets an unbounded interval from that pair when between
/// them, an empty one otherwise.
#[inline(always)]
fn slab_interval(
    n: &[DVec3; 3],
    lo: &[f64; 3],
    hi: &[f64; 3],
    o: DVec3,
    d: DVec3,
    t0: f64,
    t1: f64,
) -> Option<(f64, f64)> {
    let (mut a, mut b) = (t0, t1);
    for k in 0..3 {
        let num = n[k].dot(o);
        let den = n[k].dot(d);
        if den == 0.0 {
            if num < lo[k] || num > hi[k] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / den;
        let (x, y) = ((lo[k] - num) * inv, (hi[k] - num) * inv);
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

/// A crossing cone as stored, in 8 bytes: the axis in fixed point
/// (`q = round(S·axis)`, `S = 32767`, each component off by at most ½) and
/// the sine in the same scale, rounded up with room for the axis's rounding:
/// `|q·d| > σ|d|` then implies `|axis·d| > sin_half·|d|` for the true cone,
/// since `|q − S·axis| ≤ ½√3 < 1`.
#[derive(Clone, Copy, Debug)]
struct StoredCone {
    axis: [i16; 3],
    sin_scaled: u16,
}

/// The fixed-point scale of [`StoredCone`].
const CONE_SCALE: f64 = 32767.0;

impl StoredCone {
    fn new(c: &CrossingCone) -> Self {
        let a = c.axis.normalize_or(DVec3::Z);
        // A cone opening past a hemisphere (sine above 1) admits nothing;
        // u16::MAX exceeds any |q·d| / |d| (at most about S).
        let sigma = (CONE_SCALE * (c.sin_half + 1e-6) + 1.0).ceil();
        StoredCone {
            axis: [a.x, a.y, a.z].map(|x| (x * CONE_SCALE).round() as i16),
            sin_scaled: if c.sin_half >= 1.0 || sigma >= u16::MAX as f64 {
                u16::MAX
            } else {
                sigma as u16
            },
        }
    }

    #[inline]
    fn single_crossing(&self, d: DVec3) -> bool {
        let q = DVec3::new(
            self.axis[0] as f64,
            self.axis[1] as f64,
            self.axis[2] as f64,
        );
        q.dot(d).abs() > self.sin_scaled as f64 * d.length()
    }
}

/// A flat piece of a patch: its slab box and parameter box
/// `[u0, u1] × [v0, v1]` in multiples of `1 / DYADIC`.
#[derive(Clone, Copy, Debug)]
struct StoredSub {
    slab: StoredSlab,
    region: [u8; 4],
}

impl StoredSub {
    fn region(&self) -> (f64, f64, f64, f64) {
        let r = self.region.map(|x| x as f64 / DYADIC);
        (r[0], r[1], r[2], r[3])
    }
}

/// What a tree node does with its parameter box.
const LEAF: u8 = 0;
const SPLIT_U: u8 = 1;
const SPLIT_V: u8 = 2;

/// Node of the subdivision tree (preorder: the left child follows its
/// parent). Its leaves are the sub-patches `first..end`; its cone bounds the
/// cross products of its whole region, so a ray the cone admits crosses the
/// region at most once.
#[derive(Clone, Copy, Debug)]
struct TreeNode {
    cone: StoredCone,
    right: u16,
    first: u16,
    end: u16,
    split: u8,
}

/// The per-patch structure of §3: flat sub-patches with slab boxes in a
/// regular grid, and the tree they came from.
#[derive(Clone, Debug)]
pub struct ObstructionGrid {
    subs: Vec<StoredSub>,
    tree: Vec<TreeNode>,
    bounds: Aabb,
    /// The slab box of the whole patch: with `bounds`, the first test of
    /// every walk.
    root_slab: StoredSlab,
    /// The slab boxes of the subdivision tree's nodes at depth
    /// [`COARSE_DEPTH`] (or of shallower leaves), with the sub-patches each
    /// holds: together they hold the surface far more tightly than the root
    /// slab, and cut the segment a walk must step through.
    coarse: CoarseSlabs,
    dims: [usize; 3],
    cell: DVec3,
    inv_cell: DVec3,
    cell_start: CellStarts,
    cell_items: Vec<u16>,
}

impl ObstructionGrid {
    /// Subdivide `patch` into flat pieces and grid them.
    pub fn build(patch: &RationalBezierPatch) -> Self {
        let mut pieces = Vec::new();
        let mut tree = Vec::new();
        let mut coarse = Vec::new();
        let full = DYADIC as u8;
        let mut out = TreeOut {
            pieces: &mut pieces,
            tree: &mut tree,
            coarse: &mut coarse,
            refined: Vec::new(),
            strip: Vec::new(),
            piece: Vec::new(),
            cone: ConeScratch::default(),
        };
        build_tree(patch, (0, full, 0, full), 0, 0, &mut out);
        let bounds = pieces.iter().fold(Aabb::EMPTY, |a, p| a.union(p.aabb));
        let coarse = CoarseSlabs::new(&coarse, bounds.min);
        let subs: Vec<StoredSub> = pieces
            .iter()
            .map(|p| StoredSub {
                slab: StoredSlab::new(&p.slab, bounds.min),
                region: p.region,
            })
            .collect();
        // §3.2: cubic voxels of width ∛(X·Y·Z / Pnum), here scaled by
        // VOXEL_SCALE; flat extents get one layer.
        let ext = bounds.extent();
        let diag = ext.length().max(f64::MIN_POSITIVE);
        let e = ext.max(DVec3::splat(1e-6 * diag));
        let vw = VOXEL_SCALE * (e.x * e.y * e.z / subs.len() as f64).cbrt();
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
        // Counting sort into cells (CSR). A piece goes in every voxel its
        // surface's box touches: a root of the piece lies in one of them.
        let mut counts = vec![0u32; ncells + 1];
        let mut ranges = Vec::with_capacity(pieces.len());
        for p in &pieces {
            let b = p.aabb;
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
        ObstructionGrid {
            root_slab: StoredSlab::new(&SlabBox::of_patch(patch), bounds.min),
            coarse,
            subs,
            tree,
            bounds,
            dims,
            cell,
            inv_cell: DVec3::ONE / cell,
            cell_start: CellStarts::new(counts),
            cell_items: items,
        }
    }

    /// Number of flat sub-patches.
    pub fn sub_patch_count(&self) -> usize {
        self.subs.len()
    }

    /// Parameter box `(u0, u1, v0, v1)` of sub-patch `i`.
    ///
    /// # Panics
    /// If `i >= self.sub_patch_count()`.
    pub fn sub_patch_region(&self, i: usize) -> (f64, f64, f64, f64) {
        self.subs[i].region()
    }

    /// Box of the patch's surface (of its refined nets).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Voxels of the grid.
    pub fn voxel_count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.subs.len() * std::mem::size_of::<StoredSub>()
            + self.tree.len() * std::mem::size_of::<TreeNode>()
            + self.cell_start.memory_bytes()
            + self.cell_items.len() * 2
    }

    /// The sub-patch holding patch parameters `(u, v)`.
    pub fn locate(&self, u: f64, v: f64) -> usize {
        let (mut n, mut bx) = (0usize, (0.0, 1.0, 0.0, 1.0));
        loop {
            let nd = self.tree[n];
            match nd.split {
                LEAF => return nd.first as usize,
                _ => n = self.child(n, &mut bx, u, v),
            }
        }
    }

    /// The child of node `n` (box `bx`, updated) holding `(u, v)`.
    #[inline]
    fn child(&self, n: usize, bx: &mut (f64, f64, f64, f64), u: f64, v: f64) -> usize {
        let nd = self.tree[n];
        if nd.split == SPLIT_U {
            let mid = 0.5 * (bx.0 + bx.1);
            if u < mid {
                bx.1 = mid;
                n + 1
            } else {
                bx.0 = mid;
                nd.right as usize
            }
        } else {
            let mid = 0.5 * (bx.2 + bx.3);
            if v < mid {
                bx.3 = mid;
                n + 1
            } else {
                bx.2 = mid;
                nd.right as usize
            }
        }
    }

    /// The sub-patches `first..end` of the largest tree node around `(u, v)`
    /// that a ray along `d` provably crosses at most once, if any: a ray
    /// through the patch point at `(u, v)` meets none of them anywhere else.
    pub fn single_crossing_range(&self, u: f64, v: f64, d: DVec3) -> Option<(usize, usize)> {
        let (mut n, mut bx) = (0usize, (0.0, 1.0, 0.0, 1.0));
        loop {
            let nd = self.tree[n];
            if nd.cone.single_crossing(d) {
                return Some((nd.first as usize, nd.end as usize));
            }
            if nd.split == LEAF {
                return None;
            }
            n = self.child(n, &mut bx, u, v);
        }
    }

    /// The root of the piece over `region`, when Newton from its centre
    /// proves it: the ray crosses the piece at most once (its leaf's crossing
    /// cone) and Newton converges to a root inside the region.
    fn unique_piece_root(
        &self,
        patch: &RationalBezierPatch,
        ray: &Ray,
        frame: &mut Option<RayFrame>,
        region: (f64, f64, f64, f64),
        tolerance: f64,
    ) -> PieceRoot {
        let (u0, u1, v0, v1) = region;
        let (uc, vc) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
        if !self.leaf_cone(uc, vc).single_crossing(ray.d) {
            return PieceRoot::Unknown;
        }
        // Out of line: inlined, the frame's square root and divisions get
        // hoisted to the start of every walk, needed or not.
        let frame = frame.get_or_insert_with(|| ray_frame_cold(ray));
        let opts = NewtonOptions {
            variant: NewtonVariant::Full,
            max_iterations: NEWTON_ON_PIECE_ITERATIONS,
            tolerance,
        };
        match newton(patch, frame, (uc, vc), &opts) {
            NewtonOutcome::Converged(h, _)
                if (u0..=u1).contains(&h.u) && (v0..=v1).contains(&h.v) =>
            {
                PieceRoot::Unique(h)
            }
            _ => PieceRoot::Unknown,
        }
    }

    /// The crossing cone of the leaf (flat piece) holding `(u, v)`.
    fn leaf_cone(&self, u: f64, v: f64) -> StoredCone {
        let (mut n, mut bx) = (0usize, (0.0, 1.0, 0.0, 1.0));
        while self.tree[n].split != LEAF {
            n = self.child(n, &mut bx, u, v);
        }
        self.tree[n].cone
    }

    /// The closest root of the patch on `ray` within `(t0, t1)`, found by
    /// walking the grid and clipping only sub-patches whose slab boxes the
    /// segment enters. `own`, when given, is the parameter point of a root
    /// the segment starts or ends on; the sub-patches around it that the ray
    /// provably crosses only there are skipped (see
    /// [`ObstructionGrid::single_crossing_range`]). Returns the root in patch
    /// parameters.
    #[allow(clippy::too_many_arguments)]
    pub fn closest_on_segment(
        &self,
        patch: &RationalBezierPatch,
        ray: &Ray,
        t0: f64,
        t1: f64,
        own: Option<(f64, f64)>,
        tolerance: f64,
        scratch: &mut ClipScratch,
        stats: &mut ClipStats,
        counters: &mut GridCounters,
    ) -> Option<PatchHit> {
        let br = BoxRay::new(ray);
        self.closest_on_segment_prepared(
            patch, ray, &br, t0, t1, own, tolerance, scratch, stats, counters,
        )
    }

    /// [`ObstructionGrid::closest_on_segment`] for a ray already prepared
    /// for box tests (once per ray, not once per patch).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn closest_on_segment_prepared(
        &self,
        patch: &RationalBezierPatch,
        ray: &Ray,
        br: &BoxRay,
        t0: f64,
        t1: f64,
        own: Option<(f64, f64)>,
        tolerance: f64,
        scratch: &mut ClipScratch,
        stats: &mut ClipStats,
        counters: &mut GridCounters,
    ) -> Option<PatchHit> {
        // What the known root rules out (the rigorous Eq. 13).
        let skip = own.and_then(|(u, v)| self.single_crossing_range(u, v, ray.d));
        if own.is_some() {
            if skip.is_some() {
                counters.own_skipped += 1;
            } else {
                counters.own_clipped += 1;
            }
        }
        let (skip_lo, skip_hi) = skip.unwrap_or((0, 0));
        if skip_lo == 0 && skip_hi == self.subs.len() {
            // The ray crosses the whole patch once: at the known root.
            return None;
        }
        let (ta, tb) = br.interval(&self.bounds, t0, t1)?;
        let o_rel = ray.o - self.bounds.min;
        let (ta, tb) = self.root_slab.ray_interval(o_rel, ray.d, ta, tb)?;
        // The coarse slabs the segment enters, leaving out those whose pieces
        // are all skipped, cut it to where a root can be (beyond the paper).
        let (ta, tb) = self.coarse.span(o_rel, ray.d, ta, tb, skip_lo, skip_hi)?;
        let inv_d = br.inv_d();
        // Voxel walk (Amanatides–Woo) from the entry point.
        let p = ray.at(ta) - self.bounds.min;
        let mut idx = [0usize; 3];
        let mut step = [0isize; 3];
        let mut next = [f64::INFINITY; 3];
        let mut delta = [f64::INFINITY; 3];
        for k in 0..3 {
            // Truncation is the floor here (clamped at 0 first), and no
            // libm call on baseline x86-64.
            idx[k] = ((p[k] * self.inv_cell[k]).max(0.0) as usize).min(self.dims[k] - 1);
            // The next voxel boundary ahead, without branches on the sign
            // (they mispredict); a ray parallel to the axis never crosses.
            let up = ray.d[k] > 0.0;
            step[k] = if up { 1 } else { -1 };
            let edge = self.bounds.min[k] + (idx[k] + up as usize) as f64 * self.cell[k];
            if ray.d[k] != 0.0 {
                next[k] = (edge - ray.o[k]) * inv_d[k];
                delta[k] = self.cell[k] * inv_d[k].abs();
            }
        }
        let mut best: Option<PatchHit> = None;
        let mut tmax = t1;
        let mut tested = Mailbox::new();
        // The ray's Newton frame, made when first needed.
        let mut frame = None;
        loop {
            counters.voxels += 1;
            let c = (idx[2] * self.dims[1] + idx[1]) * self.dims[0] + idx[0];
            let cell_exit = next[0].min(next[1]).min(next[2]);
            let items = &self.cell_items[self.cell_start.range(c)];
            for &s in items {
                let si = s as usize;
                if (skip_lo..skip_hi).contains(&si) || !tested.first_visit(s) {
                    continue;
                }
                counters.slab_tests += 1;
                let sub = &self.subs[si];
                if sub.slab.ray_interval(o_rel, ray.d, t0, tmax).is_none() {
                    continue;
                }
                let region = sub.region();
                // Beyond the paper: a piece the ray provably crosses at most
                // once needs no clipping when Newton, started at its centre,
                // converges inside it: that root is its only one. (Not on
                // walks from a known root, whose neighbouring pieces seldom
                // hold a root: Newton would mostly run back to the known one.)
                if own.is_none() {
                    match self.unique_piece_root(patch, ray, &mut frame, region, tolerance) {
                        PieceRoot::Unique(h) => {
                            counters.newton_pieces += 1;
                            if h.t > t0 && h.t < tmax {
                                tmax = h.t;
                                best = Some(h);
                            }
                            continue;
                        }
                        PieceRoot::Unknown => {}
                    }
                }
                counters.sub_clips += 1;
                if own.is_some() {
                    counters.clips_from_root += 1;
                }
                let rr = Ray {
                    tmin: t0,
                    tmax,
                    ..*ray
                };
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
                        u: region.0 + h.u * (region.1 - region.0),
                        v: region.2 + h.v * (region.3 - region.2),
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

/// Voxel width relative to the paper's ∛(X·Y·Z / Pnum). Finer voxels list
/// fewer pieces a ray passes by; measured in instructions per 192×192 frame
/// of primary rays (callgrind, paper setup) at 1 / 0.8 / 0.63: rings 161M /
/// 156M / 153M for grids of 1.15 / 1.21 / 1.30 MB, teapot 144M / 140M / 139M
/// for 0.28 / 0.30 / 0.32 MB. 0.8 keeps the rings' exact memory well under
/// 1/50 of Embree's at the 1e-5 tessellation.
const VOXEL_SCALE: f64 = 0.8;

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

/// [`RayFrame::new`], kept out of line (see its one use).
#[inline(never)]
fn ray_frame_cold(ray: &Ray) -> RayFrame {
    RayFrame::new(ray)
}

/// What Newton proved about a flat piece's roots on a ray.
enum PieceRoot {
    /// Its only root (in patch parameters), wherever along the ray.
    Unique(PatchHit),
    /// Nothing: clip it.
    Unknown,
}

/// Newton's iteration cap on a flat piece: from the centre of a piece the
/// ray enters, a root is a few steps away or Newton is lost.
const NEWTON_ON_PIECE_ITERATIONS: u32 = 6;

/// Which sub-patches a walk has tested already (a piece spans several
/// voxels): a bit each for the first 256, a short list beyond (those are
/// rare: a grid holds 4096 pieces at most, and a ray meets few).
struct Mailbox {
    bits: [u64; 4],
    more: Vec<u16>,
}

impl Mailbox {
    #[inline]
    fn new() -> Self {
        Mailbox {
            bits: [0; 4],
            more: Vec::new(),
        }
    }

    /// Mark `s`; whether it was unmarked.
    #[inline]
    fn first_visit(&mut self, s: u16) -> bool {
        let i = s as usize;
        if i < 256 {
            let (w, b) = (i / 64, 1u64 << (i % 64));
            let fresh = self.bits[w] & b == 0;
            self.bits[w] |= b;
            fresh
        } else if self.more.contains(&s) {
            false
        } else {
            self.more.push(s);
            true
        }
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
    /// Sub-patches whose root Newton proved instead of clipping (a
    /// single-crossing piece, Newton from its centre converging inside it).
    pub newton_pieces: u64,
    /// Walks from a known root whose own sub-patch was skipped: its crossing
    /// cone (the rigorous Eq. 13) proved the ray crosses it only there.
    pub own_skipped: u64,
    /// Walks from a known root whose own sub-patch had to be clipped (no
    /// cone around it proved a single crossing).
    pub own_clipped: u64,
    /// Of `sub_clips`, those of walks from a known root (verifying a Newton
    /// hit, or a secondary ray leaving its own patch).
    pub clips_from_root: u64,
}

impl GridCounters {
    /// Add another set.
    pub fn add(&mut self, o: &GridCounters) {
        self.voxels += o.voxels;
        self.slab_tests += o.slab_tests;
        self.sub_clips += o.sub_clips;
        self.newton_pieces += o.newton_pieces;
        self.own_skipped += o.own_skipped;
        self.own_clipped += o.own_clipped;
        self.clips_from_root += o.clips_from_root;
    }
}

/// A flat piece while the grid is built.
struct Piece {
    slab: SlabBox,
    /// Box of its surface (of the refined nets' points), for the voxels.
    aabb: Aabb,
    region: [u8; 4],
}

/// Build the subtree over parameter box `bx` (multiples of `1 / DYADIC`),
/// `du` and `dv` splits deep; returns its node index.
fn build_tree(
    p: &RationalBezierPatch,
    bx: (u8, u8, u8, u8),
    du: u32,
    dv: u32,
    out: &mut TreeOut,
) -> u16 {
    let me = out.tree.len();
    let f = |x: u8| x as f64 / DYADIC;
    let sub = p.sub_patch(f(bx.0), f(bx.1), f(bx.2), f(bx.3));
    // Scratch buffers shared by the whole build (no allocation per node).
    let mut refined = std::mem::take(&mut out.refined);
    refined.clear();
    refined_points_into(&sub, &mut refined, &mut out.strip, &mut out.piece);
    let slab = SlabBox::of_patch_with(&sub, &refined);
    let aabb = refined_aabb(&refined, sub.degree());
    out.refined = refined;
    let cone = CrossingCone::of_patch_with(&sub, &mut out.cone);
    let first = out.pieces.len() as u16;
    out.tree.push(TreeNode {
        cone: StoredCone::new(&cone),
        right: 0,
        first,
        end: 0,
        split: LEAF,
    });
    let flat = slab.thickness() <= FLATNESS * slab.width() && cone.sin_half <= MAX_CONE_SINE;
    let (n, m) = sub.degree();
    let c = |i, j| sub.euclidean_point(i, j);
    let len_u = (c(n, 0) - c(0, 0)).length() + (c(n, m) - c(0, m)).length();
    let len_v = (c(0, m) - c(0, 0)).length() + (c(n, m) - c(n, 0)).length();
    let can_u = du < MAX_SPLIT_DEPTH;
    let can_v = dv < MAX_SPLIT_DEPTH;
    let leaf = flat || !(can_u || can_v);
    let depth = du + dv;
    if depth == COARSE_DEPTH || (leaf && depth < COARSE_DEPTH) {
        // Its pieces are the next ones; their range is closed below.
        out.coarse.push((slab, first, first));
    }
    let coarse_slot = out.coarse.len().wrapping_sub(1);
    if leaf {
        out.pieces.push(Piece {
            slab,
            aabb,
            region: [bx.0, bx.1, bx.2, bx.3],
        });
        let end = out.pieces.len() as u16;
        out.tree[me].end = end;
        if depth <= COARSE_DEPTH {
            out.coarse[coarse_slot].2 = end;
        }
        return me as u16;
    }
    // Split the less flat direction: the one whose rows of control points
    // bend further from their chords. Splitting the longer one instead would
    // keep halving a straight direction while a curved one stays thick (a
    // torus tube). Twist alone (a saddle) bends no row: split the longer.
    let (dev_u, dev_v) = row_deviations(&sub);
    let bent = dev_u.max(dev_v) > 0.25 * slab.thickness();
    let prefer_u = if bent { dev_u >= dev_v } else { len_u >= len_v };
    let split_u = can_u && (prefer_u || !can_v);
    let right = if split_u {
        let mid = (bx.0 + bx.1) / 2;
        build_tree(p, (bx.0, mid, bx.2, bx.3), du + 1, dv, out);
        build_tree(p, (mid, bx.1, bx.2, bx.3), du + 1, dv, out)
    } else {
        let mid = (bx.2 + bx.3) / 2;
        build_tree(p, (bx.0, bx.1, bx.2, mid), du, dv + 1, out);
        build_tree(p, (bx.0, bx.1, mid, bx.3), du, dv + 1, out)
    };
    let end = out.pieces.len() as u16;
    let node = &mut out.tree[me];
    node.right = right;
    node.split = if split_u { SPLIT_U } else { SPLIT_V };
    node.end = end;
    if depth == COARSE_DEPTH {
        out.coarse[coarse_slot].2 = end;
    }
    me as u16
}

/// What [`build_tree`] appends to: pieces, tree nodes and coarse slabs;
/// and the buffers it reuses from node to node.
struct TreeOut<'a> {
    pieces: &'a mut Vec<Piece>,
    tree: &'a mut Vec<TreeNode>,
    coarse: &'a mut Vec<(SlabBox, u16, u16)>,
    refined: Vec<DVec3>,
    strip: Vec<DVec4>,
    piece: Vec<DVec4>,
    cone: ConeScratch,
}

/// Depth in the subdivision tree of the nodes whose slab boxes cut each
/// walk's segment first (up to 2^depth of them).
const COARSE_DEPTH: u32 = 2;

/// Euclidean control points of the `REFINE × REFINE` sub-nets of `p`, the
/// same numbers `p.sub_patch` gives (restricted in u, then in v), appended
/// to `out`; the surface lies in the union of their hulls.
fn refined_points(p: &RationalBezierPatch, out: &mut Vec<DVec3>) {
    refined_points_into(p, out, &mut Vec::new(), &mut Vec::new());
}

/// [`refined_points`] with working buffers from the caller.
fn refined_points_into(
    p: &RationalBezierPatch,
    out: &mut Vec<DVec3>,
    strip: &mut Vec<DVec4>,
    piece: &mut Vec<DVec4>,
) {
    let (n, m) = p.degree();
    let w = n + 1;
    let k = REFINE as f64;
    let src = p.homogeneous_points();
    out.reserve(REFINE * REFINE * src.len());
    for a in 0..REFINE {
        let (u0, u1) = (a as f64 / k, (a + 1) as f64 / k);
        strip.clear();
        strip.extend_from_slice(src);
        for j in 0..=m {
            restrict_strided(strip, j * w, 1, n, u0, u1);
        }
        for b in 0..REFINE {
            let (v0, v1) = (b as f64 / k, (b + 1) as f64 / k);
            piece.clear();
            piece.extend_from_slice(strip);
            for i in 0..=n {
                restrict_strided(piece, i, w, m, v0, v1);
            }
            out.extend(piece.iter().map(|h| h.truncate() / h.w));
        }
    }
}

/// The box of the surface of `p` from its `REFINE × REFINE` refined nets:
/// about 16 times tighter than the net's own box (the BVH uses it too).
pub(crate) fn refined_bounds(p: &RationalBezierPatch) -> Aabb {
    let mut refined = Vec::new();
    refined_points(p, &mut refined);
    refined_aabb(&refined, p.degree())
}

/// The box of a piece's surface from its refined nets' points, widened by
/// the rounding of the splits and the division (a few ulps per de Casteljau
/// level).
fn refined_aabb(refined: &[DVec3], (n, m): (usize, usize)) -> Aabb {
    let b = Aabb::from_points(refined.iter().copied());
    let pad = DVec3::splat(4.0 * (n + m + 2) as f64 * f64::EPSILON * b.max_abs());
    Aabb {
        min: b.min - pad,
        max: b.max + pad,
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{load_scene, LoadOptions};
    use std::path::Path;

    use crate::test_rng::Lcg;

    fn patches(scene: &str) -> Vec<RationalBezierPatch> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes")
            .join(scene);
        let s = load_scene(&path, &LoadOptions::default()).unwrap();
        s.patches.into_iter().map(|p| p.patch).collect()
    }

    /// Every surface point of a sub-patch lies in its stored (f32) slab box
    /// and in the patch's:
    /// a ray through the point, in any direction, spends the point's `t`
    /// inside the box; and the walk from the grid finds the sub-patch's root
    /// for such a ray.
    #[test]
    fn stored_slab_boxes_hold_their_surface() {
        let mut rng = Lcg(3);
        for name in ["teapot.gltf", "rings.gltf"] {
            let ps = patches(name);
            for p in ps.iter().step_by(if name == "rings.gltf" { 9 } else { 1 }) {
                let grid = ObstructionGrid::build(p);
                let o_ref = grid.bounds.min;
                // The coarse slabs' pieces run in order and cover them all.
                let mut next = 0;
                for (_, first, end) in (0..grid.coarse.count).map(|l| grid.coarse.lane(l)) {
                    assert!(
                        first as usize == next && end > first,
                        "{name}: coarse ranges"
                    );
                    next = end as usize;
                }
                assert_eq!(next, grid.subs.len(), "{name}: coarse ranges end early");
                assert!(grid.coarse.count <= COARSE_LANES);
                for (i, sub) in grid.subs.iter().enumerate() {
                    let (u0, u1, v0, v1) = sub.region();
                    for _ in 0..6 {
                        let u = u0 + (u1 - u0) * rng.next();
                        let v = v0 + (v1 - v0) * rng.next();
                        let x = p.eval(u, v);
                        let d = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
                        let o = x - 3.0 * grid.bounds.diagonal() * d;
                        // The point is at t = 3 · diagonal.
                        let t = 3.0 * grid.bounds.diagonal();
                        let hit = sub.slab.ray_interval(o - o_ref, d, 0.0, f64::INFINITY);
                        let (a, b) = hit.unwrap_or_else(|| {
                            panic!("{name}: ray through sub-patch {i} at ({u}, {v}) misses its box")
                        });
                        let slack = 1e-9 * t;
                        assert!(
                            a <= t + slack && t - slack <= b,
                            "{name}: sub {i}: t {t} not in [{a}, {b}]"
                        );
                        // And in the whole patch's slab box.
                        let (a, b) = grid
                            .root_slab
                            .ray_interval(o - o_ref, d, 0.0, f64::INFINITY)
                            .expect("a surface point outside the patch's slab box");
                        assert!(
                            a <= t + slack && t - slack <= b,
                            "{name}: root box: t {t} not in [{a}, {b}]"
                        );
                        // And in the coarse slab box over it.
                        let (slab, ..) = (0..grid.coarse.count)
                            .map(|l| grid.coarse.lane(l))
                            .find(|c| (c.1 as usize..c.2 as usize).contains(&i))
                            .expect("a sub-patch under no coarse slab");
                        let (a, b) = slab
                            .ray_interval(o - o_ref, d, 0.0, f64::INFINITY)
                            .expect("a surface point outside its coarse slab box");
                        assert!(
                            a <= t + slack && t - slack <= b,
                            "{name}: coarse box: t {t} not in [{a}, {b}]"
                        );
                        // The lanes' span holds every lane's interval.
                        let (sa, sb) = grid
                            .coarse
                            .span(o - o_ref, d, 0.0, f64::INFINITY, 0, 0)
                            .expect("the coarse span misses a lane's interval");
                        assert!(sa <= a && b <= sb, "{name}: span [{sa}, {sb}] ⊉ [{a}, {b}]");
                        // Same arithmetic as the reference slab routine.
                        let n = sub
                            .slab
                            .n
                            .map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64));
                        let (lo, hi) = (sub.slab.lo.map(f64::from), sub.slab.hi.map(f64::from));
                        assert_eq!(
                            hit,
                            slab_interval(&n, &lo, &hi, o - o_ref, d, 0.0, f64::INFINITY)
                        );
                        // The walk finds a root no farther than the point.
                        let ray = Ray::new(o, d);
                        let end = t * (1.0 + 1e-7);
                        let found = grid.closest_on_segment(
                            p,
                            &ray,
                            0.0,
                            end,
                            None,
                            1e-10,
                            &mut ClipScratch::default(),
                            &mut ClipStats::default(),
                            &mut GridCounters::default(),
                        );
                        assert!(
                            found.is_some_and(|h| h.t <= end),
                            "{name}: the walk missed sub-patch {i}'s point at ({u}, {v})"
                        );
                    }
                }
            }
        }
    }

    /// The stored slab test agrees with the reference [`slab_interval`] on
    /// rays parallel to faces (zero direction components against axis
    /// normals) as well as on general ones: it accepts whatever the reference
    /// accepts, with an interval holding the reference's, and it rejects a
    /// ray that passes outside a pair of faces it runs parallel to.
    #[test]
    fn stored_slab_test_matches_the_reference_on_parallel_rays() {
        let mut rng = Lcg(11);
        let axes = [[1.0f32, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let (mut parallel_rejects, mut accepts) = (0, 0);
        for _ in 0..20_000 {
            let lo = [0; 3].map(|_| (rng.next() * 4.0).floor() as f32);
            let hi = lo.map(|l| l + 1.0 + (rng.next() * 2.0).floor() as f32);
            let slab = StoredSlab { n: axes, lo, hi };
            // Origins on a coarse lattice, so some lie exactly in a face's
            // plane; directions with components zeroed at random.
            let o = DVec3::from([0; 3].map(|_| (rng.next() * 12.0).floor() * 0.5 - 1.0));
            let d = DVec3::from([0; 3].map(|_| {
                if rng.next() < 0.4 {
                    0.0
                } else {
                    rng.next() - 0.5
                }
            }));
            if d == DVec3::ZERO {
                continue;
            }
            let n = axes.map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64));
            let (lo64, hi64) = (lo.map(f64::from), hi.map(f64::from));
            let reference = slab_interval(&n, &lo64, &hi64, o, d, 0.0, 1e3);
            let stored = slab.ray_interval(o, d, 0.0, 1e3);
            match (reference, stored) {
                (Some((a, b)), Some((sa, sb))) => {
                    accepts += 1;
                    assert!(
                        sa <= a && b <= sb,
                        "{o} {d}: [{sa}, {sb}] misses [{a}, {b}]"
                    );
                }
                (Some(r), None) => panic!("{o} {d}: reference {r:?}, stored rejects"),
                (None, _) => {
                    // Outside a pair of faces the ray runs parallel to:
                    // rejected by the stored test too.
                    let outside = (0..3).any(|k| d[k] == 0.0 && (o[k] < lo64[k] || o[k] > hi64[k]));
                    if outside {
                        parallel_rejects += 1;
                        assert_eq!(stored, None, "{o} {d}: parallel and outside, accepted");
                    }
                }
            }
        }
        assert!(
            accepts > 500 && parallel_rejects > 500,
            "{accepts} {parallel_rejects}"
        );
    }

    /// The 8-byte cone never admits a direction the true cone rejects, and
    /// admits nearly all it accepts with some room.
    #[test]
    fn stored_cones_are_conservative() {
        let mut rng = Lcg(5);
        let unit = |rng: &mut Lcg| {
            DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalize()
        };
        let (mut admitted, mut clear) = (0, 0);
        for _ in 0..20_000 {
            let cone = CrossingCone {
                axis: unit(&mut rng),
                sin_half: [0.0, 1e-3, 0.1, 0.3, 0.9, 0.99999, 1.5, 2.0]
                    [(rng.next() * 8.0) as usize],
            };
            let stored = StoredCone::new(&cone);
            let d = unit(&mut rng) * (0.01 + 100.0 * rng.next());
            let truth = cone.axis.dot(d).abs() - cone.sin_half * d.length();
            if stored.single_crossing(d) {
                admitted += 1;
                assert!(truth > 0.0, "{cone:?} admits {d} (margin {truth})");
            } else if truth > 1e-3 * d.length() {
                clear += 1;
            }
        }
        assert!(admitted > 1000, "admitted only {admitted}");
        // Rejected despite a clear margin: quantisation must cost < 1e-3 rad.
        assert_eq!(clear, 0, "{clear} directions rejected with a clear margin");
    }
}
