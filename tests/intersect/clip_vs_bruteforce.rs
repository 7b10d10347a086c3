//! Bézier clipping against an independent brute-force finder on random
//! rational patches (weights 1e-3..1e3, degrees 1..6) and rays.

use crate::common;
use common::brute::{self, random_patch, Brute};
use glam::DVec3;
use patchtrace::geometry::Ray;
use patchtrace::intersect::{clip_patch, ClipScratch, ClipStats, Query};
use patchtrace::surface::RationalBezierPatch;

use common::rng::Rng;

/// The random patches of a run: degrees `(n, m)`, wild weights or not.
#[derive(Clone, Copy)]
struct Kind {
    n: usize,
    m: usize,
    wild: bool,
}

/// One random patch of `kind`, `rays` rays at it, clipping at `tol` against
/// the brute-force finder.
fn check_patch(
    rng: &mut Rng,
    kind: Kind,
    rays: usize,
    tol: f64,
    stats: &mut ClipStats,
    compared: &mut usize,
) {
    let Kind { n, m, wild } = kind;
    let pts = random_patch(rng, n, m, wild);
    let patch = RationalBezierPatch::from_euclidean(n, m, &pts).unwrap();
    let mut scratch = ClipScratch::default();
    for k in 0..rays {
        // Half the rays aim at a random surface point, half are random lines
        // through the patch's neighbourhood.
        let o = 4.0 * rng.unit();
        let target = if k % 2 == 0 {
            let (u, v) = (rng.next(), rng.next());
            let p = brute::eval(n, m, &pts, u, v).0;
            DVec3::from(p)
        } else {
            DVec3::new(
                rng.range(-1.2, 1.2),
                rng.range(-1.2, 1.2),
                rng.range(-0.5, 0.5),
            )
        };
        let d = (target - o) * rng.range(0.5, 2.0);
        let ray = Ray::new(o, d);
        let got = clip_patch(&patch, &ray, tol, Query::Closest, &mut scratch, stats);
        let want = brute::closest(n, m, &pts, o.into(), d.into(), 0.0, f64::INFINITY);
        match (want, got) {
            (Brute::Undecided, _) => {}
            (Brute::Hit(t, u, v), Some(h)) => {
                let tang = brute::incidence(n, m, &pts, u, v, d.into());
                let tang2 = brute::incidence(n, m, &pts, h.u, h.v, d.into());
                if tang < 1e-4 || tang2 < 1e-4 {
                    continue; // tangent within tolerance: either answer is fine
                }
                *compared += 1;
                if (h.t - t).abs() > 1e-9 * t.abs().max(1.0) {
                    let pc = DVec3::from(brute::eval(n, m, &pts, h.u, h.v).0);
                    let pb = DVec3::from(brute::eval(n, m, &pts, u, v).0);
                    let dist = |p: DVec3| (p - o).cross(d.normalize()).length();
                    eprintln!("clip residual {:e} brute residual {:e}; tang {tang} {tang2}; pts {pts:?} o {:?} d {:?}", dist(pc), dist(pb), o, d);
                }
                assert!(
                    (h.t - t).abs() <= 1e-9 * t.abs().max(1.0),
                    "n={n} m={m} ray {k}: clip t={} brute t={t} (|Δ|={:e}) at uv ({},{}) vs ({u},{v})",
                    h.t,
                    (h.t - t).abs(),
                    h.u,
                    h.v
                );
                // The reported point is on the ray and on the surface.
                let p = DVec3::from(brute::eval(n, m, &pts, h.u, h.v).0);
                assert!(
                    (ray.at(h.t) - p).length() <= 1e-9 * (1.0 + p.length()),
                    "point off the surface by {:e}: n={n} m={m} ray {k} {h:?} pts {pts:?} o {o:?} d {d:?}",
                    (ray.at(h.t) - p).length()
                );
            }
            (Brute::Miss, None) => *compared += 1,
            (Brute::Hit(_, u, v), None) => {
                let tang = brute::incidence(n, m, &pts, u, v, d.into());
                assert!(
                    tang < 1e-4,
                    "n={n} m={m} ray {k}: clipping missed a transversal hit (|cos|={tang})"
                );
            }
            (Brute::Miss, Some(h)) => {
                let tang = brute::incidence(n, m, &pts, h.u, h.v, d.into());
                assert!(
                    tang < 1e-4,
                    "n={n} m={m} ray {k}: clipping reported a false hit t={} (|cos|={tang})",
                    h.t
                );
            }
        }
    }
}

#[test]
fn clipping_agrees_with_brute_force_on_random_rational_patches() {
    let mut rng = Rng(0xdeadbeefcafef00d);
    let mut stats = ClipStats::default();
    let mut compared = 0;
    for n in 1..=6 {
        for m in 1..=6 {
            for wild in [false, true] {
                check_patch(
                    &mut rng,
                    Kind { n, m, wild },
                    24,
                    1e-10,
                    &mut stats,
                    &mut compared,
                );
            }
        }
    }
    assert!(compared > 1400, "too few rays compared: {compared}");
    assert_eq!(stats.capped, 0);
    eprintln!("{stats:?} compared {compared}");
}

#[test]
fn default_tolerance_still_finds_the_same_hits() {
    // At the paper's Cv = 1e-4 the polish still lands on the same roots.
    let mut rng = Rng(42);
    let mut stats = ClipStats::default();
    let mut compared = 0;
    for (n, m) in [(3, 3), (2, 2), (1, 1), (5, 2)] {
        for wild in [false, true] {
            check_patch(
                &mut rng,
                Kind { n, m, wild },
                40,
                1e-4,
                &mut stats,
                &mut compared,
            );
        }
    }
    assert!(compared > 250);
}
