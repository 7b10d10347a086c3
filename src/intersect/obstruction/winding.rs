//! Boundary winding (beyond the paper): a cheap proof that a ray's line
//! misses a flat piece, so the walk need not clip it.
//!
//! A piece whose crossing cone admits the ray is mapped injectively by the
//! projection along the ray (see [`CrossingCone`](super::CrossingCone)), so
//! its image is a closed disk bounded by the image of its boundary (a
//! collapsed edge only pinches the boundary to a point). The ray's line meets
//! the piece exactly when that disk holds the ray's own point, and a point
//! outside a Jordan curve has winding number 0. The boundary is four Bézier
//! curves of the net; each is split until the convex hull of every part lies
//! strictly on one side of a line through the ray's point, and then the part
//! can be replaced by its chord without crossing that point (the hull holds
//! both): the winding number is the chord polygon's, counted exactly by the
//! signed crossings of a half-line.
//!
//! Homogeneous coordinates serve as they are: with positive weights the
//! points `(X, Y)` and `(X/W, Y/W)` lie in the same direction from the ray,
//! so their curves wind alike, and the curves stay polynomial.
//!
//! Rounding: every coordinate is within `η·W` of its exact value (the
//! clipper's floor: projection and convex combinations), and a hull counts
//! as clear of the ray only with a margin of `η` times the net's largest
//! weight (every weight of a boundary curve, restricted or halved, is a
//! convex combination of the net's), so the computed chords are a
//! deformation of the exact curves that never touches the ray's point; the
//! sign of each chord's crossing is then decided with a margin of the same
//! order (see [`chord_crossing`]).

use crate::intersect::RayFrame;
use crate::surface::{restrict_points, RationalBezierPatch};
use glam::DVec2;

/// The largest order (degree + 1) in either direction the test handles:
/// pieces of patches above bicubic are clipped as before.
const MAX_WINDING_ORDER: usize = 4;

/// How often one boundary curve is halved before the test gives up (the ray
/// passes within about 1/2^depth of the curve's length of it). Only the
/// parts near the ray split again, so a test costs about two parts a level,
/// and at most 2^8 parts for a curve lying along the ray. Measured against 4
/// (callgrind, 256², 4 spp, depth 3): teapot 2,324M → 2,292M instructions,
/// rings 2,445M → 2,430M, gallery 2,801M → 2,778M, images identical; 11
/// halvings gain 0.1% more.
const MAX_HALVINGS: u32 = 8;

/// A patch's control points in a ray's frame: `(X, Y)`, the homogeneous
/// signed distances to the ray's two planes.
pub(super) struct FramedNet {
    pts: [DVec2; MAX_WINDING_ORDER * MAX_WINDING_ORDER],
    n: usize,
    m: usize,
    /// The margin by which a hull must clear the ray: the clipper's rounding
    /// floor `η` times the largest weight.
    pad: f64,
}

impl FramedNet {
    /// `patch` in the frame of a ray, if its degrees are low enough for the
    /// test.
    pub(super) fn new(patch: &RationalBezierPatch, frame: &RayFrame) -> Option<Self> {
        let (n, m) = patch.degree();
        if n >= MAX_WINDING_ORDER || m >= MAX_WINDING_ORDER {
            return None;
        }
        let mut pts = [DVec2::ZERO; MAX_WINDING_ORDER * MAX_WINDING_ORDER];
        let (mut norm2, mut wmax) = (0.0f64, 0.0f64);
        for (p, h) in pts.iter_mut().zip(patch.homogeneous_points()) {
            let q = frame.project(*h);
            *p = DVec2::new(q.x, q.y);
            norm2 = norm2.max(h.truncate().length_squared() / (h.w * h.w));
            wmax = wmax.max(h.w);
        }
        let reach = norm2.sqrt() + frame.o.length();
        Some(FramedNet {
            pts,
            n,
            m,
            pad: 64.0 * f64::EPSILON * reach * wmax,
        })
    }

    /// The winding number around the ray of the boundary of the piece over
    /// `region = (u0, u1, v0, v1)`, projected along the ray; `None` when the
    /// boundary passes too close to the ray to tell.
    pub(super) fn boundary_winding(&self, region: (f64, f64, f64, f64)) -> Option<i32> {
        // One body per pair of orders, its loops unrolled.
        match (self.n, self.m) {
            (3, 3) => self.winding::<4, 4>(region),
            (3, 2) => self.winding::<4, 3>(region),
            (2, 3) => self.winding::<3, 4>(region),
            (2, 2) => self.winding::<3, 3>(region),
            (3, 1) => self.winding::<4, 2>(region),
            (1, 3) => self.winding::<2, 4>(region),
            (2, 1) => self.winding::<3, 2>(region),
            (1, 2) => self.winding::<2, 3>(region),
            (1, 1) => self.winding::<2, 2>(region),
            _ => None,
        }
    }

    /// [`FramedNet::boundary_winding`] for orders `N = n + 1` along `u` and
    /// `M = m + 1` along `v`.
    fn winding<const N: usize, const M: usize>(&self, region: (f64, f64, f64, f64)) -> Option<i32> {
        let (u0, u1, v0, v1) = region;
        let pad = self.pad;
        // Bottom and right forwards, top and left backwards: around the
        // parameter box (a reversed chord crosses with the opposite sign).
        // Curves along u at a v (strides 1 and N), and along v at a u.
        let bottom = self.iso_curve::<N, M, 1, N>(v0, (u0, u1));
        let mut w = crossings(&bottom, pad, 0)?;
        let top = self.iso_curve::<N, M, 1, N>(v1, (u0, u1));
        w -= crossings(&top, pad, 0)?;
        // The corners bit for bit the same on both curves through them: the
        // polygon must close exactly.
        let mut right = self.iso_curve::<M, N, N, 1>(u1, (v0, v1));
        right[0] = bottom[N - 1];
        right[M - 1] = top[N - 1];
        w += crossings(&right, pad, 0)?;
        let mut left = self.iso_curve::<M, N, N, 1>(u0, (v0, v1));
        left[0] = bottom[0];
        left[M - 1] = top[0];
        w -= crossings(&left, pad, 0)?;
        Some(w)
    }

    /// The iso-parameter curve of the net with `L` points contracted at
    /// `at`, restricted to `[a, b]`: point `k` of the curve is
    /// `Σ_l B_l(at) · pts[k·ALONG + l·ACROSS]` (along `u` at a `v`: strides
    /// 1 and `n + 1`; along `v` at a `u`: the other way round).
    #[inline(always)]
    fn iso_curve<const K: usize, const L: usize, const ALONG: usize, const ACROSS: usize>(
        &self,
        at: f64,
        (a, b): (f64, f64),
    ) -> [DVec2; K] {
        let w = basis::<L>(at);
        let mut c = [DVec2::ZERO; K];
        for (l, wl) in w.iter().enumerate() {
            for (k, p) in c.iter_mut().enumerate() {
                *p += *wl * self.pts[k * ALONG + l * ACROSS];
            }
        }
        restrict_points(&mut c, a, b);
        c
    }
}

/// The signed crossings of the half-line `Y = 0, X > 0` by the chords of
/// the curve `c`, halved until each part's hull is clear of the ray by
/// `pad`.
fn crossings<const K: usize>(c: &[DVec2; K], pad: f64, halvings: u32) -> Option<i32> {
    // A hull clear of the closed half-line (the ray's point included): its
    // chord does not cross it either. Most parts end here.
    let (mut lo, mut hi) = (c[0], c[0]);
    for p in &c[1..] {
        lo = DVec2::new(
            if p.x < lo.x { p.x } else { lo.x },
            if p.y < lo.y { p.y } else { lo.y },
        );
        hi = DVec2::new(
            if p.x > hi.x { p.x } else { hi.x },
            if p.y > hi.y { p.y } else { hi.y },
        );
    }
    if lo.y > pad || hi.y < -pad || hi.x < -pad {
        return Some(0);
    }
    // A line through the ray's point with the whole hull on one side: the
    // one facing the chord's midpoint, which nearly always serves.
    let (a, b) = (c[0], c[K - 1]);
    let mid = a + b;
    let floor = pad * mid.length();
    if floor > 0.0 && c.iter().all(|p| mid.dot(*p) > floor) {
        return Some(chord_crossing(a, b));
    }
    if halvings == MAX_HALVINGS {
        return None;
    }
    let (l, r) = halves(c);
    Some(crossings(&l, pad, halvings + 1)? + crossings(&r, pad, halvings + 1)?)
}

/// The two halves of a curve at parameter ½; they share the middle point
/// exactly.
fn halves<const K: usize>(c: &[DVec2; K]) -> ([DVec2; K], [DVec2; K]) {
    let (mut l, mut r) = (*c, *c);
    let mut w = *c;
    for level in 1..K {
        for k in 0..K - level {
            w[k] = 0.5 * (w[k] + w[k + 1]);
        }
        l[level] = w[0];
        r[K - 1 - level] = w[K - 1 - level];
    }
    (l, r)
}

/// The Bernstein basis of order `K` (degree `K − 1`, at most 3) at `t`:
/// positive weights summing to one within rounding.
#[inline(always)]
fn basis<const K: usize>(t: f64) -> [f64; K] {
    let s = 1.0 - t;
    let mut b = [0.0; K];
    match K {
        1 => b[0] = 1.0,
        2 => (b[0], b[1]) = (s, t),
        3 => (b[0], b[1], b[2]) = (s * s, 2.0 * s * t, t * t),
        _ => (b[0], b[1], b[2], b[3]) = (s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t),
    }
    b
}

/// The signed crossing of the half-line `Y = 0, X > 0` by the chord from `a`
/// to `b`: +1 upwards, −1 downwards, 0 when it does not cross. An end on the
/// line counts as below it, so chords sharing an end count it once.
///
/// The crossing's abscissa has the sign of `a × b` (upwards) or of its
/// negative (downwards). When the chord straddles the line, `|a × b|` is
/// `|b.y − a.y|` times the abscissa, which is further from the ray than the
/// margin (the hull holds the chord), while its rounding is below
/// `ε·|b.y − a.y|` times the chord's reach, 64 times less: the sign is
/// exact.
#[inline]
fn chord_crossing(a: DVec2, b: DVec2) -> i32 {
    let cross = a.x * b.y - a.y * b.x;
    if a.y <= 0.0 && b.y > 0.0 && cross > 0.0 {
        1
    } else if b.y <= 0.0 && a.y > 0.0 && cross < 0.0 {
        -1
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A square in the plane `z = 0` of side 2 about the origin, winding
    /// once around rays through it and not at all around rays beside it.
    #[test]
    fn winds_once_around_the_rays_through_a_piece() {
        let pts: Vec<DVec3> = (0..16)
            .map(|k| {
                let (i, j) = ((k % 4) as f64, (k / 4) as f64);
                DVec3::new(
                    2.0 * i / 3.0 - 1.0,
                    2.0 * j / 3.0 - 1.0,
                    0.1 * (i - j).sin(),
                )
            })
            .collect();
        let patch = RationalBezierPatch::from_points(3, 3, &pts).unwrap();
        let winding = |x: f64, y: f64| {
            let ray = crate::geometry::Ray::new(DVec3::new(x, y, 5.0), DVec3::new(0.0, 0.0, -1.0));
            let framed = FramedNet::new(&patch, &RayFrame::new(&ray)).unwrap();
            framed.boundary_winding((0.0, 1.0, 0.0, 1.0))
        };
        assert_eq!(winding(0.1, -0.2).map(i32::abs), Some(1));
        assert_eq!(winding(1.5, 0.3), Some(0));
        assert_eq!(winding(-0.3, -1.2), Some(0));
        // A ray through the boundary: too close to tell.
        assert_eq!(winding(1.0, 0.0), None);
    }
}
