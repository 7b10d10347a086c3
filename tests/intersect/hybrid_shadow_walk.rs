//! Shadow rays through the hybrid's obstruction grids: a patch the shadow
//! segment reaches is searched by the grid walk (slab boxes, single-root
//! pieces by Newton, the rest clipped), stopping at the first root, instead
//! of being clipped whole. The answer must be the one pure clipping gives:
//! occluded exactly when clipping finds a closest hit on the segment.
//!
//! Reference: pure Bézier clipping of whole patches at Cv = 1e-10 (a
//! second method), closest hit on the same segment. Rays whose reference
//! hit is tangent (incidence below 1e-3) or lies within 1e-6 of the
//! segment's end are left out: there either answer is right within
//! tolerance.

use crate::common;
use common::hybrid::*;
use common::rng::Rng;
use glam::DVec3;
use patchtrace::accel::{Accelerator, ExactAccel, Hit, Method, Prim, TraceContext};
use patchtrace::geometry::{Aabb, Ray};
use patchtrace::intersect::NewtonVariant;
use patchtrace::render::spawn::spawn_ray_to;
use patchtrace::scene::Scene;

/// |cos| between the ray and the surface normal at a patch hit (1 for
/// triangles, whose hits are never tangent here).
fn incidence(scene: &Scene, ray: &Ray, h: &Hit) -> f64 {
    let Prim::Patch(p) = h.prim else {
        return 1.0;
    };
    let n = scene.patches[p as usize].patch.normal(h.u, h.v);
    n.normalize().dot(ray.d.normalize()).abs()
}

/// Whether the reference decides `ray` clearly: no hit, or a transversal
/// hit away from the segment's end.
fn clear(scene: &Scene, ray: &Ray, reference: &Option<Hit>) -> bool {
    match reference {
        None => true,
        Some(h) => incidence(scene, ray, h) >= 1e-3 && (ray.tmax - h.t).abs() > 1e-6 * ray.tmax,
    }
}

/// A scene, the reference (pure clipping at 1e-10) and the hybrid on it,
/// and random points in a box 1.5 times the scene's around its centre.
struct Setup {
    scene: Scene,
    clip: ExactAccel,
    hybrid: ExactAccel,
    around: Box<dyn Fn(&mut Rng) -> DVec3>,
}

fn setup(name: &str) -> Setup {
    let scene = load(name);
    let clip = ExactAccel::new(&scene, opts(Method::Clip, 1e-10, NewtonVariant::Full));
    let hybrid = ExactAccel::new(&scene, opts(Method::Hybrid, 1e-4, NewtonVariant::Full));
    let b = hybrid.bounds();
    let (c, half) = (b.center(), 0.75 * (b.max - b.min));
    let around = Box::new(move |rng: &mut Rng| {
        c + DVec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        ) * half
    });
    Setup {
        scene,
        clip,
        hybrid,
        around,
    }
}

/// The shadow ray from `h` (the reference's hit of `first`, cast from
/// `eye`) to a point light at `light`, spawned as the renderer spawns it
/// (off the surface on the light's side), and the reference's closest hit
/// on it; `None` when the light is behind the surface or the reference's
/// answer is not clear.
fn shadow_ray(
    s: &Setup,
    first: &Ray,
    h: &Hit,
    eye: DVec3,
    light: DVec3,
) -> Option<(Ray, Option<Hit>)> {
    let si = s.clip.interaction(first, h);
    if si.ng.dot(light - si.p) * si.ng.dot(eye - si.p) <= 0.0 {
        return None;
    }
    let ray = spawn_ray_to(&si, light);
    let reference = s
        .clip
        .closest_hit_from(&ray, h, &mut TraceContext::default());
    clear(&s.scene, &ray, &reference).then_some((ray, reference))
}

#[test]
fn shadow_segments_through_grids_agree_with_clipping() {
    for name in ["teapot.gltf", "rings.gltf", "gallery.gltf"] {
        let Setup {
            scene,
            clip,
            hybrid,
            around,
        } = setup(name);
        let mut rng = Rng(0x5eed_0000_0000_0001 ^ name.len() as u64);
        let (mut checked, mut occluded) = (0usize, 0usize);
        let mut ctx = TraceContext::default();
        for k in 0..4000 {
            // Segments between two random points around the scene.
            let mut point = || around(&mut rng);
            let (a, z) = (point(), point());
            let ray = Ray::with_range(a, z - a, 0.0, 1.0);
            let reference = clip.closest_hit(&ray, &mut TraceContext::default());
            if !clear(&scene, &ray, &reference) {
                continue;
            }
            let got = hybrid.occluded(&ray, &mut ctx);
            assert_eq!(
                got,
                reference.is_some(),
                "{name} segment {k} {ray:?}: occluded {got}, clipping found {reference:?}"
            );
            checked += 1;
            occluded += got as usize;
        }
        eprintln!("{name}: {checked} segments, {occluded} occluded");
        // Both answers were exercised.
        assert!(occluded > checked / 20 && occluded < checked, "{name}");
    }
}

#[test]
fn shadow_rays_from_surface_points_agree_with_clipping() {
    for name in ["teapot.gltf", "rings.gltf"] {
        let s = setup(name);
        let mut rng = Rng(0x5eed_0000_0000_0002 ^ name.len() as u64);
        let (mut checked, mut occluded) = (0usize, 0usize);
        let mut ctx = TraceContext::default();
        for k in 0..3000 {
            // A surface point: where a random ray into the scene first hits.
            let mut point = || (s.around)(&mut rng);
            let (a, light) = (point(), point());
            // Aimed at a random point of a random patch.
            let sp = &s.scene.patches[rng.below(s.scene.patches.len())];
            let z = sp.patch.eval(rng.next(), rng.next());
            let first = Ray::new(a, z - a);
            let Some(h) = s.clip.closest_hit(&first, &mut TraceContext::default()) else {
                continue;
            };
            if !matches!(h.prim, Prim::Patch(_)) {
                continue;
            }
            // A shadow ray from there to a random point light.
            let Some((ray, reference)) = shadow_ray(&s, &first, &h, a, light) else {
                continue;
            };
            let got = s.hybrid.occluded_from(&ray, &h, &mut ctx);
            assert_eq!(
                got,
                reference.is_some(),
                "{name} shadow ray {k} {ray:?} from {h:?}: occluded {got}, clipping found {reference:?}"
            );
            checked += 1;
            occluded += got as usize;
        }
        eprintln!("{name}: {checked} shadow rays, {occluded} occluded");
        assert!(checked > 1000, "{name}: only {checked} shadow rays");
        assert!(occluded > checked / 50 && occluded < checked, "{name}");
    }
}

#[test]
fn coherent_shadow_rays_seeded_from_their_blocker_agree_with_clipping() {
    // Scanlines of camera rays from one eye, each hit's shadow ray to one
    // light, in order on one context (as the renderer traces a row): the
    // patch that blocked the previous shadow ray is tried first by Newton.
    // The answers must be clipping's whatever that shortcut does.
    for name in ["teapot.gltf", "rings.gltf", "gallery.gltf"] {
        let s = setup(name);
        let mut rng = Rng(0x5eed_0000_0000_0003 ^ name.len() as u64);
        let (mut checked, mut occluded, mut cut) = (0usize, 0usize, 0usize);
        let mut ctx = TraceContext::default();
        // The patches' bounds (a floor would dwarf them).
        let b = s
            .scene
            .patches
            .iter()
            .fold(Aabb::EMPTY, |b, p| b.union(p.patch.bounds()));
        let (c, size) = (b.center(), b.diagonal());
        for line in 0..16 {
            let mut far = || c + ((s.around)(&mut rng) - c).normalize() * 1.5 * size;
            let eye = far();
            // Lights far away, and (every other line) among the patches,
            // where a blocker can lie beyond the light.
            let light = if line % 2 == 0 {
                far()
            } else {
                (s.around)(&mut rng)
            };
            // A scanline through the scene's centre, across the view.
            let forward = (c - eye).normalize();
            let side = forward.any_orthonormal_vector();
            ctx.start_scanline();
            for i in 0..400 {
                let x = (i as f64 / 399.0 - 0.5) * 0.6 * size;
                let first = Ray::new(eye, c + side * x - eye);
                // Patches and the floor alike: shadows on the floor count.
                let Some(h) = s.clip.closest_hit(&first, &mut TraceContext::default()) else {
                    continue;
                };
                let Some((ray, reference)) = shadow_ray(&s, &first, &h, eye, light) else {
                    continue;
                };
                let got = s.hybrid.occluded_from(&ray, &h, &mut ctx);
                assert_eq!(
                    got,
                    reference.is_some(),
                    "{name} shadow ray {ray:?} from {h:?}: occluded {got}, clipping found {reference:?}"
                );
                checked += 1;
                occluded += got as usize;
                // Every fourth blocked ray again, cut short before its
                // blocker (a light in front of it): the blocker it now tries
                // first lies beyond the segment's end and must not count.
                // (Unblocked, it leaves the next ray no blocker to try.)
                if let Some(r) = reference.filter(|_| occluded % 4 == 0) {
                    let short = Ray {
                        tmax: 0.5 * r.t,
                        ..ray
                    };
                    let reference =
                        s.clip
                            .closest_hit_from(&short, &h, &mut TraceContext::default());
                    if clear(&s.scene, &short, &reference) {
                        let got = s.hybrid.occluded_from(&short, &h, &mut ctx);
                        assert_eq!(got, reference.is_some(), "{name} short {short:?}");
                        cut += 1;
                    }
                }
            }
        }
        let (tried, kept) = (ctx.stats.shadow_lead_tests, ctx.stats.shadow_lead_kept);
        assert!(
            cut > 40,
            "{name}: only {cut} rays cut short of their blocker"
        );
        eprintln!("{name}: {checked} shadow rays, {occluded} occluded, lead {kept} of {tried}");
        assert!(
            checked > 1000 && occluded > 100,
            "{name}: {checked} rays, {occluded} occluded"
        );
        // The shortcut itself ran and settled a good share of the blocked rays.
        assert!(
            kept as usize > occluded / 4,
            "{name}: lead kept {kept} of {occluded} blocked"
        );
    }
}
