//! Trim curves fitted to a curve known only by evaluation (an edge
//! inverted onto a curved surface): quintic Bézier pieces interpolating it
//! at six equally spaced parameters, halved until the surface points of the
//! fitted curve lie within a tolerance of those of the true one at the
//! midpoints between the interpolation points (a checked, not a proven,
//! bound).

/// Degree of the fitted pieces.
pub const FIT_DEGREE: usize = 5;

/// Deepest halving: at most 2^16 pieces per edge.
const MAX_DEPTH: usize = 16;

/// The inverse of the Bernstein collocation matrix at `k / D`.
fn collocation_inverse() -> [[f64; FIT_DEGREE + 1]; FIT_DEGREE + 1] {
    const N: usize = FIT_DEGREE + 1;
    let binom = |n: usize, k: usize| -> f64 {
        (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
    };
    let mut m = [[0.0; N]; N];
    for (k, row) in m.iter_mut().enumerate() {
        let s = k as f64 / FIT_DEGREE as f64;
        for (i, x) in row.iter_mut().enumerate() {
            *x = binom(FIT_DEGREE, i) * s.powi(i as i32) * (1.0 - s).powi((FIT_DEGREE - i) as i32);
        }
    }
    // Gauss-Jordan with partial pivoting on [m | I].
    let mut inv = [[0.0; N]; N];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for c in 0..N {
        let p = (c..N)
            .max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))
            .unwrap_or(c);
        m.swap(c, p);
        inv.swap(c, p);
        let d = m[c][c];
        for j in 0..N {
            m[c][j] /= d;
            inv[c][j] /= d;
        }
        for r in 0..N {
            if r != c {
                let f = m[r][c];
                for j in 0..N {
                    m[r][j] -= f * m[c][j];
                    inv[r][j] -= f * inv[c][j];
                }
            }
        }
    }
    inv
}

/// The point of a polynomial Bézier curve in the plane at `s`.
pub fn bezier2(points: &[[f64; 2]], s: f64) -> [f64; 2] {
    let mut d = points.to_vec();
    for r in 1..d.len() {
        for j in 0..d.len() - r {
            d[j] = [
                d[j][0] + s * (d[j + 1][0] - d[j][0]),
                d[j][1] + s * (d[j + 1][1] - d[j][1]),
            ];
        }
    }
    d[0]
}

/// Fit `f` over `[0, 1]` by quintic Bézier pieces; `error(a, b)` is the
/// distance between what the points `a` (fitted) and `b` (true) stand for
/// (their surface points), which must stay within `tol`.
///
/// # Errors
/// When halving [`MAX_DEPTH`] times does not reach the tolerance.
pub fn fit(
    f: &dyn Fn(f64) -> [f64; 2],
    error: &dyn Fn([f64; 2], [f64; 2]) -> f64,
    tol: f64,
) -> Result<Vec<Vec<[f64; 2]>>, String> {
    let inv = collocation_inverse();
    let mut out = Vec::new();
    let mut stack = vec![(0.0f64, 1.0f64, 0usize)];
    // Depth first, left before right, so pieces come out in order.
    while let Some((a, b, depth)) = stack.pop() {
        let values: Vec<[f64; 2]> = (0..=FIT_DEGREE)
            .map(|k| f(a + (b - a) * k as f64 / FIT_DEGREE as f64))
            .collect();
        let mut piece = vec![[0.0; 2]; FIT_DEGREE + 1];
        for (i, p) in piece.iter_mut().enumerate() {
            for (k, v) in values.iter().enumerate() {
                p[0] += inv[i][k] * v[0];
                p[1] += inv[i][k] * v[1];
            }
        }
        // The ends exactly.
        piece[0] = values[0];
        piece[FIT_DEGREE] = values[FIT_DEGREE];
        let mut err = 0.0f64;
        for k in 0..FIT_DEGREE {
            let s = (k as f64 + 0.5) / FIT_DEGREE as f64;
            err = err.max(error(bezier2(&piece, s), f(a + (b - a) * s)));
        }
        if !err.is_finite() {
            return Err("the fitted trim curve is not finite".into());
        }
        if err <= tol {
            out.push(piece);
        } else if depth >= MAX_DEPTH {
            return Err(format!(
                "the trim curve could not be fitted to {tol:e} (error {err:e} after {MAX_DEPTH} halvings)"
            ));
        } else {
            let m = 0.5 * (a + b);
            stack.push((m, b, depth + 1));
            stack.push((a, m, depth + 1));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quintic_is_fitted_exactly_and_a_circle_to_tolerance() {
        let quintic = |s: f64| [s, 1.0 + s.powi(5) - 2.0 * s.powi(3)];
        let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        let pieces = fit(&quintic, &d, 1e-13).unwrap();
        assert_eq!(pieces.len(), 1);
        let circle = |s: f64| {
            let a = 5.0 * s;
            [a.cos(), a.sin()]
        };
        let pieces = fit(&circle, &d, 1e-10).unwrap();
        assert!(pieces.len() > 1 && pieces.len() < 64, "{}", pieces.len());
        // Independently: dense points of the pieces lie on the unit circle.
        for p in &pieces {
            for k in 0..=20 {
                let q = bezier2(p, k as f64 / 20.0);
                assert!((q[0].hypot(q[1]) - 1.0).abs() < 1e-9);
            }
        }
    }
}
