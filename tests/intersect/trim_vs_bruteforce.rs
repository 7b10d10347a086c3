//! Trimmed patches against an independent computation: for random trimmed
//! patches and rays, the hit is the nearest root of the untrimmed surface
//! (the brute-force finder) whose `(u, v)` passes an independent even-odd
//! test (analytic: inside the outline, outside every round hole), for pure
//! clipping and the hybrid (closest hits along scanlines, so Newton runs and
//! its trimmed-away roots must not end the search) and for shadow rays, at
//! scales 1e-4, 1 and 1e5.

use crate::common;
use common::brute::{self, Brute};
use common::rng::Rng;
use glam::DVec3;
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, Method, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::scene::Scene;
use patchtrace::surface::RationalBezierPatch;
use patchtrace::trim::Trim;
use patchtrace_converters::generate::{circle_trim, rectangle_trim};
use patchtrace_model::TrimLoopData;
use std::sync::Arc;

/// The trim: an outline inset from the domain's edge and round holes, with
/// its analytic even-odd test (`None` within `margin` of a boundary).
struct Holes {
    inset: f64,
    circles: Vec<([f64; 2], f64)>,
}

impl Holes {
    fn random(rng: &mut Rng) -> Self {
        let inset = rng.range(0.02, 0.1);
        let mut circles: Vec<([f64; 2], f64)> = Vec::new();
        while circles.len() < 3 {
            let r = rng.range(0.08, 0.2);
            let c = [rng.range(0.15 + r, 0.85 - r), rng.range(0.15 + r, 0.85 - r)];
            let apart = circles.iter().all(|(d, s)| {
                ((c[0] - d[0]).powi(2) + (c[1] - d[1]).powi(2)).sqrt() > r + s + 0.02
            });
            if apart {
                circles.push((c, r));
            }
        }
        Holes { inset, circles }
    }

    fn loops(&self) -> Vec<TrimLoopData> {
        let (a, b) = (self.inset, 1.0 - self.inset);
        let mut l = vec![rectangle_trim((a, b), (a, b))];
        l.extend(self.circles.iter().map(|&(c, r)| vec![circle_trim(c, r)]));
        l
    }

    fn keep(&self, u: f64, v: f64, margin: f64) -> Option<bool> {
        let (a, b) = (self.inset, 1.0 - self.inset);
        let d_out = (u - a).min(b - u).min(v - a).min(b - v);
        if d_out.abs() < margin {
            return None;
        }
        let mut inside = d_out > 0.0;
        for &(c, r) in &self.circles {
            let d = ((u - c[0]).powi(2) + (v - c[1]).powi(2)).sqrt() - r;
            if d.abs() < margin {
                return None;
            }
            if d < 0.0 {
                inside = false;
            }
        }
        Some(inside)
    }
}

/// A random wavy patch of degree `(n, m)` at `scale` about `offset`, with
/// moderate weights.
fn random_patch(rng: &mut Rng, n: usize, m: usize, scale: f64, offset: DVec3) -> Vec<[f64; 4]> {
    let mut pts = Vec::new();
    for j in 0..=m {
        for i in 0..=n {
            let x = i as f64 / n as f64 * 2.0 - 1.0 + 0.1 * rng.range(-1.0, 1.0);
            let y = j as f64 / m as f64 * 2.0 - 1.0 + 0.1 * rng.range(-1.0, 1.0);
            let z = 0.6 * rng.range(-1.0, 1.0);
            let p = offset + scale * DVec3::new(x, y, z);
            pts.push([p.x, p.y, p.z, rng.log_range(0.3, 3.0)]);
        }
    }
    pts
}

fn opts(method: Method) -> ExactOptions {
    ExactOptions {
        method,
        tolerance: 1e-6,
        ..ExactOptions::default()
    }
}

#[test]
fn hits_are_the_nearest_kept_roots_at_every_scale() {
    let mut rng = Rng(0x7219);
    let (mut compared, mut kept_farther, mut undecided) = (0usize, 0usize, 0usize);
    for &scale in &[1e-4, 1.0, 1e5] {
        for case in 0..8 {
            let (n, m) = (2 + rng.below(2), 1 + rng.below(3));
            let offset = DVec3::new(3.0, -2.0, 1.0) * scale;
            let pts = random_patch(&mut rng, n, m, scale, offset);
            let holes = Holes::random(&mut rng);
            let patch = RationalBezierPatch::from_euclidean(n, m, &pts).unwrap();
            let mut scene = Scene::from_patches(vec![patch]);
            let loops = holes.loops();
            patchtrace_model::trim::validate_trim(&loops, ((0.0, 1.0), (0.0, 1.0))).unwrap();
            scene.patches[0].trim = Some(Arc::new(Trim::new(&loops, ((0.0, 1.0), (0.0, 1.0)))));
            let clip = ExactAccel::new(&scene, opts(Method::Clip));
            let hybrid = ExactAccel::new(&scene, opts(Method::Hybrid));
            // Scanlines from one eye sweeping across the patch, so the
            // hybrid's Newton is seeded ray after ray.
            let eye = offset + scale * (4.0 * rng.unit() + DVec3::new(0.0, 0.0, 2.0));
            for row in 0..12 {
                let b = -1.3 + 2.6 * row as f64 / 11.0;
                let rays: Vec<Ray> = (0..48)
                    .map(|k| {
                        let a = -1.3 + 2.6 * k as f64 / 47.0;
                        let target = offset + scale * DVec3::new(a, b, 0.0);
                        Ray::new(eye, target - eye)
                    })
                    .collect();
                let mut hits = vec![None; rays.len()];
                let mut ctx = TraceContext::default();
                hybrid.closest_hits(&rays, &mut hits, &mut ctx);
                let mut cctx = TraceContext::default();
                for (ray, hy) in rays.iter().zip(&hits) {
                    let cl = clip.closest_hit(ray, &mut cctx);
                    let want = brute::closest_kept(
                        n,
                        m,
                        &pts,
                        ray.o.into(),
                        ray.d.into(),
                        (0.0, f64::INFINITY),
                        &|u, v| holes.keep(u, v, 1e-6),
                    );
                    let untrimmed =
                        brute::closest(n, m, &pts, ray.o.into(), ray.d.into(), 0.0, f64::INFINITY);
                    let what = format!("scale {scale:e} case {case} ray {ray:?}");
                    match want {
                        Brute::Undecided => undecided += 1,
                        Brute::Miss => {
                            assert!(cl.is_none(), "{what}: clip hit {cl:?}, brute misses");
                            assert!(hy.is_none(), "{what}: hybrid hit {hy:?}, brute misses");
                            let any = clip.occluded(ray, &mut cctx);
                            assert!(!any, "{what}: a shadow ray is blocked, brute misses");
                            compared += 1;
                        }
                        Brute::Hit(t, u, v) => {
                            for (name, h) in [("clip", cl), ("hybrid", *hy)] {
                                let h = h.unwrap_or_else(|| {
                                    panic!("{what}: {name} misses, brute hits t {t} at ({u}, {v})")
                                });
                                assert!(
                                    (h.t - t).abs() <= 1e-7 * t,
                                    "{what}: {name} t {} (u {}, v {}), brute t {t} at ({u}, {v})",
                                    h.t,
                                    h.u,
                                    h.v
                                );
                                assert_eq!(
                                    holes.keep(h.u, h.v, 1e-9),
                                    Some(true),
                                    "{what}: {name}"
                                );
                            }
                            assert!(clip.occluded(ray, &mut cctx), "{what}: shadow ray passes");
                            let short = Ray {
                                tmax: 0.999 * t,
                                ..*ray
                            };
                            let blocked = clip.occluded(&short, &mut cctx);
                            let nearer = brute::closest_kept(
                                n,
                                m,
                                &pts,
                                ray.o.into(),
                                ray.d.into(),
                                (0.0, 0.999 * t),
                                &|u, v| holes.keep(u, v, 1e-6),
                            );
                            if !matches!(nearer, Brute::Undecided) {
                                assert!(
                                    !blocked,
                                    "{what}: a shadow ray ending before the hit is blocked"
                                );
                            }
                            if matches!(untrimmed, Brute::Hit(t0, ..) if t0 < t * (1.0 - 1e-9)) {
                                kept_farther += 1;
                            }
                            compared += 1;
                        }
                    }
                }
            }
        }
    }
    eprintln!("{compared} rays compared, {kept_farther} hit a farther root past a trimmed one, {undecided} undecided");
    assert!(compared > 10_000, "{compared}");
    assert!(
        kept_farther >= 50,
        "too few rays test the next root: {kept_farther}"
    );
}
