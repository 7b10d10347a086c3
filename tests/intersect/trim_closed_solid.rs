//! A closed solid of trimmed faces leaks no rays: the cylinder cut at a
//! slant (a trimmed NURBS side, a trimmed disc and a trimmed ellipse, each
//! trimmed to its own copy of the shared edges), read back from glTF. Rays
//! from inside, aimed at random, at the two rims (where two faces' trims
//! meet) and at the side's seam, must all hit; rays from outside aimed at a
//! rim point hit the (convex) solid no later than that point. Pure clipping
//! and the hybrid (scanlines sweeping round the rim, so Newton crosses from
//! face to face) alike.

use crate::common;
use common::rng::Rng;
use glam::DVec3;
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, Method, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::scene::{gltf_to_bytes, load_gltf_bytes, LoadOptions, Scene};
use patchtrace_converters::generate::slanted_cylinder;
use patchtrace_model::{ObjectData, SceneData, IDENTITY};
use std::path::Path;

const CX: f64 = 0.4;
const CZ: f64 = -0.2;
const R: f64 = 0.7;
const H0: f64 = 1.1;
const K: f64 = 0.6;

fn solid(scale: f64) -> Scene {
    let mut data = SceneData {
        objects: vec![ObjectData {
            name: "cut cylinder".into(),
            surfaces: slanted_cylinder(CX, CZ, R, H0, K),
            material: 0,
            transform: IDENTITY,
            instances: Vec::new(),
        }],
        materials: vec![patchtrace_model::MaterialData::diffuse("m", [0.5; 3], 0.5)],
        ..SceneData::default()
    };
    data.objects[0].transform[0] = scale;
    data.objects[0].transform[5] = scale;
    data.objects[0].transform[10] = scale;
    let bytes = gltf_to_bytes(&data, false).unwrap();
    load_gltf_bytes(&bytes, Path::new("solid.gltf"), &LoadOptions::default()).unwrap()
}

/// A point of the top rim (on the cut) and of the bottom rim at angle `a`.
fn rims(a: f64) -> [DVec3; 2] {
    let (x, z) = (CX + R * a.cos(), CZ - R * a.sin());
    [DVec3::new(x, H0 + K * (x - CX), z), DVec3::new(x, 0.0, z)]
}

/// A point well inside the solid.
fn inside(rng: &mut Rng) -> DVec3 {
    let a = rng.range(0.0, std::f64::consts::TAU);
    let rr = 0.8 * R * rng.next().sqrt();
    let (x, z) = (CX + rr * a.cos(), CZ + rr * a.sin());
    let top = H0 + K * (x - CX);
    DVec3::new(x, rng.range(0.05, top - 0.05), z)
}

#[test]
fn no_ray_leaves_the_solid_without_a_hit() {
    for scale in [1e-4, 1.0, 1e5] {
        let scene = solid(scale);
        assert_eq!(scene.surfaces.len(), 3);
        for method in [Method::Clip, Method::Hybrid] {
            let accel = ExactAccel::new(
                &scene,
                ExactOptions {
                    method,
                    ..ExactOptions::default()
                },
            );
            let mut rng = Rng(91);
            let mut ctx = TraceContext::default();
            let mut rays = 0;
            for _ in 0..40 {
                let o = inside(&mut rng);
                // Scanlines: a sweep round both rims, then the seam
                // (u = 0 = 4 on the side: x = CX + R, z = CZ), then random
                // directions.
                let n = 90;
                let mut lines: Vec<Vec<(DVec3, Option<DVec3>)>> = vec![Vec::new(); 3];
                for k in 0..n {
                    let a = rng.range(0.0, 0.02) + k as f64 / n as f64 * std::f64::consts::TAU;
                    let [top, bottom] = rims(a);
                    lines[0].push((top, Some(top)));
                    lines[1].push((bottom, Some(bottom)));
                }
                let seam_top = H0 + K * R;
                lines[2] = (0..n)
                    .map(|k| {
                        let y = seam_top * k as f64 / (n - 1) as f64;
                        let p = DVec3::new(CX + R, y, CZ);
                        (p, Some(p))
                    })
                    .chain((0..n).map(|_| (o + rng.unit(), None)))
                    .collect();
                for line in &lines {
                    let scan: Vec<Ray> = line
                        .iter()
                        .map(|(p, _)| Ray::new(o * scale, (*p - o) * scale))
                        .collect();
                    let mut hits = vec![None; scan.len()];
                    accel.closest_hits(&scan, &mut hits, &mut ctx);
                    for ((ray, h), (_, aim)) in scan.iter().zip(&hits).zip(line) {
                        rays += 1;
                        let h = h.unwrap_or_else(|| {
                            panic!("scale {scale:e} {method:?}: ray {ray:?} aimed at {aim:?} leaks")
                        });
                        if aim.is_some() {
                            // Aimed at a boundary point at t = 1: that is
                            // where it leaves.
                            assert!(
                                (h.t - 1.0).abs() < 1e-6,
                                "scale {scale:e} {method:?}: ray {ray:?} hit at t {}, not at its aim",
                                h.t
                            );
                        }
                        assert!(
                            accel.occluded(ray, &mut ctx),
                            "scale {scale:e}: shadow ray leaks"
                        );
                    }
                }
                // From outside, aimed at a rim: hit no later than the rim.
                for k in 0..30 {
                    let a = rng.range(0.0, std::f64::consts::TAU);
                    let aim = rims(a)[k % 2];
                    let from = aim + 3.0 * rng.unit();
                    let ray = Ray::new(from * scale, (aim - from) * scale);
                    let h = accel.closest_hit(&ray, &mut ctx);
                    assert!(
                        h.is_some_and(|h| h.t <= 1.0 + 1e-9),
                        "scale {scale:e} {method:?}: ray {ray:?} at the rim passes: {h:?}"
                    );
                }
            }
            assert!(rays > 10_000);
        }
    }
}
