//! Bernstein polynomials and de Casteljau subdivision.
//!
//! Degrees are at most [`MAX_DEGREE`], so every basis fits in a fixed array
//! and evaluation never allocates.

use glam::DVec4;

pub use patchtrace_model::MAX_DEGREE;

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

/// Values `B_i^n(t)` into `b` and their derivatives into `d` (`i = 0..=n`,
/// both at least `n + 1` long): the recurrence to degree `n − 1`, then one
/// step that yields both. Inlined, a constant `n` unrolls it.
#[inline(always)]
fn values_and_derivatives_into(n: usize, t: f64, b: &mut [f64], d: &mut [f64]) {
    if n == 0 {
        b[0] = 1.0;
        return;
    }
    // `b` holds degree n − 1 first.
    basis_of_degree(n - 1, t, b);
    let (s, nf) = (1.0 - t, n as f64);
    let mut prev = 0.0; // B_{i-1}^{n-1}
    for i in 0..n {
        let cur = b[i];
        d[i] = nf * (prev - cur);
        b[i] = s * cur + t * prev;
        prev = cur;
    }
    d[n] = nf * prev;
    b[n] = t * prev;
}

/// Values `B_i^k(t)` for `i = 0..=k`, computed by the triangular recurrence
/// (stable for `t` in and slightly outside `[0, 1]`).
#[inline(always)]
fn basis_of_degree(k: usize, t: f64, out: &mut [f64]) {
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

    /// The values `B_i^n(t)` and first derivatives only, from one pass of
    /// the recurrence to degree `n − 1` (what Newton's method needs; much
    /// cheaper than [`BernsteinBasis::new`]).
    ///
    /// ```
    /// use patchtrace::surface::BernsteinBasis;
    /// let (b, d) = BernsteinBasis::values_and_derivatives(3, 0.25);
    /// let full = BernsteinBasis::new(3, 0.25);
    /// for i in 0..4 {
    ///     assert!((b[i] - full.b[i]).abs() < 1e-15 && (d[i] - full.d1[i]).abs() < 1e-14);
    /// }
    /// ```
    #[inline]
    pub fn values_and_derivatives(n: usize, t: f64) -> ([f64; MAX_ORDER], [f64; MAX_ORDER]) {
        debug_assert!(n <= MAX_DEGREE);
        let mut b = [0.0; MAX_ORDER];
        let mut d = [0.0; MAX_ORDER];
        values_and_derivatives_into(n, t, &mut b, &mut d);
        (b, d)
    }

    /// [`BernsteinBasis::values_and_derivatives`] for degree `ORDER − 1`
    /// known at compile time (the same arithmetic, unrolled).
    #[inline(always)]
    pub fn values_and_derivatives_fixed<const ORDER: usize>(
        t: f64,
    ) -> ([f64; ORDER], [f64; ORDER]) {
        let mut b = [0.0; ORDER];
        let mut d = [0.0; ORDER];
        values_and_derivatives_into(ORDER - 1, t, &mut b, &mut d);
        (b, d)
    }

    /// [`BernsteinBasis::values`] for degree `ORDER − 1` known at compile
    /// time (the same arithmetic, unrolled).
    #[inline(always)]
    pub fn values_fixed<const ORDER: usize>(t: f64) -> [f64; ORDER] {
        let mut b = [0.0; ORDER];
        basis_of_degree(ORDER - 1, t, &mut b);
        b
    }

    /// Only the values `B_i^n(t)` (cheaper than [`BernsteinBasis::new`]).
    #[inline]
    pub fn values(n: usize, t: f64) -> [f64; MAX_ORDER] {
        let mut b = [0.0; MAX_ORDER];
        basis_of_degree(n, t, &mut b);
        b
    }
}

/// Restrict a curve of `n + 1` points read with a stride to `[a, b]`, in
/// place: the left piece of a split at `b`, then the right piece of that at
/// `a / b`. The arithmetic is that of two [`split_strided`] calls (the same
/// lerps in the same order, so the same bits), done in one working copy.
///
/// ```
/// use glam::DVec4;
/// use patchtrace::surface::restrict_strided;
/// // A line from 0 to 4: its piece over [0.25, 0.75] runs from 1 to 3.
/// let mut p = [DVec4::new(0.0, 0.0, 0.0, 1.0), DVec4::new(4.0, 0.0, 0.0, 1.0)];
/// restrict_strided(&mut p, 0, 1, 1, 0.25, 0.75);
/// assert_eq!((p[0].x, p[1].x), (1.0, 3.0));
/// ```
///
/// # Panics
/// If `n > MAX_DEGREE` or a point lies beyond `pts`.
#[inline]
pub fn restrict_strided(pts: &mut [DVec4], start: usize, stride: usize, n: usize, a: f64, b: f64) {
    // Low degrees (the common bilinear, biquadratic and bicubic pieces) get
    // code unrolled for their size.
    match n {
        1 => restrict_fixed::<2>(pts, start, stride, a, b),
        2 => restrict_fixed::<3>(pts, start, stride, a, b),
        3 => restrict_fixed::<4>(pts, start, stride, a, b),
        _ => restrict_any(pts, start, stride, n, a, b),
    }
}

/// [`restrict_strided`] for `ORDER = n + 1` known at compile time. (A copy
/// of `restrict_any` on a fixed-size array on purpose: one body on slices for
/// both measured 3.5% more instructions per teapot frame.)
#[inline(always)]
pub(crate) fn restrict_fixed<const ORDER: usize>(
    pts: &mut [DVec4],
    start: usize,
    stride: usize,
    a: f64,
    b: f64,
) {
    let n = ORDER - 1;
    let line = &mut pts[start..=start + n * stride];
    let mut w = [DVec4::ZERO; ORDER];
    for (k, x) in w.iter_mut().enumerate() {
        *x = line[k * stride];
    }
    restrict_points(&mut w, a, b);
    for (k, x) in w.iter().enumerate() {
        line[k * stride] = *x;
    }
}

/// Restrict the curve with control points `w` (of any point type) to
/// `[a, b]` of its parameter, in place: the left piece at `b`, then the
/// right piece of that at `a / b` (two de Casteljau passes, unrolled for the
/// order `K`).
///
/// ```
/// use glam::DVec2;
/// use patchtrace::surface::restrict_points;
/// let mut p = [DVec2::ZERO, DVec2::new(4.0, 8.0)];
/// restrict_points(&mut p, 0.25, 0.5);
/// assert_eq!(p, [DVec2::new(1.0, 2.0), DVec2::new(2.0, 4.0)]);
/// ```
#[inline(always)]
pub fn restrict_points<T, const K: usize>(w: &mut [T; K], a: f64, b: f64)
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
{
    if b < 1.0 {
        let s = 1.0 - b;
        for r in 1..K {
            for k in (r..K).rev() {
                w[k] = w[k - 1] * s + w[k] * b;
            }
        }
    }
    if a > 0.0 {
        let t = if b > 0.0 { a / b } else { 0.0 };
        let s = 1.0 - t;
        for r in 1..K {
            for k in 0..K - r {
                w[k] = w[k] * s + w[k + 1] * t;
            }
        }
    }
}

fn restrict_any(pts: &mut [DVec4], start: usize, stride: usize, n: usize, a: f64, b: f64) {
    let mut w = [DVec4::ZERO; MAX_ORDER];
    let w = &mut w[..=n];
    for (k, x) in w.iter_mut().enumerate() {
        *x = pts[start + k * stride];
    }
    if b < 1.0 {
        // Left piece at b, in place: level r leaves the r-th left point at w[r].
        let s = 1.0 - b;
        for r in 1..=n {
            for k in (r..=n).rev() {
                w[k] = s * w[k - 1] + b * w[k];
            }
        }
    }
    if a > 0.0 {
        let t = if b > 0.0 { a / b } else { 0.0 };
        let s = 1.0 - t;
        for r in 1..=n {
            for k in 0..=n - r {
                w[k] = s * w[k] + t * w[k + 1];
            }
        }
    }
    for (k, x) in w.iter().enumerate() {
        pts[start + k * stride] = *x;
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
