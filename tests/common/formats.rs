//! Builders of small scene files for the format tests (`tests/formats/`):
//! patch-file (.bpt) text, glTF documents with patchtrace extras, and sample
//! scenes full of awkward numbers for the writers' round trips.
#![allow(dead_code)]

use glam::{DMat4, DQuat, DVec3};
use patchtrace::scene::{load_scene, LoadError, LoadOptions, Scene};
use patchtrace_model::{
    CameraData, LightData, LightKind, MaterialData, MeshData, NurbsData, ObjectData, PatchData,
    SceneData, SurfaceData, IDENTITY,
};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------------------
// Files
// ---------------------------------------------------------------------------

/// A fresh empty directory for one test.
pub fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("patchtrace-formats-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write `v` as pretty JSON to `dir/name`; returns the path.
pub fn write_json(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_vec_pretty(v).unwrap()).unwrap();
    p
}

/// Load a scene with the default options (no files outside its folder).
pub fn load(p: &Path) -> Result<Scene, LoadError> {
    load_scene(p, &LoadOptions::default())
}

// ---------------------------------------------------------------------------
// Patch files (.bpt)
// ---------------------------------------------------------------------------

/// A bilinear patch record, optionally edited.
pub fn bilinear_lines() -> Vec<String> {
    ["1 1", "0 0 0", "1 0 0", "0 1 0", "1 1 0"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// A patch file of one bilinear patch (the count line, then the record),
/// its lines edited by `edit` first.
pub fn one_patch_file(edit: impl FnOnce(&mut Vec<String>)) -> String {
    let mut l = vec!["1".to_string()];
    l.extend(bilinear_lines());
    edit(&mut l);
    l.join("\n") + "\n"
}

/// A NURBS record: degree (1, 2), 3 × 3 points, one interior u knot.
pub fn nurbs_file(edit: impl FnOnce(&mut Vec<String>)) -> String {
    let mut l = vec![
        "1".to_string(),
        "nurbs 1 2 3 3".into(),
        "0 0 0.5 1 1".into(),
        "0 0 0 1 1 1".into(),
    ];
    for j in 0..3 {
        for i in 0..3 {
            l.push(format!("{i} {j} {} 1", (i * j) as f64 * 0.1));
        }
    }
    edit(&mut l);
    l.join("\n") + "\n"
}

/// The unit square in the plane `z`, as a bilinear Bézier surface.
pub fn bezier_square(z: f64) -> SurfaceData {
    SurfaceData::Bezier(PatchData {
        degree: (1, 1),
        points: vec![
            [0.0, 0.0, z, 1.0],
            [1.0, 0.0, z, 1.0],
            [0.0, 1.0, z, 1.0],
            [1.0, 1.0, z, 1.0],
        ],
        trim: Vec::new(),
    })
}

// ---------------------------------------------------------------------------
// glTF documents
// ---------------------------------------------------------------------------

/// A one-triangle buffer (3 f32 positions, then 3 u16 indices) as a data URI.
pub fn triangle_buffer() -> (Value, Vec<Value>, Vec<Value>) {
    let mut bytes = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    for n in [[0.0f32, 0.0, 1.0]; 3] {
        for c in n {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2] {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    use base64::Engine as _;
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bytes)
    );
    let buffer = json!({"byteLength": bytes.len(), "uri": uri});
    let views = vec![
        json!({"buffer": 0, "byteOffset": 0, "byteLength": 36}),
        json!({"buffer": 0, "byteOffset": 36, "byteLength": 36}),
        json!({"buffer": 0, "byteOffset": 72, "byteLength": 6}),
    ];
    let accessors = vec![
        json!({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
               "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 0.0]}),
        json!({"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"}),
        json!({"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}),
    ];
    (buffer, views, accessors)
}

/// A document whose one node has a mesh with one primitive per entry of
/// `extras` (`Value::Null`: an ordinary triangle, no extras).
pub fn doc_with_primitives(extras: &[Value]) -> Value {
    let (buffer, views, accessors) = triangle_buffer();
    let primitives: Vec<Value> = extras
        .iter()
        .map(|e| {
            let mut p = json!({"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2});
            if !e.is_null() {
                p["extras"] = e.clone();
            }
            p
        })
        .collect();
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "thing", "mesh": 0}],
        "meshes": [{"primitives": primitives}],
        "buffers": [buffer],
        "bufferViews": views,
        "accessors": accessors,
    })
}

/// A weighted bilinear Bézier surface as it appears in the extras.
pub fn bilinear_json() -> Value {
    json!({"type": "bezier", "degree": [1, 1],
           "points": [[0, 0, 0], [1, 0, 0, 1], [0, 1, 0], [1, 1, 0.5, 2]]})
}

/// A NURBS surface in the extras: degree (1, 2), 3 × 3 points, weights ≠ 1.
pub fn nurbs_json() -> Value {
    let mut points = Vec::new();
    for j in 0..3 {
        for i in 0..3 {
            points.push(json!([i, j, 0.1 * (i * j) as f64, 1.0 + 0.25 * i as f64]));
        }
    }
    json!({"type": "nurbs", "degree": [1, 2], "count": [3, 3],
           "knots_u": [0, 0, 0.5, 1, 1], "knots_v": [0, 0, 0, 2, 2, 2], "points": points})
}

/// The `patchtrace` extras object holding `surfaces`.
pub fn patchtrace(surfaces: Value) -> Value {
    json!({"patchtrace": {"version": 1, "surfaces": surfaces}})
}

pub const P0: &str = "meshes[0].primitives[0].extras.patchtrace";

/// A document with one primitive whose single surface is `s`.
pub fn doc_with_surface(s: Value) -> Value {
    doc_with_primitives(&[patchtrace(json!([s]))])
}

/// A document with one primitive whose surfaces are the array `list`.
pub fn doc_with_surface_list(list: Value) -> Value {
    doc_with_primitives(&[patchtrace(list)])
}

// ---------------------------------------------------------------------------
// Sample scenes for the writers
// ---------------------------------------------------------------------------

/// Awkward numbers: thirds, tiny, huge, negative zero.
pub fn awkward_surfaces() -> Vec<SurfaceData> {
    let mut points = Vec::new();
    for j in 0..3 {
        for i in 0..4 {
            let x = (i as f64) / 3.0;
            let y = (j as f64) * 1e-300 - 0.0;
            let z = if (i + j) % 2 == 0 {
                -0.0
            } else {
                12345678.901234567 * (i + j) as f64
            };
            let w = 1.0 + (i * j) as f64 / 7.0;
            points.push([x, y, z, w]);
        }
    }
    let bezier = SurfaceData::Bezier(PatchData {
        degree: (3, 2),
        points: points.clone(),
        trim: Vec::new(),
    });
    let polynomial = bezier_square(0.1 + 0.2);
    let nurbs = SurfaceData::Nurbs(NurbsData {
        degree: (2, 1),
        count: (4, 3),
        knots_u: vec![0.0, 0.0, 0.0, 1.0 / 3.0, 1.0, 1.0, 1.0],
        knots_v: vec![-1.5, -1.5, 0.1, 2.0, 2.0],
        points,
        trim: Vec::new(),
    });
    vec![bezier, polynomial, nurbs]
}

/// A column-major transform: non-uniform scale, two rotations, a translation.
pub fn rot_scale_translate() -> [f64; 16] {
    let m = DMat4::from_scale_rotation_translation(
        DVec3::new(0.5, 2.0, 1.25),
        DQuat::from_rotation_y(0.3) * DQuat::from_rotation_x(-1.1),
        DVec3::new(1.0 / 3.0, -2.0, 7.5),
    );
    m.to_cols_array()
}

/// A scene of every kind of content the writers handle: Bézier and NURBS
/// objects (one transformed), a mesh, three materials, a camera and three lights.
pub fn sample_scene() -> SceneData {
    SceneData {
        objects: vec![
            ObjectData {
                name: "awkward".into(),
                surfaces: awkward_surfaces(),
                material: 1,
                transform: rot_scale_translate(),
                instances: Vec::new(),
            },
            ObjectData {
                name: "plain".into(),
                surfaces: vec![bezier_square(-1.0)],
                material: 0,
                transform: IDENTITY,
                instances: Vec::new(),
            },
        ],
        meshes: vec![MeshData {
            name: "floor".into(),
            positions: vec![
                [-5.0, 0.0, -5.0],
                [5.0, 0.0, -5.0],
                [5.0, 0.0, 5.0],
                [-5.0, 0.0, 5.0],
            ],
            normals: vec![[0.0, 1.0, 0.0]; 4],
            texcoords: Vec::new(),
            triangles: vec![[0, 2, 1], [0, 3, 2]],
            material: 2,
        }],
        materials: vec![
            MaterialData::diffuse("plastic", [0.1, 0.2, 0.3], 0.45),
            MaterialData::glass("glass", 1.33),
            MaterialData::mirror("mirror", [0.9, 0.8, 0.7]),
        ],
        camera: Some(CameraData {
            eye: [3.0, 2.0, 6.0],
            target: [0.0, 0.5, 0.0],
            up: [0.0, 1.0, 0.0],
            yfov: 0.6,
            aspect: 1.5,
        }),
        lights: vec![
            LightData {
                name: "p".into(),
                kind: LightKind::Point {
                    position: [1.0, 4.0, 2.0],
                },
                color: [1.0, 0.9, 0.8],
                intensity: 20.0,
            },
            LightData {
                name: "d".into(),
                kind: LightKind::Directional {
                    direction: [0.0, -1.0, -1.0],
                },
                color: [1.0; 3],
                intensity: 2.0,
            },
            LightData {
                name: "s".into(),
                kind: LightKind::Spot {
                    position: [0.0, 3.0, 0.0],
                    direction: [0.0, -1.0, 0.0],
                    inner_cone: 0.2,
                    outer_cone: 0.4,
                },
                color: [0.5; 3],
                intensity: 9.0,
            },
        ],
    }
}

// ---------------------------------------------------------------------------
// The Khronos glTF validator and GLB files
// ---------------------------------------------------------------------------

/// The Khronos glTF-Validator's report on `files` (`.ci/validate-gltf.mjs`),
/// after asserting that it ran and found no error; `None` when node or the
/// validator is missing and `PATCHTRACE_REQUIRE_GLTF_VALIDATOR` is unset
/// (with it set, a missing validator fails the test).
pub fn khronos_validator_report(files: &[&Path]) -> Option<String> {
    let out = std::process::Command::new("node")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join(".ci/validate-gltf.mjs"))
        .args(files)
        .output();
    let required = std::env::var_os("PATCHTRACE_REQUIRE_GLTF_VALIDATOR").is_some();
    let out = match out {
        Ok(o) => o,
        Err(e) => {
            assert!(!required, "node is not available: {e}");
            eprintln!("skipped: node is not available ({e})");
            return None;
        }
    };
    let report =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(3) {
        assert!(!required, "{report}");
        eprintln!("skipped: {report}");
        return None;
    }
    assert!(out.status.success(), "{report}");
    Some(report)
}

/// The JSON and the BIN chunk of a GLB file, parsed here independently of
/// the library's reader.
pub fn glb_chunks(bytes: &[u8]) -> (Value, Vec<u8>) {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!(word(8), bytes.len());
    let json_len = word(12);
    assert_eq!(&bytes[16..20], b"JSON");
    let json = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let at = 20 + json_len;
    if at == bytes.len() {
        return (json, Vec::new());
    }
    let bin_len = word(at);
    assert_eq!(&bytes[at + 4..at + 8], b"BIN\0");
    (json, bytes[at + 8..at + 8 + bin_len].to_vec())
}

/// The bytes of buffer view `view` of a GLB document (buffer 0, the BIN
/// chunk), asserting the view is 8-byte aligned and has no stride.
pub fn glb_view<'a>(json: &Value, bin: &'a [u8], view: &Value) -> &'a [u8] {
    let v = &json["bufferViews"][view.as_u64().unwrap() as usize];
    assert_eq!(v["buffer"], 0);
    assert!(v.get("byteStride").is_none());
    let offset = v["byteOffset"].as_u64().unwrap_or(0) as usize;
    assert_eq!(offset % 8, 0, "f64 data 8-byte aligned");
    &bin[offset..offset + v["byteLength"].as_u64().unwrap() as usize]
}

/// Little-endian f64s, decoded here.
pub fn le_f64s(bytes: &[u8]) -> Vec<f64> {
    assert_eq!(bytes.len() % 8, 0);
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// A GLB file of `json` and the BIN chunk `bin`, assembled here.
pub fn glb_bytes(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut text = serde_json::to_vec(json).unwrap();
    while text.len() % 4 != 0 {
        text.push(b' ');
    }
    let mut glb = Vec::new();
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&((28 + text.len() + bin.len()) as u32).to_le_bytes());
    glb.extend_from_slice(&(text.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&text);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(bin);
    glb
}

/// The pieces of `surfaces`, built here from the data (object space).
pub fn pieces(surfaces: &[SurfaceData]) -> Vec<patchtrace::surface::RationalBezierPatch> {
    surfaces
        .iter()
        .flat_map(|s| match s {
            SurfaceData::Bezier(b) => {
                vec![patchtrace::surface::RationalBezierPatch::from_euclidean(
                    b.degree.0, b.degree.1, &b.points,
                )
                .unwrap()]
            }
            SurfaceData::Nurbs(n) => patchtrace::surface::NurbsSurface::from_euclidean(
                n.degree,
                n.count,
                n.knots_u.clone(),
                n.knots_v.clone(),
                &n.points,
            )
            .unwrap()
            .to_bezier()
            .into_iter()
            .map(|p| p.patch)
            .collect(),
        })
        .collect()
}

/// The first fenced block of `docs/formats.md` with info string `lang` whose
/// text contains `needle`.
pub fn doc_block(lang: &str, needle: &str) -> String {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/formats.md"))
            .unwrap();
    let fence = format!("```{lang}\n");
    doc.split(&fence)
        .skip(1)
        .map(|rest| rest.split("```").next().unwrap().to_string())
        .find(|b| b.contains(needle))
        .unwrap_or_else(|| panic!("no {lang} block with {needle:?} in docs/formats.md"))
}
