//! Crack-free tessellation of a whole scene: the input of triangle-based
//! baselines (Embree), with every triangle traceable back to its exact patch.
//!
//! Each patch gets a uniform `nu × nv` grid ([`super::resolution_for_tolerance`]
//! per patch). Patches that share an edge (same control points up to
//! `1e-12 ·` scene diagonal, possibly reversed, same weights up to a common
//! factor) are forced to the same resolution along that edge: the resolution
//! of a patch direction is a variable, shared edges unite variables
//! (union-find, i.e. the fixed point of "neighbours take the max" reached in
//! one pass), and each class takes the largest resolution any member asked
//! for. Vertices on a shared edge are evaluated from *one* representative
//! edge's control points (de Casteljau on the boundary curve alone), at the
//! same parameters from both sides, so both sides get bit-identical positions
//! and the mesh has no cracks. A piece of a trimmed surface keeps its grid's
//! vertices and adds the trim's (a constrained triangulation in its `(s, t)`
//! plane, `trimmed.rs`); the vertices a trim adds are evaluated on the
//! piece, so pieces or faces meeting along a trim curve can differ there by
//! the flattening's error. T-junctions (an edge shared with two shorter
//! edges) are not detected; the project's scenes have none.

use super::resolution_for_tolerance;
use crate::scene::topology::{shared_edges, Edge, Neighbours};
use crate::scene::Scene;
use glam::{DVec3, DVec4};
use rayon::prelude::*;

/// Marks triangles with no patch (plain meshes) in
/// [`TessellatedScene::tri_patch`], and patch triangles in
/// [`TessellatedScene::tri_mesh`].
pub const NO_INDEX: u32 = u32::MAX;

/// A whole scene as one triangle soup, with the way back to the exact
/// surfaces.
#[derive(Clone, Debug, Default)]
pub struct TessellatedScene {
    /// Vertex positions (f64; the f32 copy for Embree is made by its backend).
    pub positions: Vec<DVec3>,
    /// Unit vertex normals: the exact surface normal for patch vertices,
    /// the file's normal (or zero when it has none) for mesh vertices.
    pub normals: Vec<DVec3>,
    /// Piece-local `(u, v)` of each patch vertex; for mesh vertices their
    /// texture coordinates (`TEXCOORD_0`), or `(0, 0)` without.
    pub uv: Vec<(f64, f64)>,
    /// Triangles as vertex-index triples, counter-clockwise seen from the
    /// side `∂P/∂u × ∂P/∂v` points to.
    pub triangles: Vec<[u32; 3]>,
    /// Patch of each triangle, [`NO_INDEX`] for plain-mesh triangles.
    pub tri_patch: Vec<u32>,
    /// Mesh of each plain-mesh triangle, [`NO_INDEX`] for patch triangles.
    pub tri_mesh: Vec<u32>,
    /// Triangle index inside its mesh (plain meshes; 0 for patch triangles).
    pub tri_in_mesh: Vec<u32>,
    /// Grid resolution `(nu, nv)` of each patch.
    pub patch_resolution: Vec<(usize, usize)>,
    /// Index of each patch's first vertex; vertex `(i, j)` of patch `p` is at
    /// `patch_first_vertex[p] + j·(nu+1) + i`.
    pub patch_first_vertex: Vec<usize>,
    /// Per patch and edge, the edge it shares, if any.
    pub edge_matches: Vec<Neighbours>,
    /// The absolute tolerance asked for (`tol_rel ·` scene diagonal).
    pub tolerance_abs: f64,
    /// Scene bounding-box diagonal.
    pub diagonal: f64,
    /// Largest measured distance between a patch triangle and its surface,
    /// see [`tessellate_scene`].
    pub max_deviation: f64,
}

impl TessellatedScene {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Bytes held by the vertex, index and bookkeeping arrays.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.positions.capacity() * size_of::<DVec3>()
            + self.normals.capacity() * size_of::<DVec3>()
            + self.uv.capacity() * size_of::<(f64, f64)>()
            + self.triangles.capacity() * size_of::<[u32; 3]>()
            + (self.tri_patch.capacity() + self.tri_mesh.capacity() + self.tri_in_mesh.capacity())
                * size_of::<u32>()
    }

    /// Positions of the vertices along edge `edge` of patch `p`, in that
    /// edge's own parameter order (`u` for edges 0 and 2, `v` for 1 and 3).
    pub fn edge_vertices(&self, p: usize, edge: Edge) -> Vec<DVec3> {
        let (nu, nv) = self.patch_resolution[p];
        let base = self.patch_first_vertex[p];
        let at = |i: usize, j: usize| self.positions[base + j * (nu + 1) + i];
        match edge {
            Edge::V0 => (0..=nu).map(|i| at(i, 0)).collect(),
            Edge::V1 => (0..=nu).map(|i| at(i, nv)).collect(),
            Edge::U1 => (0..=nv).map(|j| at(nu, j)).collect(),
            Edge::U0 => (0..=nv).map(|j| at(0, j)).collect(),
        }
    }
}

/// The boundary curve over `pts` at `t` by de Casteljau (exact at `t = 0, 1`).
fn eval_curve(pts: &[DVec4], t: f64) -> DVec3 {
    let mut b: Vec<DVec4> = pts.to_vec();
    for r in 1..b.len() {
        for k in 0..b.len() - r {
            b[k] = (1.0 - t) * b[k] + t * b[k + 1];
        }
    }
    b[0].truncate() / b[0].w
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// One patch's grid and triangles, before concatenation.
struct PatchMesh {
    positions: Vec<DVec3>,
    normals: Vec<DVec3>,
    uv: Vec<(f64, f64)>,
    triangles: Vec<[u32; 3]>,
    deviation: f64,
}

/// Tessellate every patch of `scene` so that its triangles stay within
/// `tol_rel ·` (scene bounding-box diagonal) of the surface, without cracks
/// between patches that share an edge; plain meshes are copied as they are.
///
/// [`TessellatedScene::max_deviation`] is *measured*: for every patch
/// triangle, at its centroid and its three edge midpoints, the distance
/// between the linear interpolant of the triangle's vertices and the surface
/// point `P(u, v)` at the same interpolated parameters. That distance is an
/// upper-bound proxy for the chordal deviation (the closest surface point is
/// no farther), sampled at the points where the interpolation error of a
/// smooth function peaks.
pub fn tessellate_scene(scene: &Scene, tol_rel: f64) -> TessellatedScene {
    let diag = scene.bounds().diagonal();
    let diag = if diag.is_finite() && diag > 0.0 {
        diag
    } else {
        1.0
    };
    let tol_abs = tol_rel * diag;
    let np = scene.patches.len();
    let matches = shared_edges(&scene.patches, 1e-12 * diag);

    // Resolution variables: 2p (u direction), 2p+1 (v direction).
    let wanted: Vec<(usize, usize)> = scene
        .patches
        .par_iter()
        .map(|sp| resolution_for_tolerance(&sp.patch, tol_abs))
        .collect();
    let mut parent: Vec<usize> = (0..2 * np).collect();
    // Resolution variable of a patch's direction along an edge.
    let dir = |e: Edge| if e.along_u() { 0 } else { 1 };
    for (p, m) in matches.iter().enumerate() {
        for (e, m) in Edge::ALL.into_iter().zip(m) {
            if let Some(m) = m {
                let a = find(&mut parent, 2 * p + dir(e));
                let b = find(&mut parent, 2 * m.patch as usize + dir(m.edge));
                parent[a] = b;
            }
        }
    }
    let mut class_max = vec![1usize; 2 * np];
    for (p, &(nu, nv)) in wanted.iter().enumerate() {
        let a = find(&mut parent, 2 * p);
        class_max[a] = class_max[a].max(nu.max(1));
        let b = find(&mut parent, 2 * p + 1);
        class_max[b] = class_max[b].max(nv.max(1));
    }
    let resolution: Vec<(usize, usize)> = (0..np)
        .map(|p| {
            (
                class_max[find(&mut parent, 2 * p)],
                class_max[find(&mut parent, 2 * p + 1)],
            )
        })
        .collect();

    // Per edge: the representative edge whose control points define the
    // boundary vertices (the lowest-numbered of the edge and its match), and
    // whether its parameter runs opposite.
    let source = |p: usize, e: Edge| -> (usize, Edge, bool) {
        match matches[p][e.index()] {
            Some(m) if (m.patch as usize, m.edge) < (p, e) => {
                (m.patch as usize, m.edge, m.reversed)
            }
            _ => (p, e, false),
        }
    };

    let meshes: Vec<PatchMesh> = (0..np)
        .into_par_iter()
        .map(|p| {
            let patch = &scene.patches[p].patch;
            let (nu, nv) = resolution[p];
            let collapsed = patch.collapsed_edges();
            let edge_src: Vec<(Vec<DVec4>, bool)> = Edge::ALL
                .map(|e| {
                    let (sp, se, rev) = source(p, e);
                    (se.control_points(&scene.patches[sp].patch), rev)
                })
                .into();
            // Boundary vertex `k` of `n` along edge `e`.
            let boundary = |e: Edge, k: usize, n: usize| -> DVec3 {
                if collapsed[e.index()] {
                    let h = e.control_points(patch)[0];
                    return h.truncate() / h.w;
                }
                let (pts, rev) = &edge_src[e.index()];
                let k = if *rev { n - k } else { k };
                eval_curve(pts, k as f64 / n as f64)
            };
            let row = nu + 1;
            let mut positions = Vec::with_capacity(row * (nv + 1));
            let mut normals = Vec::with_capacity(row * (nv + 1));
            let mut uv = Vec::with_capacity(row * (nv + 1));
            for j in 0..=nv {
                let v = j as f64 / nv as f64;
                for i in 0..=nu {
                    let u = i as f64 / nu as f64;
                    // Collapsed edges first (poles win at corners), then the
                    // boundary curves, then the interior.
                    let pos = if j == 0 && collapsed[0] {
                        boundary(Edge::V0, i, nu)
                    } else if j == nv && collapsed[2] {
                        boundary(Edge::V1, i, nu)
                    } else if i == 0 && collapsed[3] {
                        boundary(Edge::U0, j, nv)
                    } else if i == nu && collapsed[1] {
                        boundary(Edge::U1, j, nv)
                    } else if j == 0 {
                        boundary(Edge::V0, i, nu)
                    } else if j == nv {
                        boundary(Edge::V1, i, nu)
                    } else if i == 0 {
                        boundary(Edge::U0, j, nv)
                    } else if i == nu {
                        boundary(Edge::U1, j, nv)
                    } else {
                        patch.eval(u, v)
                    };
                    positions.push(pos);
                    normals.push(patch.normal(u, v));
                    uv.push((u, v));
                }
            }
            let size2 = patch.bounds().extent().length_squared();
            let triangles = match scene.patches[p].trim_test() {
                None => super::grid_triangles(&positions, nu, nv, size2),
                // Trimmed: the grid's vertices and the trim, triangulated.
                Some(trim) => {
                    let tol_uv = super::trimmed::trim_tolerance_uv(patch, &trim, tol_abs);
                    let (all_uv, tris) = super::trimmed::trimmed_grid(nu, nv, &trim, tol_uv);
                    for &(s, t) in &all_uv[uv.len()..] {
                        positions.push(patch.eval(s, t));
                        normals.push(patch.normal(s, t));
                        uv.push((s, t));
                    }
                    super::trimmed::without_zero_area(&positions, tris, size2)
                }
            };
            let mut deviation = 0.0f64;
            for t in &triangles {
                let [x, y, z] = t.map(|k| positions[k as usize]);
                let [ux, uy, uz] = t.map(|k| uv[k as usize]);
                for (b0, b1, b2) in [
                    (1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0),
                    (0.5, 0.5, 0.0),
                    (0.0, 0.5, 0.5),
                    (0.5, 0.0, 0.5),
                ] {
                    let lin = b0 * x + b1 * y + b2 * z;
                    let u = b0 * ux.0 + b1 * uy.0 + b2 * uz.0;
                    let v = b0 * ux.1 + b1 * uy.1 + b2 * uz.1;
                    deviation = deviation.max((patch.eval(u, v) - lin).length());
                }
            }
            PatchMesh {
                positions,
                normals,
                uv,
                triangles,
                deviation,
            }
        })
        .collect();

    let mut out = TessellatedScene {
        patch_resolution: resolution,
        edge_matches: matches,
        tolerance_abs: tol_abs,
        diagonal: diag,
        ..Default::default()
    };
    for (p, m) in meshes.into_iter().enumerate() {
        let base = out.positions.len() as u32;
        out.patch_first_vertex.push(base as usize);
        out.max_deviation = out.max_deviation.max(m.deviation);
        out.positions.extend(m.positions);
        out.normals.extend(m.normals);
        out.uv.extend(m.uv);
        for t in m.triangles {
            out.triangles.push(t.map(|k| k + base));
            out.tri_patch.push(p as u32);
            out.tri_mesh.push(NO_INDEX);
            out.tri_in_mesh.push(0);
        }
    }
    for (mi, mesh) in scene.meshes.iter().enumerate() {
        let base = out.positions.len() as u32;
        out.positions.extend(&mesh.positions);
        match &mesh.normals {
            Some(n) if n.len() == mesh.positions.len() => out.normals.extend(n),
            _ => out
                .normals
                .extend(std::iter::repeat_n(DVec3::ZERO, mesh.positions.len())),
        }
        match &mesh.texcoords {
            Some(t) if t.len() == mesh.positions.len() => {
                out.uv.extend(t.iter().map(|st| (st.x, st.y)));
            }
            _ => out
                .uv
                .extend(std::iter::repeat_n((0.0, 0.0), mesh.positions.len())),
        }
        for (ti, t) in mesh.triangles.iter().enumerate() {
            if t.iter().any(|&k| k as usize >= mesh.positions.len()) {
                continue;
            }
            out.triangles.push(t.map(|k| k + base));
            out.tri_patch.push(NO_INDEX);
            out.tri_mesh.push(mi as u32);
            out.tri_in_mesh.push(ti as u32);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{load_scene, LoadOptions, Material, ScenePatch, SurfaceInfo, SurfaceKind};
    use crate::surface::RationalBezierPatch;
    use patchtrace_converters::generate::{sphere_patches, torus_patches};
    use patchtrace_model::PatchData;
    use std::collections::HashMap;

    fn scene_of(patches: Vec<PatchData>) -> Scene {
        let mut scene = Scene {
            materials: vec![Material::default()],
            ..Default::default()
        };
        for pd in &patches {
            let patch =
                RationalBezierPatch::from_euclidean(pd.degree.0, pd.degree.1, &pd.points).unwrap();
            scene.patches.push(ScenePatch {
                patch,
                surface: 0,
                u_range: (0.0, 1.0),
                v_range: (0.0, 1.0),
                trim: None,
            });
        }
        scene.surfaces.push(SurfaceInfo {
            kind: SurfaceKind::Bezier,
            degree: (2, 2),
            domain: ((0.0, 1.0), (0.0, 1.0)),
            material: 0,
            name: String::new(),
            first_patch: 0,
            patch_count: patches.len(),
            texcoord: glam::DAffine2::IDENTITY,
        });
        scene
    }

    fn teapot() -> Scene {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.bpt");
        load_scene(&p, &LoadOptions::default()).unwrap()
    }

    /// Boundary vertices of shared edges whose position differs (bitwise)
    /// from the vertex at the same parameter on the other side.
    fn mismatches(t: &TessellatedScene) -> usize {
        let mut bad = 0;
        for (p, m) in t.edge_matches.iter().enumerate() {
            for (e, m) in Edge::ALL.into_iter().zip(m) {
                let Some(m) = m else { continue };
                let a = t.edge_vertices(p, e);
                let mut b = t.edge_vertices(m.patch as usize, m.edge);
                if m.reversed {
                    b.reverse();
                }
                assert_eq!(a.len(), b.len(), "patch {p} edge {e:?}: resolutions differ");
                bad += a.iter().zip(&b).filter(|(x, y)| x != y).count();
            }
        }
        bad
    }

    /// Triangle edges (as bitwise position pairs) used by only one triangle:
    /// zero for a closed, crack-free mesh.
    fn open_edges(t: &TessellatedScene) -> usize {
        let key = |p: DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
        let mut count: HashMap<([u64; 3], [u64; 3]), u32> = HashMap::new();
        for tri in &t.triangles {
            for k in 0..3 {
                let (a, b) = (
                    key(t.positions[tri[k] as usize]),
                    key(t.positions[tri[(k + 1) % 3] as usize]),
                );
                *count
                    .entry(if a < b { (a, b) } else { (b, a) })
                    .or_default() += 1;
            }
        }
        count.values().filter(|&&c| c == 1).count()
    }

    #[test]
    fn shared_edges_match_exactly() {
        for (name, scene, shared_min) in [
            ("teapot", teapot(), 40),
            ("torus", scene_of(torus_patches(1.0, 0.3)), 24),
            ("sphere", scene_of(sphere_patches(1.0)), 16),
        ] {
            for tol in [1e-2, 1e-3] {
                let t = tessellate_scene(&scene, tol);
                let shared = t.edge_matches.iter().flatten().flatten().count();
                assert!(shared >= shared_min, "{name}: only {shared} shared edges");
                assert_eq!(mismatches(&t), 0, "{name} tol {tol}");
                if name != "teapot" {
                    assert_eq!(open_edges(&t), 0, "{name} tol {tol}: cracks");
                }
            }
        }
    }

    #[test]
    fn deviation_within_tolerance_and_quadratic() {
        for (name, scene) in [
            ("teapot", teapot()),
            ("torus", scene_of(torus_patches(1.0, 0.3))),
            ("sphere", scene_of(sphere_patches(1.0))),
        ] {
            let mut prev: Option<f64> = None;
            for tol in [1e-2, 2.5e-3, 6.25e-4, 1.5625e-4] {
                let t = tessellate_scene(&scene, tol);
                let rel = t.max_deviation / t.diagonal;
                eprintln!(
                    "{name} tol {tol:e}: {} triangles, deviation {rel:.3e}",
                    t.triangle_count()
                );
                assert!(rel <= tol, "{name} tol {tol}: deviation {rel}");
                if let Some(p) = prev {
                    let ratio = rel / p;
                    assert!(
                        (0.08..=0.6).contains(&ratio),
                        "{name} tol {tol}: ratio {ratio}"
                    );
                }
                prev = Some(rel);
            }
        }
    }
}
