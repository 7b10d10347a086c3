//! An independent brute-force ray/patch finder for tests: best-first
//! recursive quadtree subdivision of the parameter square with a bounding-box
//! test in the ray's frame, down to nets of 1e-12 of the scale. It
//! shares no code with the library (its own de Casteljau, its own frame).
#![allow(dead_code)]

use std::cmp::Ordering;
use std::collections::BinaryHeap;

pub type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V3) -> V3 {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

/// Homogeneous net in the ray frame: (w·d1, w·d2, w·t, w).
#[derive(Clone)]
struct Net {
    n: usize,
    m: usize,
    p: Vec<[f64; 4]>,
}

fn lerp4(a: [f64; 4], b: [f64; 4], t: f64) -> [f64; 4] {
    [
        a[0] + t * (b[0] - a[0]),
        a[1] + t * (b[1] - a[1]),
        a[2] + t * (b[2] - a[2]),
        a[3] + t * (b[3] - a[3]),
    ]
}

/// Halves of a curve by repeated midpoint averaging.
fn halve(c: &[[f64; 4]]) -> (Vec<[f64; 4]>, Vec<[f64; 4]>) {
    let mut w = c.to_vec();
    let k = w.len();
    let mut left = vec![w[0]];
    let mut right = vec![w[k - 1]];
    for level in 1..k {
        for i in 0..k - level {
            w[i] = lerp4(w[i], w[i + 1], 0.5);
        }
        left.push(w[0]);
        right.push(w[k - 1 - level]);
    }
    right.reverse();
    (left, right)
}

impl Net {
    fn at(&self, i: usize, j: usize) -> [f64; 4] {
        self.p[j * (self.n + 1) + i]
    }
    fn split_u(&self) -> (Net, Net) {
        let (mut a, mut b) = (self.clone(), self.clone());
        for j in 0..=self.m {
            let row: Vec<_> = (0..=self.n).map(|i| self.at(i, j)).collect();
            let (l, r) = halve(&row);
            for i in 0..=self.n {
                a.p[j * (self.n + 1) + i] = l[i];
                b.p[j * (self.n + 1) + i] = r[i];
            }
        }
        (a, b)
    }
    fn split_v(&self) -> (Net, Net) {
        let (mut a, mut b) = (self.clone(), self.clone());
        for i in 0..=self.n {
            let col: Vec<_> = (0..=self.m).map(|j| self.at(i, j)).collect();
            let (l, r) = halve(&col);
            for j in 0..=self.m {
                a.p[j * (self.n + 1) + i] = l[j];
                b.p[j * (self.n + 1) + i] = r[j];
            }
        }
        (a, b)
    }
    /// (d1 range, d2 range, t range) in Euclidean units.
    fn bounds(&self) -> ([f64; 2], [f64; 2], [f64; 2]) {
        let mut r = [[f64::INFINITY, f64::NEG_INFINITY]; 3];
        for q in &self.p {
            for k in 0..3 {
                let x = q[k] / q[3];
                r[k][0] = r[k][0].min(x);
                r[k][1] = r[k][1].max(x);
            }
        }
        (r[0], r[1], r[2])
    }
}

struct Cell {
    tlo: f64,
    u: (f64, f64),
    v: (f64, f64),
    net: Net,
}
impl PartialEq for Cell {
    fn eq(&self, o: &Self) -> bool {
        self.tlo == o.tlo
    }
}
impl Eq for Cell {}
impl PartialOrd for Cell {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cell {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on tlo.
        o.tlo.partial_cmp(&self.tlo).unwrap_or(Ordering::Equal)
    }
}

/// Result of the brute-force search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Brute {
    /// Closest root (t, u, v).
    Hit(f64, f64, f64),
    /// No root.
    Miss,
    /// Gave up (too many cells: a tangent ray).
    Undecided,
}

/// Closest root of the patch (Euclidean points `[x, y, z, w]`, u fastest) with
/// the ray `o + t d`, `tmin < t < tmax`.
pub fn closest(n: usize, m: usize, pts: &[[f64; 4]], o: V3, d: V3, tmin: f64, tmax: f64) -> Brute {
    closest_kept(n, m, pts, o, d, (tmin, tmax), &|_, _| Some(true))
}

/// [`closest`] among the roots whose `(u, v)` `keep` accepts (a trimmed
/// patch): `keep` says `Some(true)` for a kept point, `Some(false)` for a
/// point cut away (the search goes on), `None` when it cannot tell (then the
/// answer is [`Brute::Undecided`]).
pub fn closest_kept(
    n: usize,
    m: usize,
    pts: &[[f64; 4]],
    o: V3,
    d: V3,
    (tmin, tmax): (f64, f64),
    keep: &dyn Fn(f64, f64) -> Option<bool>,
) -> Brute {
    let dn = norm(d);
    let helper = if dn[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = norm(cross(dn, helper));
    let e2 = cross(dn, e1);
    let dd = dot(d, d);
    let mut scale: f64 = 0.0;
    let p: Vec<[f64; 4]> = pts
        .iter()
        .map(|c| {
            let w = c[3];
            let q = sub([c[0], c[1], c[2]], o);
            scale = scale.max(dot(q, q).sqrt());
            [w * dot(e1, q), w * dot(e2, q), w * dot(d, q) / dd, w]
        })
        .collect();
    // Slack for rounding in the projection and the subdivision.
    let slack = 1e-13 * scale;
    let mut heap = BinaryHeap::new();
    heap.push(Cell {
        tlo: f64::NEG_INFINITY,
        u: (0.0, 1.0),
        v: (0.0, 1.0),
        net: Net { n, m, p },
    });
    let mut cells = 0usize;
    while let Some(c) = heap.pop() {
        cells += 1;
        if cells > 400_000 {
            return Brute::Undecided;
        }
        let (b1, b2, bt) = c.net.bounds();
        if b1[0] > slack || b1[1] < -slack || b2[0] > slack || b2[1] < -slack {
            continue;
        }
        if bt[1] <= tmin || bt[0] >= tmax {
            continue;
        }
        // A leaf when the net is geometrically tiny (t to 1e-12 relative), or
        // the parameter box is at the limit of f64.
        let size = (c.u.1 - c.u.0).max(c.v.1 - c.v.0);
        let small = (bt[1] - bt[0]) <= 1e-12 * bt[1].abs().max(1e-3)
            && (b1[1] - b1[0]).max(b2[1] - b2[0]) <= 1e-12 * scale;
        if small || size < 1e-15 {
            let t = 0.5 * (bt[0] + bt[1]);
            if t > tmin && t < tmax {
                let (u, v) = (0.5 * (c.u.0 + c.u.1), 0.5 * (c.v.0 + c.v.1));
                match keep(u, v) {
                    Some(true) => return Brute::Hit(t, u, v),
                    Some(false) => {}
                    None => return Brute::Undecided,
                }
            }
            continue;
        }
        let (um, vm) = (0.5 * (c.u.0 + c.u.1), 0.5 * (c.v.0 + c.v.1));
        let (a, b) = c.net.split_u();
        for (net, u) in [(a, (c.u.0, um)), (b, (um, c.u.1))] {
            let (x, y) = net.split_v();
            for (q, v) in [(x, (c.v.0, vm)), (y, (vm, c.v.1))] {
                let tlo = q.bounds().2[0];
                heap.push(Cell { tlo, u, v, net: q });
            }
        }
    }
    Brute::Miss
}

/// Direct rational Bernstein evaluation with first derivatives by the
/// quotient rule (binomial coefficients, powers): independent of the library.
pub fn eval(n: usize, m: usize, pts: &[[f64; 4]], u: f64, v: f64) -> (V3, V3, V3) {
    let binom =
        |n: usize, k: usize| (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64);
    let b = |n: usize, i: usize, t: f64| {
        binom(n, i) * t.powi(i as i32) * (1.0 - t).powi((n - i) as i32)
    };
    let db = |n: usize, i: usize, t: f64| {
        if n == 0 {
            return 0.0;
        }
        let l = if i >= 1 { b(n - 1, i - 1, t) } else { 0.0 };
        let r = if i < n { b(n - 1, i, t) } else { 0.0 };
        n as f64 * (l - r)
    };
    let (mut h, mut hu, mut hv) = ([0.0; 4], [0.0; 4], [0.0; 4]);
    for j in 0..=m {
        for i in 0..=n {
            let c = pts[j * (n + 1) + i];
            let hc = [c[0] * c[3], c[1] * c[3], c[2] * c[3], c[3]];
            let (w0, wu, wv) = (
                b(n, i, u) * b(m, j, v),
                db(n, i, u) * b(m, j, v),
                b(n, i, u) * db(m, j, v),
            );
            for k in 0..4 {
                h[k] += w0 * hc[k];
                hu[k] += wu * hc[k];
                hv[k] += wv * hc[k];
            }
        }
    }
    let p = [h[0] / h[3], h[1] / h[3], h[2] / h[3]];
    let pu = [
        (hu[0] - hu[3] * p[0]) / h[3],
        (hu[1] - hu[3] * p[1]) / h[3],
        (hu[2] - hu[3] * p[2]) / h[3],
    ];
    let pv = [
        (hv[0] - hv[3] * p[0]) / h[3],
        (hv[1] - hv[3] * p[1]) / h[3],
        (hv[2] - hv[3] * p[2]) / h[3],
    ];
    (p, pu, pv)
}

/// |cos| of the angle between the ray and the surface normal at (u, v).
pub fn incidence(n: usize, m: usize, pts: &[[f64; 4]], u: f64, v: f64, d: V3) -> f64 {
    let (_, pu, pv) = eval(n, m, pts, u, v);
    let nn = cross(pu, pv);
    let l = dot(nn, nn).sqrt() * dot(d, d).sqrt();
    if l == 0.0 {
        0.0
    } else {
        dot(nn, d).abs() / l
    }
}

/// A random patch: a wavy height field (so it has a clear shape) plus noise,
/// with log-uniform weights in [1e-3, 1e3]; `wild`: taller and more
/// jittered, so it folds (Euclidean points `[x, y, z, w]`, u fastest).
pub fn random_patch(
    rng: &mut crate::common::rng::Rng,
    n: usize,
    m: usize,
    wild: bool,
) -> Vec<[f64; 4]> {
    let mut pts = Vec::new();
    for j in 0..=m {
        for i in 0..=n {
            let (x, y) = (
                i as f64 / n as f64 * 2.0 - 1.0,
                j as f64 / m as f64 * 2.0 - 1.0,
            );
            let amp = if wild { 1.0 } else { 0.4 };
            let z = amp * rng.range(-1.0, 1.0);
            let jit = if wild { 0.6 } else { 0.1 };
            pts.push([
                x + jit * rng.range(-1.0, 1.0),
                y + jit * rng.range(-1.0, 1.0),
                z,
                10f64.powf(rng.range(-3.0, 3.0)),
            ]);
        }
    }
    pts
}
