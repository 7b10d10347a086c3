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
//! Rays are traced a scanline at a time, as streams (a wavefront): the
//! camera rays' hits are shaded, which queues their shadow rays and their
//! mirror and glass rays; the mirror and glass rays of each depth are traced
//! as one batch and shaded in turn; the row's shadow rays go last, as one
//! batch grouped by light. Radiance is linear in what each ray brings, so
//! every queued ray carries its throughput (the product of the mirror and
//! glass factors along its path) and the sample it adds to. Each kind of ray
//! meets its accelerator context in the order a depth-first tracer would
//! give it (the order within one depth is the same), so the Newton seeds and
//! hence the hits are the same; only the order of the sums differs. Timers
//! run per batch, not per ray.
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
    /// The scanline's queued rays (buffers kept from row to row).
    queues: Queues,
}

/// A mirror or glass ray waiting for its depth's batch.
#[derive(Clone, Copy, Debug)]
struct PathRay {
    ray: Ray,
    /// The hit it leaves from.
    origin: Hit,
    kind: RayKind,
    depth: u32,
    /// Its largest contribution to the pixel (see [`MIN_WEIGHT`]).
    weight: f64,
    /// What its radiance is multiplied by on the way to the sample.
    throughput: DVec3,
    /// The camera sample it adds to.
    slot: u32,
}

/// A shadow ray waiting for the scanline's batch.
#[derive(Clone, Copy, Debug)]
struct ShadowRay {
    ray: Ray,
    /// The hit it leaves from.
    origin: Hit,
    /// The light it is aimed at (the batch is grouped by light).
    light: u32,
    /// The depth of the hit it leaves from (for the ray counts).
    depth: u32,
    /// What reaches the sample when the light is not blocked.
    value: DVec3,
    /// The camera sample it adds to.
    slot: u32,
}

/// Where a hit being shaded sits in its path: depth (1 = camera ray),
/// largest contribution to the pixel, throughput and camera sample.
#[derive(Clone, Copy, Debug)]
struct Path {
    depth: u32,
    weight: f64,
    throughput: DVec3,
    slot: u32,
}

/// The rays a scanline has queued but not traced yet.
#[derive(Debug, Default)]
struct Queues {
    /// Mirror and glass rays of the depth being shaded.
    paths: Vec<PathRay>,
    /// The batch being traced (and its hits).
    batch: Vec<PathRay>,
    hits: Vec<Option<Hit>>,
    shadows: Vec<ShadowRay>,
    /// Indices into `shadows`, grouped by light (and counts per light).
    shadow_order: Vec<u32>,
    per_light: Vec<u32>,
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
            queues: Queues::default(),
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

    /// Shade the camera rays of one scanline, whose closest hits (from the
    /// scanline's batch) are `hits`: trace and shade their mirror and glass
    /// rays depth by depth and their shadow rays, each as one batch. One
    /// sample per ray, in order.
    ///
    /// # Panics
    ///
    /// If `rays` and `hits` differ in length.
    pub fn shade_scanline(
        &self,
        rays: &[Ray],
        hits: &[Option<Hit>],
        st: &mut ThreadState,
    ) -> Vec<CameraSample> {
        assert_eq!(rays.len(), hits.len(), "one hit per camera ray");
        let mut q = std::mem::take(&mut st.queues);
        q.paths.clear();
        q.shadows.clear();
        // Camera rays: what their hits send back, and the rays they queue.
        let mut out: Vec<CameraSample> = Vec::with_capacity(rays.len());
        for (slot, (ray, hit)) in rays.iter().zip(hits).enumerate() {
            let mut first = None;
            let at = Path {
                depth: 1,
                weight: 1.0,
                throughput: DVec3::ONE,
                slot: slot as u32,
            };
            let radiance = self.shade(
                ray,
                *hit,
                at,
                &mut q.paths,
                &mut q.shadows,
                Some(&mut first),
            );
            out.push(match (hit, first) {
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
            });
        }
        // Mirror and glass rays, a depth at a time: trace the batch, then
        // shade its hits in order (which queues the next depth).
        while !q.paths.is_empty() {
            std::mem::swap(&mut q.paths, &mut q.batch);
            q.paths.clear();
            self.trace_batch(&mut q, st);
            for (p, hit) in q.batch.iter().zip(&q.hits) {
                let at = Path {
                    depth: p.depth,
                    weight: p.weight,
                    throughput: p.throughput,
                    slot: p.slot,
                };
                let l = self.shade(&p.ray, *hit, at, &mut q.paths, &mut q.shadows, None);
                out[p.slot as usize].radiance += p.throughput * l;
            }
        }
        // Shadow rays, grouped by light (neighbouring points towards one
        // light walk the same parts of the scene), each light's in the order
        // queued: a counting sort of indices (moving the rays themselves,
        // 150 bytes each, cost more than tracing some of them).
        group_by_light(
            &q.shadows,
            |s| s.light,
            self.lights.len(),
            &mut q.per_light,
            &mut q.shadow_order,
        );
        let t0 = Instant::now();
        for &i in &q.shadow_order {
            let s = &q.shadows[i as usize];
            if !self
                .accel
                .occluded_from(&s.ray, &s.origin, &mut st.shadow_ctx)
            {
                out[s.slot as usize].radiance += s.value;
            }
        }
        st.time.shadow += t0.elapsed();
        for s in &q.shadows {
            st.rays.count(RayKind::Shadow, s.depth);
        }
        st.queues = q;
        out
    }

    /// Shade one camera ray whose closest hit is `hit` (a scanline of one
    /// ray; see [`Whitted::shade_scanline`]).
    pub fn camera_sample(&self, ray: &Ray, hit: Option<Hit>, st: &mut ThreadState) -> CameraSample {
        self.shade_scanline(std::slice::from_ref(ray), &[hit], st)[0]
    }

    /// Trace the mirror and glass rays of `q.batch` (all of one depth) into
    /// `q.hits`: the reflection rays in order on their context, then the
    /// refraction rays on theirs.
    fn trace_batch(&self, q: &mut Queues, st: &mut ThreadState) {
        let Some(first) = q.batch.first() else {
            return;
        };
        let depth = first.depth;
        let d = (depth.max(1) - 1) as usize;
        for ctxs in [&mut st.secondary_ctx, &mut st.refraction_ctx] {
            if ctxs.len() <= d {
                ctxs.resize_with(d + 1, TraceContext::default);
            }
        }
        if st.time.secondary_by_depth.len() <= d {
            st.time
                .secondary_by_depth
                .resize(d + 1, std::time::Duration::ZERO);
        }
        q.hits.clear();
        q.hits.resize(q.batch.len(), None);
        let t0 = Instant::now();
        for kind in [RayKind::Reflection, RayKind::Refraction] {
            let ctx = match kind {
                RayKind::Refraction => &mut st.refraction_ctx[d],
                _ => &mut st.secondary_ctx[d],
            };
            for (p, h) in q.batch.iter().zip(q.hits.iter_mut()) {
                if p.kind == kind {
                    debug_assert_eq!(p.depth, depth, "a batch is one depth");
                    *h = self.accel.closest_hit_from(&p.ray, &p.origin, ctx);
                }
            }
        }
        let dt = t0.elapsed();
        st.time.secondary += dt;
        st.time.secondary_by_depth[d] += dt;
        for p in &q.batch {
            st.rays.count(p.kind, p.depth);
        }
    }

    /// Radiance arriving along `ray` from its closest hit `hit`, apart from
    /// what the rays it queues bring: the direct light (into `shadows`, one
    /// ray per light) and, while the path is shorter than the maximum depth,
    /// the mirror and glass rays (into `paths`). `at` places the hit in its
    /// path; `first` receives the shading normal and surface of the hit.
    fn shade(
        &self,
        ray: &Ray,
        hit: Option<Hit>,
        at: Path,
        paths: &mut Vec<PathRay>,
        shadows: &mut Vec<ShadowRay>,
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

        let l = emitted + self.ambient * bsdf.diffuse;
        self.queue_direct(&si, &hit, n, ng_f, wo, bsdf, at, shadows);

        let cos_o = n.dot(wo).clamp(0.0, 1.0);
        if at.depth >= self.max_depth {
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
        let mut queue = |ray: Ray, kind: RayKind, weight: f64, factor: DVec3| {
            paths.push(PathRay {
                ray,
                origin: hit,
                kind,
                depth: at.depth + 1,
                weight,
                throughput: at.throughput * factor,
                slot: at.slot,
            })
        };
        let w = at.weight * mirror.max_element();
        if w >= MIN_WEIGHT {
            let r = reflect(d, n);
            queue(spawn_ray(&si, r), RayKind::Reflection, w, mirror);
        }
        if let Some((t, tw)) = transmitted {
            let w = at.weight * tw.max_element();
            if w >= MIN_WEIGHT && t.is_finite() {
                queue(spawn_ray(&si, t), RayKind::Refraction, w, tw);
            }
        }
        l
    }

    /// Queue a shadow ray to every light that would light this hit (what it
    /// brings, times the path's throughput, reaches the sample unless the ray
    /// is blocked).
    #[allow(clippy::too_many_arguments)]
    fn queue_direct(
        &self,
        si: &SurfaceInteraction,
        hit: &Hit,
        n: DVec3,
        ng_f: DVec3,
        wo: DVec3,
        bsdf: &Bsdf,
        at: Path,
        shadows: &mut Vec<ShadowRay>,
    ) {
        for (i, light) in self.lights.iter().enumerate() {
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
            shadows.push(ShadowRay {
                ray,
                origin: *hit,
                light: i as u32,
                depth: at.depth,
                value: at.throughput * (f * ls.irradiance),
                slot: at.slot,
            });
        }
    }
}

/// Into `order`, the indices of `shadows` grouped by `light` (each below
/// `lights`), lights in ascending order and each light's rays in queue
/// order (what a stable sort by light gives); `counts` is working space.
fn group_by_light<T>(
    shadows: &[T],
    light: impl Fn(&T) -> u32,
    lights: usize,
    counts: &mut Vec<u32>,
    order: &mut Vec<u32>,
) {
    counts.clear();
    counts.resize(lights + 1, 0);
    for s in shadows {
        counts[light(s) as usize + 1] += 1;
    }
    for l in 1..counts.len() {
        counts[l] += counts[l - 1];
    }
    order.clear();
    order.resize(shadows.len(), 0);
    for (i, s) in shadows.iter().enumerate() {
        let at = &mut counts[light(s) as usize];
        order[*at as usize] = i as u32;
        *at += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::group_by_light;

    /// The grouping is the order a stable sort by light gives.
    #[test]
    fn shadow_rays_group_by_light_as_a_stable_sort_would() {
        let mut rng = crate::test_rng::Lcg(15);
        let (mut counts, mut order) = (Vec::new(), Vec::new());
        for lights in [1usize, 2, 3, 7, 40] {
            for n in [0usize, 1, 5, 300] {
                // (light, position queued)
                let rays: Vec<(u32, usize)> = (0..n)
                    .map(|k| {
                        (
                            ((rng.next() * lights as f64) as u32).min(lights as u32 - 1),
                            k,
                        )
                    })
                    .collect();
                group_by_light(&rays, |r| r.0, lights, &mut counts, &mut order);
                let mut sorted = rays.clone();
                sorted.sort_by_key(|r| r.0);
                let grouped: Vec<(u32, usize)> = order.iter().map(|&i| rays[i as usize]).collect();
                assert_eq!(grouped, sorted, "{lights} lights, {n} rays");
            }
        }
    }
}
