//! Unit tests of the generators. Nothing expected comes from the code under
//! test: this file holds independent evaluators (rational Bézier patches by
//! the Bernstein sum, NURBS by Cox–de Boor, transforms written out, sampling
//! and bounds); `quadrics` checks the exact patches against the analytic
//! surfaces, `scenes` every generated scene (validity, placement, framing,
//! no overlaps, determinism).

mod quadrics;
mod scenes;

use patchtrace_model::{NurbsData, ObjectData, PatchData, SurfaceData};

/// Hand-written LCG (Knuth's MMIX constants): uniform in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

fn bernstein(n: usize, i: usize, t: f64) -> f64 {
    binomial(n, i) * t.powi(i as i32) * (1.0 - t).powi((n - i) as i32)
}

/// Rational Bézier patch by the Bernstein sum.
fn eval_patch(p: &PatchData, u: f64, v: f64) -> [f64; 3] {
    let (n, m) = p.degree;
    let (mut num, mut den) = ([0.0; 3], 0.0);
    for j in 0..=m {
        for i in 0..=n {
            let q = p.points[j * (n + 1) + i];
            let b = bernstein(n, i, u) * bernstein(m, j, v) * q[3];
            for c in 0..3 {
                num[c] += b * q[c];
            }
            den += b;
        }
    }
    num.map(|x| x / den)
}

/// Cox–de Boor B-spline basis N_{i,p}(t), closed at the last knot.
fn basis(knots: &[f64], i: usize, p: usize, t: f64) -> f64 {
    if p == 0 {
        let (a, b) = (knots[i], knots[i + 1]);
        let last = knots[knots.len() - 1];
        return if (a <= t && t < b) || (t == last && b == last && a < b) {
            1.0
        } else {
            0.0
        };
    }
    let mut out = 0.0;
    let d1 = knots[i + p] - knots[i];
    if d1 > 0.0 {
        out += (t - knots[i]) / d1 * basis(knots, i, p - 1, t);
    }
    let d2 = knots[i + p + 1] - knots[i + 1];
    if d2 > 0.0 {
        out += (knots[i + p + 1] - t) / d2 * basis(knots, i + 1, p - 1, t);
    }
    out
}

fn eval_nurbs(s: &NurbsData, u: f64, v: f64) -> [f64; 3] {
    let (nu, nv) = s.count;
    let (mut num, mut den) = ([0.0; 3], 0.0);
    for j in 0..nv {
        for i in 0..nu {
            let q = s.points[j * nu + i];
            let b =
                basis(&s.knots_u, i, s.degree.0, u) * basis(&s.knots_v, j, s.degree.1, v) * q[3];
            for c in 0..3 {
                num[c] += b * q[c];
            }
            den += b;
        }
    }
    num.map(|x| x / den)
}

fn eval_surface(s: &SurfaceData, u: f64, v: f64) -> [f64; 3] {
    match s {
        SurfaceData::Bezier(p) => eval_patch(p, u, v),
        SurfaceData::Nurbs(n) => eval_nurbs(n, u, v),
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
fn cosine(a: [f64; 3], b: [f64; 3]) -> f64 {
    dot(a, b) / (norm(a) * norm(b))
}

/// ∂S/∂u × ∂S/∂v by central differences.
fn fd_normal(s: &SurfaceData, u: f64, v: f64) -> [f64; 3] {
    let h = 1e-6;
    let du = sub(eval_surface(s, u + h, v), eval_surface(s, u - h, v));
    let dv = sub(eval_surface(s, u, v + h), eval_surface(s, u, v - h));
    cross(du, dv)
}

/// Column-major 4×4 applied to a point (written out, not via the module).
fn apply(m: &[f64; 16], p: [f64; 3]) -> [f64; 3] {
    [
        m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12],
        m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
        m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14],
    ]
}

/// Applies the linear part only (directions).
fn apply_dir(m: &[f64; 16], d: [f64; 3]) -> [f64; 3] {
    sub(apply(m, d), apply(m, [0.0; 3]))
}

/// World-space sample points of an object, `k × k` per surface and
/// placement.
fn samples(o: &ObjectData, k: usize) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for m in std::iter::once(&o.transform).chain(&o.instances) {
        for s in &o.surfaces {
            for a in 0..k {
                for b in 0..k {
                    let (u, v) = (a as f64 / (k - 1) as f64, b as f64 / (k - 1) as f64);
                    out.push(apply(m, eval_surface(s, u, v)));
                }
            }
        }
    }
    out
}

fn bounds(points: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    (lo, hi)
}

fn boxes_overlap(a: &([f64; 3], [f64; 3]), b: &([f64; 3], [f64; 3]), margin: f64) -> bool {
    (0..3).all(|c| a.0[c] - margin < b.1[c] && b.0[c] - margin < a.1[c])
}

fn teapot() -> Vec<PatchData> {
    crate::newell::teapot()
}
