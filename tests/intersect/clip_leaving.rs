//! Clipping a ray that leaves a patch from one of its points
//! (`clip_patch_leaving`: the boxes that hold only that root are dropped)
//! against the independent brute-force finder on the same ray: random
//! rational height fields, calm and folded (rays from a surface point often
//! meet the patch again), torus patches (concave on the hole side) and the
//! teapot's.
//!
//! The same on pieces of a patch holding the known root (the obstruction
//! grid's walk clips those), for rays leaving the root and for rays that
//! arrive at it, the segment ending before it (a Newton hit being
//! verified).
//!
//! Rays whose origin is nearly tangent (incidence below 1e-3), whose
//! brute-force hit is tangent (below 1e-4) or lies within 1e-6 of `tmin`
//! are left out: there either answer is right within tolerance.

use crate::common;
use common::brute::{self, random_patch, Brute};
use common::hybrid::load;
use common::rng::Rng;
use patchtrace::geometry::Ray;
use patchtrace::intersect::{clip_patch_leaving, ClipScratch, ClipStats, Query};
use patchtrace::surface::RationalBezierPatch;
use patchtrace_converters::generate::torus_patches;

/// The whole patch as a region.
const WHOLE: (f64, f64, f64, f64) = (0.0, 1.0, 0.0, 1.0);

/// What the rays of one run found: rays compared, rays that met the patch
/// again, and the clipping counters.
#[derive(Default)]
struct Tally {
    compared: usize,
    again: usize,
    stats: ClipStats,
}

/// Which rays a run shoots: from the root or toward it, on the whole patch
/// or on random pieces holding the root.
#[derive(Clone, Copy)]
struct Rays {
    arriving: bool,
    pieces: bool,
}

/// `rays` rays through random points `(u0, v0)` of `pts`, each clipped with
/// the point as the known root, on the whole patch or (`pieces`) on a random
/// piece holding it, the ray leaving the point or (`arriving`) arriving at
/// it with the segment ending just before it; both queries against the
/// brute-force finder on the piece.
fn check(
    rng: &mut Rng,
    (n, m): (usize, usize),
    pts: &[[f64; 4]],
    rays: usize,
    Rays { arriving, pieces }: Rays,
    tally: &mut Tally,
) {
    let patch = RationalBezierPatch::from_euclidean(n, m, pts).unwrap();
    let size = patch.bounds().diagonal();
    let mut scratch = ClipScratch::default();
    for k in 0..rays {
        let (u0, v0) = (rng.range(0.02, 0.98), rng.range(0.02, 0.98));
        let region = if pieces {
            (
                rng.range(0.0, u0),
                rng.range(u0, 1.0),
                rng.range(0.0, v0),
                rng.range(v0, 1.0),
            )
        } else {
            WHOLE
        };
        let (a, b, c, e) = region;
        let piece = patch.sub_patch(a, b, c, e).euclidean_points();
        let p = patch.eval(u0, v0);
        let d = rng.unit();
        if brute::incidence(n, m, pts, u0, v0, d.into()) < 1e-3 {
            continue;
        }
        // Leaving the point, or arriving at it from up to a patch size away.
        let ray = if arriving {
            let back = rng.range(0.1, 1.0) * size;
            Ray {
                tmin: 0.0,
                tmax: back * (1.0 - 1e-9),
                ..Ray::new(p - back * d, d)
            }
        } else {
            Ray {
                tmin: 1e-9 * size,
                ..Ray::new(p, d)
            }
        };
        let want = brute::closest(n, m, &piece, ray.o.into(), d.into(), ray.tmin, ray.tmax);
        let clear = match want {
            Brute::Undecided => false,
            Brute::Miss => true,
            Brute::Hit(t, u, v) => {
                brute::incidence(n, m, &piece, u, v, d.into()) >= 1e-4
                    && t > ray.tmin + 1e-6 * size
                    && t < ray.tmax - 1e-6 * size
            }
        };
        if !clear {
            continue;
        }
        let mut clip = |query| {
            let (s, st) = (&mut scratch, &mut tally.stats);
            clip_patch_leaving(&patch, region, None, (u0, v0), &ray, 1e-4, query, s, st)
        };
        let (closest, any) = (clip(Query::Closest), clip(Query::Any));
        tally.compared += 1;
        let what = if arriving { "arriving" } else { "leaving" };
        match want {
            Brute::Hit(t, u, v) => {
                tally.again += 1;
                let h = closest.unwrap_or_else(|| {
                    panic!("{n}x{m} {what} ray {k} on {region:?}: missed the root at t = {t}")
                });
                assert!(
                    (h.t - t).abs() <= 1e-9 * size && (h.u - u).abs() + (h.v - v).abs() < 1e-4,
                    "{n}x{m} {what} ray {k}: ({}, {}, {}) against ({t}, {u}, {v})",
                    h.t,
                    h.u,
                    h.v
                );
                let a =
                    any.unwrap_or_else(|| panic!("{n}x{m} {what} ray {k}: any-hit missed t = {t}"));
                assert!(
                    a.t > ray.tmin && a.t < ray.tmax,
                    "{n}x{m} {what} ray {k}: any-hit outside"
                );
            }
            _ => {
                assert!(
                    closest.is_none(),
                    "{n}x{m} {what} ray {k}: false hit {closest:?}"
                );
                assert!(
                    any.is_none(),
                    "{n}x{m} {what} ray {k}: false any-hit {any:?}"
                );
            }
        }
    }
}

/// [`check`] with `per` rays on random rational height fields of every
/// degree up to 4, calm and wild (folded), weights 1e-3..1e3.
fn random_patches(rng: &mut Rng, per: usize, rays: Rays, tally: &mut Tally) {
    for n in 1..=4 {
        for m in 1..=4 {
            for wild in [false, true] {
                let pts = random_patch(rng, n, m, wild);
                check(rng, (n, m), &pts, per, rays, tally);
            }
        }
    }
}

impl Tally {
    /// The run must exercise both answers and the shortcut itself.
    fn assert_exercised(&self, what: &str, compared: usize, again: usize) {
        let Tally {
            compared: c,
            again: a,
            stats,
        } = self;
        eprintln!("{what}: compared {c}, met again {a}, {stats:?}");
        assert!(*c > compared, "{what}: only {c} rays compared");
        assert!(*a > again, "{what}: only {a} rays met the patch again");
        assert!(
            stats.left_behind > *c as u64 / 2,
            "{what}: the known root's boxes were dropped only {} times",
            stats.left_behind
        );
    }
}

#[test]
fn rays_leaving_a_patch_find_what_brute_force_finds() {
    let mut rng = Rng(0x1eaf_cafe);
    let mut tally = Tally::default();
    let rays = Rays {
        arriving: false,
        pieces: false,
    };
    random_patches(&mut rng, 24, rays, &mut tally);
    // The torus (rational, concave on the hole side) and the teapot.
    let torus: Vec<_> = torus_patches(1.0, 0.35)
        .iter()
        .map(|p| RationalBezierPatch::from_euclidean(p.degree.0, p.degree.1, &p.points).unwrap())
        .collect();
    let teapot = load("teapot.gltf");
    let teapot = teapot.patches.iter().map(|p| p.patch.clone());
    for patch in torus.into_iter().chain(teapot) {
        let pts = patch.euclidean_points();
        check(&mut rng, patch.degree(), &pts, 12, rays, &mut tally);
    }
    tally.assert_exercised("whole patches", 800, 80);
}

#[test]
fn rays_leaving_or_reaching_a_root_on_a_piece_find_what_brute_force_finds() {
    let mut rng = Rng(0x9_1ece_5eed);
    let teapot = load("teapot.gltf");
    for arriving in [false, true] {
        let mut tally = Tally::default();
        let rays = Rays {
            arriving,
            pieces: true,
        };
        random_patches(&mut rng, 40, rays, &mut tally);
        for patch in teapot.patches.iter().map(|p| &p.patch) {
            let pts = patch.euclidean_points();
            check(&mut rng, patch.degree(), &pts, 16, rays, &mut tally);
        }
        let what = if arriving {
            "arriving on pieces"
        } else {
            "leaving on pieces"
        };
        tally.assert_exercised(what, 600, 40);
    }
}
