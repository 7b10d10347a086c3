//! Writing plain scene data as glTF 2.0 (`.gltf` with an embedded buffer, or
//! `.glb`), with exact surfaces in `extras.patchtrace`.
//!
//! Layout: one mesh per object, whose single primitive carries a fallback
//! tessellation for other viewers (POSITION, NORMAL, u32 indices; each Bézier
//! piece on a grid of at most 8 × 8 cells, coarser where the piece is flat to
//! within 0.3% of the object's size) and the object's exact surfaces, exactly
//! (Euclidean `[x, y, z, w]`: f64 JSON numbers in `.gltf`, little-endian f64
//! in buffer views of the binary chunk in `.glb`), placed by one node per
//! placement (node `matrix` = the placement unless the identity; the object's
//! `transform`, then each of its `instances`) or, in `.glb` with more than
//! [`MAX_INSTANCE_NODES`] placements that are all translation · rotation ·
//! scale, by one node with `EXT_mesh_gpu_instancing`; then one node and mesh
//! per plain triangle mesh; the camera; the lights (KHR_lights_punctual).
//! Extensions are listed in `extensionsUsed` only, never required: a viewer
//! without them still shows the scene.
//!
//! The output is deterministic (same data → same bytes) and is written via a
//! temporary file and a rename.

use super::atomic::write_atomically;
use super::build::surface_pieces;
use super::error::WriteError;
use super::gltf_extras::VERSION;
use super::json_fmt;
use crate::geometry::Aabb;
use crate::tessellate::{resolution_for_tolerance, tessellate_patch};
use base64::Engine as _;
use glam::{DMat4, DVec2, DVec3};
use patchtrace_model::{
    AnimationData, CameraData, ImageData, LightData, LightKind, MaterialData, MeshData, ObjectData,
    SceneData, SurfaceData, ViewFrame,
};
use serde_json::{json, Map, Value};
use std::collections::BTreeSet;
use std::path::Path;

mod animation;
mod exact;
mod textures;
mod view;

use exact::{trs, Trs};

/// Most grid cells per direction of a Bézier piece in the fallback mesh.
const FALLBACK_MAX_GRID: usize = 8;

/// Chordal tolerance of the fallback mesh, relative to the object's size:
/// enough for a preview, and flat or gently curved pieces stay light.
const FALLBACK_TOLERANCE: f64 = 3e-3;

/// Most placements of one object written as one node each in `.glb`; more
/// use `EXT_mesh_gpu_instancing` (when every placement is a TRS).
pub const MAX_INSTANCE_NODES: usize = 16;

/// Tolerance, relative to the largest entry of its linear part, to which a
/// placement must equal the translation · rotation · scale recomposed from
/// it (in f64) to be written as one.
const TRS_TOLERANCE: f64 = 1e-12;

const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// Write `scene` to `path`: binary glTF for `.glb` (exact data in the binary
/// chunk), JSON with an embedded base64 buffer for `.gltf` (exact data as
/// JSON numbers).
///
/// # Errors
/// [`WriteError::UnknownExtension`] for other extensions, the errors of
/// [`gltf_to_bytes`], and [`WriteError::Io`].
pub fn write_gltf(path: &Path, scene: &SceneData) -> Result<(), WriteError> {
    write_animated_gltf(path, scene, &[])
}

/// [`write_gltf`] with `animations` moving the camera and objects (see
/// [`animated_gltf_to_bytes`]).
///
/// # Errors
/// As [`write_gltf`] and [`animated_gltf_to_bytes`].
pub fn write_animated_gltf(
    path: &Path,
    scene: &SceneData,
    animations: &[AnimationData],
) -> Result<(), WriteError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let binary = match ext.as_deref() {
        Some("gltf") => false,
        Some("glb") => true,
        _ => {
            return Err(WriteError::UnknownExtension {
                path: path.to_path_buf(),
                expected: ".gltf or .glb",
            })
        }
    };
    write_atomically(path, &animated_gltf_to_bytes(scene, animations, binary)?)
}

/// The bytes of `scene` as a glTF file (`binary`: GLB, else JSON text).
///
/// In GLB the exact surfaces' control points and knots are little-endian f64
/// in buffer views (`"points": {"bufferView": k}`), and an object with more
/// than `MAX_INSTANCE_NODES` (16) placements, all translation · rotation ·
/// scale, is one node with `EXT_mesh_gpu_instancing`; in JSON text they are
/// JSON numbers and every placement is a node of its own.
///
/// ```
/// use patchtrace::scene::gltf_to_bytes;
/// use patchtrace_model::{ObjectData, PatchData, SceneData, SurfaceData, MaterialData, IDENTITY};
/// let square = SurfaceData::Bezier(PatchData {
///     degree: (1, 1),
///     points: vec![[0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 1.0]],
///     trim: Vec::new(),
/// });
/// let scene = SceneData {
///     objects: vec![ObjectData { name: "square".into(), surfaces: vec![square], material: 0, transform: IDENTITY, instances: Vec::new() }],
///     materials: vec![MaterialData::diffuse("grey", [0.5; 3], 0.5)],
///     ..SceneData::default()
/// };
/// let text = String::from_utf8(gltf_to_bytes(&scene, false).unwrap()).unwrap();
/// assert!(text.contains("\"patchtrace\""));
/// assert_eq!(gltf_to_bytes(&scene, false).unwrap(), text.into_bytes(), "deterministic");
/// ```
///
/// # Errors
/// [`WriteError::Surface`] for an invalid surface, [`WriteError::Invalid`] for
/// a material index out of range, a triangle index out of range, or a
/// non-finite number (JSON cannot hold it).
pub fn gltf_to_bytes(scene: &SceneData, binary: bool) -> Result<Vec<u8>, WriteError> {
    animated_gltf_to_bytes(scene, &[], binary)
}

/// [`gltf_to_bytes`] with glTF animations: each channel's keys in f32
/// accessors, its node (the camera's, or an object's first placement)
/// written as translation · rotation · scale whose own values are the first
/// key's, so that the file unanimated shows the pose at the first key.
///
/// # Errors
/// As [`gltf_to_bytes`], and [`WriteError::Invalid`] for a channel whose
/// target does not exist, whose keys are not finite, strictly increasing
/// (in f32) and as many as its interpolation needs, whose node's placement
/// is not a translation · rotation · scale, or that animates what another
/// channel does.
pub fn animated_gltf_to_bytes(
    scene: &SceneData,
    animations: &[AnimationData],
    binary: bool,
) -> Result<Vec<u8>, WriteError> {
    let mut w = Writer {
        binary,
        ..Writer::default()
    };
    for (k, o) in scene.objects.iter().enumerate() {
        let textured = scene
            .materials
            .get(o.material)
            .is_some_and(|m| m.textures.any());
        w.object(k, o, scene.materials.len(), textured)?;
    }
    for (k, m) in scene.meshes.iter().enumerate() {
        w.mesh(k, m, scene.materials.len())?;
    }
    if let Some(c) = &scene.camera {
        w.camera(c, scene_diagonal(w.surface_bounds, &scene.meshes))?;
    }
    for (k, l) in scene.lights.iter().enumerate() {
        w.light(k, l)?;
    }
    let animations = w.animations(animations)?;
    let materials = scene
        .materials
        .iter()
        .enumerate()
        .map(|(k, m)| w.material(k, m))
        .collect::<Result<Vec<_>, _>>()?;
    let mut root = Map::new();
    root.insert(
        "asset".into(),
        json!({"version": "2.0", "generator": "patchtrace"}),
    );
    root.insert("scene".into(), json!(0));
    root.insert(
        "scenes".into(),
        json!([{"nodes": (0..w.nodes.len()).collect::<Vec<_>>()}]),
    );
    root.insert("nodes".into(), Value::Array(std::mem::take(&mut w.nodes)));
    let mut put = |key: &str, v: Vec<Value>| {
        if !v.is_empty() {
            root.insert(key.into(), Value::Array(v));
        }
    };
    put("meshes", std::mem::take(&mut w.meshes));
    put("materials", materials);
    put("textures", std::mem::take(&mut w.textures));
    put("images", std::mem::take(&mut w.images));
    put("samplers", std::mem::take(&mut w.samplers));
    put("cameras", std::mem::take(&mut w.cameras));
    put("animations", animations);
    put("accessors", std::mem::take(&mut w.accessors));
    put("bufferViews", std::mem::take(&mut w.views));
    if !w.lights.is_empty() {
        w.used.insert("KHR_lights_punctual");
        root.insert(
            "extensions".into(),
            json!({"KHR_lights_punctual": {"lights": std::mem::take(&mut w.lights)}}),
        );
    }
    if !w.used.is_empty() {
        root.insert(
            "extensionsUsed".into(),
            json!(w.used.iter().collect::<Vec<_>>()),
        );
    }
    let bin = std::mem::take(&mut w.bin);
    if binary {
        if !bin.is_empty() {
            root.insert("buffers".into(), json!([{"byteLength": bin.len()}]));
        }
        Ok(super::glb::assemble(
            json_fmt::to_string(&Value::Object(root)).into_bytes(),
            bin,
        ))
    } else {
        if !bin.is_empty() {
            let uri = format!(
                "data:application/octet-stream;base64,{}",
                base64::engine::general_purpose::STANDARD.encode(&bin)
            );
            root.insert(
                "buffers".into(),
                json!([{"byteLength": bin.len(), "uri": uri}]),
            );
        }
        Ok(json_fmt::to_string(&Value::Object(root)).into_bytes())
    }
}

/// The document being assembled.
#[derive(Default)]
struct Writer {
    /// GLB output: exact data in the binary chunk, instancing by extension.
    binary: bool,
    nodes: Vec<Value>,
    meshes: Vec<Value>,
    cameras: Vec<Value>,
    lights: Vec<Value>,
    accessors: Vec<Value>,
    views: Vec<Value>,
    bin: Vec<u8>,
    used: BTreeSet<&'static str>,
    /// World bounds of the objects' pieces' boxes, for the camera.
    surface_bounds: Aabb,
    /// The camera's node, once written.
    camera_node: Option<usize>,
    /// Each object's first node (its `transform`'s), as written.
    object_nodes: Vec<usize>,
    textures: Vec<Value>,
    images: Vec<Value>,
    samplers: Vec<Value>,
    /// The image each entry of `images` was written from.
    image_data: Vec<ImageData>,
}

impl Writer {
    /// Object `k`; `textured` when its material has a texture (its fallback
    /// mesh then carries the surfaces' normalised `(u, v)` as `TEXCOORD_0`,
    /// the default texture mapping of exact surfaces).
    fn object(
        &mut self,
        k: usize,
        o: &ObjectData,
        n_materials: usize,
        textured: bool,
    ) -> Result<(), WriteError> {
        let what = format!("objects[{k}]");
        check_material(&what, o.material, n_materials)?;
        finite(&format!("{what}.transform"), &o.transform)?;
        for (i, m) in o.instances.iter().enumerate() {
            finite(&format!("{what}.instances[{i}]"), m)?;
        }
        let placements: Vec<&[f64; 16]> =
            std::iter::once(&o.transform).chain(&o.instances).collect();
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut texcoords = Vec::new();
        let mut triangles = Vec::new();
        let mut surfaces = Vec::with_capacity(o.surfaces.len());
        let mut all = Vec::with_capacity(o.surfaces.len());
        for (s, surface) in o.surfaces.iter().enumerate() {
            // Validated and split once: the pieces make the fallback mesh
            // and bound the object for the camera.
            let pieces = surface_pieces(surface).map_err(|error| WriteError::Surface {
                what: format!("{what}.surfaces[{s}]"),
                error,
            })?;
            all.push(pieces);
        }
        surfaces.extend(self.surfaces_json(&o.surfaces));
        for m in placements.iter().map(|m| DMat4::from_cols_array(m)) {
            for p in all.iter().flat_map(|p| &p.pieces) {
                let bb = p.patch.bounds();
                for c in 0..8 {
                    let corner = DVec3::new(
                        if c & 1 == 0 { bb.min.x } else { bb.max.x },
                        if c & 2 == 0 { bb.min.y } else { bb.max.y },
                        if c & 4 == 0 { bb.min.z } else { bb.max.z },
                    );
                    self.surface_bounds = self.surface_bounds.including(m.transform_point3(corner));
                }
            }
        }
        let size = all
            .iter()
            .flat_map(|p| &p.pieces)
            .fold(Aabb::EMPTY, |b, p| b.union(p.patch.bounds()))
            .diagonal();
        for pieces in &all {
            let ((u0, u1), (v0, v1)) = pieces.domain;
            for piece in &pieces.pieces {
                let (nu, nv) = resolution_for_tolerance(&piece.patch, FALLBACK_TOLERANCE * size);
                let grid = (nu.min(FALLBACK_MAX_GRID), nv.min(FALLBACK_MAX_GRID));
                let (p, n, t, local) = match &pieces.trim {
                    None => {
                        let (p, n, t) = tessellate_patch(&piece.patch, grid.0, grid.1);
                        (p, n, t, None)
                    }
                    // Trimmed: only what the trim keeps.
                    Some(trim) => {
                        let ((p, n, t), uv) = crate::tessellate::tessellate_trimmed_patch_with_uv(
                            &piece.patch,
                            grid.0,
                            grid.1,
                            &crate::trim::TrimTest::new(trim, piece.u_range, piece.v_range),
                            FALLBACK_TOLERANCE * size,
                        );
                        (p, n, t, Some(uv))
                    }
                };
                if textured {
                    // Each vertex at the piece's (u, v), normalised to the
                    // surface's domain.
                    let (pu, pv) = (piece.u_range, piece.v_range);
                    let at = |s: f64, t: f64| {
                        let u = pu.0 + (pu.1 - pu.0) * s;
                        let v = pv.0 + (pv.1 - pv.0) * t;
                        DVec2::new((u - u0) / (u1 - u0), (v - v0) / (v1 - v0))
                    };
                    match &local {
                        Some(uv) => texcoords.extend(uv.iter().map(|&(s, t)| at(s, t))),
                        // The grid's vertices, u fastest.
                        None => {
                            for j in 0..=grid.1.max(1) {
                                let t = j as f64 / grid.1.max(1) as f64;
                                for i in 0..=grid.0.max(1) {
                                    texcoords.push(at(i as f64 / grid.0.max(1) as f64, t));
                                }
                            }
                        }
                    }
                }
                let base = u32::try_from(positions.len())
                    .map_err(|_| WriteError::Invalid(format!("{what}: fallback mesh too large")))?;
                triangles.extend(t.iter().map(|t| t.map(|i| i + base)));
                positions.extend(p);
                normals.extend(n);
            }
        }
        let mesh_index = (!o.surfaces.is_empty()).then(|| {
            let st = textured.then_some(texcoords.as_slice());
            let mut prim = self.primitive(&positions, Some(&normals), st, &triangles);
            prim.insert("material".into(), json!(o.material));
            prim.insert(
                "extras".into(),
                json!({"patchtrace": {"version": VERSION, "surfaces": surfaces}}),
            );
            let mut mesh = Map::new();
            put_name(&mut mesh, &o.name);
            mesh.insert("primitives".into(), json!([prim]));
            self.meshes.push(Value::Object(mesh));
            self.meshes.len() - 1
        });
        // The mesh is written once and placed by each node.
        let node = |matrix: &[f64; 16]| {
            let mut node = Map::new();
            put_name(&mut node, &o.name);
            if *matrix != patchtrace_model::IDENTITY {
                node.insert("matrix".into(), nums(matrix));
            }
            if let Some(m) = mesh_index {
                node.insert("mesh".into(), json!(m));
            }
            node
        };
        let trs: Option<Vec<Trs>> = if self.binary && placements.len() > MAX_INSTANCE_NODES {
            placements.iter().map(|m| trs(m)).collect()
        } else {
            None
        };
        self.object_nodes.push(self.nodes.len());
        match (trs, mesh_index) {
            (Some(trs), Some(_)) => {
                let mut n = node(&patchtrace_model::IDENTITY);
                let ext = self.instancing(&trs);
                n.insert(
                    "extensions".into(),
                    json!({"EXT_mesh_gpu_instancing": {"attributes": ext}}),
                );
                // The exact placements, which the f32 TRS only approximate.
                let exact = self.f64_view(placements.iter().flat_map(|m| m.iter().copied()));
                n.insert(
                    "extras".into(),
                    json!({"patchtrace": {"version": VERSION, "placements": {"bufferView": exact}}}),
                );
                self.used.insert("EXT_mesh_gpu_instancing");
                self.nodes.push(Value::Object(n));
            }
            _ => {
                for m in &placements {
                    self.nodes.push(Value::Object(node(m)));
                }
            }
        }
        Ok(())
    }

    fn mesh(&mut self, k: usize, m: &MeshData, n_materials: usize) -> Result<(), WriteError> {
        let what = format!("meshes[{k}]");
        check_material(&what, m.material, n_materials)?;
        if m.triangles.is_empty() {
            return Ok(()); // nothing to see; glTF forbids empty accessors
        }
        let positions: Vec<DVec3> = m.positions.iter().map(|&p| DVec3::from_array(p)).collect();
        finite(&format!("{what}.positions"), m.positions.iter().flatten())?;
        if let Some(t) = m
            .triangles
            .iter()
            .flatten()
            .find(|&&i| i as usize >= positions.len())
        {
            return Err(WriteError::Invalid(format!(
                "{what}: triangle index {t} is out of range ({} positions)",
                positions.len()
            )));
        }
        // Normals only when there is a usable one per position.
        let normals: Option<Vec<DVec3>> = (m.normals.len() == m.positions.len()
            && m.normals.iter().flatten().all(|x| x.is_finite()))
        .then(|| {
            m.normals
                .iter()
                .map(|&n| DVec3::from_array(n).normalize_or_zero())
                .collect()
        });
        // Texture coordinates likewise.
        let texcoords: Option<Vec<DVec2>> = (m.texcoords.len() == m.positions.len())
            .then(|| m.texcoords.iter().map(|&t| DVec2::from_array(t)).collect());
        finite(&format!("{what}.texcoords"), m.texcoords.iter().flatten())?;
        let mut prim = self.primitive(
            &positions,
            normals.as_deref(),
            texcoords.as_deref(),
            &m.triangles,
        );
        prim.insert("material".into(), json!(m.material));
        let mut node = Map::new();
        put_name(&mut node, &m.name);
        node.insert("mesh".into(), json!(self.meshes.len()));
        let mut mesh = Map::new();
        put_name(&mut mesh, &m.name);
        mesh.insert("primitives".into(), json!([prim]));
        self.meshes.push(Value::Object(mesh));
        self.nodes.push(Value::Object(node));
        Ok(())
    }

    /// A primitive over new accessors. Without triangles (a surface collapsed
    /// to a curve) it is a POINTS primitive, since glTF forbids empty
    /// accessors.
    fn primitive(
        &mut self,
        pos: &[DVec3],
        nrm: Option<&[DVec3]>,
        st: Option<&[DVec2]>,
        tri: &[[u32; 3]],
    ) -> Map<String, Value> {
        let mut attributes = Map::new();
        attributes.insert("POSITION".into(), json!(self.vec3(pos, true)));
        if let Some(n) = nrm {
            // Unit after rounding to f32; a zero normal would not be.
            if n.iter().all(|v| v.length_squared() > 0.5) {
                attributes.insert("NORMAL".into(), json!(self.vec3(n, false)));
            }
        }
        if let Some(st) = st {
            attributes.insert("TEXCOORD_0".into(), json!(self.vec2(st)));
        }
        let mut prim = Map::new();
        prim.insert("attributes".into(), Value::Object(attributes));
        if tri.is_empty() {
            prim.insert("mode".into(), json!(0));
        } else {
            prim.insert("indices".into(), json!(self.indices(tri)));
        }
        prim
    }

    /// A VEC3 FLOAT accessor (with min/max for positions, as glTF requires).
    /// Coordinates beyond the f32 range are clamped to it (and NaN, from a
    /// tessellation that overflowed, is 0): the fallback mesh is a preview,
    /// and glTF allows no infinite float.
    fn vec3(&mut self, v: &[DVec3], min_max: bool) -> usize {
        let to_f32 = |c: f32| {
            if c.is_nan() {
                0.0
            } else {
                c.clamp(-f32::MAX, f32::MAX)
            }
        };
        let f: Vec<[f32; 3]> = v
            .iter()
            .map(|p| p.as_vec3().to_array().map(to_f32))
            .collect();
        let offset = self.bin.len();
        for p in &f {
            for c in p {
                self.bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        let view = self.view(offset, ARRAY_BUFFER);
        let mut acc =
            json!({"bufferView": view, "componentType": FLOAT, "count": f.len(), "type": "VEC3"});
        if min_max {
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            for p in &f {
                for c in 0..3 {
                    lo[c] = lo[c].min(p[c]);
                    hi[c] = hi[c].max(p[c]);
                }
            }
            // The exact f32 values, printed as f64 so readers compare equal.
            acc["min"] = nums(&lo.map(f64::from));
            acc["max"] = nums(&hi.map(f64::from));
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    /// A VEC2 FLOAT accessor (texture coordinates).
    fn vec2(&mut self, v: &[DVec2]) -> usize {
        let offset = self.bin.len();
        for p in v {
            for c in p.as_vec2().to_array() {
                let c = if c.is_nan() {
                    0.0
                } else {
                    c.clamp(-f32::MAX, f32::MAX)
                };
                self.bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        let view = self.view(offset, ARRAY_BUFFER);
        self.accessors.push(
            json!({"bufferView": view, "componentType": FLOAT, "count": v.len(), "type": "VEC2"}),
        );
        self.accessors.len() - 1
    }

    fn indices(&mut self, tri: &[[u32; 3]]) -> usize {
        let offset = self.bin.len();
        for i in tri.iter().flatten() {
            self.bin.extend_from_slice(&i.to_le_bytes());
        }
        let view = self.view(offset, ELEMENT_ARRAY_BUFFER);
        self.accessors.push(json!({
            "bufferView": view, "componentType": UNSIGNED_INT, "count": 3 * tri.len(), "type": "SCALAR"
        }));
        self.accessors.len() - 1
    }

    /// A buffer view over `bin[offset..]` (every block is 4-byte aligned).
    fn view(&mut self, offset: usize, target: u32) -> usize {
        self.views.push(json!({
            "buffer": 0, "byteOffset": offset, "byteLength": self.bin.len() - offset, "target": target
        }));
        self.views.len() - 1
    }
}

/// Diagonal of `surface_bounds` (the objects' pieces' boxes, world space)
/// grown by the mesh vertices; it scales the camera's near plane.
fn scene_diagonal(surface_bounds: Aabb, meshes: &[MeshData]) -> f64 {
    let mut b = surface_bounds;
    for m in meshes {
        for &p in &m.positions {
            b = b.including(DVec3::from_array(p));
        }
    }
    let d = b.diagonal();
    if d.is_finite() && d > 0.0 {
        d
    } else {
        1.0
    }
}

fn check_material(what: &str, material: usize, n: usize) -> Result<(), WriteError> {
    if material < n {
        Ok(())
    } else {
        Err(WriteError::Invalid(format!(
            "{what}: material {material} does not exist ({n} material(s))"
        )))
    }
}

fn finite<'a>(what: &str, xs: impl IntoIterator<Item = &'a f64>) -> Result<(), WriteError> {
    if xs.into_iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(WriteError::Invalid(format!(
            "{what}: a number is NaN or infinite"
        )))
    }
}

fn put_name(m: &mut Map<String, Value>, name: &str) {
    if !name.is_empty() {
        m.insert("name".into(), json!(name));
    }
}

/// JSON numbers (all finite: checked by the callers).
fn nums(xs: &[f64]) -> Value {
    Value::Array(xs.iter().map(|&x| json!(x)).collect())
}
