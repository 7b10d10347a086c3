//! The Embree baseline against the exact tracer: same hits away from
//! silhouettes, hit-point error that follows the tessellation tolerance.

use patchtrace::accel::{
    Accelerator, EmbreeAccel, ExactAccel, ExactOptions, Hit, Method, TraceContext,
};
use patchtrace::geometry::Ray;
use patchtrace::scene::{load_scene, LoadOptions, Scene};
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;

const RES: usize = 200;

fn load(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    load_scene(&p, &LoadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn camera_rays(scene: &Scene) -> Vec<Ray> {
    let cam = scene.camera_or_framing();
    let aspect = cam.aspect.unwrap_or(1.0);
    let mut rays = Vec::with_capacity(RES * RES);
    for j in 0..RES {
        for i in 0..RES {
            let x = 2.0 * (i as f64 + 0.5) / RES as f64 - 1.0;
            let y = 1.0 - 2.0 * (j as f64 + 0.5) / RES as f64;
            rays.push(Ray::new(cam.position, cam.direction(x, y, aspect)));
        }
    }
    rays
}

/// What a pixel sees: `None` for a miss, else (surface or mesh key, hit point, |cos θ|).
type Seen = Option<(i64, glam::DVec3, f64)>;

fn trace(acc: &dyn Accelerator, rays: &[Ray]) -> Vec<Seen> {
    rays.par_chunks(RES)
        .flat_map_iter(|row| {
            let mut ctx = TraceContext::default();
            let mut hits: Vec<Option<Hit>> = vec![None; row.len()];
            acc.closest_hits(row, &mut hits, &mut ctx);
            row.iter()
                .zip(hits)
                .map(|(r, h)| {
                    h.map(|h| {
                        let si = acc.interaction(r, &h);
                        let key = match si.surface {
                            Some(s) => s as i64,
                            None => -1 - si.material as i64,
                        };
                        (key, si.p, si.ng.dot(r.d.normalize()).abs())
                    })
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Pixels one of whose 8 neighbours has a different exact hit/miss or surface.
fn near_silhouette(exact: &[Seen]) -> Vec<bool> {
    let key = |k: usize| exact[k].map(|s| s.0);
    let mut out = vec![false; exact.len()];
    for j in 0..RES {
        for i in 0..RES {
            let k = j * RES + i;
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    let (ii, jj) = (i as i64 + di, j as i64 + dj);
                    if ii < 0 || jj < 0 || ii >= RES as i64 || jj >= RES as i64 {
                        continue;
                    }
                    if key(jj as usize * RES + ii as usize) != key(k) {
                        out[k] = true;
                    }
                }
            }
        }
    }
    out
}

struct Compare {
    /// Hit/miss disagreements away from silhouettes.
    hit_miss: usize,
    /// Hits on different surfaces away from silhouettes.
    surface: usize,
    /// Max hit-point distance / diagonal over same-surface hits away from silhouettes.
    max_err: f64,
    /// The same, times |cos θ| at the exact hit (the error along the normal).
    max_err_normal: f64,
    hits: usize,
}

fn compare(exact: &[Seen], emb: &[Seen], diag: f64) -> Compare {
    let sil = near_silhouette(exact);
    let mut c = Compare {
        hit_miss: 0,
        surface: 0,
        max_err: 0.0,
        max_err_normal: 0.0,
        hits: 0,
    };
    for k in 0..exact.len() {
        if sil[k] {
            continue;
        }
        match (exact[k], emb[k]) {
            (None, None) => {}
            (Some(x), Some(e)) if x.0 == e.0 => {
                c.hits += 1;
                let d = (x.1 - e.1).length() / diag;
                c.max_err = c.max_err.max(d);
                c.max_err_normal = c.max_err_normal.max(d * x.2);
            }
            (Some(_), Some(_)) => c.surface += 1,
            _ => c.hit_miss += 1,
        }
    }
    c
}

fn exact_of(scene: &Scene, rays: &[Ray]) -> Vec<Seen> {
    let acc = ExactAccel::new(
        scene,
        ExactOptions {
            method: Method::Clip,
            tolerance: 1e-10,
            ..ExactOptions::default()
        },
    );
    trace(&acc, rays)
}

#[test]
fn agrees_with_exact_away_from_silhouettes_and_error_follows_tolerance() {
    for name in ["teapot.gltf", "rings.gltf"] {
        let scene = load(name);
        let rays = camera_rays(&scene);
        let exact = exact_of(&scene, &rays);
        let mut prev: Option<f64> = None;
        for tol in [1e-2, 2.5e-3, 6.25e-4, 1.5625e-4, 1e-5] {
            let t0 = Instant::now();
            let emb = EmbreeAccel::new(&scene, tol).unwrap();
            let setup = t0.elapsed().as_secs_f64();
            let seen = trace(&emb, &rays);
            let diag = emb.tessellation().diagonal;
            let c = compare(&exact, &seen, diag);
            eprintln!(
                "{name} tol {tol:.3e}: {} tris, tess {:.3} s, build {:.3} s (total {setup:.3}), \
                 embree {:.1} MiB (peak {:.1}), total {:.1} MiB, deviation {:.3e}; \
                 {} hits compared, hit/miss {} surface {}, err {:.3e} (·cos {:.3e})",
                emb.tessellation().triangle_count(),
                emb.tessellation_seconds(),
                emb.build_seconds(),
                emb.embree_bytes() as f64 / 1048576.0,
                emb.embree_peak_bytes() as f64 / 1048576.0,
                emb.memory_bytes() as f64 / 1048576.0,
                emb.tessellation().max_deviation / diag,
                c.hits,
                c.hit_miss,
                c.surface,
                c.max_err,
                c.max_err_normal,
            );
            assert!(c.hits > RES * RES / 20, "{name}: too few hits to compare");
            assert_eq!(
                c.hit_miss, 0,
                "{name} tol {tol}: hit/miss differ off silhouettes"
            );
            // The error along the surface normal is what the tolerance bounds
            // (the distance along the ray grows as 1/|cos θ| at grazing hits:
            // measured up to 3.3× the tolerance on the teapot at 2.5e-3).
            assert!(
                c.max_err_normal <= tol,
                "{name} tol {tol}: normal error {:.3e}",
                c.max_err_normal
            );
            // Quadratic convergence: 4× less tolerance, 2× the resolution,
            // ~4× less error (measured 0.12–0.38; the 1e-2 step is left out,
            // its meshes are so coarse the lid and body swap). From 1.5625e-4
            // to 1e-5 (15.6×) the expected ratio is 0.064 (measured 0.056–0.07).
            if let Some(p) = prev {
                let ratio = c.max_err_normal / p;
                let ok = if tol == 1e-5 {
                    (0.03..=0.15).contains(&ratio)
                } else {
                    (0.08..=0.5).contains(&ratio)
                };
                assert!(ok, "{name} tol {tol}: error ratio {ratio:.3}");
            }
            if tol <= 2.5e-3 {
                prev = Some(c.max_err_normal);
            }
        }
    }
}

/// Throughput of single rays (not a correctness test): `cargo test --release
/// --features embree --test embree -- --ignored --nocapture`.
#[test]
#[ignore]
fn throughput_single_rays() {
    let scene = load("teapot.gltf");
    let cam = scene.camera_or_framing();
    let n = 1024;
    let rays: Vec<Ray> = (0..n * n)
        .map(|k| {
            let (i, j) = (k % n, k / n);
            let x = 2.0 * (i as f64 + 0.5) / n as f64 - 1.0;
            let y = 1.0 - 2.0 * (j as f64 + 0.5) / n as f64;
            Ray::new(cam.position, cam.direction(x, y, 1.0))
        })
        .collect();
    for tol in [1e-3, 1e-4, 1e-5] {
        let emb = EmbreeAccel::new(&scene, tol).unwrap();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let t0 = Instant::now();
            let hits: usize = pool.install(|| {
                rays.par_chunks(n)
                    .map(|row| {
                        let mut ctx = TraceContext::default();
                        let mut h = vec![None; row.len()];
                        emb.closest_hits(row, &mut h, &mut ctx);
                        h.iter().filter(|h| h.is_some()).count()
                    })
                    .sum()
            });
            (rays.len() as f64 / t0.elapsed().as_secs_f64() / 1e6, hits)
        };
        let (m1, hits) = run(1);
        let (m2, _) = run(2);
        eprintln!(
            "teapot tol {tol:e}: {} tris, build {:.3} s, {:.1} MiB Embree, {:.0}% hit, \
             {m1:.2} Mrays/s 1 thread, {m2:.2} Mrays/s 2 threads",
            emb.tessellation().triangle_count(),
            emb.build_seconds(),
            emb.embree_bytes() as f64 / 1048576.0,
            100.0 * hits as f64 / rays.len() as f64
        );
    }
}

#[test]
fn invalid_rays_miss_and_occlusion_matches_closest_hit() {
    let scene = load("teapot.gltf");
    let emb = EmbreeAccel::new(&scene, 1e-3).unwrap();
    let mut ctx = TraceContext::default();
    let c = emb.bounds().center();
    let far = c + glam::DVec3::new(0.0, 0.0, 10.0 * emb.bounds().diagonal());
    let toward = c - far;
    // The Debian build aborts on these unless they are sanitised.
    for r in [
        Ray::new(far, glam::DVec3::new(f64::NAN, 0.0, -1.0)),
        Ray::new(far, glam::DVec3::new(f64::INFINITY, 0.0, -1.0)),
        Ray::new(far, glam::DVec3::ZERO),
        Ray::with_range(far, toward, 1.0, 0.5),
        Ray::with_range(far, toward, 0.0, f64::NAN),
        Ray::new(far, glam::DVec3::new(1e-300, 0.0, 0.0)),
    ] {
        assert!(emb.closest_hit(&r, &mut ctx).is_none(), "{r:?}");
        assert!(!emb.occluded(&r, &mut ctx), "{r:?}");
    }
    let r = Ray::new(far, toward);
    let h = emb.closest_hit(&r, &mut ctx).expect("the centre is hit");
    assert!(emb.occluded(&r, &mut ctx));
    assert!(!emb.occluded(&Ray::with_range(far, toward, 0.0, 0.99 * h.t), &mut ctx));
    let si = emb.interaction(&r, &h);
    assert!((si.p - r.at(h.t)).length() < 1e-5 * emb.bounds().diagonal());
    assert!(
        si.p_error > 0.0
            && si.p_error < 1e-5 * emb.bounds().diagonal() + 1e-5 * si.p.abs().max_element()
    );
}

/// A batch (16-wide packets) finds what single rays find, lane by lane,
/// including rays Embree must not see mixed in with good ones (which must
/// neither abort the Debian build nor disturb their neighbours).
#[test]
fn packets_agree_with_single_rays() {
    let scene = load("teapot.gltf");
    let emb = EmbreeAccel::new(&scene, 1e-3).unwrap();
    let mut rays = camera_rays(&scene);
    // Poison some lanes of some packets (and leave a ragged last packet).
    for (k, r) in rays.iter_mut().enumerate().filter(|(k, _)| k % 37 == 5) {
        *r = match k % 3 {
            0 => Ray::new(r.o, glam::DVec3::new(f64::NAN, 0.0, -1.0)),
            1 => Ray::new(r.o, glam::DVec3::ZERO),
            _ => Ray::with_range(r.o, r.d, 1.0, 0.5),
        };
    }
    rays.truncate(rays.len() - 7);
    let mut ctx = TraceContext::default();
    let mut batch = vec![None; rays.len()];
    emb.closest_hits(&rays, &mut batch, &mut ctx);
    let (mut hits, mut differ) = (0, 0);
    for (r, b) in rays.iter().zip(&batch) {
        let single = emb.closest_hit(r, &mut ctx);
        match (single, b) {
            (Some(s), Some(b)) => {
                hits += 1;
                // The packet kernels may round differently from the single
                // ray's, and pick the other triangle of a shared edge.
                assert!((s.t - b.t).abs() <= 1e-5 * s.t, "{r:?}: {} vs {}", s.t, b.t);
                if s.prim != b.prim {
                    differ += 1;
                }
            }
            (None, None) => {}
            _ => differ += 1,
        }
        if !(r.d.is_finite() && r.d != glam::DVec3::ZERO && r.tmax > r.tmin) {
            assert!(b.is_none(), "an invalid ray hit: {r:?}");
        }
    }
    assert!(hits > rays.len() / 10, "{hits} hits");
    assert!(
        differ * 1000 <= rays.len(),
        "{differ} of {} rays differ",
        rays.len()
    );
}
