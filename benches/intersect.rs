//! Criterion benchmarks of the intersector: teapot scanlines of primary rays
//! by pure Bézier clipping and by the hybrid, side by side.
//!
//! `cargo bench --bench intersect`

use criterion::{criterion_group, criterion_main, Criterion};
use glam::DVec3;
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, Hit, Method, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::scene::{load_scene, LoadOptions};
use std::hint::black_box;

fn scanlines(n: usize) -> Vec<Vec<Ray>> {
    // Rays towards the teapot (z-up data) from the front-left, rows across
    // the body, spout and handle.
    let eye = DVec3::new(-8.0, -9.0, 7.0);
    (0..n)
        .map(|row| {
            let z = 0.3 + 2.6 * row as f64 / n as f64;
            (0..256)
                .map(|k| {
                    let x = -3.6 + 7.4 * k as f64 / 255.0;
                    let target = DVec3::new(x * 0.75, -x * 0.66, z);
                    Ray::new(eye, target - eye)
                })
                .collect()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let scene = load_scene(
        std::path::Path::new("scenes/teapot.bpt"),
        &LoadOptions::default(),
    )
    .expect("teapot");
    let lines = scanlines(16);
    let mut group = c.benchmark_group("teapot_scanlines_16x256");
    for method in [Method::Clip, Method::Hybrid] {
        let accel = ExactAccel::new(
            &scene,
            ExactOptions {
                method,
                ..ExactOptions::default()
            },
        );
        let mut ctx = TraceContext::default();
        let mut hits: Vec<Option<Hit>> = vec![None; 256];
        group.bench_function(format!("{method:?}"), |b| {
            b.iter(|| {
                for l in &lines {
                    accel.closest_hits(black_box(l), &mut hits, &mut ctx);
                }
                black_box(&hits);
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
