//! The engine under test, run both ways on every ray (`ExactAccel` with the
//! method under test, and `clip_patch` on every patch) and checked against a
//! reference answer; for the hybrid also along scanlines.

use super::method::{MethodUnderTest, NewtonCounts, Variant};
use super::reference::Answer;
use super::rules::{t_bound, Tally, AMB_REL, BRUTE_TANGENT, K_COND};
use super::scenes::euclid_nets;
use super::EPS;
use crate::common::brute;
use glam::DVec3;
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, Hit, Method, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::intersect::{clip_patch, ClipScratch, ClipStats, NewtonVariant, PatchHit, Query};
use patchtrace::scene::Scene;
use patchtrace::surface::RationalBezierPatch;
use std::cell::Cell;
use std::rc::Rc;

/// The engine under test, both ways: `ExactAccel` with the method under
/// test (closest_hit / occluded; for the hybrid also
/// `closest_hits` over the rays buffered in `scan`, see `flush_scan`) and
/// `clip_patch` on every patch directly (Closest / Any).
pub struct Engine {
    pub variant: Variant,
    /// Rays (with their answers and labels) waiting to be traced again as one
    /// scanline through `closest_hits` (hybrid only).
    pub scan: Vec<(Ray, Answer, String, Outcome)>,
    pub accel: ExactAccel,
    pub patches: Vec<RationalBezierPatch>,
    pub tolerance: f64,
    pub ctx: TraceContext,
    pub scratch: ClipScratch,
    pub stats: ClipStats,
    /// Size of the object (for the tangency band).
    pub size: f64,
    /// Independent distance from the surface (for hits on tangent rays).
    pub dist: Option<Box<dyn Fn(DVec3) -> f64>>,
    /// Euclidean nets (for the independent incidence).
    pub nets: Vec<(usize, usize, Vec<[f64; 4]>)>,
    /// Largest coordinate magnitude of the scene (for rounding bounds).
    pub mag: f64,
    pub tally: Tally,
    /// The test's scanline Newton counters (shared with `MethodUnderTest`).
    newton: Rc<Cell<NewtonCounts>>,
}

/// Everything the engine said about one ray.
#[derive(Clone, Copy, Debug)]
pub struct Outcome {
    pub accel: Option<Hit>,
    pub clip: Option<(usize, PatchHit)>,
    pub occluded: bool,
    pub any: bool,
}

impl Engine {
    /// `method` chooses what `ExactAccel` runs and collects the Newton
    /// counters; `size` is the object's size (for the tangency band).
    pub fn new(method: &MethodUnderTest, scene: &Scene, tolerance: f64, size: f64) -> Self {
        let variant = method.variant;
        let newton_counts = Rc::clone(&method.newton);
        let (method, newton) = match variant {
            Variant::Clip => (Method::Clip, NewtonVariant::Full),
            Variant::HybridFull => (Method::Hybrid, NewtonVariant::Full),
            Variant::HybridSimple => (Method::Hybrid, NewtonVariant::Simple),
        };
        let accel = ExactAccel::new(
            scene,
            ExactOptions {
                method,
                newton,
                tolerance,
                self_skip: false,
                ..ExactOptions::default()
            },
        );
        let mag = scene.bounds().max_abs();
        Engine {
            variant,
            scan: Vec::new(),
            accel,
            patches: scene.patches.iter().map(|p| p.patch.clone()).collect(),
            tolerance,
            ctx: TraceContext::default(),
            scratch: ClipScratch::default(),
            stats: ClipStats::default(),
            size,
            nets: euclid_nets(scene),
            dist: None,
            mag,
            tally: Tally::default(),
            newton: newton_counts,
        }
    }

    /// Run all four queries on `ray`.
    pub fn run(&mut self, ray: &Ray) -> Outcome {
        self.run_with(ray, None)
    }

    /// As `run`, with the accelerator's closest hit given (from a scanline).
    pub fn run_with(&mut self, ray: &Ray, given: Option<Option<Hit>>) -> Outcome {
        let accel = match given {
            Some(h) => h,
            None => self.accel.closest_hit(ray, &mut self.ctx),
        };
        let occluded = self.accel.occluded(ray, &mut self.ctx);
        let mut clip: Option<(usize, PatchHit)> = None;
        let mut any = false;
        for (k, p) in self.patches.iter().enumerate() {
            let r = Ray {
                tmax: clip.map_or(ray.tmax, |c| c.1.t),
                ..*ray
            };
            if let Some(h) = clip_patch(
                p,
                &r,
                self.tolerance,
                Query::Closest,
                &mut self.scratch,
                &mut self.stats,
            ) {
                clip = Some((k, h));
            }
            if !any {
                any = clip_patch(
                    p,
                    ray,
                    self.tolerance,
                    Query::Any,
                    &mut self.scratch,
                    &mut self.stats,
                )
                .is_some();
            }
        }
        Outcome {
            accel,
            clip,
            occluded,
            any,
        }
    }

    /// |cos| between the ray and the exact normal at a library hit, from the
    /// independent evaluator.
    pub fn incidence(&self, k: usize, u: f64, v: f64, ray: &Ray) -> f64 {
        let (n, m, pts) = &self.nets[k];
        brute::incidence(*n, *m, pts, u, v, ray.d.into())
    }

    /// Check the engine against the reference `want` on `ray`; returns what
    /// the engine said.
    pub fn check(&mut self, ray: &Ray, want: &Answer, label: &str) -> Outcome {
        self.check_with(ray, want, label, None)
    }

    /// Buffer a ray for the scanline pass (hybrid only; no-op for Clip).
    /// `out` is what the single-ray pass said: the scanline pass replaces
    /// only the accelerator's closest hit (the per-patch clipping and the
    /// any-hit answers do not depend on the order of the rays).
    pub fn queue(&mut self, ray: &Ray, want: &Answer, label: &str, out: &Outcome) {
        if self.variant.is_hybrid() {
            self.scan.push((*ray, *want, label.to_string(), *out));
        }
    }

    /// Trace the buffered rays, in order, as one scanline through
    /// `closest_hits` (Newton seeded from the previous ray, verified by
    /// obstruction detection) and check every hit against the same
    /// expectations; returns the tally of that pass.
    pub fn flush_scan(&mut self) -> Tally {
        let scan = std::mem::take(&mut self.scan);
        let saved = std::mem::take(&mut self.tally);
        if !scan.is_empty() {
            let rays: Vec<Ray> = scan.iter().map(|s| s.0).collect();
            let mut hits = vec![None; rays.len()];
            let before = self.ctx.stats.hybrid;
            self.accel.closest_hits(&rays, &mut hits, &mut self.ctx);
            let h = self.ctx.stats.hybrid;
            let mut n = self.newton.get();
            n.calls += h.newton_calls - before.newton_calls;
            n.converged += h.newton_converged - before.newton_converged;
            n.closest += h.closest - before.closest;
            n.not_closest += h.not_closest - before.not_closest;
            self.newton.set(n);
            for ((r, want, label, out), h) in scan.iter().zip(hits) {
                let out = Outcome { accel: h, ..*out };
                self.check_with(r, want, &format!("scanline {label}"), Some(out));
            }
        }
        std::mem::replace(&mut self.tally, saved)
    }

    /// `check` with the outcome given (from a scanline).
    pub fn check_with(
        &mut self,
        ray: &Ray,
        want: &Answer,
        label: &str,
        given: Option<Outcome>,
    ) -> Outcome {
        let out = match given {
            Some(o) => o,
            None => self.run(ray),
        };
        let dl = ray.d.length();
        let scale = ray.o.length() + self.mag;
        self.tally.rays += 1;
        // Interaction data must be finite and unit.
        if let Some(h) = out.accel {
            let si = self.accel.interaction(ray, &h);
            let ok = h.t.is_finite()
                && h.u.is_finite()
                && h.v.is_finite()
                && si.p.is_finite()
                && si.ng.is_finite()
                && si.ns.is_finite()
                && (si.ns.length() - 1.0).abs() <= 1e-12
                && (si.ng.length() - 1.0).abs() <= 1e-12
                && si.uv.0.is_finite()
                && si.uv.1.is_finite()
                && si.p_error.is_finite();
            if !ok {
                self.tally.nan += 1;
                self.tally.fail(format!(
                    "{label}: non-finite/non-unit interaction {si:?} for {ray:?}"
                ));
            }
        }
        if want.undecided {
            self.tally.undecided += 1;
            return out;
        }
        let tangent_ref = if want.brute {
            want.t.is_some() && want.sin < BRUTE_TANGENT
        } else {
            want.tangency < AMB_REL * self.size
        };
        if tangent_ref {
            self.tally.ambiguous += 1;
            // A hit on a ray tangent within tolerance must lie where the ray is
            // that close to the surface (by the independent distance).
            if let Some(dist) = &self.dist {
                let band = 2.0 * AMB_REL * self.size + K_COND * EPS * scale;
                for (name, h) in [
                    ("accel", out.accel.map(|h| h.t)),
                    ("clip_patch", out.clip.map(|c| c.1.t)),
                ] {
                    if let Some(lt) = h {
                        let d = dist(ray.at(lt));
                        self.tally.max_tangent_dist =
                            self.tally.max_tangent_dist.max(d / self.size);
                        if !(d <= band) {
                            self.tally.ambiguous_far += 1;
                            self.tally.fail(format!(
                                "{label}: tangent ray: {name} hit t={lt} is {d:.3e} from the surface (> {band:.3e}); contact t={:?} want {:?} ray {ray:?}",
                                want.contact, want.t
                            ));
                        }
                    }
                }
            }
            if out.occluded != out.accel.is_some() || out.any != out.clip.is_some() {
                self.tally.ambiguous_any_mismatch += 1;
            }
            return out;
        }
        // The two library answers: (name, t, patch, u, v).
        let accel = out.accel.map(|h| {
            let k = match h.prim {
                patchtrace::accel::Prim::Patch(p) => p as usize,
                _ => usize::MAX,
            };
            (h.t, k, h.u, h.v)
        });
        let clip = out.clip.map(|(k, h)| (h.t, k, h.u, h.v));
        match want.t {
            Some(_) => self.tally.expected_hits += 1,
            None => self.tally.expected_misses += 1,
        }
        for (name, got) in [("accel", accel), ("clip_patch", clip)] {
            match (want.t, got) {
                (Some(tw), None) => {
                    self.tally.leaks += 1;
                    self.tally.fail(format!(
                        "{label}: {name} missed, want t={tw} (sin {:.3e}, tangency {:.3e}) ray {ray:?}",
                        want.sin, want.tangency
                    ));
                }
                (None, Some((lt, k, u, v))) => {
                    if want.brute && self.incidence(k, u, v, ray) < BRUTE_TANGENT {
                        self.tally.tangent_alternatives += 1;
                        continue;
                    }
                    self.tally.false_hits += 1;
                    self.tally.fail(format!(
                        "{label}: {name} hit t={lt} (patch {k} uv {u},{v}), want a miss (tangency {:.3e}) ray {ray:?}",
                        want.tangency
                    ));
                }
                (Some(tw), Some((lt, k, u, v))) => {
                    let err = (lt - tw).abs();
                    let bound = t_bound(tw, want.sin, scale, dl);
                    if err > bound {
                        if want.brute && lt < tw && self.incidence(k, u, v, ray) < BRUTE_TANGENT {
                            // An earlier root tangent within tolerance.
                            self.tally.tangent_alternatives += 1;
                            continue;
                        }
                        self.tally.wrong_t += 1;
                        self.tally.fail(format!(
                            "{label}: {name} t={lt} want {tw} (|Δ|={err:.3e} > {bound:.3e}; sin {:.3e}, patch {k} uv {u},{v}) ray {ray:?}",
                            want.sin
                        ));
                    }
                    let t = &mut self.tally;
                    let rel = err / tw.abs();
                    t.max_rel_all = t.max_rel_all.max(rel);
                    if want.sin >= 1e-3 {
                        t.max_rel_well = t.max_rel_well.max(rel);
                    }
                    let c = err * dl * want.sin / (EPS * scale);
                    if c > t.max_cond {
                        t.max_cond = c;
                        t.worst = format!("{label}: {name} t={lt} want {tw} sin {:.3e} patch {k} uv ({u},{v}) ray {ray:?}", want.sin);
                    }
                }
                (None, None) => {}
            }
        }
        // Any-hit existence must equal closest-hit existence, both ways.
        if out.occluded != out.accel.is_some() || out.any != out.clip.is_some() {
            self.tally.any_mismatch += 1;
            self.tally.fail(format!(
                "{label}: any-hit (occluded {}, Query::Any {}) vs closest (accel {:?}, clip {:?}); want {:?}; ray {ray:?}",
                out.occluded, out.any, out.accel, out.clip, want.t
            ));
        }
        // The accelerator and the per-patch minimum must agree with each other.
        if let (Some(a), Some(c)) = (accel, clip) {
            let bound = t_bound(want.t.unwrap_or(a.0), want.sin.max(1e-300), scale, dl);
            if (a.0 - c.0).abs() > 2.0 * bound && !want.brute {
                self.tally.accel_mismatch += 1;
                self.tally.fail(format!(
                    "{label}: accel t={} vs clip_patch t={} ray {ray:?}",
                    a.0, c.0
                ));
            }
        } else if accel.is_some() != clip.is_some() && !want.brute {
            self.tally.accel_mismatch += 1;
            self.tally.fail(format!(
                "{label}: accel {:?} vs clip_patch {:?} ray {ray:?}",
                out.accel, out.clip
            ));
        }
        out
    }
}

/// Run `e.check` on one ray and fold the result into `acc`.
///
/// For the hybrid the ray is also queued, in order, for the scanline pass
/// (`closest_hits`: Newton seeded from the previous ray); the queue is traced
/// every `SCAN_LEN` rays (and by `flush`) and its tally folded into `acc`.
pub fn check_into(e: &mut Engine, acc: &mut Tally, r: &Ray, want: &Answer, label: &str) -> Outcome {
    e.tally = Tally::default();
    let out = e.check(r, want, label);
    acc.merge(&e.tally);
    e.queue(r, want, label, &out);
    if e.scan.len() >= SCAN_LEN {
        flush(e, acc);
    }
    out
}

/// Rays per scanline pass.
pub const SCAN_LEN: usize = 500;

/// Trace the rays queued on `e` as one scanline and fold the tally into `acc`.
pub fn flush(e: &mut Engine, acc: &mut Tally) {
    let t = e.flush_scan();
    acc.merge(&t);
}
