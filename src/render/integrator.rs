//! A Whitted ray tracer over any [`Accelerator`].
//!
//! At each hit: a constant ambient term on the diffuse albedo (and, at the
//! last bounce, in place of the mirror and glass rays not traced), direct light
//! from every punctual light (one shadow ray each, through
//! [`Accelerator::occluded_from`]), and — while the path is shorter than the
//! maximum depth — a mirror ray for metals and glass and a refracted ray for
//! glass (through [`Accelerator::closest_hit_from`]), see
//! [`crate::render::material`]. Misses see the background.
//!
//! A scene without lights gets a directional headlight (see
//! [`crate::render::light::headlight`]), so bare patch files render lit.
//!
//! Shadow rays treat every surface as opaque: glass casts a full shadow (a
//! Whitted tracer cannot focus light through it anyway, and this keeps shadow
//! rays on the cheap any-hit path).
//!
//! Emission (`emissiveFactor`, `emissiveTexture`) adds to what a hit sends
//! back; emissive surfaces light nothing else (only punctual lights do).
//! Textured materials are evaluated at each hit ([`crate::render::texture`]).
//!
//! Normals: shading uses the exact surface normal `ns` (perturbed by a
//! normal texture), turned to face the incoming ray; secondary rays start off the surface along the geometric
//! normal `ng` (see [`crate::render::spawn`]). The solid/inside test of glass
//! uses `ng`, which the scene's patches orient outwards.

use super::environment::Environment;
use super::light::{headlight, sample_light};
use super::material::{fresnel_dielectric, reflect, refract, schlick, Bsdf};
use super::spawn::{spawn_ray, spawn_ray_to};
use super::stats::{AccelTime, RayCounts, RayKind};
use super::texture::textured_inputs;
use crate::accel::{Accelerator, Hit, SurfaceInteraction, TraceContext};
use crate::geometry::Ray;
use crate::scene::{Camera, Light, Material, Scene};
use glam::DVec3;
use std::sync::Arc;
use std::time::Instant;

/// Rays whose contribution to the pixel would be weighted below this are
/// not traced.
pub const MIN_WEIGHT: f64 = 1e-3;

/// What rays that leave the scene see: a vertical gradient (a constant
/// colour when both ends agree) or an environment image.
#[derive(Clone, Debug, PartialEq)]
pub enum Background {
    /// A vertical gradient.
    Gradient {
        /// Radiance looking straight down (and below the horizon, blended).
        nadir: DVec3,
        /// Radiance looking straight up.
        zenith: DVec3,
    },
    /// An equirectangular environment (see [`Environment`]).
    Environment(Arc<Environment>),
}

impl Default for Background {
    /// A dark grey-blue sky.
    fn default() -> Self {
        Background::Gradient {
            nadir: DVec3::new(0.035, 0.037, 0.045),
            zenith: DVec3::new(0.13, 0.16, 0.23),
        }
    }
}

impl Background {
    /// A constant background.
    pub fn constant(c: DVec3) -> Self {
        Background::Gradient {
            nadir: c,
            zenith: c,
        }
    }

    /// The radiance seen along direction `d` (any length).
    pub fn eval(&self, d: DVec3) -> DVec3 {
        match self {
            Background::Gradient { nadir, zenith } => {
                let y = d.normalize_or_zero().y;
                let t = (0.5 * (y + 1.0)).clamp(0.0, 1.0);
                nadir.lerp(*zenith, t * t)
            }
            Background::Environment(e) => e.eval(d),
        }
    }
}

/// Per-thread state: the accelerator's contexts and the render's counters.
#[derive(Debug, Default)]
pub struct ThreadState {
    /// Scratch buffers and trace counters of the accelerator (camera rays).
    pub ctx: TraceContext,
    /// Contexts of reflection rays, by depth (index 0 unused), so their
    /// counters stay apart (Table 3) and each carries the Newton seeds of its
    /// own kind of ray along the scanline.
    pub secondary_ctx: Vec<TraceContext>,
    /// Contexts of refraction rays, by depth, likewise; their counters are
    /// reported with the reflection rays of the same depth.
    pub refraction_ctx: Vec<TraceContext>,
    /// Context of shadow rays.
    pub shadow_ctx: TraceContext,
    /// Rays traced by kind and depth.
    pub rays: RayCounts,
    /// Time inside the accelerator.
    pub time: AccelTime,
}

impl ThreadState {
    /// Fresh state for paths up to `max_depth` rays long.
    pub fn new(max_depth: u32) -> Self {
        Self::fresh(max_depth)
    }

    /// Start an image row: no context keeps Newton seeds from rays of
    /// another row, so a row renders the same on any thread.
    pub fn start_scanline(&mut self) {
        self.ctx.start_scanline();
        self.shadow_ctx.start_scanline();
        for c in self
            .secondary_ctx
            .iter_mut()
            .chain(self.refraction_ctx.iter_mut())
        {
            c.start_scanline();
        }
    }

    fn fresh(max_depth: u32) -> Self {
        ThreadState {
            ctx: TraceContext::default(),
            secondary_ctx: (0..max_depth.max(1))
                .map(|_| TraceContext::default())
                .collect(),
            refraction_ctx: (0..max_depth.max(1))
                .map(|_| TraceContext::default())
                .collect(),
            shadow_ctx: TraceContext::default(),
            rays: RayCounts::new(max_depth),
            time: AccelTime::default(),
        }
    }
}

/// What a camera ray found: its radiance and its first hit's data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraSample {
    /// Radiance along the ray.
    pub radiance: DVec3,
    /// Ray parameter of the first hit (`+∞` for a miss).
    pub t: f64,
    /// Shading normal at the first hit, facing the ray (zero for a miss).
    pub normal: DVec3,
    /// Input surface at the first hit (`None` for a miss or a mesh).
    pub surface: Option<usize>,
}

/// The Whitted integrator.
pub struct Whitted<'a> {
    accel: &'a dyn Accelerator,
    lights: Vec<Light>,
    bsdfs: Vec<Bsdf>,
    /// The scene's materials (textures, emission).
    materials: Vec<Material>,
    fallback: Bsdf,
    max_depth: u32,
    ambient: f64,
    background: Background,
}

impl<'a> Whitted<'a> {
    /// An integrator for `scene` (its lights and materials) traced through
    /// `accel`, with paths of at most `max_depth` rays (1: camera rays only),
    /// ambient radiance `ambient` (times the diffuse albedo) and `background`.
    /// A scene without lights is lit by the [`headlight`] of `camera`.
    ///
    /// [`headlight`]: crate::render::light::headlight
    pub fn new(
        scene: &Scene,
        camera: &Camera,
        accel: &'a dyn Accelerator,
        max_depth: u32,
        ambient: f64,
        background: Background,
    ) -> Self {
        let lights = if scene.lights.is_empty() {
            vec![headlight(camera)]
        } else {
            scene.lights.clone()
        };
        Whitted {
            accel,
            lights,
            bsdfs: scene.materials.iter().map(Bsdf::new).collect(),
            materials: scene.materials.clone(),
            fallback: Bsdf::new(&Material::default()),
            max_depth: max_depth.max(1),
            ambient,
            background,
        }
    }

    /// Shade a camera ray whose closest hit (from a scanline batch) is `hit`.
    pub fn camera_sample(&self, ray: &Ray, hit: Option<Hit>, st: &mut ThreadState) -> CameraSample {
        let mut first = None;
        let radiance = self.shade(ray, hit, 1, 1.0, st, Some(&mut first));
        match (hit, first) {
            (Some(h), Some((n, s))) => CameraSample {
                radiance,
                t: h.t * ray.d.length(),
                normal: n,
                surface: s,
            },
            _ => CameraSample {
                radiance,
                t: f64::INFINITY,
                normal: DVec3::ZERO,
                surface: None,
            },
        }
    }

    /// Trace a secondary ray leaving the surface hit at `origin` and shade
    /// what it finds.
    fn trace(
        &self,
        ray: &Ray,
        origin: &Hit,
        depth: u32,
        kind: RayKind,
        weight: f64,
        st: &mut ThreadState,
    ) -> DVec3 {
        st.rays.count(kind, depth);
        let d = (depth.max(1) - 1) as usize;
        let contexts = match kind {
            RayKind::Refraction => &mut st.refraction_ctx,
            _ => &mut st.secondary_ctx,
        };
        if contexts.len() <= d {
            contexts.resize_with(d + 1, TraceContext::default);
        }
        if st.time.secondary_by_depth.len() <= d {
            st.time
                .secondary_by_depth
                .resize(d + 1, std::time::Duration::ZERO);
        }
        let t0 = Instant::now();
        let hit = self.accel.closest_hit_from(ray, origin, &mut contexts[d]);
        let dt = t0.elapsed();
        st.time.secondary += dt;
        st.time.secondary_by_depth[d] += dt;
        self.shade(ray, hit, depth, weight, st, None)
    }

    /// Radiance arriving along `ray` from its closest hit `hit`; `depth` is
    /// the ray's place in the path (1 = camera ray), `weight` its largest
    /// contribution to the pixel. `first` receives the shading normal and
    /// surface of the hit.
    fn shade(
        &self,
        ray: &Ray,
        hit: Option<Hit>,
        depth: u32,
        weight: f64,
        st: &mut ThreadState,
        first: Option<&mut Option<(DVec3, Option<usize>)>>,
    ) -> DVec3 {
        let Some(hit) = hit else {
            return self.background.eval(ray.d);
        };
        let si = self.accel.interaction(ray, &hit);
        let d = ray.d.normalize();
        let wo = -d;
        let ng = if si.ng.is_finite() && si.ng != DVec3::ZERO {
            si.ng
        } else {
            wo
        };
        let ns = if si.ns.is_finite() && si.ns != DVec3::ZERO {
            si.ns
        } else {
            ng
        };
        // Which side of the surface the ray arrives on (front = along ng).
        let front = ng.dot(wo) >= 0.0;
        let ng_f = if front { ng } else { -ng };
        let facing = if ns.dot(wo) < 0.0 { -1.0 } else { 1.0 };
        let si = SurfaceInteraction { ng, ns, ..si };
        // The material at this point: its textures, if it has any.
        let material = self.materials.get(si.material);
        let textured = material
            .filter(|m| m.textures.any())
            .map(|m| textured_inputs(m, &si, ns));
        let (bsdf, emitted, ns) = match &textured {
            Some(t) => (&t.bsdf, t.emissive, t.normal),
            None => (
                self.bsdfs.get(si.material).unwrap_or(&self.fallback),
                material.map_or(DVec3::ZERO, |m| m.emissive),
                ns,
            ),
        };
        let n = facing * ns;
        if let Some(f) = first {
            *f = Some((n, si.surface));
        }

        let mut l = emitted + self.ambient * bsdf.diffuse;
        l += self.direct(&si, &hit, n, ng_f, wo, bsdf, depth, st);

        let cos_o = n.dot(wo).clamp(0.0, 1.0);
        if depth >= self.max_depth {
            // The untraced mirror and glass rays see the ambient radiance, so
            // that a mirror seen in a mirror at the last bounce is not black.
            let untraced = bsdf.metal * schlick(bsdf.base, cos_o).max_element() + bsdf.glass;
            return l + DVec3::splat(self.ambient * untraced);
        }
        let mut mirror = DVec3::ZERO;
        if bsdf.metal > 0.0 {
            mirror += bsdf.metal * schlick(bsdf.base, cos_o);
        }
        let mut transmitted = None;
        if bsdf.glass > 0.0 {
            if bsdf.thin {
                // Thin-walled: entry and exit cancel; the ray goes straight on.
                let (f, _) = fresnel_dielectric(cos_o, 1.0 / bsdf.ior);
                mirror += DVec3::splat(bsdf.glass * f);
                transmitted = Some((d, bsdf.glass * (1.0 - f) * bsdf.base));
            } else {
                // A solid: entering through the front, leaving through the back.
                let eta = if front { 1.0 / bsdf.ior } else { bsdf.ior };
                let (f, cos_t) = fresnel_dielectric(cos_o, eta);
                mirror += DVec3::splat(bsdf.glass * f);
                if f < 1.0 {
                    let t = refract(d, n, eta, cos_t);
                    transmitted = Some((t, bsdf.glass * (1.0 - f) * bsdf.base));
                }
            }
        }
        let w = weight * mirror.max_element();
        if w >= MIN_WEIGHT {
            let r = reflect(d, n);
            let ray = spawn_ray(&si, r);
            l += mirror * self.trace(&ray, &hit, depth + 1, RayKind::Reflection, w, st);
        }
        if let Some((t, tw)) = transmitted {
            let w = weight * tw.max_element();
            if w >= MIN_WEIGHT && t.is_finite() {
                let ray = spawn_ray(&si, t);
                l += tw * self.trace(&ray, &hit, depth + 1, RayKind::Refraction, w, st);
            }
        }
        l
    }

    /// Direct light from every light, with shadow rays.
    #[allow(clippy::too_many_arguments)]
    fn direct(
        &self,
        si: &SurfaceInteraction,
        hit: &Hit,
        n: DVec3,
        ng_f: DVec3,
        wo: DVec3,
        bsdf: &Bsdf,
        depth: u32,
        st: &mut ThreadState,
    ) -> DVec3 {
        let mut l = DVec3::ZERO;
        for light in &self.lights {
            let Some(ls) = sample_light(light, si.p) else {
                continue;
            };
            // Light behind the surface (geometrically) never reaches this side.
            if ng_f.dot(ls.wi) <= 0.0 {
                continue;
            }
            let f = bsdf.eval(n, wo, ls.wi);
            if f.max_element() <= 0.0 {
                continue;
            }
            let ray = match ls.position {
                Some(p) => spawn_ray_to(si, p),
                None => spawn_ray(si, ls.wi),
            };
            st.rays.count(RayKind::Shadow, depth);
            let t0 = Instant::now();
            let blocked = self.accel.occluded_from(&ray, hit, &mut st.shadow_ctx);
            st.time.shadow += t0.elapsed();
            if !blocked {
                l += f * ls.irradiance;
            }
        }
        l
    }
}
