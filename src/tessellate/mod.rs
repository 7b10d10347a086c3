//! Triangle meshes from rational Bézier patches: the fallback meshes written
//! into glTF for other viewers, and (with [`resolution_for_tolerance`]) dense
//! tessellations for triangle-based baselines.

mod scene_mesh;
mod trimmed;

pub use scene_mesh::{tessellate_scene, TessellatedScene, NO_INDEX};
pub use trimmed::{tessellate_trimmed_patch, tessellate_trimmed_patch_with_uv};

use crate::surface::RationalBezierPatch;
use glam::DVec3;

/// Largest grid resolution per direction [`resolution_for_tolerance`] returns.
pub const MAX_RESOLUTION: usize = 512;

/// A triangle mesh: positions, unit normals (one per position) and
/// vertex-index triples.
pub type Tessellation = (Vec<DVec3>, Vec<DVec3>, Vec<[u32; 3]>);

/// Tessellate `patch` on a uniform `nu × nv` grid of parameter cells
/// (`nu`, `nv` of 0 count as 1).
///
/// Vertex `(i, j)` is at index `j·(nu+1) + i`, at `(u, v) = (i/nu, j/nv)`; its
/// normal is the exact surface normal [`RationalBezierPatch::normal`]
/// (the limit normal at a pole). Each cell becomes two triangles,
/// counter-clockwise seen from the side `∂P/∂u × ∂P/∂v` points to. Vertices on
/// a collapsed edge are placed exactly on its point and triangles of zero area
/// there are left out.
///
/// ```
/// use glam::DVec3;
/// use patchtrace::surface::RationalBezierPatch;
/// use patchtrace::tessellate::tessellate_patch;
/// let square = RationalBezierPatch::from_points(1, 1, &[
///     DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0),
/// ]).unwrap();
/// let (pos, nrm, tri) = tessellate_patch(&square, 2, 3);
/// assert_eq!((pos.len(), tri.len()), (12, 12));
/// assert!(nrm.iter().all(|&n| n == DVec3::Z));
/// // Counter-clockwise seen from +z, the side du × dv points to.
/// let [a, b, c] = tri[0].map(|i| pos[i as usize]);
/// assert!((b - a).cross(c - a).z > 0.0);
/// ```
pub fn tessellate_patch(patch: &RationalBezierPatch, nu: usize, nv: usize) -> Tessellation {
    let (nu, nv) = (nu.max(1), nv.max(1));
    let (n, m) = patch.degree();
    let collapsed = patch.collapsed_edges();
    let mut positions = Vec::with_capacity((nu + 1) * (nv + 1));
    let mut normals = Vec::with_capacity(positions.capacity());
    for j in 0..=nv {
        let v = j as f64 / nv as f64;
        for i in 0..=nu {
            let u = i as f64 / nu as f64;
            // On a collapsed edge, its control point exactly (evaluation would
            // scatter the pole by rounding and hide the zero-area triangles).
            let pole = match (i, j) {
                (_, 0) if collapsed[0] => Some(patch.euclidean_point(0, 0)),
                (_, _) if j == nv && collapsed[2] => Some(patch.euclidean_point(0, m)),
                (0, _) if collapsed[3] => Some(patch.euclidean_point(0, 0)),
                (_, _) if i == nu && collapsed[1] => Some(patch.euclidean_point(n, 0)),
                _ => None,
            };
            positions.push(pole.unwrap_or_else(|| patch.eval(u, v)));
            normals.push(patch.normal(u, v));
        }
    }
    let size2 = patch.bounds().extent().length_squared();
    let triangles = grid_triangles(&positions, nu, nv, size2);
    (positions, normals, triangles)
}

/// Two counter-clockwise triangles per cell of a `(nu + 1) × (nv + 1)` vertex
/// grid (row-major, u fastest), leaving out those of zero area relative to
/// the patch's squared size `size2` (at collapsed edges): scale-free.
pub(crate) fn grid_triangles(
    positions: &[DVec3],
    nu: usize,
    nv: usize,
    size2: f64,
) -> Vec<[u32; 3]> {
    let row = nu + 1;
    let mut triangles = Vec::with_capacity(2 * nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            let a = (j * row + i) as u32;
            let b = a + 1;
            let c = a + 1 + row as u32;
            let d = a + row as u32;
            for t in [[a, b, c], [a, c, d]] {
                let [p, q, r] = t.map(|k| positions[k as usize]);
                let area2 = (q - p).cross(r - p).length_squared();
                if area2 > 1e-28 * size2 * size2 {
                    triangles.push(t);
                }
            }
        }
    }
    triangles
}

/// Grid resolution `(nu, nv)` for [`tessellate_patch`] whose triangles stay
/// within `tol_abs` of the surface (chordal deviation), capped at
/// [`MAX_RESOLUTION`] per direction.
///
/// For a polynomial patch (all weights equal) this uses the classic bound for
/// piecewise-linear interpolation on triangles with legs `h_u = 1/nu`,
/// `h_v = 1/nv`:
/// `dev ≤ (h_u² M_uu + 2 h_u h_v M_uv + h_v² M_vv) / 8`, with
/// `M_uu = n(n−1)·max|Δ²_u P|`, `M_uv = n·m·max|Δ_u Δ_v P|`,
/// `M_vv = m(m−1)·max|Δ²_v P|` over the control net. For a rational patch no
/// such simple bound holds, so the deviation is measured at edge midpoints,
/// cell centres and triangle centroids, refining until it is below `tol_abs`
/// (a measurement, not a proof). A `tol_abs` that is not positive gives the
/// cap.
///
/// ```
/// use glam::DVec3;
/// use patchtrace::surface::RationalBezierPatch;
/// use patchtrace::tessellate::resolution_for_tolerance;
/// // A flat bilinear patch needs no refinement at all.
/// let square = RationalBezierPatch::from_points(1, 1, &[
///     DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0),
/// ]).unwrap();
/// assert_eq!(resolution_for_tolerance(&square, 1e-6), (1, 1));
/// ```
pub fn resolution_for_tolerance(patch: &RationalBezierPatch, tol_abs: f64) -> (usize, usize) {
    if tol_abs.is_nan() || tol_abs <= 0.0 {
        return (MAX_RESOLUTION, MAX_RESOLUTION);
    }
    let (wmin, wmax) = patch.weight_range();
    let (muu, muv, mvv) = second_difference_bounds(patch);
    // The bound's terms, the mixed one split evenly between u and v; their
    // sum is the bound.
    let polynomial = |nu: usize, nv: usize| {
        let (hu, hv) = (1.0 / nu as f64, 1.0 / nv as f64);
        let du = (hu * hu * muu + hu * hv * muv) / 8.0;
        let dv = (hv * hv * mvv + hu * hv * muv) / 8.0;
        (du, dv, du + dv)
    };
    let (nu, nv) = refine(&polynomial, (1, 1), tol_abs);
    if wmin == wmax {
        return (nu, nv);
    }
    // Rational: start from the control-net estimate, then measure.
    let measured = |nu, nv| {
        let (du, dv) = measured_deviation(patch, nu, nv);
        (du, dv, du.max(dv))
    };
    refine(&measured, (nu, nv), tol_abs)
}

/// Grow the resolution, in the direction whose deviation `dev` reports larger
/// (`(along u, along v, total)`), until the total is within `tol`.
fn refine(
    dev: &dyn Fn(usize, usize) -> (f64, f64, f64),
    (mut nu, mut nv): (usize, usize),
    tol: f64,
) -> (usize, usize) {
    let grow = |n: usize| (n + n.div_ceil(2)).min(MAX_RESOLUTION);
    loop {
        let (du, dv, total) = dev(nu, nv);
        if total <= tol || (nu == MAX_RESOLUTION && nv == MAX_RESOLUTION) {
            return (nu, nv);
        }
        if (du >= dv && nu < MAX_RESOLUTION) || nv == MAX_RESOLUTION {
            nu = grow(nu);
        } else {
            nv = grow(nv);
        }
    }
}

/// `(M_uu, M_uv, M_vv)` of [`resolution_for_tolerance`] from the Euclidean
/// control net.
fn second_difference_bounds(patch: &RationalBezierPatch) -> (f64, f64, f64) {
    let (n, m) = patch.degree();
    let p = |i, j| patch.euclidean_point(i, j);
    let (mut duu, mut duv, mut dvv) = (0.0f64, 0.0f64, 0.0f64);
    for j in 0..=m {
        for i in 0..=n {
            if i + 2 <= n {
                duu = duu.max((p(i + 2, j) - 2.0 * p(i + 1, j) + p(i, j)).length());
            }
            if j + 2 <= m {
                dvv = dvv.max((p(i, j + 2) - 2.0 * p(i, j + 1) + p(i, j)).length());
            }
            if i < n && j < m {
                duv = duv.max((p(i + 1, j + 1) - p(i + 1, j) - p(i, j + 1) + p(i, j)).length());
            }
        }
    }
    let (nf, mf) = (n as f64, m as f64);
    (nf * (nf - 1.0) * duu, nf * mf * duv, mf * (mf - 1.0) * dvv)
}

/// Largest distance between the surface and its `nu × nv` triangulation at
/// sample points, split into `(along u, along v)`: u-edge midpoints count for
/// u, v-edge midpoints for v, cell centres and triangle centroids for both.
fn measured_deviation(patch: &RationalBezierPatch, nu: usize, nv: usize) -> (f64, f64) {
    let (hu, hv) = (1.0 / nu as f64, 1.0 / nv as f64);
    let (mut du, mut dv) = (0.0f64, 0.0f64);
    // The grid's vertices once (each is shared by up to four cells).
    let grid: Vec<DVec3> = (0..=nv)
        .flat_map(|j| (0..=nu).map(move |i| (i, j)))
        .map(|(i, j)| patch.eval(i as f64 * hu, j as f64 * hv))
        .collect();
    let at = |i: usize, j: usize| grid[j * (nu + 1) + i];
    for j in 0..=nv {
        for i in 0..=nu {
            let p00 = at(i, j);
            if i < nu {
                let mid = 0.5 * (p00 + at(i + 1, j));
                du = du.max((patch.eval((i as f64 + 0.5) * hu, j as f64 * hv) - mid).length());
            }
            if j < nv {
                let mid = 0.5 * (p00 + at(i, j + 1));
                dv = dv.max((patch.eval(i as f64 * hu, (j as f64 + 0.5) * hv) - mid).length());
            }
            if i < nu && j < nv {
                let (p10, p11, p01) = (at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                let (u0, v0) = (i as f64 * hu, j as f64 * hv);
                let samples = [
                    (0.5, 0.5, 0.5 * (p00 + p11)),
                    (2.0 / 3.0, 1.0 / 3.0, (p00 + p10 + p11) / 3.0),
                    (1.0 / 3.0, 2.0 / 3.0, (p00 + p11 + p01) / 3.0),
                ];
                for (s, t, lin) in samples {
                    let d = (patch.eval(u0 + s * hu, v0 + t * hv) - lin).length();
                    du = du.max(d);
                    dv = dv.max(d);
                }
            }
        }
    }
    (du, dv)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quadratic_bowl() -> RationalBezierPatch {
        // z = (2u−1)² + (2v−1)² as a biquadratic: control z = 1, −1, 1 per row.
        let mut pts = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                let z = [1.0, -1.0, 1.0][i] + [1.0, -1.0, 1.0][j];
                pts.push(DVec3::new(i as f64 / 2.0, j as f64 / 2.0, z));
            }
        }
        RationalBezierPatch::from_points(2, 2, &pts).unwrap()
    }

    #[test]
    fn polynomial_resolution_meets_tolerance() {
        let p = quadratic_bowl();
        for tol in [1e-1, 1e-2, 1e-3] {
            let (nu, nv) = resolution_for_tolerance(&p, tol);
            let (du, dv) = measured_deviation(&p, nu, nv);
            assert!(
                du.max(dv) <= tol,
                "tol {tol}: {nu}x{nv} deviates {}",
                du.max(dv)
            );
            // Not absurdly fine either: within a factor 4 of the true need.
            let (du, dv) = measured_deviation(&p, nu / 4 + 1, nv / 4 + 1);
            assert!(du.max(dv) > tol / 64.0);
        }
        assert_eq!(
            resolution_for_tolerance(&p, 0.0),
            (MAX_RESOLUTION, MAX_RESOLUTION)
        );
    }

    #[test]
    fn rational_resolution_meets_tolerance_when_measured() {
        // A quarter cylinder, exact with weights 1, √½, 1.
        let w = std::f64::consts::FRAC_1_SQRT_2;
        let mut h = Vec::new();
        for j in 0..2 {
            for (i, (x, y)) in [(1.0, 0.0), (1.0, 1.0), (0.0, 1.0)].into_iter().enumerate() {
                let wi = if i == 1 { w } else { 1.0 };
                h.push(glam::DVec4::new(x * wi, y * wi, j as f64 * wi, wi));
            }
        }
        let p = RationalBezierPatch::new(2, 1, h).unwrap();
        let (nu, nv) = resolution_for_tolerance(&p, 1e-4);
        assert_eq!(nv, 1, "straight along v");
        // Chord sagitta of a unit circle over angle θ is 1 − cos(θ/2).
        let sag = 1.0 - (std::f64::consts::FRAC_PI_2 / nu as f64 / 2.0).cos();
        assert!(sag < 2e-4, "{nu} segments sag {sag}");
    }

    #[test]
    fn collapsed_edges_drop_degenerate_triangles() {
        // A cone-like patch whose v = 0 row collapses to the apex.
        let mut pts = Vec::new();
        for j in 0..2 {
            for i in 0..2 {
                pts.push(if j == 0 {
                    DVec3::ZERO
                } else {
                    DVec3::new(i as f64, 1.0, 0.0)
                });
            }
        }
        let p = RationalBezierPatch::from_points(1, 1, &pts).unwrap();
        let (pos, nrm, tri) = tessellate_patch(&p, 4, 4);
        assert_eq!(pos.len(), 25);
        assert_eq!(
            tri.len(),
            2 * 16 - 4,
            "one triangle per cell of the apex row is empty"
        );
        for n in nrm {
            assert!((n.length() - 1.0).abs() < 1e-12);
        }
    }
}
