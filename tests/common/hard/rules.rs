//! What "correct" means for a hard case: the tangency band, the bound on
//! `t`, and the tally of what went wrong (by kind) with the measured figures.
//!
//! # The rules (what "correct" means)
//!
//! - **Hit/miss** must match the reference on every ray further than
//!   `AMB_REL = 1e-11` of the object's size from tangency (sphere: `|R −
//!   distance of the line from the centre|`; torus: `|g|` at the quartic's
//!   critical points before the first root, or the depth of the pair it
//!   opens). That is 100× tighter than a band of 1e-9 of the size and 10× the
//!   clipper's own singular-case tolerance (1e-12 of a patch). Silhouette
//!   scanlines from 0.99R to 1.01R and rays at R(1 ± 1e-7) are covered, and
//!   rays are checked down to R(1 ± 1e-10).
//! - Inside that band a ray is **tangent within tolerance** (e.g. grazing
//!   rays at α ≤ 1e-6 on the unit sphere: the chord's depth α²R/2 is below
//!   it): a hit or a miss are both right, but a reported hit must lie within
//!   the band of the surface (independent distance of `o + t·d`).
//! - **t**: `|Δt| ≤ 1e-9·t + 64·ε·scale / (sin α·|d|)`, α the grazing angle
//!   at the reference root, `scale` the magnitude of the coordinates (|o| plus
//!   the scene's). The first term is a 1e-9 relative bar; the second is
//!   the conditioning of the root itself: every coordinate is rounded by
//!   ~ε·scale and grazing incidence stretches that by 1/sin α along the ray,
//!   so no method can do better. Every ray with sin α ≥ 1e-3 must also meet
//!   1e-9 relative outright. The measured conditioning coefficient is printed
//!   ("max cond coeff", ≤ ~20 against the allowed 64).
//! - **Any-hit** (`occluded`, Query::Any) must exist exactly when closest-hit
//!   does, on every ray outside the tangency band, also on windows
//!   `(tmin, tmax)` that end just before or start just after the first root.
//! - Brute-force references: a root with incidence |cos| < 1e-4 is tangent
//!   within tolerance (as in `clip_vs_bruteforce.rs`).

use super::method::Variant;
use super::EPS;

/// Hit/miss is only required when the ray is further than this (relative to
/// the object's size) from tangency: 100× tighter than a band of 1e-9 of
/// the size and 10× the clipper's singular-case tolerance (1e-12 of a patch).
pub const AMB_REL: f64 = 1e-11;

/// Brute-force answers: incidence below which a root is tangent within
/// tolerance (as in `clip_vs_bruteforce.rs`).
pub const BRUTE_TANGENT: f64 = 1e-4;

/// Relative bar on `t` for well-conditioned rays.
pub const T_REL: f64 = 1e-9;

/// Coefficient of the conditioning term of the `t` bound: a root is
/// determined only to `K_COND·ε·scale / sin(grazing angle)` in length, where
/// `scale` is the magnitude of the coordinates (ray origin plus scene), since
/// every coordinate carries a rounding error of `ε·scale` and grazing
/// incidence stretches a perpendicular error by `1/sin` along the ray.
pub const K_COND: f64 = 64.0;

/// The bound on `|t_lib − t_ref|` (units of |d|).
pub fn t_bound(t: f64, sin: f64, scale: f64, dl: f64) -> f64 {
    T_REL * t.abs() + K_COND * EPS * scale / (sin.max(1e-300) * dl)
}

/// What went wrong, by kind, and the measured figures.
#[derive(Debug, Default, Clone)]
pub struct Tally {
    pub rays: usize,
    pub expected_hits: usize,
    pub expected_misses: usize,
    pub ambiguous: usize,
    pub undecided: usize,
    /// Expected a hit, got none (a crack or a lost root).
    pub leaks: usize,
    /// Expected a miss, got a hit.
    pub false_hits: usize,
    /// `t` outside the bound.
    pub wrong_t: usize,
    /// Any-hit (occluded / Query::Any) disagrees with closest-hit existence.
    pub any_mismatch: usize,
    /// Accelerator and per-patch clipping disagree.
    pub accel_mismatch: usize,
    /// Non-finite or non-unit data in a hit or interaction.
    pub nan: usize,
    /// Brute-force rays where the library hit a tangent-within-tolerance root
    /// the brute force did not choose.
    pub tangent_alternatives: usize,
    /// Largest |Δt|/t over rays with sin ≥ 1e-3 (well-conditioned).
    pub max_rel_well: f64,
    /// Largest |Δt|/t over all compared rays.
    pub max_rel_all: f64,
    /// Largest |Δt|·|d|·sin/(ε·scale) over compared rays: the conditioning
    /// coefficient actually needed (compare with K_COND).
    pub max_cond: f64,
    /// Ambiguous rays on which closest-hit and any-hit disagreed (reported,
    /// not asserted).
    pub ambiguous_any_mismatch: usize,
    /// Hits on tangent-within-tolerance rays off the surface by more than
    /// the band.
    pub ambiguous_far: usize,
    /// Largest distance/size of such a hit point from the surface.
    pub max_tangent_dist: f64,
    /// The ray with the largest conditioning coefficient.
    pub worst: String,
    pub messages: Vec<String>,
}

impl Tally {
    pub(super) fn fail(&mut self, msg: String) {
        if self.messages.len() < 12 {
            self.messages.push(msg);
        }
    }

    pub fn merge(&mut self, o: &Tally) {
        self.rays += o.rays;
        self.expected_hits += o.expected_hits;
        self.expected_misses += o.expected_misses;
        self.ambiguous += o.ambiguous;
        self.undecided += o.undecided;
        self.leaks += o.leaks;
        self.false_hits += o.false_hits;
        self.wrong_t += o.wrong_t;
        self.any_mismatch += o.any_mismatch;
        self.accel_mismatch += o.accel_mismatch;
        self.nan += o.nan;
        self.tangent_alternatives += o.tangent_alternatives;
        self.max_rel_well = self.max_rel_well.max(o.max_rel_well);
        self.max_rel_all = self.max_rel_all.max(o.max_rel_all);
        if o.max_cond > self.max_cond {
            self.max_cond = o.max_cond;
            self.worst = o.worst.clone();
        }
        self.ambiguous_any_mismatch += o.ambiguous_any_mismatch;
        self.ambiguous_far += o.ambiguous_far;
        self.max_tangent_dist = self.max_tangent_dist.max(o.max_tangent_dist);
        for m in &o.messages {
            if self.messages.len() < 12 {
                self.messages.push(m.clone());
            }
        }
    }

    /// Print the figures and assert that nothing went wrong.
    /// `variant` is the method the figures are of (it heads every label).
    pub fn assert_clean(&self, variant: Variant, label: &str) {
        let label = &format!("{} {label}", variant.name());
        eprintln!(
            "[{label}] rays {} (hits {}, misses {}, ambiguous {}, undecided {}): leaks {} false hits {} wrong t {} any-mismatch {} accel-mismatch {} nan {} tangent-alt {} amb-any {} amb-far {}; max rel Δt {:.3e} (sin≥1e-3) {:.3e} (all), max cond coeff {:.2}, tangent hits ≤ {:.2e}·size off",
            self.rays,
            self.expected_hits,
            self.expected_misses,
            self.ambiguous,
            self.undecided,
            self.leaks,
            self.false_hits,
            self.wrong_t,
            self.any_mismatch,
            self.accel_mismatch,
            self.nan,
            self.tangent_alternatives,
            self.ambiguous_any_mismatch,
            self.ambiguous_far,
            self.max_rel_well,
            self.max_rel_all,
            self.max_cond,
            self.max_tangent_dist,
        );
        eprintln!("  [{label}] worst: {}", self.worst);
        for m in &self.messages {
            eprintln!("  [{label}] {m}");
        }
        assert_eq!(self.leaks, 0, "[{label}] leaks");
        assert_eq!(self.false_hits, 0, "[{label}] false hits");
        assert_eq!(self.wrong_t, 0, "[{label}] wrong t");
        assert_eq!(self.any_mismatch, 0, "[{label}] any-hit mismatches");
        assert_eq!(
            self.accel_mismatch, 0,
            "[{label}] accelerator/clip mismatches"
        );
        assert_eq!(self.nan, 0, "[{label}] non-finite data");
        assert_eq!(
            self.ambiguous_far, 0,
            "[{label}] tangent hits off the surface"
        );
        assert!(
            self.max_rel_well <= T_REL,
            "[{label}] relative t error {:e} > {T_REL:e} on a well-conditioned ray (sin ≥ 1e-3)",
            self.max_rel_well
        );
    }
}

/// Print every tally, then assert them all (so one failure shows the rest).
pub fn assert_all(variant: Variant, all: &[(String, Tally)]) {
    for (label, t) in all {
        let r = std::panic::catch_unwind(|| t.assert_clean(variant, label));
        if r.is_err() {
            for (l, t) in all {
                eprintln!(
                    "{l}: leaks {} false {} wrong-t {} any {} accel {} nan {} far {}",
                    t.leaks,
                    t.false_hits,
                    t.wrong_t,
                    t.any_mismatch,
                    t.accel_mismatch,
                    t.nan,
                    t.ambiguous_far
                );
            }
            panic!("{label} failed (see above)");
        }
    }
}
