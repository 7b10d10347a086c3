//! Accepting a root of a clipped box: Newton polish to ulps from the box
//! centre (a verified simple root), the test that a closest-hit box holds
//! only one root, and evaluation of the ray-frame net.

use super::hull::{restrict, Dir};
use super::Item;
use crate::intersect::PatchHit;
use crate::surface::BernsteinBasis;
use glam::{DVec2, DVec4};

/// Evaluate the ray-frame net: homogeneous value and first derivatives.
#[inline(always)]
fn eval_frame(root: &[DVec4], n: usize, m: usize, u: f64, v: f64) -> (DVec4, DVec4, DVec4) {
    let (bu, du) = BernsteinBasis::values_and_derivatives(n, u);
    let (bv, dv) = BernsteinBasis::values_and_derivatives(m, v);
    let (mut h, mut hu, mut hv) = (DVec4::ZERO, DVec4::ZERO, DVec4::ZERO);
    for j in 0..=m {
        let row = &root[j * (n + 1)..(j + 1) * (n + 1)];
        let (mut r0, mut r1) = (DVec4::ZERO, DVec4::ZERO);
        for i in 0..=n {
            r0 += bu[i] * row[i];
            r1 += du[i] * row[i];
        }
        h += bv[j] * r0;
        hu += bv[j] * r1;
        hv += dv[j] * r0;
    }
    (h, hu, hv)
}

pub(super) fn eval_hit(root: &[DVec4], n: usize, m: usize, u: f64, v: f64) -> PatchHit {
    let bu = BernsteinBasis::values(n, u);
    let bv = BernsteinBasis::values(m, v);
    let mut h = DVec4::ZERO;
    for j in 0..=m {
        let mut r = DVec4::ZERO;
        for i in 0..=n {
            r += bu[i] * root[j * (n + 1) + i];
        }
        h += bv[j] * r;
    }
    PatchHit { t: h.z / h.w, u, v }
}

/// Newton may step this far (parameter units) beyond the patch: a root on a
/// seam is, after rounding, as likely just outside the patch as inside; the
/// converged point is clamped back onto it.
pub(super) const EDGE_PAD: f64 = 1e-12;

/// How far beyond the patch (parameter units) the Newton run of a size-
/// accepted piece may go to tell a crossing just past the patch's edge
/// (the neighbour's) from one on the patch.
pub(super) const BEYOND: f64 = 1e-6;

/// The parameter region a polish of box `it` may converge in: the box,
/// widened by 10% (and a little more) on each side, within the patch
/// widened by [`EDGE_PAD`].
fn polish_region(it: &Item) -> (f64, f64, f64, f64) {
    let (wu, wv) = (it.u1 - it.u0, it.v1 - it.v0);
    let pad_u = 0.1 * wu + 1e-12;
    let pad_v = 0.1 * wv + 1e-12;
    (
        (it.u0 - pad_u).max(-EDGE_PAD),
        (it.u1 + pad_u).min(1.0 + EDGE_PAD),
        (it.v0 - pad_v).max(-EDGE_PAD),
        (it.v1 + pad_v).min(1.0 + EDGE_PAD),
    )
}

/// Whether the ray has at most one root in the polish region of box `it`.
///
/// Roots are the zeros of the polynomial map `G = (X, Y)` (the first two
/// homogeneous ray-frame coordinates; `W > 0`). For two points of the
/// (convex) region, `G(q) − G(p) = Δu·A + Δv·B` with `A` in the convex hull
/// of the control vectors of `∂G/∂u` and `B` in that of `∂G/∂v`; when every
/// pair of those control vectors has a determinant of the same strict sign,
/// `det(A, B) ≠ 0` and `G(q) = G(p)` forces `q = p`: `G` is injective, so it
/// has at most one zero there.
pub(super) fn single_root(
    root: &[DVec4],
    region: &mut Vec<DVec4>,
    n: usize,
    m: usize,
    it: &Item,
) -> bool {
    let (u0, u1, v0, v1) = polish_region(it);
    let (u0, u1, v0, v1) = (u0.max(0.0), u1.min(1.0), v0.max(0.0), v1.min(1.0));
    region.clear();
    region.extend_from_slice(root);
    restrict(region, n, m, Dir::U, u0, u1);
    restrict(region, n, m, Dir::V, v0, v1);
    injective(region, n, m)
}

/// Whether the ray-frame net's map `G = (X, Y)` is injective over its box
/// (so the ray crosses the piece at most once): every pair of control
/// vectors of `∂G/∂u` and `∂G/∂v` has a determinant of the same strict
/// sign (see [`single_root`]).
///
/// Each family of control vectors is reduced to the two extremes of the
/// cone it spans (which must be under 180°, or the test fails anyway); by
/// bilinearity, the determinants of the four extreme pairs decide all the
/// others: a vector of a cone is a non-negative combination of its extremes.
pub(super) fn injective(net: &[DVec4], n: usize, m: usize) -> bool {
    // Constant degrees for bicubic and biquadratic nets (see
    // `with_constant_degrees`).
    with_constant_degrees!(n, m, {
        let at = |i: usize, j: usize| {
            let q = net[j * (n + 1) + i];
            DVec2::new(q.x, q.y)
        };
        let du = |k: usize| {
            let (i, j) = (k % n, k / n);
            at(i + 1, j) - at(i, j)
        };
        let dv = |k: usize| {
            let (i, j) = (k % (n + 1), k / (n + 1));
            at(i, j + 1) - at(i, j)
        };
        let (Some((a_cw, a_ccw)), Some((b_cw, b_ccw))) =
            (cone(n * (m + 1), du), cone((n + 1) * m, dv))
        else {
            return false;
        };
        // The four extreme pairs: one strict sign, beyond the rounding of the
        // determinants and of the choice of extremes.
        let sign = a_cw.perp_dot(b_cw).signum();
        [(a_cw, b_cw), (a_cw, b_ccw), (a_ccw, b_cw), (a_ccw, b_ccw)]
            .iter()
            .all(|&(a, b)| {
                let det = a.perp_dot(b);
                let floor = 16.0 * f64::EPSILON;
                det * sign > 0.0
                    && det * det > floor * floor * a.length_squared() * b.length_squared()
            })
    })
}

/// The clockwise-most and counter-clockwise-most of the `k` vectors `at(i)`,
/// when they span a cone of less than 180° (none zero); `None` otherwise.
///
/// The cone grows one vector at a time: a vector outside it becomes its new
/// clockwise or counter-clockwise edge, whichever keeps the cone under 180°;
/// when neither does, the vectors span a half-plane or more.
#[inline(always)]
fn cone(k: usize, at: impl Fn(usize) -> DVec2) -> Option<(DVec2, DVec2)> {
    let first = at(0);
    if first == DVec2::ZERO || !first.is_finite() {
        return None;
    }
    let (mut cw, mut ccw) = (first, first);
    for i in 1..k {
        let a = at(i);
        let (from_cw, to_ccw) = (cw.perp_dot(a), a.perp_dot(ccw));
        // Inside (or on an edge): within 90° of the nearer edge, too, or an
        // opposite vector whose determinants round to zero would pass.
        if from_cw >= 0.0 && to_ccw >= 0.0 && (a.dot(cw) > 0.0 || a.dot(ccw) > 0.0) {
            continue;
        }
        if ccw.perp_dot(a) > 0.0 && from_cw > 0.0 {
            ccw = a;
        } else if a.perp_dot(cw) > 0.0 && to_ccw > 0.0 {
            cw = a;
        } else {
            return None;
        }
    }
    Some((cw, ccw))
}

/// Newton's method on the projected 2D system (Eq. 6–9) from the box centre,
/// used to polish a clipped box. Succeeds only when it converges inside the
/// box (slightly widened), so the box's own root is the one found; it iterates
/// until the residual reaches the rounding floor `res_floor` or the step is a
/// few ulps, so the point is exact whatever the parametrisation's speed.
pub(super) fn polish(
    root: &[DVec4],
    n: usize,
    m: usize,
    it: &Item,
    res_floor: f64,
) -> Option<PatchHit> {
    let centre = (0.5 * (it.u0 + it.u1), 0.5 * (it.v0 + it.v1));
    polish_newton(root, n, m, centre, polish_region(it), res_floor)
        .map(|h| clamp_hit(root, n, m, h))
}

/// Whether `(u, v)` is on the patch, up to [`EDGE_PAD`].
#[inline]
pub(super) fn on_patch(u: f64, v: f64) -> bool {
    let r = -EDGE_PAD..=1.0 + EDGE_PAD;
    r.contains(&u) && r.contains(&v)
}

/// A root found up to [`EDGE_PAD`] outside the patch, moved onto it.
pub(super) fn clamp_hit(root: &[DVec4], n: usize, m: usize, h: PatchHit) -> PatchHit {
    if (0.0..=1.0).contains(&h.u) && (0.0..=1.0).contains(&h.v) {
        h
    } else {
        eval_hit(root, n, m, h.u.clamp(0.0, 1.0), h.v.clamp(0.0, 1.0))
    }
}

/// Newton's method from `start`, failing when an iterate leaves `region`
/// (`(u0, u1, v0, v1)`, which may reach beyond the patch), the Jacobian is
/// ill-conditioned, or it does not converge in 12 steps. The point is not
/// clamped: see [`clamp_hit`].
pub(super) fn polish_newton(
    root: &[DVec4],
    n: usize,
    m: usize,
    start: (f64, f64),
    region: (f64, f64, f64, f64),
    res_floor: f64,
) -> Option<PatchHit> {
    // Constant degrees for bicubic and biquadratic nets (see
    // `with_constant_degrees`).
    with_constant_degrees!(n, m, {
        let (lo_u, hi_u, lo_v, hi_v) = region;
        let (mut u, mut v) = start;
        for _ in 0..12 {
            let (h, hu, hv) = eval_frame(root, n, m, u, v);
            // Off the patch the weight may vanish (wild weights): no root there.
            if !(h.w > 0.0) {
                return None;
            }
            let inv = 1.0 / h.w;
            let f = DVec2::new(h.x, h.y) * inv;
            if f.length() <= res_floor {
                return Some(PatchHit { t: h.z * inv, u, v });
            }
            let fu = (DVec2::new(hu.x, hu.y) - f * hu.w) * inv;
            let fv = (DVec2::new(hv.x, hv.y) - f * hv.w) * inv;
            let det = fu.x * fv.y - fu.y * fv.x;
            // Ill-conditioned relative to the tangents' own lengths: hand over.
            if !(det.abs() > 1e-10 * fu.length() * fv.length()) {
                return None;
            }
            let du = -(fv.y * f.x - fv.x * f.y) / det;
            let dv = -(-fu.y * f.x + fu.x * f.y) / det;
            u += du;
            v += dv;
            if !(u >= lo_u && u <= hi_u && v >= lo_v && v <= hi_v) {
                return None;
            }
            if du.abs() + dv.abs() <= 4.0 * f64::EPSILON {
                return Some(eval_hit(root, n, m, u, v));
            }
        }
        None
    })
}

#[cfg(test)]
mod tests {
    use super::injective;
    use glam::{DVec2, DVec4};

    /// The definition: every pair of control vectors of `∂G/∂u` and
    /// `∂G/∂v`, one strict sign (beyond a rounding floor of 64 ulps).
    fn every_pair(net: &[DVec4], n: usize, m: usize) -> bool {
        let at = |i: usize, j: usize| DVec2::new(net[j * (n + 1) + i].x, net[j * (n + 1) + i].y);
        let mut signs = Vec::new();
        for j in 0..=m {
            for i in 0..n {
                let a = at(i + 1, j) - at(i, j);
                for jj in 0..m {
                    for ii in 0..=n {
                        let b = at(ii, jj + 1) - at(ii, jj);
                        let det = a.perp_dot(b);
                        if det.abs() <= 64.0 * f64::EPSILON * a.length() * b.length() {
                            return false;
                        }
                        signs.push(det > 0.0);
                    }
                }
            }
        }
        signs.iter().all(|&s| s == signs[0])
    }

    /// A small xorshift generator (the tests' own, no dependency).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn the_cone_test_decides_as_every_pair_does() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut yes, mut no) = (0, 0);
        for case in 0..20_000 {
            let (n, m) = (1 + case % 4, 1 + (case / 4) % 4);
            // A skewed, sheared grid plus noise of every size: from clearly
            // injective to folded.
            let noise = [0.0, 0.05, 0.3, 1.0][(case / 16) % 4];
            let (sx, sy) = (rng.next() - 0.5, rng.next() - 0.5);
            let net: Vec<DVec4> = (0..=m)
                .flat_map(|j| (0..=n).map(move |i| (i, j)))
                .map(|(i, j)| (i as f64 / n as f64, j as f64 / m as f64))
                .map(|(x, y)| {
                    let w = 0.1 + rng.next();
                    let p = DVec2::new(x + sx * y, y + sy * x)
                        + noise * DVec2::new(rng.next() - 0.5, rng.next() - 0.5);
                    DVec4::new(w * p.x, w * p.y, rng.next(), w)
                })
                .collect();
            let (fast, slow) = (injective(&net, n, m), every_pair(&net, n, m));
            // Never injective where a pair says otherwise; the same answer
            // away from the rounding floor.
            assert!(
                !fast || slow,
                "case {case}: the cone test passed a net with a bad pair"
            );
            assert_eq!(fast, slow, "case {case} ({n}x{m}, noise {noise})");
            if fast {
                yes += 1;
            } else {
                no += 1;
            }
        }
        assert!(yes > 2000 && no > 2000, "{yes} injective, {no} not");
    }
}
