//! Texture coordinates and their derivatives at a hit, shared by both
//! backends so the Embree baseline shades textures as the exact tracer does.
//!
//! A hit carries `(s, t)` and `∂P/∂s`, `∂P/∂t` (the tangent frame of normal
//! textures). Exact surfaces: `(s, t)` from `(u, v)` by the surface's map
//! ([`SurfaceInfo::uv_to_st`]), the derivatives from `∂P/∂u`, `∂P/∂v` through
//! the map's inverse. Triangles: `(s, t)` interpolated, the derivatives of
//! the triangle's own plane (or the mesh's `TANGENT`s where it has them).

use crate::scene::{Material, SurfaceInfo};
use glam::{DAffine2, DVec2, DVec3, DVec4};

/// Each surface's map from `(u, v)` to `(s, t)`, or nothing when no surface
/// has a textured material (then no hit needs texture coordinates).
pub(crate) fn surface_maps(surfaces: &[SurfaceInfo], materials: &[Material]) -> Vec<DAffine2> {
    let textured = |s: &SurfaceInfo| materials.get(s.material).is_some_and(|m| m.textures.any());
    if surfaces.iter().any(textured) {
        surfaces.iter().map(SurfaceInfo::uv_to_st).collect()
    } else {
        Vec::new()
    }
}

/// `(s, t)`, `∂P/∂s` and `∂P/∂t` at surface parameters `uv` where the
/// surface has derivatives `dpdu`, `dpdv`, under the map `uv_to_st`.
pub(crate) fn surface_frame(
    uv_to_st: &DAffine2,
    uv: (f64, f64),
    dpdu: DVec3,
    dpdv: DVec3,
) -> (DVec2, DVec3, DVec3) {
    let st = uv_to_st.transform_point2(DVec2::new(uv.0, uv.1));
    // (∂P/∂s, ∂P/∂t) = (∂P/∂u, ∂P/∂v) · A⁻¹, A the map's linear part.
    let inv = uv_to_st.matrix2.inverse();
    if !inv.is_finite() {
        return (st, DVec3::ZERO, DVec3::ZERO);
    }
    let dpds = inv.x_axis.x * dpdu + inv.x_axis.y * dpdv;
    let dpdt = inv.y_axis.x * dpdu + inv.y_axis.y * dpdv;
    (st, dpds, dpdt)
}

/// `(s, t)` at barycentrics `(b1, b2)` of a triangle with corners `p` and
/// texture coordinates `st`, and the derivatives `∂P/∂s`, `∂P/∂t` of its
/// plane (zero when its texture coordinates are degenerate).
fn triangle_frame(p: [DVec3; 3], st: [DVec2; 3], b1: f64, b2: f64) -> (DVec2, DVec3, DVec3) {
    let b0 = 1.0 - b1 - b2;
    let at = b0 * st[0] + b1 * st[1] + b2 * st[2];
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = (st[1] - st[0], st[2] - st[0]);
    let det = d1.x * d2.y - d2.x * d1.y;
    let dpds = (d2.y * e1 - d1.y * e2) / det;
    let dpdt = (d1.x * e2 - d2.x * e1) / det;
    if det == 0.0 || !dpds.is_finite() || !dpdt.is_finite() {
        return (at, DVec3::ZERO, DVec3::ZERO);
    }
    (at, dpds, dpdt)
}

/// `∂P/∂s` and `∂P/∂t` standing for the interpolated vertex tangents `t`
/// (glTF `TANGENT`: `xyz` and the bitangent's sign `w`) at barycentrics
/// `(b1, b2)` about the unit normal `ns`: the tangent, and minus the
/// bitangent `w · ns × T` (glTF's bitangent points up the image, against
/// `t`).
fn tangent_frame(t: [DVec4; 3], b1: f64, b2: f64, ns: DVec3) -> (DVec3, DVec3) {
    let b0 = 1.0 - b1 - b2;
    let m = b0 * t[0] + b1 * t[1] + b2 * t[2];
    let tangent = m.truncate();
    let w = if m.w < 0.0 { -1.0 } else { 1.0 };
    (tangent, -w * ns.cross(tangent))
}

/// Texture coordinates and `∂P/∂s`, `∂P/∂t` at barycentrics `(b1, b2)` of a
/// mesh triangle with corners `p`, corner texture coordinates `st` and
/// corner tangents `tangents` (each when the mesh has them), whose shading
/// normal there is `ns`: the tangents where given, else the triangle's own
/// derivatives; zero without texture coordinates.
pub(crate) fn triangle_texture_frame(
    p: [DVec3; 3],
    st: Option<[DVec2; 3]>,
    tangents: Option<[DVec4; 3]>,
    b1: f64,
    b2: f64,
    ns: DVec3,
) -> (DVec2, DVec3, DVec3) {
    let Some(st) = st else {
        return (DVec2::ZERO, DVec3::ZERO, DVec3::ZERO);
    };
    let (at, dpds, dpdt) = triangle_frame(p, st, b1, b2);
    match tangents {
        Some(t) => {
            let (dpds, dpdt) = tangent_frame(t, b1, b2, ns);
            (at, dpds, dpdt)
        }
        None => (at, dpds, dpdt),
    }
}
