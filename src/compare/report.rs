//! The comparison's JSON report and its text table.
//!
//! Version 1. Times are seconds, memory bytes, hit errors relative to the
//! scene's bounding-box diagonal, normal errors degrees. `psnr_db` is `null`
//! for an image identical to the reference (infinite PSNR).

use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// The report format's version.
pub const REPORT_VERSION: u32 = 1;

/// How PSNR is computed (written into the report).
pub const PSNR_NOTE: &str = "PSNR over 8-bit sRGB codes of all three channels (what the PNG \
holds), 10 log10(255^2 / MSE); null means identical images (infinite PSNR)";

/// The machine the comparison ran on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    /// Logical cores available to the process.
    pub nproc: usize,
    /// CPU model from `/proc/cpuinfo` ("unknown" elsewhere).
    pub cpu: String,
}

/// One configuration's measurements.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// "clip" (the reference), "hybrid" or "embree".
    pub method: String,
    /// The exact tracer's tolerance (exact methods only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub tolerance: Option<f64>,
    /// The tessellation tolerance relative to the diagonal (Embree only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub tess_tolerance: Option<f64>,
    /// Triangles of the tessellation (Embree only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub triangles: Option<u64>,
    /// Tessellation time (Embree only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub tessellation_seconds: Option<f64>,
    /// Embree BVH build time (Embree only).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub build_seconds: Option<f64>,
    /// Accelerator construction (Embree: tessellation + build).
    pub setup_seconds: f64,
    /// One primary ray per pixel centre, scanline batches.
    pub trace_seconds: f64,
    /// `setup_seconds + trace_seconds`.
    pub total_seconds: f64,
    /// The full image render (spp, depth of the report).
    pub render_seconds: f64,
    /// The same render at 4 samples per pixel (0 in reports written before
    /// it was measured).
    #[serde(default)]
    pub render_4spp_seconds: f64,
    /// The accelerator's `memory_bytes()`.
    pub memory_bytes: u64,
    /// Largest primary hit-point distance to the reference over pixels both hit.
    pub hit_error_max: f64,
    /// Mean of the same.
    pub hit_error_mean: f64,
    /// 99th percentile of the same.
    pub hit_error_p99: f64,
    /// Largest shading-normal angle to the reference, degrees.
    pub normal_error_max_deg: f64,
    /// Mean shading-normal angle, degrees.
    pub normal_error_mean_deg: f64,
    /// Pixels where both hit.
    pub both_hit_pixels: u64,
    /// Pixels where exactly one of the two hit.
    pub silhouette_mismatch_pixels: u64,
    /// Pixels both hit on different surfaces (a silhouette in front of
    /// another object, e.g. the floor); their distance is in `hit_error_max`.
    pub surface_mismatch_pixels: u64,
    /// `hit_error_max` over the pixels both hit on the same surface.
    pub hit_error_max_same_surface: f64,
    /// Mean LDR-FLIP of the rendered image against the reference render.
    pub flip_mean: f64,
    /// PSNR in dB (see [`PSNR_NOTE`]); `null` when identical.
    pub psnr_db: Option<f64>,
    /// Mean LDR-FLIP against the second image reference (see
    /// [`Report::image_reference_alt`]).
    pub flip_mean_alt: f64,
    /// PSNR against the second image reference; `null` when identical.
    pub psnr_db_alt: Option<f64>,
}

/// The speed-against-error target: at a hit error of `error` or less, the
/// fastest exact configuration against the fastest Embree configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TargetCheck {
    /// Which error: "hit_error_max" or "hit_error_p99".
    pub metric: String,
    /// The fastest (setup + trace) hybrid reaching the error: its tolerance.
    pub exact_tolerance: Option<f64>,
    /// Its setup + trace seconds.
    pub exact_seconds: Option<f64>,
    /// Its memory.
    pub exact_memory_bytes: Option<u64>,
    /// The fastest Embree level reaching the error: its tessellation tolerance.
    pub embree_tess_tolerance: Option<f64>,
    /// Its tessellation + build + trace seconds.
    pub embree_seconds: Option<f64>,
    /// Its memory.
    pub embree_memory_bytes: Option<u64>,
    /// Exact faster and below 1/50 of Embree's memory; `null` when either
    /// side has no configuration reaching the error.
    pub holds: Option<bool>,
}

/// The target checks of a report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// The error threshold, relative to the diagonal.
    pub error: f64,
    /// One check per error metric.
    pub checks: Vec<TargetCheck>,
}

impl Target {
    /// Evaluate the target at `error` on the max and the p99 hit error.
    pub fn evaluate(error: f64, exact: &[Entry], embree: &[Entry]) -> Self {
        let best = |v: &[Entry], f: fn(&Entry) -> f64| -> Option<Entry> {
            v.iter()
                .filter(|e| f(e) <= error)
                .min_by(|a, b| a.total_seconds.total_cmp(&b.total_seconds))
                .cloned()
        };
        let metrics: [(&str, ErrorMeasure); 3] = [
            ("hit_error_max", |e| e.hit_error_max),
            ("hit_error_p99", |e| e.hit_error_p99),
            ("hit_error_max_same_surface", |e| {
                e.hit_error_max_same_surface
            }),
        ];
        let checks = metrics
            .iter()
            .map(|(name, f)| {
                let x = best(exact, *f);
                let m = best(embree, *f);
                let holds = match (&x, &m) {
                    (Some(x), Some(m)) => Some(
                        x.total_seconds < m.total_seconds
                            && x.memory_bytes.saturating_mul(50) < m.memory_bytes,
                    ),
                    _ => None,
                };
                TargetCheck {
                    metric: (*name).into(),
                    exact_tolerance: x.as_ref().and_then(|e| e.tolerance),
                    exact_seconds: x.as_ref().map(|e| e.total_seconds),
                    exact_memory_bytes: x.as_ref().map(|e| e.memory_bytes),
                    embree_tess_tolerance: m.as_ref().and_then(|e| e.tess_tolerance),
                    embree_seconds: m.as_ref().map(|e| e.total_seconds),
                    embree_memory_bytes: m.as_ref().map(|e| e.memory_bytes),
                    holds,
                }
            })
            .collect();
        Target { error, checks }
    }
}

/// The whole report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// [`REPORT_VERSION`].
    pub version: u32,
    /// The scene file as given.
    pub scene: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Samples per pixel of the renders.
    pub spp: u32,
    /// Path depth of the renders.
    pub depth: u32,
    /// Worker threads.
    pub threads: usize,
    /// FLIP's pixels per degree.
    pub flip_ppd: f64,
    /// How PSNR is computed.
    pub psnr_note: String,
    /// What the second image reference (`*_alt`) is and why.
    pub image_reference_alt: String,
    /// The machine.
    pub machine: Machine,
    /// The scene's bounding-box diagonal (hit errors are relative to it).
    pub diagonal: f64,
    /// The reference: pure clipping at 1e-12 (its errors are zero by definition).
    pub reference: Entry,
    /// The hybrid over its tolerances.
    pub exact: Vec<Entry>,
    /// Embree over its tessellation tolerances (empty without the feature).
    pub embree: Vec<Entry>,
    /// Why `embree` is empty, when it is.
    pub embree_note: Option<String>,
    /// The speed-against-error target.
    pub target: Target,
}

fn mib(b: u64) -> f64 {
    b as f64 / (1024.0 * 1024.0)
}

impl Report {
    /// A readable table of the report (Markdown).
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} at {}x{} (spp {}, depth {}), {} threads, {} ({} cores)",
            self.scene,
            self.width,
            self.height,
            self.spp,
            self.depth,
            self.threads,
            self.machine.cpu,
            self.machine.nproc
        );
        let _ = writeln!(
            s,
            "| method | tolerance | triangles | setup s | trace s | setup+trace s | render s | render 4 spp s | memory MiB | hit err max | max same surf. | mean | p99 | normal max ° | silhouette px | other-surface px | FLIP | PSNR dB | FLIP alt | PSNR alt |"
        );
        let _ = writeln!(
            s,
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        let all = std::iter::once(&self.reference)
            .chain(&self.exact)
            .chain(&self.embree);
        for e in all {
            let tol = e.tolerance.or(e.tess_tolerance).unwrap_or(f64::NAN);
            let _ = writeln!(
                s,
                "| {} | {:.0e} | {} | {:.3} | {:.3} | {:.3} | {:.2} | {:.2} | {:.2} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.3} | {} | {} | {:.4} | {} | {:.4} | {} |",
                if e.method == "clip" { "clip (reference)" } else { &e.method },
                tol,
                e.triangles.map_or("–".to_string(), |t| t.to_string()),
                e.setup_seconds,
                e.trace_seconds,
                e.total_seconds,
                e.render_seconds,
                e.render_4spp_seconds,
                mib(e.memory_bytes),
                e.hit_error_max,
                e.hit_error_max_same_surface,
                e.hit_error_mean,
                e.hit_error_p99,
                e.normal_error_max_deg,
                e.silhouette_mismatch_pixels,
                e.surface_mismatch_pixels,
                e.flip_mean,
                e.psnr_db.map_or("∞".to_string(), |p| format!("{p:.2}")),
                e.flip_mean_alt,
                e.psnr_db_alt.map_or("∞".to_string(), |p| format!("{p:.2}")),
            );
        }
        let _ = writeln!(s, "alt: {}", self.image_reference_alt);
        if let Some(n) = &self.embree_note {
            let _ = writeln!(s, "note: {n}");
        }
        for c in &self.target.checks {
            let _ = writeln!(
                s,
                "target at {} ≤ {:.0e}: exact {} ({}), embree {} ({}) → {}",
                c.metric,
                self.target.error,
                c.exact_tolerance
                    .map_or("none".into(), |t| format!("{t:.0e}")),
                match (c.exact_seconds, c.exact_memory_bytes) {
                    (Some(t), Some(m)) => format!("{t:.3} s, {:.2} MiB", mib(m)),
                    _ => "–".into(),
                },
                c.embree_tess_tolerance
                    .map_or("none".into(), |t| format!("{t:.0e}")),
                match (c.embree_seconds, c.embree_memory_bytes) {
                    (Some(t), Some(m)) => format!("{t:.3} s, {:.2} MiB", mib(m)),
                    _ => "–".into(),
                },
                match c.holds {
                    Some(true) => "holds",
                    Some(false) => "does not hold",
                    None => "undecided (no configuration on one side reaches the error)",
                }
            );
        }
        s
    }
}

/// One way of reading an entry's error.
type ErrorMeasure = fn(&Entry) -> f64;
