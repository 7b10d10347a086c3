//! Counters and timings of a render, and their JSON form.

use crate::accel::TraceStats;
use serde_json::{json, Value};
use std::time::Duration;

/// Why a ray was traced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayKind {
    /// From the eye (depth 1).
    Camera,
    /// Mirror reflection (metal or glass).
    Reflection,
    /// Transmission through glass.
    Refraction,
    /// Shadow ray towards a light.
    Shadow,
}

/// Rays traced, by kind and by depth (index 0 is depth 1, the camera ray's;
/// a shadow ray has the depth of the ray whose hit it lights).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RayCounts {
    /// Camera rays.
    pub camera: u64,
    /// Reflection rays by depth.
    pub reflection: Vec<u64>,
    /// Refraction rays by depth.
    pub refraction: Vec<u64>,
    /// Shadow rays by depth.
    pub shadow: Vec<u64>,
}

impl RayCounts {
    /// Zero counts for paths up to `max_depth` rays long.
    pub fn new(max_depth: u32) -> Self {
        let n = max_depth.max(1) as usize;
        RayCounts {
            camera: 0,
            reflection: vec![0; n],
            refraction: vec![0; n],
            shadow: vec![0; n],
        }
    }

    /// Count one ray of `kind` at `depth` (1 = camera ray).
    pub fn count(&mut self, kind: RayKind, depth: u32) {
        let d = (depth.max(1) - 1) as usize;
        let v = match kind {
            RayKind::Camera => {
                self.camera += 1;
                return;
            }
            RayKind::Reflection => &mut self.reflection,
            RayKind::Refraction => &mut self.refraction,
            RayKind::Shadow => &mut self.shadow,
        };
        if v.len() <= d {
            v.resize(d + 1, 0);
        }
        v[d] += 1;
    }

    /// Add another set of counts.
    pub fn add(&mut self, o: &RayCounts) {
        self.camera += o.camera;
        for (a, b) in [
            (&mut self.reflection, &o.reflection),
            (&mut self.refraction, &o.refraction),
            (&mut self.shadow, &o.shadow),
        ] {
            if a.len() < b.len() {
                a.resize(b.len(), 0);
            }
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
        }
    }

    /// Reflection plus refraction rays (depth ≥ 2).
    pub fn secondary(&self) -> u64 {
        self.reflection.iter().sum::<u64>() + self.refraction.iter().sum::<u64>()
    }

    /// All shadow rays.
    pub fn shadow_total(&self) -> u64 {
        self.shadow.iter().sum()
    }

    /// Every ray: camera, secondary and shadow.
    pub fn total(&self) -> u64 {
        self.camera + self.secondary() + self.shadow_total()
    }

    /// Non-shadow rays at each depth (camera rays at depth 1).
    pub fn by_depth(&self) -> Vec<u64> {
        let n = self.reflection.len().max(self.refraction.len()).max(1);
        (0..n)
            .map(|d| {
                let c = if d == 0 { self.camera } else { 0 };
                c + self.reflection.get(d).copied().unwrap_or(0)
                    + self.refraction.get(d).copied().unwrap_or(0)
            })
            .collect()
    }
}

/// Time spent inside the accelerator, summed over threads, by ray kind.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AccelTime {
    /// Camera rays (the scanline batches).
    pub camera: Duration,
    /// Reflection and refraction rays.
    pub secondary: Duration,
    /// Reflection and refraction rays by depth (index 0 is depth 1, unused).
    pub secondary_by_depth: Vec<Duration>,
    /// Shadow rays.
    pub shadow: Duration,
}

impl AccelTime {
    /// Add another set of timings.
    pub fn add(&mut self, o: &AccelTime) {
        self.camera += o.camera;
        self.secondary += o.secondary;
        self.shadow += o.shadow;
        if self.secondary_by_depth.len() < o.secondary_by_depth.len() {
            self.secondary_by_depth
                .resize(o.secondary_by_depth.len(), Duration::ZERO);
        }
        for (a, b) in self
            .secondary_by_depth
            .iter_mut()
            .zip(&o.secondary_by_depth)
        {
            *a += *b;
        }
    }
}

/// The accelerator's counters split by ray kind, for the paper's Table 3.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TraceByKind {
    /// Camera rays.
    pub camera: TraceStats,
    /// Reflection and refraction rays by depth (index 0 is depth 1, unused).
    pub secondary: Vec<TraceStats>,
    /// Shadow rays.
    pub shadow: TraceStats,
}

impl TraceByKind {
    /// Add another set.
    pub fn add(&mut self, o: &TraceByKind) {
        self.camera.add(&o.camera);
        self.shadow.add(&o.shadow);
        if self.secondary.len() < o.secondary.len() {
            self.secondary
                .resize(o.secondary.len(), TraceStats::default());
        }
        for (a, b) in self.secondary.iter_mut().zip(&o.secondary) {
            a.add(b);
        }
    }
}

/// Everything counted during a render. The counts are exact and the same for
/// every thread count; the timings are not.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Longest path in rays.
    pub max_depth: u32,
    /// Worker threads.
    pub threads: usize,
    /// Rays by kind and depth.
    pub rays: RayCounts,
    /// The accelerator's counters, summed over threads.
    pub trace: TraceStats,
    /// The same counters by ray kind.
    pub trace_by_kind: TraceByKind,
    /// Samples whose radiance came out NaN or infinite (written as black);
    /// expected to be zero.
    pub nonfinite_samples: u64,
    /// Time inside the accelerator by ray kind (thread time).
    pub accel_time: AccelTime,
    /// Wall time of the render proper (tracing and shading).
    pub render_time: Duration,
}

impl RenderStats {
    /// Rays per second of one kind: its count over its accelerator time
    /// spread over the worker threads (what the whole machine would trace of
    /// that kind per second). Zero when nothing was timed.
    pub fn rays_per_second(&self, count: u64, thread_time: Duration) -> f64 {
        let s = thread_time.as_secs_f64() / self.threads.max(1) as f64;
        if s > 0.0 {
            count as f64 / s
        } else {
            0.0
        }
    }

    /// The one-line summary printed after a render.
    pub fn summary(&self, setup: Duration) -> String {
        let r = &self.rays;
        let rate = |n: u64, t: Duration| human(self.rays_per_second(n, t));
        format!(
            "rendered {}x{} at {} spp, depth {}, {} threads in {:.2} s (setup {:.2} s): \
             primary {} rays ({}/s), secondary {} ({}/s), shadow {} ({}/s); {} rays/s overall",
            self.width,
            self.height,
            self.spp,
            self.max_depth,
            self.threads,
            self.render_time.as_secs_f64(),
            setup.as_secs_f64(),
            human(r.camera as f64),
            rate(r.camera, self.accel_time.camera),
            human(r.secondary() as f64),
            rate(r.secondary(), self.accel_time.secondary),
            human(r.shadow_total() as f64),
            rate(r.shadow_total(), self.accel_time.shadow),
            human(r.total() as f64 / self.render_time.as_secs_f64().max(1e-9)),
        )
    }

    /// The statistics as JSON (the `--stats` file), with the setup time
    /// (scene loading and accelerator build) measured by the caller.
    pub fn to_json(&self, setup: Duration) -> Value {
        let r = &self.rays;
        let t = &self.trace;
        let c = &t.clip;
        let secs = |d: Duration| d.as_secs_f64();
        json!({
            "image": { "width": self.width, "height": self.height },
            "spp": self.spp,
            "max_depth": self.max_depth,
            "threads": self.threads,
            "timings": {
                "setup_seconds": secs(setup),
                "render_seconds": secs(self.render_time),
                "accel_thread_seconds": {
                    "camera": secs(self.accel_time.camera),
                    "secondary": secs(self.accel_time.secondary),
                    "shadow": secs(self.accel_time.shadow),
                },
            },
            "rays": {
                "total": r.total(),
                "camera": r.camera,
                "reflection_by_depth": r.reflection,
                "refraction_by_depth": r.refraction,
                "shadow_by_depth": r.shadow,
                "by_depth": r.by_depth(),
                "secondary": r.secondary(),
                "shadow": r.shadow_total(),
            },
            "rays_per_second": {
                "camera": self.rays_per_second(r.camera, self.accel_time.camera),
                "secondary": self.rays_per_second(r.secondary(), self.accel_time.secondary),
                "shadow": self.rays_per_second(r.shadow_total(), self.accel_time.shadow),
                "overall": r.total() as f64 / secs(self.render_time).max(1e-9),
            },
            "trace": {
                "rays": t.rays,
                "patch_tests": t.patch_tests,
                "triangle_tests": t.triangle_tests,
                "fan_rays": t.fan_rays,
                "fan_leaves": t.fan_leaves,
                "fan_box_tests": t.fan_box_tests,
                "slab_culled": t.slab_culled,
                "newton_blocked": t.newton_blocked,
                "shadow_lead_tests": t.shadow_lead_tests,
                "shadow_lead_kept": t.shadow_lead_kept,
                "self_tests": t.self_calls,
                "self_tests_avoided": t.self_avoided,
                "clip": {
                    "calls": c.calls,
                    "hits": c.hits,
                    "boxes": c.boxes,
                    "clips": c.clips,
                    "splits": c.splits,
                    "polished": c.polished,
                    "by_size": c.by_size,
                    "capped": c.capped,
                    "trimmed": c.trimmed,
                    "left_behind": c.left_behind,
                },
                "grid": {
                    "voxels": t.grid.voxels,
                    "slab_tests": t.grid.slab_tests,
                    "sub_clips": t.grid.sub_clips,
                    "newton_pieces": t.grid.newton_pieces,
                    "pieces_missed": t.grid.pieces_missed,
                    "own_skipped": t.grid.own_skipped,
                    "own_clipped": t.grid.own_clipped,
                    "own_convex": t.grid.own_convex,
                    "clips_from_root": t.grid.clips_from_root,
                    "clips_holding_root": t.grid.clips_holding_root,
                },
                "newton": {
                    "calls": t.hybrid.newton_calls,
                    "converged": t.hybrid.newton_converged,
                    "iterations": t.hybrid.newton_iterations,
                    "closest": t.hybrid.closest,
                    "not_closest": t.hybrid.not_closest,
                    "clip_hits": t.hybrid.clip_hits,
                    "left_domain": t.hybrid.newton_left_domain,
                    "ill_conditioned": t.hybrid.newton_ill_conditioned,
                    "no_convergence": t.hybrid.newton_no_convergence,
                    "handovers": t.hybrid.newton_handovers,
                    "trimmed": t.hybrid.newton_trimmed,
                },
            },
            "nonfinite_samples": self.nonfinite_samples,
        })
    }
}

/// A count or rate in at most 4 significant digits with k/M/G suffixes.
fn human(x: f64) -> String {
    let (v, s) = if x >= 1e9 {
        (x / 1e9, "G")
    } else if x >= 1e6 {
        (x / 1e6, "M")
    } else if x >= 1e3 {
        (x / 1e3, "k")
    } else {
        return format!("{x:.0}");
    };
    let digits = if v >= 100.0 {
        0
    } else if v >= 10.0 {
        1
    } else {
        2
    };
    format!("{v:.digits$}{s}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_add_and_group() {
        let mut a = RayCounts::new(3);
        a.count(RayKind::Camera, 1);
        a.count(RayKind::Shadow, 1);
        a.count(RayKind::Reflection, 2);
        a.count(RayKind::Refraction, 3);
        let mut b = RayCounts::new(2);
        b.count(RayKind::Reflection, 5);
        b.add(&a);
        assert_eq!(b.camera, 1);
        assert_eq!(b.reflection, vec![0, 1, 0, 0, 1]);
        assert_eq!(b.by_depth(), vec![1, 1, 1, 0, 1]);
        assert_eq!(b.total(), 5);
        assert_eq!(human(1234.0), "1.23k");
        assert_eq!(human(12.0), "12");
        assert_eq!(human(2.5e6), "2.50M");
    }
}
