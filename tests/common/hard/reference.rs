//! Independent reference answers for the hard-case tests. They never come
//! from the code under test:
//! - spheres: the ray/sphere quadratic, solved in the stable form through the
//!   point of closest approach;
//! - tori: the quartic `(|p|²+R²−r²)² − 4R²(x²+y²)` along the ray (shifted to
//!   the point of closest approach to the centre), all real roots isolated by
//!   the recursive derivative method (the roots of p' split the line into
//!   monotone pieces, each bisected to the last bit), with the exact signed
//!   distance `g = hypot(hypot(x,y) − R, z) − r` measuring how far every
//!   critical point is from tangency;
//! - everything else: the brute-force quadtree finder of `brute.rs`.

use super::rules::BRUTE_TANGENT;
use crate::common::brute::{self, Brute};
use glam::DVec3;
use patchtrace::geometry::Ray;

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
                if best.is_none_or(|b| t < b.0) {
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

/// The independent answer for any ray at a reference shape.
pub type ReferenceAnswer = Box<dyn Fn(&Ray) -> Answer>;
