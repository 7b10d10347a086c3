//! Reading a glTF 2.0 scene (`.gltf` or `.glb`) with exact surfaces.
//!
//! The `gltf` crate parses and validates the document and gives its structure;
//! every number that matters (node transforms, material factors, camera and
//! light parameters, control points) is read as f64 from the JSON text itself,
//! because the crate stores them as f32 and an exact renderer must place a
//! patch exactly where the file says.
//!
//! Conventions (see `docs/formats.md`):
//! * the default scene (or scene 0; with no scenes at all, every root node)
//!   is traversed depth first, children in array order;
//! * surfaces are numbered in that order, per node's mesh primitives in order,
//!   per primitive `extras.patchtrace.surfaces` in order, a `file` entry
//!   expanding to its patch file's surfaces in file order;
//! * a primitive with `extras.patchtrace` contributes only its exact surfaces
//!   (its triangles are a fallback for other viewers); other primitives are
//!   triangle meshes: `TRIANGLES`, `TRIANGLE_STRIP` and `TRIANGLE_FAN` are read
//!   as triangles, `POINTS` and the line modes are skipped (they have no area
//!   a ray could hit);
//! * `Scene::materials[0]` is [`Material::default`], glTF material `k` is
//!   `Scene::materials[k + 1]`, and primitives without a material use 0;
//! * every node with a camera (perspective or orthographic) gives a camera,
//!   in traversal order; the first is the default one;
//! * every world-space control point, vertex, camera and light position must
//!   lie within ±[`MAX_COORDINATE`](super::MAX_COORDINATE);
//! * at a scene time ([`LoadOptions::time`]) the animations set the nodes'
//!   translation, rotation and scale first (`super::gltf_animation`);
//! * a mesh with exact surfaces that several nodes place (or that a node
//!   places through `EXT_mesh_gpu_instancing`) is stored once, in object
//!   space, as an [`InstancedObject`] with one placement per node (or per
//!   instance); its surfaces are numbered after all others, placement by
//!   placement in traversal order.

use super::build::{push_surface, SceneBuilder};
use super::error::{LoadError, LoadErrorKind, Location};
use super::glb;
use super::gltf_animation::{self, NodePose};
use super::gltf_buffers::{self, Buffer, Context};
use super::gltf_extras::{self, ExtraSurface};
use super::gltf_textures::TextureReader;
use super::range;
use super::types::{Camera, InstancedObject, Light, Material, Placement, Projection, TriangleMesh};
use super::{bpt, LoadOptions, Scene};
use glam::{DAffine2, DAffine3, DMat3, DMat4, DQuat, DVec3};
use gltf::mesh::Mode;
use patchtrace_model::{LightKind, SurfaceData};
use serde_json::Value;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Load a `.gltf` or `.glb` file (recognised by content: GLB starts `glTF`).
pub(crate) fn load_gltf(path: &Path, opts: &LoadOptions) -> Result<Scene, LoadError> {
    let bytes = std::fs::read(path)
        .map_err(|e| LoadError::new(path, Location::File, LoadErrorKind::Io(e.to_string())))?;
    load_gltf_bytes(&bytes, path, opts)
}

/// Load glTF (JSON or GLB) from bytes; `path` names the file in errors and
/// is the folder that relative URIs resolve against.
pub(crate) fn load_gltf_bytes(
    bytes: &[u8],
    path: &Path,
    opts: &LoadOptions,
) -> Result<Scene, LoadError> {
    let file_err = |kind| LoadError::new(path, Location::File, kind);
    let (json, blob) = if bytes.starts_with(glb::MAGIC) {
        glb::split(bytes).map_err(|e| file_err(LoadErrorKind::Gltf(e)))?
    } else {
        (bytes, None)
    };
    let raw: Value = serde_json::from_slice(json)
        .map_err(|e| file_err(LoadErrorKind::Gltf(format!("JSON syntax: {e}"))))?;
    let root: gltf::json::Root = serde_json::from_value(raw.clone())
        .map_err(|e| file_err(LoadErrorKind::Gltf(format!("schema: {e}"))))?;
    precheck(&root).map_err(|p| {
        LoadError::at_path(path, p, LoadErrorKind::Gltf("index out of bounds".into()))
    })?;
    let doc = gltf::Document::from_json(root).map_err(|e| validation_error(path, e))?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    let cx = Context {
        file: path,
        base_dir,
        allow_external: opts.allow_external_files,
    };
    let buffers = gltf_buffers::load(&doc, blob, &cx)?;
    // Animated nodes at the time asked for, if one was.
    let poses = match opts.time {
        Some(t) => gltf_animation::poses_at(&raw, &doc, &buffers, &cx, t)?,
        None => HashMap::new(),
    };
    let mut materials = vec![Material::default()];
    materials.extend(
        doc.materials()
            .filter_map(|m| m.index())
            .map(|k| material(&raw, k)),
    );
    let mut textures = TextureReader::new(&cx, &raw, &buffers);
    for (k, m) in materials.iter_mut().skip(1).enumerate() {
        textures.complete(k, m)?;
    }
    let mut r = Reader {
        cx,
        raw: &raw,
        doc: &doc,
        buffers,
        builder: SceneBuilder::new(materials),
        bpt_cache: HashMap::new(),
        scene_index: opts.scene,
        object_bounds: Vec::new(),
        poses,
    };
    r.traverse(&doc)?;
    Ok(r.builder.scene)
}

/// The JSON path of a POSITION accessor index out of range, if any: the
/// `gltf` crate's own validation indexes with it unchecked (and panics).
fn precheck(root: &gltf::json::Root) -> Result<(), String> {
    use gltf::json::validation::Checked;
    let positions = Checked::Valid(gltf::json::mesh::Semantic::Positions);
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(i) = prim.attributes.get(&positions) {
                if i.value() >= root.accessors.len() {
                    return Err(format!("meshes[{m}].primitives[{p}].attributes.POSITION"));
                }
            }
        }
    }
    Ok(())
}

/// The first schema violation as a located error (with a count of the rest).
fn validation_error(path: &Path, e: gltf::Error) -> LoadError {
    match e {
        gltf::Error::Validation(list) if !list.is_empty() => {
            let (p, first) = &list[0];
            let more = match list.len() {
                1 => String::new(),
                n => format!(" (and {} more problem(s))", n - 1),
            };
            LoadError::at_path(
                path,
                p.to_string(),
                LoadErrorKind::Gltf(format!("{first}{more}")),
            )
        }
        e => LoadError::new(path, Location::File, LoadErrorKind::Gltf(e.to_string())),
    }
}

struct Reader<'a> {
    cx: Context<'a>,
    raw: &'a Value,
    doc: &'a gltf::Document,
    buffers: Vec<Buffer<'a>>,
    builder: SceneBuilder,
    bpt_cache: HashMap<PathBuf, Vec<SurfaceData>>,
    /// The scene asked for ([`LoadOptions::scene`]), else the default.
    scene_index: Option<usize>,
    /// Object-space bounds of each instanced object, for placing them.
    object_bounds: Vec<crate::geometry::Aabb>,
    /// The animated nodes' translation, rotation and scale at the time
    /// loaded (empty without a time).
    poses: HashMap<usize, NodePose>,
}

impl Reader<'_> {
    fn traverse(&mut self, doc: &gltf::Document) -> Result<(), LoadError> {
        let chosen = match self.scene_index {
            Some(k) => Some(doc.scenes().nth(k).ok_or_else(|| {
                self.cx.invalid(
                    "scenes",
                    match doc.scenes().len() {
                        0 => format!("no scene {k}: the file defines no scenes"),
                        n => format!("no scene {k}: the file has {n} (0 to {})", n - 1),
                    },
                )
            })?),
            None => doc.default_scene().or_else(|| doc.scenes().next()),
        };
        let roots: Vec<usize> = match chosen {
            Some(s) => s.nodes().map(|n| n.index()).collect(),
            None => {
                let mut is_child = vec![false; doc.nodes().len()];
                for n in doc.nodes() {
                    for c in n.children() {
                        if let Some(slot) = is_child.get_mut(c.index()) {
                            *slot = true;
                        }
                    }
                }
                (0..is_child.len()).filter(|&i| !is_child[i]).collect()
            }
        };
        let nodes: Vec<gltf::Node> = doc.nodes().collect();
        // The nodes in traversal order with their world transforms.
        let mut visits: Vec<(usize, DMat4)> = Vec::new();
        let mut visited = vec![false; nodes.len()];
        // Explicit stack: a deep hierarchy in a hostile file must not overflow
        // the call stack. Children are pushed reversed to pop in array order.
        let mut stack: Vec<(usize, DMat4)> =
            roots.iter().rev().map(|&i| (i, DMat4::IDENTITY)).collect();
        while let Some((i, parent)) = stack.pop() {
            let path = format!("nodes[{i}]");
            let node = nodes
                .get(i)
                .ok_or_else(|| self.cx.invalid(&path, "no such node"))?;
            if std::mem::replace(&mut visited[i], true) {
                return Err(self.cx.invalid(
                    path,
                    "reached twice in the scene (a cycle, or a child of two parents)",
                ));
            }
            let world = parent * self.local_transform(i)?;
            visits.push((i, world));
            for c in node.children().collect::<Vec<_>>().into_iter().rev() {
                stack.push((c.index(), world));
            }
        }
        // Meshes with exact surfaces that several nodes place, or that a node
        // places through EXT_mesh_gpu_instancing, are stored once.
        let mut uses = vec![0usize; doc.meshes().len()];
        for &(i, _) in &visits {
            if let Some(m) = nodes[i].mesh() {
                uses[m.index()] += 1;
                if self.gpu_instancing(i).is_some() {
                    uses[m.index()] += 1;
                }
            }
        }
        let mut objects: HashMap<usize, usize> = HashMap::new();
        // Placements in traversal order, for their surface numbers.
        let mut order: Vec<(usize, usize)> = Vec::new();
        for (i, world) in visits {
            let node = &nodes[i];
            let instanced = node
                .mesh()
                .filter(|m| uses[m.index()] > 1 && self.has_exact_surfaces(m.index()));
            match instanced {
                Some(mesh) => {
                    self.visit(node, &world, false)?;
                    let o = match objects.get(&mesh.index()) {
                        Some(&o) => o,
                        None => {
                            let o = self.instanced_object(&mesh)?;
                            objects.insert(mesh.index(), o);
                            o
                        }
                    };
                    for to_world in self.placements(i, &world)? {
                        // Plain triangle primitives of the mesh are copied per
                        // placement, as for a mesh placed once.
                        self.mesh_triangles(node, &mesh, &to_world)?;
                        self.check_placed(i, o, &to_world)?;
                        let placements = &mut self.builder.scene.instanced[o].placements;
                        order.push((o, placements.len()));
                        placements.push(Placement {
                            to_world: affine(&to_world).ok_or_else(|| {
                                self.cx.invalid(
                                    format!("nodes[{i}]"),
                                    "the placement of an instanced mesh is not an invertible \
                                     affine map",
                                )
                            })?,
                            first_surface: 0,
                        });
                    }
                }
                None => self.visit(node, &world, true)?,
            }
        }
        // Instanced surfaces are numbered after all others, placement by
        // placement in traversal order.
        let mut next = self.builder.scene.surfaces.len();
        for (o, k) in order {
            let object = &mut self.builder.scene.instanced[o];
            object.placements[k].first_surface = next;
            next += object.surfaces.len();
        }
        Ok(())
    }

    /// Whether any primitive of mesh `m` carries exact surfaces.
    fn has_exact_surfaces(&self, m: usize) -> bool {
        self.raw["meshes"][m]["primitives"]
            .as_array()
            .is_some_and(|ps| ps.iter().any(|p| !p["extras"]["patchtrace"].is_null()))
    }

    /// The object of `mesh`'s exact surfaces, in object space, as the next
    /// instanced object (no placements yet); returns its index.
    fn instanced_object(&mut self, mesh: &gltf::Mesh) -> Result<usize, LoadError> {
        let name = mesh.name().unwrap_or("").to_string();
        let mut object = InstancedObject {
            name: name.clone(),
            ..InstancedObject::default()
        };
        for prim in mesh.primitives() {
            let path = format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
            let material = prim.material().index().map_or(0, |k| k + 1);
            let extras = &self.raw["meshes"][mesh.index()]["primitives"][prim.index()]["extras"];
            let views = gltf_buffers::Views::new(&self.raw["bufferViews"], &self.buffers);
            let surfaces = gltf_extras::parse(extras, &format!("{path}.extras"), &views)
                .map_err(|(p, kind)| self.cx.err(p, kind))?;
            for (s, spath, texcoord) in surfaces.into_iter().flatten() {
                for d in self.surface_data(s, &spath)? {
                    push_surface(
                        &mut object.surfaces,
                        &mut object.patches,
                        &d,
                        &DMat4::IDENTITY,
                        material,
                        &name,
                    )
                    .map_err(|e| self.cx.err(&spath, LoadErrorKind::Surface(e)))?;
                    set_texcoord(&mut object.surfaces, texcoord);
                }
                if let Some(v) = object
                    .patches
                    .iter()
                    .find_map(|p| range::box_beyond(&p.patch.bounds()))
                {
                    return Err(self
                        .cx
                        .invalid(&spath, range::beyond_message("the surface", v)));
                }
            }
        }
        self.object_bounds.push(
            object
                .patches
                .iter()
                .fold(crate::geometry::Aabb::EMPTY, |b, p| {
                    b.union(p.patch.bounds())
                }),
        );
        self.builder.scene.instanced.push(object);
        Ok(self.builder.scene.instanced.len() - 1)
    }

    /// Where node `i` (world transform `world`) places its mesh: once, or
    /// once per instance of its `EXT_mesh_gpu_instancing`.
    fn placements(&self, i: usize, world: &DMat4) -> Result<Vec<DMat4>, LoadError> {
        let Some(ext) = self.gpu_instancing(i) else {
            return Ok(vec![*world]);
        };
        // The exact placements patchtrace writes beside the f32 attributes.
        let extras = &self.raw["nodes"][i]["extras"]["patchtrace"]["placements"];
        if !extras.is_null() {
            let path = format!("nodes[{i}].extras.patchtrace.placements.bufferView");
            let view = extras["bufferView"]
                .as_u64()
                .ok_or_else(|| self.cx.invalid(&path, "expected a buffer view index"))?;
            let views = gltf_buffers::Views::new(&self.raw["bufferViews"], &self.buffers);
            let bytes = views
                .f64_data(view, 128)
                .map_err(|(_, what)| self.cx.invalid(&path, what))?;
            let values: Vec<f64> = gltf_buffers::f64s_le(bytes).collect();
            return values
                .chunks_exact(16)
                .enumerate()
                .map(|(k, m)| {
                    let m = DMat4::from_cols_slice(m);
                    if !m.is_finite() {
                        return Err(self
                            .cx
                            .invalid(&path, format!("placement {k} is not finite")));
                    }
                    Ok(*world * m)
                })
                .collect();
        }
        let path = format!("nodes[{i}].extensions.EXT_mesh_gpu_instancing.attributes");
        let attr = |key: &str| -> Result<Option<Vec<glam::DVec4>>, LoadError> {
            let Some(a) = ext["attributes"].get(key) else {
                return Ok(None);
            };
            let k = a.as_u64().ok_or_else(|| {
                self.cx
                    .invalid(format!("{path}.{key}"), "expected an accessor index")
            })?;
            let acc = self
                .doc_accessor(k as usize)
                .ok_or_else(|| self.cx.invalid(format!("{path}.{key}"), "no such accessor"))?;
            let width = if key == "ROTATION" { 4 } else { 3 };
            gltf_buffers::read_vec_n(&acc, width, &self.buffers, &self.cx).map(Some)
        };
        let t = attr("TRANSLATION")?;
        let r = attr("ROTATION")?;
        let s = attr("SCALE")?;
        let counts: Vec<usize> = [&t, &r, &s]
            .iter()
            .filter_map(|v| v.as_ref().map(|v| v.len()))
            .collect();
        let Some(&n) = counts.first() else {
            return Err(self
                .cx
                .invalid(path, "names no TRANSLATION, ROTATION or SCALE"));
        };
        if counts.iter().any(|&c| c != n) {
            return Err(self
                .cx
                .invalid(path, format!("attributes of different counts: {counts:?}")));
        }
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let tk = t.as_ref().map_or(DVec3::ZERO, |v| v[k].truncate());
            let sk = s.as_ref().map_or(DVec3::ONE, |v| v[k].truncate());
            let rk = match &r {
                None => DQuat::IDENTITY,
                Some(v) => {
                    let q = DQuat::from_vec4(v[k]);
                    if !(q.length() > 0.0) {
                        return Err(self.cx.invalid(
                            format!("{path}.ROTATION"),
                            format!("element {k} is not a non-zero quaternion"),
                        ));
                    }
                    q.normalize()
                }
            };
            out.push(*world * DMat4::from_scale_rotation_translation(sk, rk, tk));
        }
        Ok(out)
    }

    /// Node `i`'s `EXT_mesh_gpu_instancing` object, if it has one.
    fn gpu_instancing(&self, i: usize) -> Option<&Value> {
        self.raw["nodes"][i]["extensions"]
            .get("EXT_mesh_gpu_instancing")
            .filter(|v| v.is_object())
    }

    /// Accessor `k` of the document.
    fn doc_accessor(&self, k: usize) -> Option<gltf::Accessor<'_>> {
        self.doc.accessors().nth(k)
    }

    /// A node's local matrix in f64: `matrix`, or `T·R·S` (each as animated
    /// at the time loaded, if it is).
    fn local_transform(&self, i: usize) -> Result<DMat4, LoadError> {
        let pose = self.poses.get(&i).copied().unwrap_or_default();
        let n = &self.raw["nodes"][i];
        if let Some(m) = n.get("matrix") {
            let a = f64s::<16>(m).ok_or_else(|| {
                self.cx
                    .invalid(format!("nodes[{i}].matrix"), "expected 16 numbers")
            })?;
            // glTF requires a TRS matrix: its last row is 0 0 0 1. Any other
            // row is projective, and would turn weights to zero or below.
            if [a[3], a[7], a[11], a[15]] != [0.0, 0.0, 0.0, 1.0] {
                return Err(self.cx.invalid(
                    format!("nodes[{i}].matrix"),
                    format!(
                        "not an affine transform: its last row (elements 3, 7, 11, 15) is \
                         [{}, {}, {}, {}], glTF requires [0, 0, 0, 1]",
                        a[3], a[7], a[11], a[15]
                    ),
                ));
            }
            return Ok(DMat4::from_cols_array(&a));
        }
        let vec3 = |key: &str, default: DVec3| -> Result<DVec3, LoadError> {
            match n.get(key) {
                None => Ok(default),
                Some(v) => f64s::<3>(v).map(DVec3::from_array).ok_or_else(|| {
                    self.cx
                        .invalid(format!("nodes[{i}].{key}"), "expected 3 numbers")
                }),
            }
        };
        let t = vec3("translation", DVec3::ZERO)?;
        let s = vec3("scale", DVec3::ONE)?;
        let t = pose.translation.unwrap_or(t);
        let s = pose.scale.unwrap_or(s);
        let r = match (pose.rotation, n.get("rotation")) {
            (Some(q), _) => q,
            (None, None) => DQuat::IDENTITY,
            (None, Some(v)) => {
                let q = f64s::<4>(v)
                    .map(DQuat::from_array)
                    .filter(|q| q.length() > 0.0)
                    .ok_or_else(|| {
                        self.cx.invalid(
                            format!("nodes[{i}].rotation"),
                            "expected a non-zero quaternion [x, y, z, w]",
                        )
                    })?;
                // glTF requires unit quaternions; tolerate rounding in writers.
                q.normalize()
            }
        };
        Ok(DMat4::from_scale_rotation_translation(s, r, t))
    }

    /// Node `node`'s camera and light, and with `mesh` its mesh, placed by
    /// `world`.
    fn visit(&mut self, node: &gltf::Node, world: &DMat4, mesh: bool) -> Result<(), LoadError> {
        let i = node.index();
        if let Some(cam) = node.camera() {
            let mut c = self.camera(i, cam.index(), world)?;
            c.name = node
                .name()
                .filter(|s| !s.is_empty())
                .or(cam.name())
                .unwrap_or("")
                .to_string();
            let scene = &mut self.builder.scene;
            if scene.camera.is_none() {
                scene.camera = Some(c.clone());
            }
            scene.cameras.push(c);
        }
        if let Some(light) = node.light() {
            let l = self.light(i, light.index(), light.kind(), world)?;
            self.builder.scene.lights.push(l);
        }
        if let (true, Some(m)) = (mesh, node.mesh()) {
            let name = node_name(node, &m);
            for prim in m.primitives() {
                let path = format!("meshes[{}].primitives[{}]", m.index(), prim.index());
                let material = prim.material().index().map_or(0, |k| k + 1);
                let extras = &self.raw["meshes"][m.index()]["primitives"][prim.index()]["extras"];
                let views = gltf_buffers::Views::new(&self.raw["bufferViews"], &self.buffers);
                let surfaces = gltf_extras::parse(extras, &format!("{path}.extras"), &views)
                    .map_err(|(p, kind)| self.cx.err(p, kind))?;
                match surfaces {
                    Some(list) => {
                        for (s, spath, texcoord) in list {
                            let first = self.builder.scene.patches.len();
                            self.add_surfaces(s, &spath, world, material, &name, texcoord)?;
                            self.check_surfaces(i, first, &spath)?;
                        }
                    }
                    None => self.add_mesh(&prim, &path, world, material, &name)?,
                }
            }
        }
        Ok(())
    }

    /// The plain triangle primitives of `mesh` (those without exact
    /// surfaces), placed by `world`.
    fn mesh_triangles(
        &mut self,
        node: &gltf::Node,
        mesh: &gltf::Mesh,
        world: &DMat4,
    ) -> Result<(), LoadError> {
        let name = node_name(node, mesh);
        for prim in mesh.primitives() {
            if !self.raw["meshes"][mesh.index()]["primitives"][prim.index()]["extras"]["patchtrace"]
                .is_null()
            {
                continue;
            }
            let path = format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
            let material = prim.material().index().map_or(0, |k| k + 1);
            self.add_mesh(&prim, &path, world, material, &name)?;
        }
        Ok(())
    }

    fn add_surfaces(
        &mut self,
        s: ExtraSurface,
        path: &str,
        world: &DMat4,
        material: usize,
        name: &str,
        texcoord: DAffine2,
    ) -> Result<(), LoadError> {
        for d in &self.surface_data(s, path)? {
            self.builder
                .add_surface(d, world, material, name)
                .map_err(|e| self.cx.err(path, LoadErrorKind::Surface(e)))?;
            set_texcoord(&mut self.builder.scene.surfaces, texcoord);
        }
        Ok(())
    }

    /// The surfaces of an `extras.patchtrace.surfaces` entry: itself, or
    /// its patch file's (read once per file).
    fn surface_data(&mut self, s: ExtraSurface, path: &str) -> Result<Vec<SurfaceData>, LoadError> {
        Ok(match s {
            ExtraSurface::Inline(d) => vec![d],
            ExtraSurface::File(uri) => {
                let upath = format!("{path}.uri");
                let file = self.cx.resolve(&upath, &uri)?;
                if !self.bpt_cache.contains_key(&file) {
                    let surfaces = bpt::read_bpt(&file)
                        .map_err(|e| self.cx.err(&upath, LoadErrorKind::Referenced(Box::new(e))))?;
                    self.bpt_cache.insert(file.clone(), surfaces);
                }
                self.bpt_cache.get(&file).cloned().unwrap_or_default()
            }
        })
    }

    fn add_mesh(
        &mut self,
        prim: &gltf::Primitive,
        path: &str,
        world: &DMat4,
        material: usize,
        name: &str,
    ) -> Result<(), LoadError> {
        let mode = prim.mode();
        if matches!(
            mode,
            Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip
        ) {
            return Ok(());
        }
        let pos = prim.get(&gltf::Semantic::Positions).ok_or_else(|| {
            self.cx
                .invalid(format!("{path}.attributes"), "no POSITION attribute")
        })?;
        let positions = gltf_buffers::read_vec3(&pos, &self.buffers, &self.cx)?;
        let normals = match prim.get(&gltf::Semantic::Normals) {
            Some(acc) => {
                let n = gltf_buffers::read_vec3(&acc, &self.buffers, &self.cx)?;
                if n.len() != positions.len() {
                    return Err(self.cx.invalid(
                        format!("{path}.attributes.NORMAL"),
                        format!("{} normals for {} positions", n.len(), positions.len()),
                    ));
                }
                Some(n)
            }
            None => None,
        };
        let (texcoords, tangents) = self.texturing_attributes(prim, path, positions.len())?;
        let indices: Vec<u32> = match prim.indices() {
            Some(acc) => gltf_buffers::read_indices(&acc, &self.buffers, &self.cx)?,
            None => {
                let n = u32::try_from(positions.len())
                    .map_err(|_| self.cx.invalid(path, "too many vertices"))?;
                (0..n).collect()
            }
        };
        if let Some(k) = indices.iter().position(|&i| i as usize >= positions.len()) {
            return Err(self.cx.invalid(
                format!("{path}.indices"),
                format!(
                    "index {} at position {k} is out of range ({} vertices)",
                    indices[k],
                    positions.len()
                ),
            ));
        }
        let mut triangles = assemble(mode, &indices).map_err(|what| self.cx.invalid(path, what))?;
        // A mirroring transform turns counter-clockwise into clockwise.
        let lin = DMat3::from_mat4(*world);
        if lin.determinant() < 0.0 {
            for t in &mut triangles {
                t.swap(1, 2);
            }
        }
        if triangles.is_empty() {
            return Ok(());
        }
        let positions: Vec<DVec3> = positions
            .iter()
            .map(|&p| world.transform_point3(p))
            .collect();
        // Every vertex, used by a triangle or not: the scene's bounds hold
        // them all.
        if let Some(k) = positions.iter().position(|&p| !range::point_in_range(p)) {
            let p = positions[k];
            let what = if p.is_finite() {
                range::beyond_message(&format!("vertex {k}"), p.abs().max_element())
            } else {
                format!("vertex {k} is not finite in world space ({p})")
            };
            return Err(self.cx.invalid(format!("{path}.attributes.POSITION"), what));
        }
        // Normals by the inverse transpose; a singular transform has none.
        let nm = lin.inverse().transpose();
        let normals = normals
            .filter(|_| nm.is_finite())
            .map(|ns| ns.iter().map(|&n| (nm * n).normalize_or_zero()).collect());
        // Tangents by the transform itself; a mirror flips the bitangent.
        let sign = lin.determinant().signum();
        let tangents = tangents.map(|ts| {
            ts.iter()
                .map(|t| {
                    let xyz = (lin * t.truncate()).normalize_or_zero();
                    xyz.extend(if t.w < 0.0 { -sign } else { sign })
                })
                .collect()
        });
        self.builder.scene.meshes.push(TriangleMesh {
            name: name.to_string(),
            positions,
            normals,
            texcoords,
            tangents,
            triangles,
            material,
        });
        Ok(())
    }

    /// A primitive's `TEXCOORD_0` and `TANGENT` (object space), each one per
    /// position when present.
    fn texturing_attributes(
        &self,
        prim: &gltf::Primitive,
        path: &str,
        n: usize,
    ) -> Result<MeshTexturing, LoadError> {
        let count = |what: &str, len: usize| {
            if len == n {
                Ok(())
            } else {
                Err(self.cx.invalid(
                    format!("{path}.attributes.{what}"),
                    format!("{len} elements for {n} positions"),
                ))
            }
        };
        let texcoords = match prim.get(&gltf::Semantic::TexCoords(0)) {
            Some(acc) => {
                let t = gltf_buffers::read_texcoords(&acc, &self.buffers, &self.cx)?;
                count("TEXCOORD_0", t.len())?;
                Some(t)
            }
            None => None,
        };
        let tangents = match prim.get(&gltf::Semantic::Tangents) {
            Some(acc) => {
                let t = gltf_buffers::read_vec_n(&acc, 4, &self.buffers, &self.cx)?;
                count("TANGENT", t.len())?;
                Some(t)
            }
            None => None,
        };
        Ok((texcoords, tangents))
    }

    /// Camera `cam` as node `node` (world transform `world`) places it.
    fn camera(&self, node: usize, cam: usize, world: &DMat4) -> Result<Camera, LoadError> {
        let c = &self.raw["cameras"][cam];
        let (projection, aspect) = if c["type"].as_str() == Some("orthographic") {
            let o = &c["orthographic"];
            let path = format!("cameras[{cam}].orthographic");
            let mag = |key: &str| -> Result<f64, LoadError> {
                o[key]
                    .as_f64()
                    .filter(|m| *m > 0.0 && m.is_finite())
                    .ok_or_else(|| {
                        self.cx.invalid(
                            format!("{path}.{key}"),
                            "must be a number > 0 (half the view's width or height)",
                        )
                    })
            };
            let (xmag, ymag) = (mag("xmag")?, mag("ymag")?);
            if !(ymag <= range::MAX_COORDINATE && xmag <= range::MAX_COORDINATE) {
                return Err(self
                    .cx
                    .invalid(path, range::beyond_message("the view", xmag.max(ymag))));
            }
            (
                Projection::Orthographic { half_height: ymag },
                Some(xmag / ymag).filter(|a| a.is_finite() && *a > 0.0),
            )
        } else {
            let p = &c["perspective"];
            let path = format!("cameras[{cam}].perspective");
            let yfov = p["yfov"].as_f64().unwrap_or(f64::NAN);
            if !(yfov > 0.0 && yfov < std::f64::consts::PI) {
                return Err(self
                    .cx
                    .invalid(format!("{path}.yfov"), "must be in (0, π) radians"));
            }
            let aspect = p["aspectRatio"].as_f64();
            if aspect.is_some_and(|a| !(a > 0.0 && a.is_finite())) {
                return Err(self
                    .cx
                    .invalid(format!("{path}.aspectRatio"), "must be > 0"));
            }
            (Projection::Perspective { yfov }, aspect)
        };
        let position = world.transform_point3(DVec3::ZERO);
        let forward = world.transform_vector3(-DVec3::Z).normalize_or_zero();
        let up = world.transform_vector3(DVec3::Y);
        let up = (up - up.dot(forward) * forward).normalize_or_zero();
        if forward == DVec3::ZERO || up == DVec3::ZERO || !position.is_finite() {
            return Err(self.cx.invalid(
                format!("nodes[{node}]"),
                "the camera's transform is degenerate",
            ));
        }
        if !range::point_in_range(position) {
            return Err(self.cx.invalid(
                format!("nodes[{node}]"),
                range::beyond_message("the camera's position", position.abs().max_element()),
            ));
        }
        Ok(Camera {
            position,
            forward,
            up,
            projection,
            aspect,
            name: String::new(),
        })
    }

    /// The surfaces node `node` just added (its patches from `first` on,
    /// from the entry at `path`) must lie within the traced range.
    fn check_surfaces(&self, node: usize, first: usize, path: &str) -> Result<(), LoadError> {
        match self.builder.scene.patches[first..]
            .iter()
            .find_map(|p| range::box_beyond(&p.patch.bounds()))
        {
            Some(v) => Err(self.cx.invalid(
                path,
                range::beyond_message(&format!("placed by nodes[{node}], the surface"), v),
            )),
            None => Ok(()),
        }
    }

    /// Instanced object `o` placed by node `node` at `to_world` must lie
    /// within the traced range.
    fn check_placed(&self, node: usize, o: usize, to_world: &DMat4) -> Result<(), LoadError> {
        let object = &self.builder.scene.instanced[o];
        let placed = match affine(to_world) {
            Some(a) => self.object_bounds[o].transformed(&a),
            // Refused by the caller, with its own message.
            None => return Ok(()),
        };
        match range::box_beyond(&placed) {
            Some(v) => Err(self.cx.invalid(
                format!("nodes[{node}]"),
                range::beyond_message(&format!("mesh {:?} placed here", object.name), v),
            )),
            None => Ok(()),
        }
    }

    fn light(
        &self,
        node: usize,
        index: usize,
        kind: gltf::khr_lights_punctual::Kind,
        world: &DMat4,
    ) -> Result<Light, LoadError> {
        use gltf::khr_lights_punctual::Kind;
        let l = &self.raw["extensions"]["KHR_lights_punctual"]["lights"][index];
        let position = world.transform_point3(DVec3::ZERO);
        let direction = world.transform_vector3(-DVec3::Z).normalize_or_zero();
        if direction == DVec3::ZERO || !position.is_finite() {
            return Err(self.cx.invalid(
                format!("nodes[{node}]"),
                "the light's transform is degenerate",
            ));
        }
        if !range::point_in_range(position) {
            return Err(self.cx.invalid(
                format!("nodes[{node}]"),
                range::beyond_message("the light's position", position.abs().max_element()),
            ));
        }
        let (position, direction) = (position.to_array(), direction.to_array());
        let kind = match kind {
            Kind::Point => LightKind::Point { position },
            Kind::Directional => LightKind::Directional { direction },
            Kind::Spot { .. } => LightKind::Spot {
                position,
                direction,
                inner_cone: l["spot"]["innerConeAngle"].as_f64().unwrap_or(0.0),
                outer_cone: l["spot"]["outerConeAngle"]
                    .as_f64()
                    .unwrap_or(std::f64::consts::FRAC_PI_4),
            },
        };
        Ok(Light {
            name: l["name"].as_str().unwrap_or("").to_string(),
            kind,
            color: f64s::<3>(&l["color"]).map_or(DVec3::ONE, DVec3::from_array),
            intensity: l["intensity"].as_f64().unwrap_or(1.0),
        })
    }
}

/// A primitive's texture coordinates and tangents, when it has them.
type MeshTexturing = (Option<Vec<glam::DVec2>>, Option<Vec<glam::DVec4>>);

/// Give the surface just pushed its texture mapping.
fn set_texcoord(surfaces: &mut [super::SurfaceInfo], texcoord: DAffine2) {
    if let Some(s) = surfaces.last_mut() {
        s.texcoord = texcoord;
    }
}

/// The name a node gives its mesh's surfaces: its own, else the mesh's.
fn node_name(node: &gltf::Node, mesh: &gltf::Mesh) -> String {
    node.name()
        .filter(|s| !s.is_empty())
        .or(mesh.name())
        .unwrap_or("")
        .to_string()
}

/// `m` as an invertible affine map (its last row `0 0 0 1`), if it is one.
fn affine(m: &DMat4) -> Option<DAffine3> {
    let row = m.row(3);
    let a = DAffine3::from_mat4(*m);
    (row == glam::DVec4::W && a.is_finite() && a.matrix3.determinant().abs() > 0.0).then_some(a)
}

/// Triangles from a primitive's vertex indices in its mode.
fn assemble(mode: Mode, idx: &[u32]) -> Result<Vec<[u32; 3]>, String> {
    Ok(match mode {
        Mode::Triangles => {
            if idx.len() % 3 != 0 {
                return Err(format!(
                    "{} indices is not a multiple of 3 (TRIANGLES)",
                    idx.len()
                ));
            }
            idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
        }
        // Every other strip triangle is flipped to keep a consistent winding.
        Mode::TriangleStrip => (0..idx.len().saturating_sub(2))
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i], idx[i + 1], idx[i + 2]]
                } else {
                    [idx[i + 1], idx[i], idx[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..idx.len().saturating_sub(1))
            .map(|i| [idx[0], idx[i], idx[i + 1]])
            .collect(),
        _ => Vec::new(),
    })
}

/// Material `k` of the document, with the glTF defaults for absent values.
fn material(raw: &Value, k: usize) -> Material {
    let m = &raw["materials"][k];
    let pbr = &m["pbrMetallicRoughness"];
    let ext = &m["extensions"];
    let num = |v: &Value, default: f64| v.as_f64().unwrap_or(default);
    let base = f64s::<4>(&pbr["baseColorFactor"]).unwrap_or([1.0; 4]);
    Material {
        name: m["name"].as_str().unwrap_or("").to_string(),
        base_color: DVec3::new(base[0], base[1], base[2]),
        metallic: num(&pbr["metallicFactor"], 1.0),
        roughness: num(&pbr["roughnessFactor"], 1.0),
        transmission: num(
            &ext["KHR_materials_transmission"]["transmissionFactor"],
            0.0,
        ),
        ior: num(&ext["KHR_materials_ior"]["ior"], 1.5),
        thickness: num(&ext["KHR_materials_volume"]["thicknessFactor"], 0.0),
        // Emission and textures: `gltf_textures`.
        ..Material::default()
    }
}

/// A JSON array of exactly `N` finite numbers.
fn f64s<const N: usize>(v: &Value) -> Option<[f64; N]> {
    let a = v.as_array().filter(|a| a.len() == N)?;
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x.as_f64().filter(|x| x.is_finite())?;
    }
    Some(out)
}
