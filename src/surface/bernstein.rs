//! Bernstein polynomials and de Casteljau subdivision.
//!
//! Degrees are at most [`MAX_DEGREE`], so every basis fits in a fixed array
//! and evaluation never allocates.

use glam::DVec4;

/// Highest supported degree in either parameter direction.
pub const MAX_DEGREE: usize = 15;

/// `MAX_DEGREE + 1`: the size of a basis array.
pub const MAX_ORDER: usize = MAX_DEGREE + 1;

/// Bernstein basis values `B_i^n(t)` and their first two derivatives,
/// `i = 0..=n`, in fixed arrays (entries past `n` are zero).
#[derive(Clone, Copy, Debug)]
pub struct BernsteinBasis {
    /// `B_i^n(t)`.
    pub b: [f64; MAX_ORDER],
    /// `d/dt B_i^n(t)`.
    pub d1: [f64; MAX_ORDER],
    /// `d²/dt² B_i^n(t)`.
    pub d2: [f64; MAX_ORDER],
}

/// Values `B_i^k(t)` for `i = 0..=k`, computed by the triangular recurrence
/// (stable for `t` in and slightly outside `[0, 1]`).
#[inline]
fn basis_of_degree(k: usize, t: f64, out: &mut [f64; MAX_ORDER]) {
    let s = 1.0 - t;
    out[0] = 1.0;
    for d in 1..=k {
        let mut prev = 0.0;
        for i in 0..d {
            let cur = out[i];
            out[i] = s * cur + prev;
            prev = t * cur;
        }
        out[d] = prev;
    }
}

impl BernsteinBasis {
    /// The basis of degree `n` (`n ≤ MAX_DEGREE`) at `t`.
    ///
    /// Derivatives use the identity `d/dt B_i^n = n (B_{i-1}^{n-1} − B_i^{n-1})`.
    ///
    /// ```
    /// use patchtrace::surface::BernsteinBasis;
    /// let b = BernsteinBasis::new(3, 0.5);
    /// assert!((b.b[..4].iter().sum::<f64>() - 1.0).abs() < 1e-15);
    /// assert!((b.b[1] - 0.375).abs() < 1e-15);
    /// ```
    #[inline]
    pub fn new(n: usize, t: f64) -> Self {
        debug_assert!(n <= MAX_DEGREE);
        let mut b = [0.0; MAX_ORDER];
        let mut d1 = [0.0; MAX_ORDER];
        let mut d2 = [0.0; MAX_ORDER];
        basis_of_degree(n, t, &mut b);
        if n >= 1 {
            let mut lower = [0.0; MAX_ORDER];
            basis_of_degree(n - 1, t, &mut lower);
            let nf = n as f64;
            for i in 0..=n {
                let left = if i >= 1 { lower[i - 1] } else { 0.0 };
                let right = if i < n { lower[i] } else { 0.0 };
                d1[i] = nf * (left - right);
            }
            if n >= 2 {
                basis_of_degree(n - 2, t, &mut lower);
                let c = nf * (n as f64 - 1.0);
                for i in 0..=n {
                    let a = if i >= 2 { lower[i - 2] } else { 0.0 };
                    let m = if i >= 1 && i - 1 <= n - 2 {
                        lower[i - 1]
                    } else {
                        0.0
                    };
                    let z = if i <= n - 2 { lower[i] } else { 0.0 };
                    d2[i] = c * (a - 2.0 * m + z);
                }
            }
        }
        BernsteinBasis { b, d1, d2 }
    }

    /// Only the values `B_i^n(t)` (cheaper than [`BernsteinBasis::new`]).
    #[inline]
    pub fn values(n: usize, t: f64) -> [f64; MAX_ORDER] {
        let mut b = [0.0; MAX_ORDER];
        basis_of_degree(n, t, &mut b);
        b
    }
}

/// De Casteljau split of a curve of `n + 1` points read with a stride.
///
/// `pts[k * stride]` for `k = 0..=n` are the control points. On return they
/// hold the left piece (`[0, t]`) and `right[k]` the right piece (`[t, 1]`).
#[inline]
pub fn split_strided(
    pts: &mut [DVec4],
    start: usize,
    stride: usize,
    n: usize,
    t: f64,
    right: &mut [DVec4],
) {
    // Working copy of the column, reduced in place; the left piece is the
    // first point of every level, the right piece the last.
    let mut work = [DVec4::ZERO; MAX_ORDER];
    for k in 0..=n {
        work[k] = pts[start + k * stride];
    }
    let s = 1.0 - t;
    right[n] = work[n];
    pts[start] = work[0];
    for level in 1..=n {
        for k in 0..=(n - level) {
            work[k] = s * work[k] + t * work[k + 1];
        }
        pts[start + level * stride] = work[0];
        right[n - level] = work[n - level];
    }
}
