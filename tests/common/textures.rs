//! Textured test scenes: a glTF with an exact unit square and a mesh quad
//! beside it, both in the plane z = 0 facing +z, written to a temporary
//! folder with the materials and images a test gives, and the means to look
//! at them head-on with rays of one's own.
#![allow(dead_code)]

use glam::{DVec2, DVec3};
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::render::{Background, CameraSample, ThreadState, Whitted};
use patchtrace::scene::{load_scene, Camera, Light, LightKind, LoadError, LoadOptions, Scene};
use serde_json::{json, Value};
use std::path::PathBuf;

/// The sRGB decoding of an 8-bit code, as IEC 61966-2-1 defines it (written
/// here, not taken from the renderer).
pub fn srgb(code: u8) -> f64 {
    let c = code as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A PNG data URI of an RGB image, rows from the top.
pub fn png_uri(width: u32, height: u32, pixels: &[[u8; 3]]) -> String {
    use base64::Engine as _;
    let png = patchtrace_converters::generate::png_rgb8(width, height, pixels);
    format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(png)
    )
}

/// Where the pieces are: the exact square `[0, 1]²` (u = x, v = y) and the
/// mesh quad `[2, 3] × [0, 1]`.
pub const MESH_X: f64 = 2.0;

/// A glTF document of the square (material 0, exact, with `extras` entry
/// `surface_extras` merged in) and the mesh quad (material 1, its corners'
/// TEXCOORD_0 `mesh_st` in the order (2,0), (3,0), (3,1), (2,1), and
/// TANGENTs if given), with `materials`, `textures`, `images` and
/// `samplers` as given.
pub fn document(
    materials: Value,
    textures: Value,
    images: Value,
    samplers: Value,
    surface_extras: Value,
    mesh_st: [[f32; 2]; 4],
    tangents: Option<[f32; 4]>,
) -> Value {
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut push = |bytes: Vec<u8>,
                    count: usize,
                    ty: &str,
                    comp: u32,
                    minmax: Option<(Value, Value)>| {
        let offset = bin.len();
        bin.extend(&bytes);
        views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}));
        let mut a = json!({"bufferView": views.len() - 1, "componentType": comp, "count": count, "type": ty});
        if let Some((lo, hi)) = minmax {
            a["min"] = lo;
            a["max"] = hi;
        }
        accessors.push(a);
        accessors.len() - 1
    };
    let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let x0 = MESH_X as f32;
    let quad = [
        x0,
        0.0,
        0.0,
        x0 + 1.0,
        0.0,
        0.0,
        x0 + 1.0,
        1.0,
        0.0,
        x0,
        1.0,
        0.0,
    ];
    let pos = push(
        f32s(&quad),
        4,
        "VEC3",
        5126,
        Some((json!([x0, 0.0, 0.0]), json!([x0 + 1.0, 1.0, 0.0]))),
    );
    let st: Vec<f32> = mesh_st.iter().flatten().copied().collect();
    let tex = push(f32s(&st), 4, "VEC2", 5126, None);
    let normals = push(f32s(&[0.0, 0.0, 1.0].repeat(4)), 4, "VEC3", 5126, None);
    let tangent = tangents.map(|t| push(f32s(&t.repeat(4)), 4, "VEC4", 5126, None));
    let idx: Vec<u8> = [0u16, 1, 2, 0, 2, 3, 0]
        .iter()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let indices = push(idx[..12].to_vec(), 6, "SCALAR", 5123, None);
    // The square's fallback triangle (a viewer's preview; not traced).
    let tri = push(
        f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]),
        3,
        "VEC3",
        5126,
        Some((json!([0.0, 0.0, 0.0]), json!([1.0, 1.0, 0.0]))),
    );
    let mut surface = json!({"type": "bezier", "degree": [1, 1],
        "points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]});
    if let Value::Object(extra) = surface_extras {
        for (k, v) in extra {
            surface[k] = v;
        }
    }
    let mut attributes = json!({"POSITION": pos, "TEXCOORD_0": tex, "NORMAL": normals});
    if let Some(t) = tangent {
        attributes["TANGENT"] = json!(t);
    }
    use base64::Engine as _;
    let mut doc = json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0}, {"mesh": 1}],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": tri}, "material": 0,
              "extras": {"patchtrace": {"version": 1, "surfaces": [surface]}}}]},
            {"primitives": [{"attributes": attributes, "indices": indices, "material": 1}]}
        ],
        "materials": materials,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin))}],
    });
    for (key, v) in [
        ("textures", textures),
        ("images", images),
        ("samplers", samplers),
    ] {
        if !v.is_null() {
            doc[key] = v;
        }
    }
    doc
}

/// A fresh temporary folder for test `name`.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("patchtrace-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Write `doc` as `scene.gltf` in `dir` and load it.
pub fn load(dir: &std::path::Path, doc: &Value) -> Result<Scene, LoadError> {
    let path = dir.join("scene.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(doc).unwrap()).unwrap();
    load_scene(&path, &LoadOptions::default())
}

/// An emissive material: black base, the texture's colour emitted.
pub fn emissive_material(texture: usize, extra: Value) -> Value {
    let mut info = json!({"index": texture});
    if let Value::Object(e) = extra {
        for (k, v) in e {
            info[k] = v;
        }
    }
    json!({"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0},
           "emissiveFactor": [1, 1, 1], "emissiveTexture": info})
}

/// Looks at a scene head-on: rays straight down −z onto z = 0, shaded by
/// the Whitted integrator at depth 1 with ambient `ambient` and only a
/// light from behind the plane (so no direct light reaches its front).
pub struct HeadOn<'a> {
    whitted: Whitted<'a>,
    accel: &'a dyn Accelerator,
    state: ThreadState,
    ctx: TraceContext,
}

impl<'a> HeadOn<'a> {
    /// The scene's lights replaced by one shining from behind.
    pub fn prepare(scene: &mut Scene) {
        scene.lights = vec![Light {
            name: "behind".into(),
            kind: LightKind::Directional {
                direction: [0.0, 0.0, 1.0],
            },
            color: DVec3::ONE,
            intensity: 1.0,
        }];
    }

    /// The viewer of `scene` (prepared) through `accel`.
    pub fn new(scene: &Scene, accel: &'a dyn Accelerator, ambient: f64) -> Self {
        let camera = Camera::look_at(
            DVec3::new(0.5, 0.5, 3.0),
            DVec3::new(0.5, 0.5, 0.0),
            DVec3::Y,
            0.5,
        );
        HeadOn {
            whitted: Whitted::new(
                scene,
                &camera,
                accel,
                1,
                ambient,
                Background::constant(DVec3::ZERO),
            ),
            accel,
            state: ThreadState::new(1),
            ctx: TraceContext::default(),
        }
    }

    /// What the ray down onto `(x, y, 0)` sees.
    pub fn at(&mut self, x: f64, y: f64) -> CameraSample {
        let ray = Ray::new(DVec3::new(x, y, 1.0), DVec3::new(0.0, 0.0, -1.0));
        let hit = self.accel.closest_hit(&ray, &mut self.ctx);
        assert!(hit.is_some(), "the ray onto ({x}, {y}) missed");
        self.whitted.camera_sample(&ray, hit, &mut self.state)
    }
}

/// The exact backend of `scene`.
pub fn exact(scene: &Scene) -> ExactAccel {
    ExactAccel::new(scene, ExactOptions::default())
}

/// Points of a grid over the unit square, away from texel boundaries of
/// textures up to `n` texels a side (offset by a quarter of a texel of a
/// `4n` grid).
pub fn probe_points(n: u32) -> Vec<DVec2> {
    let m = 4 * n;
    (0..m)
        .flat_map(|j| {
            (0..m).map(move |i| {
                DVec2::new((i as f64 + 0.37) / m as f64, (j as f64 + 0.61) / m as f64)
            })
        })
        .collect()
}
