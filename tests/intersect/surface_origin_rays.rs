//! Rays that start on a surface (secondary rays), towards and away from it,
//! on convex (sphere) and concave (torus hole side) parts, for every method
//! and with the §5 self-skip on and off. Expected answers are analytic.

use crate::common;

use glam::DVec3;
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, Method, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::intersect::NewtonVariant;
use patchtrace::render::spawn::spawn_ray;
use patchtrace::scene::Scene;
use patchtrace::surface::RationalBezierPatch;
use patchtrace_converters::generate::{sphere_patches, torus_patches};

use common::rng::Rng;

fn scene_of(patches: Vec<patchtrace_model::PatchData>) -> Scene {
    Scene::from_patches(
        patches
            .iter()
            .map(|p| {
                RationalBezierPatch::from_euclidean(p.degree.0, p.degree.1, &p.points).unwrap()
            })
            .collect(),
    )
}

fn accels(scene: &Scene) -> Vec<(String, ExactAccel)> {
    let mut v = Vec::new();
    for (name, method, newton) in [
        ("clip", Method::Clip, NewtonVariant::Full),
        ("hybrid-full", Method::Hybrid, NewtonVariant::Full),
        ("hybrid-simple", Method::Hybrid, NewtonVariant::Simple),
    ] {
        for self_skip in [false, true] {
            let o = ExactOptions {
                method,
                newton,
                self_skip,
                ..ExactOptions::default()
            };
            v.push((
                format!("{name} self_skip={self_skip}"),
                ExactAccel::new(scene, o),
            ));
        }
    }
    v
}

/// Second root of the ray o + t d (|d| = 1) with the sphere |x| = r, o on it.
fn sphere_exit(o: DVec3, d: DVec3) -> f64 {
    -2.0 * o.dot(d)
}

#[test]
fn sphere_rays_from_the_surface_inwards_hit_the_far_side_and_outwards_escape() {
    let r = 1.5;
    let scene = scene_of(sphere_patches(r));
    let mut rng = Rng(99);
    for (name, accel) in accels(&scene) {
        let mut ctx = TraceContext::default();
        let (mut inward, mut outward) = (0, 0);
        for _ in 0..400 {
            // A surface point from an exact hit of a ray from outside.
            let o = 4.0 * rng.unit();
            let ray = Ray::new(o, (0.3 * rng.unit() - o).normalize());
            let Some(h) = accel.closest_hit(&ray, &mut ctx) else {
                continue;
            };
            let si = accel.interaction(&ray, &h);
            let n = si.p.normalize();
            // Inwards (any direction into the sphere): the far side, analytically.
            let mut d = rng.unit();
            if d.dot(n) > 0.0 {
                d = -d;
            }
            if d.dot(n) > -1e-3 {
                continue; // too tangent for a clear answer
            }
            let sr = spawn_ray(&si, d);
            let want = sphere_exit(si.p, d);
            let got = accel.closest_hit_from(&sr, &h, &mut ctx).map(|g| g.t);
            let g = got.unwrap_or_else(|| panic!("{name}: inward ray from the surface escaped"));
            // t is from the offset origin; compare the hit points.
            let hp = sr.at(g);
            assert!(
                (hp - (si.p + want * d)).length() < 1e-9 * r,
                "{name}: inward hit off by {:e}",
                (hp - (si.p + want * d)).length()
            );
            assert!(
                accel.occluded_from(&sr, &h, &mut ctx),
                "{name}: inward shadow ray unoccluded"
            );
            inward += 1;
            // Outwards: a convex surface is never met again.
            let out = -d;
            let so = spawn_ray(&si, out);
            assert!(
                accel.closest_hit_from(&so, &h, &mut ctx).is_none(),
                "{name}: outward ray self-hit (acne)"
            );
            assert!(
                !accel.occluded_from(&so, &h, &mut ctx),
                "{name}: outward shadow ray occluded (acne)"
            );
            outward += 1;
        }
        assert!(
            inward > 200 && outward > 200,
            "{name}: too few rays checked ({inward}, {outward})"
        );
    }
}

#[test]
fn torus_rays_from_the_hole_side_meet_the_surface_again() {
    // Major radius 1, minor 0.35, z up. A point on the inner equator faces the
    // hole: a ray leaving it across the hole (direction towards −p in the
    // plane) must hit the opposite inner equator at distance 2(R − r).
    let (big, small) = (1.0, 0.35);
    let scene = scene_of(torus_patches(big, small));
    let mut rng = Rng(7);
    for (name, accel) in accels(&scene) {
        let mut ctx = TraceContext::default();
        let mut checked = 0;
        for _ in 0..200 {
            let phi = std::f64::consts::TAU * rng.next();
            let radial = DVec3::new(phi.cos(), phi.sin(), 0.0);
            // A ray from the axis outwards hits the inner equator first.
            let ray = Ray::new(DVec3::new(0.0, 0.0, 0.0), radial);
            let Some(h) = accel.closest_hit(&ray, &mut ctx) else {
                panic!("{name}: ray from the axis missed the inner equator");
            };
            let si = accel.interaction(&ray, &h);
            assert!(
                (si.p.length() - (big - small)).abs() < 1e-9,
                "{name}: inner equator at {}",
                si.p.length()
            );
            // Back across the hole: the concave side meets the surface again.
            let sr = spawn_ray(&si, -radial);
            let g = accel
                .closest_hit_from(&sr, &h, &mut ctx)
                .unwrap_or_else(|| panic!("{name}: ray across the hole missed the far side"));
            let hp = sr.at(g.t);
            let want = -radial * (big - small);
            assert!(
                (hp - want).length() < 1e-9,
                "{name}: far-side hit off by {:e}",
                (hp - want).length()
            );
            assert!(
                accel.occluded_from(&sr, &h, &mut ctx),
                "{name}: shadow ray across the hole unoccluded"
            );
            // Into the tube (outwards from the axis, just past the surface):
            // the ray crosses the tube and leaves at the outer equator.
            let st = spawn_ray(&si, radial);
            let g = accel
                .closest_hit_from(&st, &h, &mut ctx)
                .unwrap_or_else(|| panic!("{name}: ray through the tube escaped"));
            let hp = st.at(g.t);
            assert!(
                (hp - radial * (big + small)).length() < 1e-9,
                "{name}: tube exit off by {:e}",
                (hp - radial * (big + small)).length()
            );
            checked += 1;
        }
        assert_eq!(checked, 200);
    }
}
