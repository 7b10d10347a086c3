//! A ray tangent to a surface at a pole, where the hybrid's fallback once
//! did 5,000 times the work of plain clipping (issue #15): rays in the
//! plane z = 0 through the centre of Newell's teapot, whose bottom patches
//! collapse to that point and only touch the plane there (their height is
//! 0.075·B₂(v) + 0.15·B₃(v) in the data, zero only at v = 0).
//!
//! Reference: the touching point, the origin, known from the data (no other
//! part of the teapot reaches down to z = 0). The cost: Bézier clipping
//! boxes counted by the tracer for the hybrid and for pure clipping.

use crate::common;
use common::hybrid::*;
use glam::DVec3;
use patchtrace::accel::{Accelerator, ExactAccel, Method, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::intersect::NewtonVariant;

/// The teapot's size: its bounding box's diagonal is about 7.
const SIZE: f64 = 7.0;

#[test]
fn tangent_rays_at_the_bottom_pole_cost_the_hybrid_at_most_twice_clipping() {
    let scene = load("teapot.bpt");
    let clip = ExactAccel::new(&scene, opts(Method::Clip, 1e-4, NewtonVariant::Full));
    let hybrid = ExactAccel::new(&scene, opts(Method::Hybrid, 1e-4, NewtonVariant::Full));
    let (mut clip_boxes, mut hybrid_boxes) = (0u64, 0u64);
    // The ray first (along -y), then directions all around.
    let angles = (0..24).map(|k| -std::f64::consts::FRAC_PI_2 + k as f64 * 0.2618);
    for (k, a) in angles.enumerate() {
        let d = DVec3::new(a.cos(), a.sin(), 0.0);
        let ray = Ray::new(-10.0 * d, d);
        let mut boxes = [0u64; 2];
        for (i, accel) in [&clip, &hybrid].into_iter().enumerate() {
            // A fresh context: no Newton seed, the fallback alone.
            let mut ctx = TraceContext::default();
            let hit = accel
                .closest_hit(&ray, &mut ctx)
                .unwrap_or_else(|| panic!("ray {k} (angle {a:.3}): no hit on method {i}"));
            let p = accel.interaction(&ray, &hit).p;
            // A tangent touch is a double root: within 1e-12 of the ray for
            // about 1e-6 along it, so the point is known to about that.
            assert!(
                p.length() <= 1e-5 * SIZE,
                "ray {k} (angle {a:.3}), method {i}: hit {p:?}, not the pole"
            );
            boxes[i] = ctx.stats.clip.boxes;
        }
        eprintln!("ray {k}: clip boxes {} hybrid {}", boxes[0], boxes[1]);
        // The ray strictly; the others with a floor of ten boxes
        // (most cost clipping three, the hybrid's walk one or two pieces
        // more).
        let allowed = if k == 0 { boxes[0] } else { boxes[0].max(10) };
        assert!(
            boxes[1] <= 2 * allowed,
            "ray {k} (angle {a:.3}): the hybrid clipped {} boxes, clipping {}",
            boxes[1],
            boxes[0]
        );
        clip_boxes += boxes[0];
        hybrid_boxes += boxes[1];
    }
    eprintln!("boxes: clip {clip_boxes}, hybrid {hybrid_boxes}");
    assert!(
        hybrid_boxes <= 2 * clip_boxes,
        "the hybrid clipped {hybrid_boxes} boxes in all, clipping {clip_boxes}"
    );
}
