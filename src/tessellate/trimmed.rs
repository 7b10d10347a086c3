//! Tessellating a piece of a trimmed surface: a constrained Delaunay
//! triangulation in the piece's `(s, t)` plane (the `spade` crate) of its
//! grid's vertices and the trim loops, flattened and clipped to the piece,
//! keeping the triangles the trim keeps.
//!
//! The trim polylines are constraint edges, so no triangle crosses a trim
//! curve's flattening; a triangle is kept when its centroid is in the
//! trimmed region (the exact test, [`TrimTest::contains`]).

use crate::surface::RationalBezierPatch;
use crate::trim::{RectClass, TrimTest};
use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// The triangulation of a trimmed piece on its `nu × nv` grid: every
/// vertex's local `(s, t)` (the grid's `(nu + 1)(nv + 1)` first, vertex
/// `(i, j)` at `j·(nu + 1) + i`, then those the trim adds) and the kept
/// triangles, counter-clockwise in `(s, t)`. `tol_uv` bounds the distance
/// (in the surface's `(u, v)` units) from the trim curves to their
/// flattening.
pub(crate) fn trimmed_grid(
    nu: usize,
    nv: usize,
    trim: &TrimTest,
    tol_uv: f64,
) -> (Vec<(f64, f64)>, Vec<[u32; 3]>) {
    let (nu, nv) = (nu.max(1), nv.max(1));
    let row = nu + 1;
    let mut uv: Vec<(f64, f64)> = Vec::with_capacity(row * (nv + 1));
    for j in 0..=nv {
        for i in 0..=nu {
            uv.push((i as f64 / nu as f64, j as f64 / nv as f64));
        }
    }
    // A piece the trim keeps or cuts away whole needs no triangulation.
    match trim.classify(0.0, 1.0, 0.0, 1.0) {
        RectClass::Out => return (uv, Vec::new()),
        RectClass::In => {
            let tris = grid_cells(nu, nv);
            return (uv, tris);
        }
        RectClass::Mixed => {}
    }
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let mut grid_handles = Vec::with_capacity(uv.len());
    for &(s, t) in &uv {
        match cdt.insert(Point2::new(s, t)) {
            Ok(h) => grid_handles.push(Some(h)),
            Err(_) => grid_handles.push(None),
        }
    }
    // The trim loops, flattened, clipped to the piece, as constraints. A
    // vertex within the flattening tolerance of the piece's edge goes onto
    // it: a loop that follows the edge a hair inside (a CAD face bounded by
    // its surface's own domain, 1e-9 in) would otherwise cut the grid's edge
    // vertices off and leave the strip between its lines without one
    // vertex (a cylinder drawn as a prism).
    let (o, su, sv) = (
        trim.surface_uv(0.0, 0.0),
        trim.surface_uv(1.0, 0.0),
        trim.surface_uv(0.0, 1.0),
    );
    let snap_s = tol_uv / (su.0 - o.0).abs().max(f64::MIN_POSITIVE);
    let snap_t = tol_uv / (sv.1 - o.1).abs().max(f64::MIN_POSITIVE);
    let snap = |x: f64, tol: f64| {
        if x.abs() <= tol {
            0.0
        } else if (1.0 - x).abs() <= tol {
            1.0
        } else {
            x
        }
    };
    for poly in trim.local_polylines(tol_uv) {
        let poly: Vec<DVec2> = poly
            .into_iter()
            .map(|p| DVec2::new(snap(p.x, snap_s), snap(p.y, snap_t)))
            .collect();
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let Some((a, b)) = clip_to_unit(a, b) else {
                continue;
            };
            let (Ok(ha), Ok(hb)) = (
                cdt.insert(Point2::new(a.x, a.y)),
                cdt.insert(Point2::new(b.x, b.y)),
            ) else {
                continue;
            };
            if ha != hb {
                cdt.add_constraint_and_split(ha, hb, |p| p);
            }
        }
    }
    // Vertex numbering: the grid first, in grid order, then the rest.
    let mut index = vec![u32::MAX; cdt.num_vertices()];
    for (g, h) in grid_handles.iter().enumerate() {
        if let Some(h) = h {
            index[h.index()] = g as u32;
        }
    }
    for v in cdt.vertices() {
        let i = v.fix().index();
        if index[i] == u32::MAX {
            index[i] = uv.len() as u32;
            let p = v.position();
            uv.push((p.x, p.y));
        }
    }
    let mut tris = Vec::new();
    for f in cdt.inner_faces() {
        let vs = f.vertices();
        let c = vs.iter().fold(DVec2::ZERO, |a, v| {
            a + DVec2::new(v.position().x, v.position().y)
        }) / 3.0;
        if trim.contains(c.x, c.y) {
            tris.push(vs.map(|v| index[v.fix().index()]));
        }
    }
    (uv, tris)
}

/// Two counter-clockwise triangles per cell of the grid.
fn grid_cells(nu: usize, nv: usize) -> Vec<[u32; 3]> {
    let row = nu + 1;
    let mut t = Vec::with_capacity(2 * nu * nv);
    for j in 0..nv {
        for i in 0..nu {
            let a = (j * row + i) as u32;
            let (b, c, d) = (a + 1, a + 1 + row as u32, a + row as u32);
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    t
}

/// The part of segment `a → b` inside `[0, 1]²` (Liang–Barsky), if any.
fn clip_to_unit(a: DVec2, b: DVec2) -> Option<(DVec2, DVec2)> {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-d.x, a.x), (d.x, 1.0 - a.x), (-d.y, a.y), (d.y, 1.0 - a.y)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a + t * d).clamp(DVec2::ZERO, DVec2::ONE)
        }
    };
    Some((at(t0), at(t1)))
}

/// A trimmed piece's triangles on its `nu × nv` grid, as
/// [`super::tessellate_patch`] gives an untrimmed one's (its grid vertices
/// first, then those the trim adds; normals exact; zero-area triangles at
/// collapsed edges left out). `tol_abs` bounds the trim curves'
/// flattening in world units (through a bound on the patch's speed).
pub fn tessellate_trimmed_patch(
    patch: &RationalBezierPatch,
    nu: usize,
    nv: usize,
    trim: &TrimTest,
    tol_abs: f64,
) -> super::Tessellation {
    tessellate_trimmed_patch_with_uv(patch, nu, nv, trim, tol_abs).0
}

/// [`tessellate_trimmed_patch`], with each vertex's `(s, t)` on the piece
/// (its `[0, 1]²`), one per vertex.
pub fn tessellate_trimmed_patch_with_uv(
    patch: &RationalBezierPatch,
    nu: usize,
    nv: usize,
    trim: &TrimTest,
    tol_abs: f64,
) -> (super::Tessellation, Vec<(f64, f64)>) {
    let (grid_pos, grid_nrm, _) = super::tessellate_patch(patch, nu, nv);
    let (uv, tris) = trimmed_grid(nu, nv, trim, trim_tolerance_uv(patch, trim, tol_abs));
    let mut positions = grid_pos;
    let mut normals = grid_nrm;
    for &(s, t) in &uv[positions.len()..] {
        positions.push(patch.eval(s, t));
        normals.push(patch.normal(s, t));
    }
    let size2 = patch.bounds().extent().length_squared();
    let triangles = without_zero_area(&positions, tris, size2);
    ((positions, normals, triangles), uv)
}

/// `tris` without the triangles of zero area relative to the squared size
/// `size2` (the rule of [`super::grid_triangles`]).
pub(crate) fn without_zero_area(
    positions: &[DVec3],
    tris: Vec<[u32; 3]>,
    size2: f64,
) -> Vec<[u32; 3]> {
    tris.into_iter()
        .filter(|t| {
            let [p, q, r] = t.map(|k| positions[k as usize]);
            (q - p).cross(r - p).length_squared() > 1e-28 * size2 * size2
        })
        .collect()
}

/// A flattening tolerance in the surface's `(u, v)` units that keeps the
/// trim's image within about `tol_abs` of the surface's trim curve: the
/// world tolerance over a bound on the patch's speed (degree times the
/// longest control-net leg, per unit of the piece's parameter), floored
/// at the trim's boundary band.
pub(crate) fn trim_tolerance_uv(patch: &RationalBezierPatch, trim: &TrimTest, tol_abs: f64) -> f64 {
    let (n, m) = patch.degree();
    let mut speed: f64 = 0.0;
    for j in 0..=m {
        for i in 0..=n {
            let p = patch.euclidean_point(i, j);
            if i < n {
                speed = speed.max(n as f64 * (patch.euclidean_point(i + 1, j) - p).length());
            }
            if j < m {
                speed = speed.max(m as f64 * (patch.euclidean_point(i, j + 1) - p).length());
            }
        }
    }
    // Local units to surface units: the piece's smaller side.
    let (a, b) = (trim.surface_uv(0.0, 0.0), trim.surface_uv(1.0, 1.0));
    let side = (b.0 - a.0).abs().min((b.1 - a.1).abs());
    if speed > 0.0 && tol_abs > 0.0 {
        tol_abs / speed * side
    } else {
        side * 1e-3
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trim::Trim;
    use patchtrace_model::{TrimCurveData, TrimLoopData};

    fn square_with_hole(r: f64) -> Vec<TrimLoopData> {
        let line = |a: [f64; 2], b: [f64; 2]| TrimCurveData {
            degree: 1,
            points: vec![[a[0], a[1], 1.0], [b[0], b[1], 1.0]],
            knots: None,
        };
        vec![
            vec![
                line([0.0, 0.0], [1.0, 0.0]),
                line([1.0, 0.0], [1.0, 1.0]),
                line([1.0, 1.0], [0.0, 1.0]),
                line([0.0, 1.0], [0.0, 0.0]),
            ],
            vec![crate::trim::tests::circle([0.5, 0.5], r)],
        ]
    }

    /// A loop that follows the piece's edges a hair inside (as CAD faces
    /// bounded by their surface's domain do) keeps the grid: every grid
    /// vertex is used and no triangle spans more than one cell in `t`.
    /// (Before, the loop's lines cut the edge columns off and two triangles
    /// spanned the whole piece: a cylinder became a prism.)
    #[test]
    fn a_loop_just_inside_the_edges_keeps_the_grid() {
        let e = 1e-9;
        let line = |a: [f64; 2], b: [f64; 2]| TrimCurveData {
            degree: 1,
            points: vec![[a[0], a[1], 1.0], [b[0], b[1], 1.0]],
            knots: None,
        };
        let (lo, hi) = (e, 1.0 - e);
        let loops = vec![vec![
            line([lo, lo], [hi, lo]),
            line([hi, lo], [hi, hi]),
            line([hi, hi], [lo, hi]),
            line([lo, hi], [lo, lo]),
        ]];
        let trim = Trim::new(&loops, ((0.0, 1.0), (0.0, 1.0)));
        let view = TrimTest::new(&trim, (0.0, 1.0), (0.0, 1.0));
        let (nu, nv) = (1, 8);
        let (uv, tris) = trimmed_grid(nu, nv, &view, 1e-4);
        let mut used = vec![false; (nu + 1) * (nv + 1)];
        for t in &tris {
            let ts = t.map(|k| uv[k as usize].1);
            let span = ts.iter().cloned().fold(f64::MIN, f64::max)
                - ts.iter().cloned().fold(f64::MAX, f64::min);
            assert!(
                span <= 1.0 / nv as f64 + 1e-6,
                "triangle {t:?} spans {span} in t"
            );
            for &k in t {
                if let Some(u) = used.get_mut(k as usize) {
                    *u = true;
                }
            }
        }
        assert!(used.iter().all(|&u| u), "grid vertices left out: {used:?}");
    }

    /// The kept triangles cover the trimmed region: their area is the
    /// square's less the hole's (π r², analytic) to the flattening's
    /// error, none of them lies in the hole, and all are counter-clockwise.
    #[test]
    fn triangles_cover_the_trimmed_region() {
        let r = 0.25;
        let trim = Trim::new(&square_with_hole(r), ((0.0, 1.0), (0.0, 1.0)));
        // Two pieces side by side: [0, ½] and [½, 1] in u.
        let mut area = 0.0;
        let tol = 1e-4;
        for (u0, u1) in [(0.0, 0.5), (0.5, 1.0)] {
            let view = TrimTest::new(&trim, (u0, u1), (0.0, 1.0));
            let (uv, tris) = trimmed_grid(6, 12, &view, tol);
            assert_eq!(uv[7 * 13 - 1], (1.0, 1.0), "the grid comes first");
            for t in &tris {
                let [a, b, c] = t.map(|k| {
                    let (s, t) = uv[k as usize];
                    DVec2::new(u0 + s * (u1 - u0), t)
                });
                let cross = (b - a).perp_dot(c - a);
                assert!(cross > 0.0, "clockwise triangle {a} {b} {c}");
                area += 0.5 * cross;
                let m = (a + b + c) / 3.0;
                assert!(
                    (m - DVec2::splat(0.5)).length() > r,
                    "a triangle in the hole at {m}"
                );
            }
        }
        let want = 1.0 - std::f64::consts::PI * r * r;
        assert!((area - want).abs() < 8.0 * tol, "area {area}, want {want}");
    }
}
