//! Convex pieces (beyond the paper): a region of a surface that bends away
//! from one side of every one of its tangent planes. A ray through a point
//! of such a region, on that side (leaving it, or arriving at it), meets the
//! region nowhere else, however grazing the ray: the proof a crossing cone
//! cannot give near the terminator of a lit sphere, or for the neighbours of
//! a Newton hit that a grazing camera ray passes over.
//!
//! For a polynomial net over a parameter rectangle, Taylor's formula with
//! integral remainder along the segment from `x` to `y` gives
//! `n·(P(y) − P(x)) = ∫₀¹ (1 − s)·Δᵀ H(x + sΔ) Δ ds` with `H` the matrix of
//! `n·P_uu`, `n·P_uv`, `n·P_vv` and `n` the normal at `x` (orthogonal to
//! `P_u`, `P_v` there). The second derivatives are Bézier nets of the
//! control points' second differences, so their values lie in the hulls of
//! those; the normal lies in the region's crossing cone. When `H` is
//! negative definite for every normal of the cone and every point, the
//! region lies below each of its tangent planes (on the side `−n`); when
//! positive definite, above. A rational net gets the same argument on the
//! polynomial `w·(n·P − n·P(x))` (see [`bending`]): tori and spheres are
//! proven as well.

use super::build::Net;
use super::cone::CrossingCone;
use glam::DVec3;

/// The region bends away from the side its cone's axis points to (lies
/// below every tangent plane, normals oriented along the axis).
pub(super) const BENDS_FROM_AXIS: u8 = 1;

/// The region bends away from the side opposite its cone's axis.
pub(super) const BENDS_TO_AXIS: u8 = 2;

/// Which way the region with net `net` and normal cone `cone` provably
/// bends ([`BENDS_FROM_AXIS`], [`BENDS_TO_AXIS`] or 0 when neither is
/// proven). `cone` must bound the normals `P_u × P_v` (the generator cone,
/// not a planar stand-in); `polynomial`: the net's weights are all equal.
///
/// A rational net `P = H/w` (weights positive) gets the same proof on
/// `F(y) = n·H(y) − (n·P(x))·w(y) = w(y)·(n·P(y) − n·P(x))`, a polynomial of
/// the net's degrees with the sign of the height over the tangent plane at
/// `x`: `F(x) = 0`, and `∇F(x) = 0` because `H_u = w_u·P + w·P_u` and `n` is
/// normal to `P_u`, `P_v` there. Its second derivatives have the Bernstein
/// coefficients `n·(D − e·P(x))`, with `D` a second difference of the
/// homogeneous points and `e` the same difference of the weights; `P(x)`
/// lies in the box of the Euclidean control points.
pub(super) fn bending(net: &Net, cone: &CrossingCone, polynomial: bool) -> u8 {
    let (n, m) = (net.n, net.m);
    // A degree-1 direction has no second derivative along it: the form
    // cannot be definite.
    if n < 2 || m < 2 || !(cone.sin_half < 1.0) {
        return 0;
    }
    if !polynomial && !net.pts.iter().all(|h| h.w > 0.0) {
        return 0;
    }
    let sin = cone.sin_half;
    let cos = (1.0 - sin * sin).max(0.0).sqrt();
    let a = cone.axis;
    // The range of `n·w` over the cone's unit normals `n`.
    let range = |w: DVec3| {
        let along = a.dot(w);
        let across = sin * (w - along * a).length();
        let (hi, lo) = if along >= 0.0 {
            (along, cos * along)
        } else {
            (cos * along, along)
        };
        (lo - across, hi + across)
    };
    // What the differences are taken of: Euclidean points with no weight
    // term for a polynomial net; homogeneous points and weights otherwise,
    // `P(x)` anywhere in the box `centre ± half`, and the magnitude of the
    // coefficients of `F` (for the rounding floor).
    let (mut centre, mut half, mut size) = (DVec3::ZERO, 0.0, 0.0f64);
    if !polynomial {
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for h in net.pts {
            let e = h.truncate() / h.w;
            lo = lo.min(e);
            hi = hi.max(e);
        }
        centre = 0.5 * (lo + hi);
        half = (0.5 * (hi - lo)).length();
        let reach = lo.abs().max(hi.abs()).max_element();
        for h in net.pts {
            size = size.max(h.truncate().abs().max_element() + h.w * reach);
        }
    }
    let point = |i: usize, j: usize| {
        if polynomial {
            (net.euclid(i, j), 0.0)
        } else {
            let h = net.at(i, j);
            (h.truncate(), h.w)
        }
    };
    // Bounds of `n·(D − e·p)` over the cone and the box of `p`.
    let bound = |(d, e): (DVec3, f64)| {
        let (lo, hi) = range(d - e * centre);
        let r = e.abs() * half;
        (lo - r, hi + r)
    };
    let diff = |(a, wa): (DVec3, f64), (b, wb): (DVec3, f64), (c, wc): (DVec3, f64)| {
        (a - 2.0 * b + c, wa - 2.0 * wb + wc)
    };
    // Bounds of each second derivative's normal component over the region
    // and the cone, scaled as the derivatives are.
    let (mut uu, mut vv, mut uv) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    let widen = |acc: &mut (f64, f64), (lo, hi): (f64, f64), k: f64| {
        acc.0 = acc.0.min(k * lo);
        acc.1 = acc.1.max(k * hi);
    };
    let (nf, mf) = (n as f64, m as f64);
    for j in 0..=m {
        for i in 0..=n {
            if polynomial {
                size = size.max(net.euclid(i, j).abs().max_element());
            }
            if i + 2 <= n {
                let w = diff(point(i + 2, j), point(i + 1, j), point(i, j));
                widen(&mut uu, bound(w), nf * (nf - 1.0));
            }
            if j + 2 <= m {
                let w = diff(point(i, j + 2), point(i, j + 1), point(i, j));
                widen(&mut vv, bound(w), mf * (mf - 1.0));
            }
            if i < n && j < m {
                let (p11, p10, p01, p00) = (
                    point(i + 1, j + 1),
                    point(i + 1, j),
                    point(i, j + 1),
                    point(i, j),
                );
                let w = (p11.0 - p10.0 - p01.0 + p00.0, p11.1 - p10.1 - p01.1 + p00.1);
                widen(&mut uv, bound(w), nf * mf);
            }
        }
    }
    // Rounding of the differences and products: far below any curvature
    // this proof can use.
    let floor = 1e-9 * size * nf.max(mf) * nf.max(mf);
    let twist = uv.0.abs().max(uv.1.abs()) + floor;
    // Definite for every (A, B, C) in the boxes: one sign of A and C beyond
    // the floor, and A·C > B² at the smallest |A|, |C| and largest |B|.
    let definite = |a: f64, c: f64| a > floor && c > floor && a * c > twist * twist;
    if definite(-uu.1, -vv.1) {
        BENDS_FROM_AXIS
    } else if definite(uu.0, vv.0) {
        BENDS_TO_AXIS
    } else {
        0
    }
}
