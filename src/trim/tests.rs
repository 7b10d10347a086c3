//! The point test against an independent even-odd test on densely sampled
//! curves, and the rectangle classes against point tests.

use super::*;
use crate::test_rng::Lcg;
use glam::DVec2;
use patchtrace_model::TrimCurveData;

fn line(a: [f64; 2], b: [f64; 2]) -> TrimCurveData {
    TrimCurveData {
        degree: 1,
        points: vec![[a[0], a[1], 1.0], [b[0], b[1], 1.0]],
        knots: None,
    }
}

/// A full circle as a clamped rational quadratic B-spline of 9 points (one
/// curve, four segments).
pub(crate) fn circle(c: [f64; 2], r: f64) -> TrimCurveData {
    let w = std::f64::consts::FRAC_1_SQRT_2;
    let p = |x: f64, y: f64, w: f64| [c[0] + r * x, c[1] + r * y, w];
    TrimCurveData {
        degree: 2,
        points: vec![
            p(1.0, 0.0, 1.0),
            p(1.0, 1.0, w),
            p(0.0, 1.0, 1.0),
            p(-1.0, 1.0, w),
            p(-1.0, 0.0, 1.0),
            p(-1.0, -1.0, w),
            p(0.0, -1.0, 1.0),
            p(1.0, -1.0, w),
            p(1.0, 0.0, 1.0),
        ],
        knots: Some(vec![
            0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 4.0, 4.0,
        ]),
    }
}

/// A random wavy cubic loop around `c`: star-shaped, so it does not cross
/// itself (the radius varies smoothly with the angle).
fn wavy(c: [f64; 2], r: f64, rng: &mut Lcg) -> Vec<TrimCurveData> {
    let k = 6;
    let amp: Vec<f64> = (0..3).map(|_| 0.25 * rng.next()).collect();
    let radius = |a: f64| {
        r * (1.0 + amp[0] * (2.0 * a).sin() + amp[1] * (3.0 * a).cos() + amp[2] * (5.0 * a).sin())
    };
    let at = |a: f64| [c[0] + radius(a) * a.cos(), c[1] + radius(a) * a.sin()];
    (0..k)
        .map(|i| {
            let a0 = i as f64 / k as f64 * std::f64::consts::TAU;
            let a1 = (i + 1) as f64 / k as f64 * std::f64::consts::TAU;
            // Interior points off the curve (a Bézier segment through none of
            // them), weights random: the curve is whatever they make.
            let m1 = at(a0 + (a1 - a0) / 3.0);
            let m2 = at(a0 + 2.0 * (a1 - a0) / 3.0);
            let end = if i + 1 == k { at(0.0) } else { at(a1) };
            TrimCurveData {
                degree: 3,
                points: vec![
                    [at(a0)[0], at(a0)[1], 1.0],
                    [m1[0], m1[1], 0.5 + rng.next()],
                    [m2[0], m2[1], 0.5 + rng.next()],
                    [end[0], end[1], 1.0],
                ],
                knots: None,
            }
        })
        .collect()
}

/// The exact curves as a dense polyline per loop (independent of the
/// flattening: uniform parameters, rational de Casteljau from the data).
fn dense(loops: &[Vec<TrimCurveData>]) -> Vec<Vec<DVec2>> {
    loops
        .iter()
        .map(|lp| {
            let mut out = Vec::new();
            for c in lp {
                for s in curve::segments(c) {
                    for k in 0..2000 {
                        out.push(curve::eval(&s.points, k as f64 / 2000.0));
                    }
                }
            }
            out
        })
        .collect()
}

/// Even-odd by crossing count with a horizontal half-line, and the distance
/// to the polyline.
fn reference(polys: &[Vec<DVec2>], q: DVec2) -> (bool, f64) {
    let mut odd = false;
    let mut dist = f64::INFINITY;
    for p in polys {
        for i in 0..p.len() {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            if (a.y > q.y) != (b.y > q.y) {
                let x = a.x + (q.y - a.y) * (b.x - a.x) / (b.y - a.y);
                if x > q.x {
                    odd = !odd;
                }
            }
            let d = b - a;
            let t = ((q - a).dot(d) / d.length_squared().max(1e-300)).clamp(0.0, 1.0);
            dist = dist.min((a + t * d - q).length());
        }
    }
    (odd, dist)
}

#[test]
fn points_agree_with_dense_even_odd() {
    let mut rng = Lcg(17);
    for case in 0..6 {
        let outer = vec![
            line([0.0, 0.0], [1.0, 0.0]),
            line([1.0, 0.0], [1.0, 1.0]),
            line([1.0, 1.0], [0.0, 1.0]),
            line([0.0, 1.0], [0.0, 0.0]),
        ];
        let loops = vec![
            outer,
            vec![circle([0.3, 0.3], 0.15)],
            wavy([0.68, 0.62], 0.2, &mut rng),
        ];
        let dom = ((0.0, 1.0), (0.0, 1.0));
        patchtrace_model::trim::validate_trim(&loops, dom).unwrap();
        let trim = Trim::new(&loops, dom);
        let polys = dense(&loops);
        let (mut checked, mut near) = (0, 0);
        for _ in 0..4000 {
            // Half the points close to a curve, to exercise the exact test.
            let mut q = DVec2::new(rng.next(), rng.next());
            if rng.next() < 0.5 {
                let p = &polys[1 + (rng.next() * 2.0) as usize];
                let c = p[(rng.next() * p.len() as f64) as usize];
                let r = 10f64.powf(-2.0 - 5.0 * rng.next());
                q = c + r * DVec2::new(rng.next() - 0.5, rng.next() - 0.5);
            }
            let (want, dist) = reference(&polys, q);
            // The dense polyline is within ~1e-7 of the curves; closer than
            // that, the reference cannot tell.
            if dist < 1e-6 {
                near += 1;
                continue;
            }
            checked += 1;
            assert_eq!(
                trim.contains(q.x, q.y),
                want,
                "case {case}: {q}, {dist:e} from a curve"
            );
        }
        assert!(checked > 3000 && near > 50, "{checked} {near}");
    }
}

#[test]
fn points_on_the_curves_are_in() {
    let loops = vec![vec![circle([0.5, 0.5], 0.3)]];
    let trim = Trim::new(&loops, ((0.0, 1.0), (0.0, 1.0)));
    let mut rng = Lcg(3);
    for _ in 0..2000 {
        let a = rng.next() * std::f64::consts::TAU;
        let q = DVec2::new(0.5 + 0.3 * a.cos(), 0.5 + 0.3 * a.sin());
        assert!(trim.contains(q.x, q.y), "{q}");
        // Within ε of the circle: in; farther than 2ε outside: out.
        let eps = trim.boundary_band();
        let out = DVec2::new(0.5, 0.5) + (0.3 + 0.9 * eps) * DVec2::new(a.cos(), a.sin());
        assert!(trim.contains(out.x, out.y), "{out}");
        let far = DVec2::new(0.5, 0.5) + (0.3 + 4.0 * eps) * DVec2::new(a.cos(), a.sin());
        assert!(!trim.contains(far.x, far.y), "{far}");
    }
}

#[test]
fn rectangles_agree_with_their_points() {
    let loops = vec![vec![circle([0.5, 0.5], 0.3)], vec![circle([0.5, 0.5], 0.1)]];
    let trim = Trim::new(&loops, ((0.0, 1.0), (0.0, 1.0)));
    let mut rng = Lcg(5);
    let mut seen = [0usize; 3];
    for _ in 0..3000 {
        let (u0, v0) = (rng.next(), rng.next());
        let s = 0.2 * rng.next();
        let (u1, v1) = ((u0 + s).min(1.0), (v0 + s).min(1.0));
        let class = trim.classify_rect(u0, u1, v0, v1);
        seen[class as usize] += 1;
        if class == RectClass::Mixed {
            continue;
        }
        for _ in 0..20 {
            let (u, v) = (u0 + (u1 - u0) * rng.next(), v0 + (v1 - v0) * rng.next());
            assert_eq!(
                trim.contains(u, v),
                class == RectClass::In,
                "{u} {v} in {class:?}"
            );
        }
    }
    assert!(seen.iter().all(|&n| n > 100), "{seen:?}");
}

#[test]
fn a_non_unit_domain_and_piece_views_map_parameters() {
    // A NURBS-like domain [2, 6] × [−1, 1], a circle hole in it.
    let dom = ((2.0, 6.0), (-1.0, 1.0));
    let loops = vec![
        vec![
            line([2.0, -1.0], [6.0, -1.0]),
            line([6.0, -1.0], [6.0, 1.0]),
            line([6.0, 1.0], [2.0, 1.0]),
            line([2.0, 1.0], [2.0, -1.0]),
        ],
        vec![circle([4.0, 0.0], 0.5)],
    ];
    patchtrace_model::trim::validate_trim(&loops, dom).unwrap();
    let trim = Trim::new(&loops, dom);
    assert!(!trim.contains(4.0, 0.0));
    assert!(trim.contains(3.0, 0.0));
    // The piece over [4, 6] × [0, 1]; its local (0, 0) is the hole's centre.
    let piece = TrimTest::new(&trim, (4.0, 6.0), (0.0, 1.0));
    assert!(!piece.contains(0.0, 0.0));
    assert!(piece.contains(0.5, 0.5));
    // Its sub-rectangle [0, ½]²: local (1, 0) is (5, 0), outside the hole.
    let sub = piece.restricted((0.0, 0.5, 0.0, 0.5));
    assert_eq!(sub.surface_uv(1.0, 0.0), (5.0, 0.0));
    assert!(sub.contains(1.0, 0.0));
    assert_eq!(sub.classify(0.0, 0.1, 0.0, 0.1), RectClass::Out);
    assert_eq!(piece.classify(0.5, 0.9, 0.5, 0.9), RectClass::In);
    // Touching the outer boundary (u = 6): a curve passes through it.
    assert_eq!(piece.classify(0.5, 1.0, 0.5, 0.9), RectClass::Mixed);
}
