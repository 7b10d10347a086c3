//! Geometry core: evaluation, derivatives, splits, NURBS → Bézier.
//! Expected values come from independent evaluators written here (direct
//! Bernstein sums, Cox–de Boor), never from the code under test.

use crate::common;

use glam::{DVec3, DVec4};
use patchtrace::surface::{NurbsSurface, RationalBezierPatch, SurfaceError};

use common::rng::Rng;

fn binom(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// Direct rational Bernstein sum, the textbook formula.
fn bezier_direct(n: usize, m: usize, pts: &[[f64; 4]], u: f64, v: f64) -> DVec3 {
    let mut num = DVec3::ZERO;
    let mut den = 0.0;
    for j in 0..=m {
        for i in 0..=n {
            let b = binom(n, i)
                * u.powi(i as i32)
                * (1.0 - u).powi((n - i) as i32)
                * binom(m, j)
                * v.powi(j as i32)
                * (1.0 - v).powi((m - j) as i32);
            let p = pts[j * (n + 1) + i];
            num += b * p[3] * DVec3::new(p[0], p[1], p[2]);
            den += b * p[3];
        }
    }
    num / den
}

fn random_patch(rng: &mut Rng, n: usize, m: usize, wlog: f64) -> Vec<[f64; 4]> {
    (0..(n + 1) * (m + 1))
        .map(|_| {
            [
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                10f64.powf(rng.range(-wlog, wlog)),
            ]
        })
        .collect()
}

#[test]
fn evaluation_matches_direct_bernstein_sum() {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    for n in 1..=7 {
        for m in [1, 2, 3, 5, 15] {
            let pts = random_patch(&mut rng, n, m, 1.0);
            let p = RationalBezierPatch::from_euclidean(n, m, &pts).unwrap();
            for _ in 0..10 {
                let (u, v) = (rng.next(), rng.next());
                let got = p.eval(u, v);
                let want = bezier_direct(n, m, &pts, u, v);
                assert!(
                    (got - want).length() < 1e-12,
                    "n={n} m={m}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn derivatives_match_finite_differences() {
    let mut rng = Rng(12345);
    for (n, m) in [(1, 1), (2, 3), (3, 3), (4, 2), (6, 5)] {
        let pts = random_patch(&mut rng, n, m, 0.5);
        let p = RationalBezierPatch::from_euclidean(n, m, &pts).unwrap();
        for _ in 0..10 {
            let (u, v) = (rng.range(0.1, 0.9), rng.range(0.1, 0.9));
            let h = 1e-5;
            let d = p.derivatives(u, v);
            let fu = (bezier_direct(n, m, &pts, u + h, v) - bezier_direct(n, m, &pts, u - h, v))
                / (2.0 * h);
            let fv = (bezier_direct(n, m, &pts, u, v + h) - bezier_direct(n, m, &pts, u, v - h))
                / (2.0 * h);
            let scale = 1.0 + d.du.length().max(d.dv.length());
            assert!((d.du - fu).length() < 1e-6 * scale, "du {n}{m}");
            assert!((d.dv - fv).length() < 1e-6 * scale, "dv {n}{m}");
            // Second derivatives from differences of the (checked) first ones.
            let h2 = 1e-4;
            let duu = (p.derivatives(u + h2, v).du - p.derivatives(u - h2, v).du) / (2.0 * h2);
            let duv = (p.derivatives(u, v + h2).du - p.derivatives(u, v - h2).du) / (2.0 * h2);
            let dvv = (p.derivatives(u, v + h2).dv - p.derivatives(u, v - h2).dv) / (2.0 * h2);
            let s2 = 1.0 + d.duu.length().max(d.dvv.length()).max(d.duv.length());
            assert!((d.duu - duu).length() < 1e-5 * s2, "duu {n}{m}");
            assert!((d.duv - duv).length() < 1e-5 * s2, "duv {n}{m}");
            assert!((d.dvv - dvv).length() < 1e-5 * s2, "dvv {n}{m}");
        }
    }
}

#[test]
fn splits_and_sub_patches_reproduce_the_parent() {
    let mut rng = Rng(777);
    for (n, m) in [(1, 2), (3, 3), (5, 4), (15, 2)] {
        let pts = random_patch(&mut rng, n, m, 1.5);
        let p = RationalBezierPatch::from_euclidean(n, m, &pts).unwrap();
        let t = rng.range(0.2, 0.8);
        let (a, b) = p.split_u(t);
        let (c, d) = p.split_v(t);
        let (u0, u1, v0, v1) = (
            rng.range(0.0, 0.4),
            rng.range(0.6, 1.0),
            rng.range(0.0, 0.4),
            rng.range(0.6, 1.0),
        );
        let s = p.sub_patch(u0, u1, v0, v1);
        for _ in 0..20 {
            let (x, y) = (rng.next(), rng.next());
            let tol = 1e-12;
            assert!((a.eval(x, y) - bezier_direct(n, m, &pts, x * t, y)).length() < tol);
            assert!(
                (b.eval(x, y) - bezier_direct(n, m, &pts, t + x * (1.0 - t), y)).length() < tol
            );
            assert!((c.eval(x, y) - bezier_direct(n, m, &pts, x, y * t)).length() < tol);
            assert!(
                (d.eval(x, y) - bezier_direct(n, m, &pts, x, t + y * (1.0 - t))).length() < tol
            );
            let want = bezier_direct(n, m, &pts, u0 + x * (u1 - u0), v0 + y * (v1 - v0));
            assert!((s.eval(x, y) - want).length() < tol, "sub-patch {n}{m}");
        }
        // The control-net bounds contain the surface.
        let bb = p.bounds();
        for _ in 0..50 {
            let q = p.eval(rng.next(), rng.next());
            assert!(q.cmpge(bb.min).all() && q.cmple(bb.max).all());
        }
    }
}

/// Cox–de Boor basis function N_{i,p}(t), straight from the recursion.
fn cox_de_boor(i: usize, p: usize, k: &[f64], t: f64) -> f64 {
    if p == 0 {
        // Half-open spans, except the very last span is closed at its end.
        let last = k[k.len() - 1];
        return if (k[i] <= t && t < k[i + 1]) || (t == last && k[i] < k[i + 1] && k[i + 1] == last)
        {
            1.0
        } else {
            0.0
        };
    }
    let mut r = 0.0;
    let d1 = k[i + p] - k[i];
    if d1 > 0.0 {
        r += (t - k[i]) / d1 * cox_de_boor(i, p - 1, k, t);
    }
    let d2 = k[i + p + 1] - k[i + 1];
    if d2 > 0.0 {
        r += (k[i + p + 1] - t) / d2 * cox_de_boor(i + 1, p - 1, k, t);
    }
    r
}

#[allow(clippy::too_many_arguments)]
fn nurbs_direct(
    p: usize,
    q: usize,
    nu: usize,
    nv: usize,
    ku: &[f64],
    kv: &[f64],
    pts: &[[f64; 4]],
    u: f64,
    v: f64,
) -> DVec3 {
    let mut num = DVec3::ZERO;
    let mut den = 0.0;
    for j in 0..nv {
        let bv = cox_de_boor(j, q, kv, v);
        if bv == 0.0 {
            continue;
        }
        for i in 0..nu {
            let b = cox_de_boor(i, p, ku, u) * bv;
            let c = pts[j * nu + i];
            num += b * c[3] * DVec3::new(c[0], c[1], c[2]);
            den += b * c[3];
        }
    }
    num / den
}

fn check_nurbs(p: usize, q: usize, nu: usize, nv: usize, ku: Vec<f64>, kv: Vec<f64>, seed: u64) {
    let mut rng = Rng(seed);
    let pts: Vec<[f64; 4]> = (0..nu * nv)
        .map(|_| {
            [
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
                10f64.powf(rng.range(-1.0, 1.0)),
            ]
        })
        .collect();
    let s = NurbsSurface::from_euclidean((p, q), (nu, nv), ku.clone(), kv.clone(), &pts).unwrap();
    let ((a0, a1), (b0, b1)) = s.domain();
    assert_eq!((a0, a1), (ku[p], ku[nu]));
    assert_eq!((b0, b1), (kv[q], kv[nv]));
    let pieces = s.to_bezier();
    let distinct = |k: &[f64], d: usize, n: usize| (d..n).filter(|&i| k[i] < k[i + 1]).count();
    assert_eq!(pieces.len(), distinct(&ku, p, nu) * distinct(&kv, q, nv));
    let scale: f64 = 2.0;
    for piece in &pieces {
        for _ in 0..25 {
            let (x, y) = (rng.next(), rng.next());
            let u = piece.u_range.0 + x * (piece.u_range.1 - piece.u_range.0);
            let v = piece.v_range.0 + y * (piece.v_range.1 - piece.v_range.0);
            let want = nurbs_direct(p, q, nu, nv, &ku, &kv, &pts, u, v);
            let got = piece.patch.eval(x, y);
            assert!(
                (got - want).length() <= 1e-12 * scale.max(want.length()),
                "p={p} q={q}: {got} vs {want} at ({u},{v})"
            );
        }
    }
}

#[test]
fn nurbs_pieces_agree_with_cox_de_boor() {
    // Clamped, interior knots of various multiplicities, non-uniform.
    check_nurbs(
        3,
        2,
        7,
        5,
        vec![0., 0., 0., 0., 0.2, 0.5, 0.5, 1., 1., 1., 1.],
        vec![0., 0., 0., 0.3, 0.7, 1., 1., 1.],
        1,
    );
    check_nurbs(
        2,
        2,
        9,
        5,
        vec![0., 0., 0., 1., 1., 2., 2., 3., 3., 4., 4., 4.],
        vec![0., 0., 0., 1., 1., 2., 2., 2.],
        2,
    );
    check_nurbs(
        1,
        4,
        3,
        6,
        vec![-1., -1., 0., 3., 3.],
        vec![0., 0., 0., 0., 0., 0.5, 1., 1., 1., 1., 1.],
        3,
    );
    check_nurbs(
        5,
        3,
        6,
        4,
        vec![0., 0., 0., 0., 0., 0., 1., 1., 1., 1., 1., 1.],
        vec![0., 0., 0., 0., 1., 1., 1., 1.],
        4,
    );
    // A repeated interior knot at full multiplicity p + 1 (a crease/discontinuity).
    check_nurbs(
        2,
        2,
        6,
        3,
        vec![0., 0., 0., 0.5, 0.5, 0.5, 1., 1., 1.],
        vec![0., 0., 0., 1., 1., 1.],
        5,
    );
}

#[test]
fn unclamped_nurbs_are_clamped_without_changing_the_surface() {
    // Uniform (unclamped) knots: the domain is [U_p, U_n].
    check_nurbs(
        3,
        2,
        7,
        6,
        (0..11).map(|i| i as f64).collect(),
        (0..9).map(|i| i as f64 * 0.5).collect(),
        6,
    );
    // Partly clamped: clamped at the start, not at the end.
    check_nurbs(
        2,
        3,
        6,
        5,
        vec![0., 0., 0., 1., 2., 3., 4., 5., 6.],
        vec![0., 0., 0., 0., 1., 2., 3., 4., 5.],
        7,
    );
}

#[test]
fn bad_surfaces_are_refused() {
    let p = |d: usize, e: usize, k: usize| {
        RationalBezierPatch::new(d, e, vec![DVec4::new(0.0, 0.0, 0.0, 1.0); k])
    };
    assert!(matches!(
        p(0, 1, 4),
        Err(SurfaceError::Degree { degree: 0 })
    ));
    assert!(matches!(
        p(16, 1, 34),
        Err(SurfaceError::Degree { degree: 16 })
    ));
    assert!(matches!(
        p(1, 1, 3),
        Err(SurfaceError::PointCount {
            expected: 4,
            found: 3
        })
    ));
    let mut pts = vec![[0.0, 0.0, 0.0, 1.0]; 4];
    pts[2][3] = 0.0;
    assert!(matches!(
        RationalBezierPatch::from_euclidean(1, 1, &pts),
        Err(SurfaceError::Weight { index: 2, .. })
    ));
    pts[2][3] = 1.0;
    pts[1][0] = f64::NAN;
    assert!(matches!(
        RationalBezierPatch::from_euclidean(1, 1, &pts),
        Err(SurfaceError::NonFinite { index: 1 })
    ));
    let good = vec![[0.0, 0.0, 0.0, 1.0]; 4];
    let n = |ku: Vec<f64>| {
        NurbsSurface::from_euclidean((1, 1), (2, 2), ku, vec![0., 0., 1., 1.], &good)
    };
    assert!(
        matches!(n(vec![0., 0., 1.]), Err(SurfaceError::Knots { .. })),
        "wrong length"
    );
    assert!(
        matches!(n(vec![0., 1., 0.5, 1.]), Err(SurfaceError::Knots { .. })),
        "decreasing"
    );
    assert!(
        matches!(
            n(vec![0., 0., f64::NAN, 1.]),
            Err(SurfaceError::Knots { .. })
        ),
        "NaN knot"
    );
    assert!(
        matches!(n(vec![1., 1., 1., 1.]), Err(SurfaceError::Knots { .. })),
        "empty domain"
    );
}

#[test]
fn normals_at_collapsed_edges_are_the_interior_limit() {
    // A cone-like patch: the v = 0 row collapsed to the apex (0, 0, 1),
    // the v = 1 row on a quarter circle of radius 1 at z = 0 (rational).
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let apex = [0.0, 0.0, 1.0, 1.0];
    let pts = vec![
        apex,
        [0.0, 0.0, 1.0, s],
        apex,
        [1.0, 0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0, s],
        [0.0, 1.0, 0.0, 1.0],
    ];
    let p = RationalBezierPatch::from_euclidean(2, 1, &pts).unwrap();
    assert!(p.edge_collapsed(0) && !p.edge_collapsed(2));
    for k in 0..=10 {
        let u = k as f64 / 10.0;
        let n0 = p.normal(u, 0.0);
        // Analytic cone normal along the generator through this u: the
        // generator direction g and the tangent circle direction t.
        let base = p.eval(u, 1.0);
        let g = base - DVec3::new(0.0, 0.0, 1.0);
        let t = DVec3::new(-base.y, base.x, 0.0);
        let want = t.cross(g).normalize() * -1.0;
        let want = if want.dot(p.normal(u, 0.5)) < 0.0 {
            -want
        } else {
            want
        };
        assert!((n0.length() - 1.0).abs() < 1e-12, "unit");
        assert!((n0 - want).length() < 1e-6, "u={u}: {n0} vs {want}");
        // Agrees with the regular normal just inside.
        assert!((n0 - p.normal(u, 1e-6)).length() < 1e-5);
    }
}

/// `first_derivatives` (Newton's evaluation, with fast paths for degrees
/// 1–3 and for equal weights) against the direct Bernstein sum and central
/// differences of it, for rational nets, polynomial nets (weights 1) and nets
/// whose weights are all one other number.
#[test]
fn first_derivatives_match_the_direct_sum() {
    let mut rng = Rng(777);
    for (n, m) in [(1, 1), (2, 2), (3, 3), (3, 2), (4, 4)] {
        for weights in ["rational", "one", "equal"] {
            let mut pts = random_patch(&mut rng, n, m, 0.5);
            let w = rng.range(0.5, 3.0);
            for q in &mut pts {
                match weights {
                    "one" => q[3] = 1.0,
                    "equal" => q[3] = w,
                    _ => {}
                }
            }
            let p = RationalBezierPatch::from_euclidean(n, m, &pts).unwrap();
            for _ in 0..10 {
                let (u, v) = (rng.range(0.1, 0.9), rng.range(0.1, 0.9));
                let (x, xu, xv) = p.first_derivatives(u, v);
                let want = bezier_direct(n, m, &pts, u, v);
                assert!(
                    (x - want).length() < 1e-12,
                    "{weights} {n}{m}: {x} vs {want}"
                );
                let h = 1e-5;
                let fu = (bezier_direct(n, m, &pts, u + h, v)
                    - bezier_direct(n, m, &pts, u - h, v))
                    / (2.0 * h);
                let fv = (bezier_direct(n, m, &pts, u, v + h)
                    - bezier_direct(n, m, &pts, u, v - h))
                    / (2.0 * h);
                let scale = 1.0 + xu.length().max(xv.length());
                assert!((xu - fu).length() < 1e-6 * scale, "{weights} du {n}{m}");
                assert!((xv - fv).length() < 1e-6 * scale, "{weights} dv {n}{m}");
            }
        }
    }
}

/// `taylor_bound` (what lets Newton skip its last evaluation) against the
/// actual remainder of the first-order expansion, from the direct Bernstein
/// sum and its central differences: random polynomial nets and
/// checkerboard nets (control points at ±1 alternately, the largest second
/// differences a net of that size can have), steps up to the whole patch.
/// Rational nets get no bound.
#[test]
fn taylor_bound_holds_for_polynomial_patches() {
    let mut rng = Rng(4242);
    for (n, m) in [(1, 1), (2, 2), (3, 3), (3, 2), (2, 4), (4, 4)] {
        for kind in ["random", "checkerboard"] {
            let mut pts = random_patch(&mut rng, n, m, 0.5);
            for (k, q) in pts.iter_mut().enumerate() {
                q[3] = 1.0;
                if kind == "checkerboard" {
                    let (i, j) = (k % (n + 1), k / (n + 1));
                    let s = if (i + j) % 2 == 0 { 1.0 } else { -1.0 };
                    *q = [s, -s, s, 1.0];
                }
            }
            let p = RationalBezierPatch::from_euclidean(n, m, &pts).unwrap();
            let c = p.taylor_bound().expect("a polynomial patch has a bound");
            let mut worst: f64 = 0.0;
            for _ in 0..200 {
                let (u, v) = (rng.range(0.0, 1.0), rng.range(0.0, 1.0));
                let (a, b) = (rng.range(-u, 1.0 - u), rng.range(-v, 1.0 - v));
                let h = 1e-6;
                let at = |x: f64, y: f64| bezier_direct(n, m, &pts, x, y);
                let du = (at(u + h, v) - at(u - h, v)) / (2.0 * h);
                let dv = (at(u, v + h) - at(u, v - h)) / (2.0 * h);
                let r = (at(u + a, v + b) - at(u, v) - a * du - b * dv).length();
                let bound = c * (a.abs() + b.abs()).powi(2);
                assert!(
                    r <= bound + 1e-8,
                    "{kind} {n}{m}: remainder {r} over the bound {bound}"
                );
                worst = worst.max(r / bound.max(1e-300));
            }
            // The bound is not vacuous: some steps come within a factor of
            // 30 of it.
            assert!(worst > 1.0 / 30.0, "{kind} {n}{m}: loosest ratio {worst}");
        }
    }
    let mut pts = random_patch(&mut rng, 3, 3, 0.5);
    pts[5][3] = 2.0;
    let rational = RationalBezierPatch::from_euclidean(3, 3, &pts).unwrap();
    assert!(rational.taylor_bound().is_none());
}
