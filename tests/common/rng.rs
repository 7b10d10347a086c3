//! Deterministic random numbers for tests (xorshift64), so every failure
//! reproduces.
#![allow(dead_code)]

use glam::DVec3;

/// xorshift64: deterministic, so every failure reproduces.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// An index in `0..n` (0 when `n` is 0), by the remainder of `next_u64`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    /// Log-uniform in [a, b] (a, b > 0).
    pub fn log_range(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.next()).exp()
    }
    /// Uniform on the unit sphere (rejection from the cube).
    pub fn unit(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let l2 = v.length_squared();
            if l2 > 1e-4 && l2 <= 1.0 {
                return v / l2.sqrt();
            }
        }
    }
    /// Uniform on the hemisphere around unit `n`, at least `min_cos` from
    /// the tangent plane (`w·n ≥ min_cos`).
    pub fn hemisphere(&mut self, n: DVec3, min_cos: f64) -> DVec3 {
        loop {
            let w = self.unit();
            let c = w.dot(n);
            if c >= min_cos {
                return w;
            }
            if -c >= min_cos {
                return -w;
            }
        }
    }
    /// A unit vector perpendicular to unit `n`, uniformly around it.
    pub fn tangent(&mut self, n: DVec3) -> DVec3 {
        let (a, b) = n.any_orthonormal_pair();
        let phi = self.range(0.0, std::f64::consts::TAU);
        a * phi.cos() + b * phi.sin()
    }
}
