//! Independent reference answers and a checking harness for the hard-case
//! tests (`tests/clip_hard_cases.rs`).
//!
//! The reference answers never come from the code under test:
//! - spheres: the ray/sphere quadratic, solved in the stable form through the
//!   point of closest approach;
//! - tori: the quartic `(|p|²+R²−r²)² − 4R²(x²+y²)` along the ray (shifted to
//!   the point of closest approach to the centre), all real roots isolated by
//!   the recursive derivative method (the roots of p' split the line into
//!   monotone pieces, each bisected to the last bit), with the exact signed
//!   distance `g = hypot(hypot(x,y) − R, z) − r` measuring how far every
//!   critical point is from tangency;
//! - everything else: the brute-force quadtree finder of `brute.rs`.
#![allow(dead_code)]

use super::brute::{self, Brute};
use glam::DVec3;
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, Hit, Method, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::intersect::{clip_patch, ClipScratch, ClipStats, NewtonVariant, PatchHit, Query};
use patchtrace::scene::Scene;
use patchtrace::surface::RationalBezierPatch;
use patchtrace_model::PatchData;
use std::cell::Cell;
use std::rc::Rc;

pub const EPS: f64 = f64::EPSILON;

// ---------------------------------------------------------------------------
// Methods under test
// ---------------------------------------------------------------------------

/// The intersection methods every hard case runs through.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// `Method::Clip`.
    Clip,
    /// `Method::Hybrid` with full Newton.
    HybridFull,
    /// `Method::Hybrid` with simple Newton.
    HybridSimple,
}

impl Variant {
    pub fn name(self) -> &'static str {
        match self {
            Variant::Clip => "clip",
            Variant::HybridFull => "hybrid+full",
            Variant::HybridSimple => "hybrid+simple",
        }
    }
    pub fn is_hybrid(self) -> bool {
        self != Variant::Clip
    }
}

/// Newton counters of the scanline passes (`closest_hits`, see
/// `Engine::flush_scan`).
#[derive(Clone, Copy, Debug, Default)]
pub struct NewtonCounts {
    /// Newton runs started from a coherent seed.
    pub calls: u64,
    /// Runs that converged.
    pub converged: u64,
    /// Newton hits that obstruction detection proved closest on their patch.
    pub closest: u64,
    /// Newton hits that were not the closest (a closer root was clipped).
    pub not_closest: u64,
}

/// The method one test runs: every `Engine` of the test builds `variant`
/// and adds its scanline Newton counters to the test's own tally (shared by
/// the test's engines only: tests run in parallel threads, each with its
/// own `MethodUnderTest`).
pub struct MethodUnderTest {
    pub variant: Variant,
    newton: Rc<Cell<NewtonCounts>>,
}

impl MethodUnderTest {
    pub fn new(variant: Variant) -> Self {
        MethodUnderTest {
            variant,
            newton: Rc::new(Cell::new(NewtonCounts::default())),
        }
    }

    /// The scanline Newton counters of every engine built so far.
    pub fn newton(&self) -> NewtonCounts {
        self.newton.get()
    }
}

/// Run the hard case `body` (called `name`) with the method `variant`, then
/// print the case, the method, the time and the scanline Newton counters
/// (also when the body fails, before its panic goes on).
pub fn run_hard_case(name: &str, variant: Variant, body: fn(&MethodUnderTest)) {
    let method = MethodUnderTest::new(variant);
    let start = std::time::Instant::now();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| body(&method)));
    let NewtonCounts {
        calls,
        converged,
        closest,
        not_closest,
    } = method.newton();
    eprintln!(
        "== {name}, method {}: {:.2?}; scanline Newton: {calls} runs, {converged} converged, {closest} proven closest, {not_closest} not closest",
        variant.name(),
        start.elapsed()
    );
    if let Err(panic) = result {
        std::panic::resume_unwind(panic);
    }
}

// ---------------------------------------------------------------------------
// Deterministic random numbers
// ---------------------------------------------------------------------------

#[allow(unused_imports)]
pub use super::rng::Rng;

// ---------------------------------------------------------------------------
// Scenes built from plain patch data
// ---------------------------------------------------------------------------

/// A scene with one Bézier surface per patch, every control point mapped by
/// `map` (weights unchanged: an affine map of the Euclidean points is exact
/// for rational patches).
pub fn scene_of(patches: &[PatchData], map: impl Fn(DVec3) -> DVec3) -> Scene {
    Scene::from_patches(
        patches
            .iter()
            .map(|pd| {
                let pts: Vec<[f64; 4]> = pd
                    .points
                    .iter()
                    .map(|p| {
                        let q = map(DVec3::new(p[0], p[1], p[2]));
                        [q.x, q.y, q.z, p[3]]
                    })
                    .collect();
                RationalBezierPatch::from_euclidean(pd.degree.0, pd.degree.1, &pts).unwrap()
            })
            .collect(),
    )
}

/// The Euclidean `[x, y, z, w]` control points of every patch of a scene (for
/// the brute-force finder, which never sees the library's types).
pub fn euclid_nets(scene: &Scene) -> Vec<(usize, usize, Vec<[f64; 4]>)> {
    scene
        .patches
        .iter()
        .map(|p| {
            let (n, m) = p.patch.degree();
            (n, m, p.patch.euclidean_points())
        })
        .collect()
}

// ---------------------------------------------------------------------------
// Reference answers
// ---------------------------------------------------------------------------

/// The reference answer for one ray.
#[derive(Clone, Copy, Debug)]
pub struct Answer {
    /// First root `t` in `(tmin, tmax)` (units of |d|, like the library).
    pub t: Option<f64>,
    /// |cos| between the ray and the surface normal at that root (the sine of
    /// the grazing angle): `t` is conditioned as `1/sin`.
    pub sin: f64,
    /// Distance (length units) from tangency of the ray's nearest contact
    /// that decides the answer: for a sphere `|R − dist(centre, line)|`; for a
    /// torus the smallest `|g|` at a critical point of the quartic before the
    /// second root. A miss by less, or a pair of roots shallower than this, is
    /// a tangent ray within tolerance.
    pub tangency: f64,
    /// Ray parameter of that nearest contact (closest approach), if any.
    pub contact: Option<f64>,
    /// The answer is from the brute-force finder: tangency is then judged by
    /// the incidence at the roots (as in `clip_vs_bruteforce.rs`).
    pub brute: bool,
    /// The reference could not decide (brute-force gave up).
    pub undecided: bool,
}

/// Exact sphere of centre `c` and radius `r`.
#[derive(Clone, Copy, Debug)]
pub struct Sphere {
    pub c: DVec3,
    pub r: f64,
}

impl Sphere {
    /// Stable closed form: with `q` the closest point of the line to the
    /// centre (a perpendicular, well-conditioned), the half chord is
    /// `√((R−|q|)(R+|q|))`, and the roots are `t* ∓ h` with no cancellation
    /// between terms of opposite sign except at the origin's own distance.
    pub fn answer(&self, ray: &Ray) -> Answer {
        let dl = ray.d.length();
        let dn = ray.d / dl;
        let oc = ray.o - self.c;
        let s_star = -oc.dot(dn); // unit-speed parameter of closest approach
        let q = oc + s_star * dn;
        let ql = q.length();
        let tangency = (self.r - ql).abs();
        let h2 = (self.r - ql) * (self.r + ql);
        let mut a = Answer {
            t: None,
            sin: 0.0,
            tangency,
            contact: Some(s_star / dl),
            brute: false,
            undecided: false,
        };
        if h2 < 0.0 {
            return a;
        }
        let h = h2.sqrt();
        for s in [s_star - h, s_star + h] {
            let t = s / dl;
            if t > ray.tmin && t < ray.tmax {
                a.t = Some(t);
                a.sin = h / self.r;
                return a;
            }
        }
        a
    }
}

/// Exact ring torus about the z axis through `c`: tube radius `r` around the
/// circle of radius `big`.
#[derive(Clone, Copy, Debug)]
pub struct Torus {
    pub c: DVec3,
    pub big: f64,
    pub r: f64,
}

fn poly_eval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

fn poly_deriv(c: &[f64]) -> Vec<f64> {
    c.iter()
        .enumerate()
        .skip(1)
        .map(|(i, &k)| i as f64 * k)
        .collect()
}

/// Bisect a monotone piece `[a, b]` with `p(a)`, `p(b)` of opposite signs to
/// the last bit.
fn bisect(c: &[f64], mut a: f64, mut b: f64, mut pa: f64) -> f64 {
    for _ in 0..2000 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let pm = poly_eval(c, m);
        if pm == 0.0 {
            return m;
        }
        if (pm < 0.0) == (pa < 0.0) {
            a = m;
            pa = pm;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// All real roots of the polynomial `c` (coefficients low to high, leading
/// coefficient non-zero) in `(lo, hi)`, ascending, and its critical points
/// (real roots of `c'`) in `(lo, hi)`.
fn real_roots(c: &[f64], lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let deg = c.len() - 1;
    if deg == 1 {
        let x = -c[0] / c[1];
        return (if x > lo && x < hi { vec![x] } else { vec![] }, vec![]);
    }
    let crit = real_roots(&poly_deriv(c), lo, hi).0;
    let mut knots = vec![lo];
    knots.extend(crit.iter().copied());
    knots.push(hi);
    let mut roots = Vec::new();
    for w in knots.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (pa, pb) = (poly_eval(c, a), poly_eval(c, b));
        if pa == 0.0 && a > lo {
            if roots.last() != Some(&a) {
                roots.push(a);
            }
        } else if pb != 0.0 && (pa < 0.0) != (pb < 0.0) {
            roots.push(bisect(c, a, b, pa));
        }
    }
    (roots, crit)
}

impl Torus {
    /// Signed distance to the torus (exact for a ring torus), Lipschitz 1.
    pub fn sdf(&self, p: DVec3) -> f64 {
        let q = p - self.c;
        let rho = q.x.hypot(q.y);
        (rho - self.big).hypot(q.z) - self.r
    }

    /// Unit outward normal (gradient of the distance) at `p`.
    pub fn grad(&self, p: DVec3) -> DVec3 {
        let q = p - self.c;
        let rho = q.x.hypot(q.y);
        let a = rho - self.big;
        let dd = a.hypot(q.z);
        if rho == 0.0 || dd == 0.0 {
            return DVec3::Z;
        }
        DVec3::new(a / dd * q.x / rho, a / dd * q.y / rho, q.z / dd)
    }

    /// The surface point at main angle `phi` and tube angle `theta` (0 = outer
    /// equator, π/2 = top), with its unit outward normal.
    pub fn point(&self, phi: f64, theta: f64) -> (DVec3, DVec3) {
        let n = DVec3::new(
            theta.cos() * phi.cos(),
            theta.cos() * phi.sin(),
            theta.sin(),
        );
        let rho = self.big + self.r * theta.cos();
        (
            self.c + DVec3::new(rho * phi.cos(), rho * phi.sin(), self.r * theta.sin()),
            n,
        )
    }

    pub fn answer(&self, ray: &Ray) -> Answer {
        let dl = ray.d.length();
        let dn = ray.d / dl;
        let oc = ray.o - self.c;
        let s_q = -oc.dot(dn);
        let q = oc + s_q * dn;
        // Along p(s) = q + s·dn (|dn| = 1, q·dn ≈ 0 but kept):
        // |p|² = s² + 2bs + |q|²; F = (|p|² + R² − r²)² − 4R²(px² + py²).
        let (big, r) = (self.big, self.r);
        let b = q.dot(dn);
        let a = q.length_squared() + big * big - r * r;
        let k = 4.0 * big * big;
        let (dxy2, qdxy, qxy2) = (
            dn.x * dn.x + dn.y * dn.y,
            q.x * dn.x + q.y * dn.y,
            q.x * q.x + q.y * q.y,
        );
        let coeffs = [
            a * a - k * qxy2,
            4.0 * a * b - 2.0 * k * qdxy,
            4.0 * b * b + 2.0 * a - k * dxy2,
            4.0 * b,
            1.0,
        ];
        // Every real root has |p(s)| ≤ R + r, hence |s| ≤ R + r (+ |b|).
        let lim = 1.01 * (big + r) + b.abs() + 1e-300;
        let (roots, crit) = real_roots(&coeffs, -lim, lim);
        // Window (tmin, tmax) in unit-speed s.
        let (smin, smax) = (ray.tmin * dl - s_q, ray.tmax * dl - s_q);
        let inside: Vec<f64> = roots
            .iter()
            .copied()
            .filter(|&s| s > smin && s < smax)
            .collect();
        let at = |s: f64| q + s * dn + self.c;
        // What decides the first root: near-touches before it (clearance
        // |g| at critical points), and the depth of the pair it opens (the
        // deepest g between the first and second roots).
        let r1 = inside.first().copied().unwrap_or(smax);
        let mut tangency = f64::INFINITY;
        let mut contact = None;
        for &c in crit.iter().filter(|&&c| c > smin && c < r1) {
            let g = self.sdf(at(c)).abs();
            if g < tangency {
                tangency = g;
                contact = Some((c + s_q) / dl);
            }
        }
        if inside.len() >= 2 {
            let (mut deep, mut deep_c) = (f64::NEG_INFINITY, 0.0);
            for &c in crit.iter().filter(|&&c| c > inside[0] && c < inside[1]) {
                let g = -self.sdf(at(c));
                if g > deep {
                    deep = g;
                    deep_c = c;
                }
            }
            if deep < tangency {
                tangency = deep.max(0.0);
                contact = Some((deep_c + s_q) / dl);
            }
        }
        let mut ans = Answer {
            t: None,
            sin: 0.0,
            tangency,
            contact,
            brute: false,
            undecided: false,
        };
        if let Some(&s) = inside.first() {
            ans.t = Some((s + s_q) / dl);
            ans.sin = self.grad(at(s)).dot(dn).abs();
        }
        ans
    }
}

/// Brute-force closest root over all patches (Euclidean nets).
pub fn brute_answer(nets: &[(usize, usize, Vec<[f64; 4]>)], ray: &Ray) -> Answer {
    let mut best: Option<(f64, usize, f64, f64)> = None;
    let mut undecided = false;
    for (k, (n, m, pts)) in nets.iter().enumerate() {
        let tmax = best.map_or(ray.tmax, |b| b.0);
        match brute::closest(*n, *m, pts, ray.o.into(), ray.d.into(), ray.tmin, tmax) {
            Brute::Hit(t, u, v) => {
                if best.map_or(true, |b| t < b.0) {
                    best = Some((t, k, u, v));
                }
            }
            Brute::Miss => {}
            Brute::Undecided => undecided = true,
        }
    }
    let mut a = Answer {
        t: None,
        sin: 0.0,
        tangency: f64::INFINITY,
        contact: None,
        brute: true,
        undecided,
    };
    if let Some((t, k, u, v)) = best {
        let (n, m, pts) = &nets[k];
        a.sin = brute::incidence(*n, *m, pts, u, v, ray.d.into());
        a.t = Some(match refine(*n, *m, pts, ray, t, u, v) {
            Some(tr) if a.sin >= BRUTE_TANGENT => tr,
            _ => t,
        });
    }
    a
}

/// Newton on `S(u, v) − (o + t·d) = 0` (3×3, the independent evaluator of
/// `brute.rs`) from a brute-force root, to take its `t` from the finder's
/// 1e-12 cells to ulps. `None` unless it converges near the start.
pub fn refine(
    n: usize,
    m: usize,
    pts: &[[f64; 4]],
    ray: &Ray,
    t0: f64,
    u0: f64,
    v0: f64,
) -> Option<f64> {
    let (mut t, mut u, mut v) = (t0, u0, v0);
    let mut done = 0;
    for _ in 0..12 {
        let (p, pu, pv) = brute::eval(n, m, pts, u, v);
        let (p, pu, pv) = (DVec3::from(p), DVec3::from(pu), DVec3::from(pv));
        let f = p - ray.at(t);
        let md = -ray.d;
        let det = pu.dot(pv.cross(md));
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        // Cramer's rule for [pu pv −d]·(du, dv, dt) = −f.
        let du = -f.dot(pv.cross(md)) / det;
        let dv = -pu.dot(f.cross(md)) / det;
        let dt = -pu.dot(pv.cross(f)) / det;
        u += du;
        v += dv;
        t += dt;
        if (u - u0).abs() > 1e-6 || (v - v0).abs() > 1e-6 || !t.is_finite() {
            return None;
        }
        // Quadratic convergence: once a step is this small the next one is at
        // the rounding noise; take it and stop.
        if du.abs() + dv.abs() <= 1e-10 && dt.abs() <= 1e-10 * t.abs() {
            done += 1;
            if done == 2 {
                return Some(t);
            }
        }
    }
    None
}

// ---------------------------------------------------------------------------
// The harness
// ---------------------------------------------------------------------------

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
    fn fail(&mut self, msg: String) {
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
