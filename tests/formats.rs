//! The file formats: every malformed input gets an error naming the file, the
//! line (patch file) or JSON path (glTF) and what is wrong, never a panic; and
//! what the writers write, the readers read back exactly.

use glam::{DMat4, DQuat, DVec3, DVec4};
use patchtrace::scene::{
    bpt_to_string, gltf_to_bytes, load_scene, parse_bpt, read_bpt, write_bpt, write_gltf,
    LightKind as SceneLight, LoadError, LoadErrorKind, LoadOptions, Location, Scene,
};
use patchtrace::surface::{NurbsSurface, RationalBezierPatch, SurfaceError};
use patchtrace_converters::data::IDENTITY;
use patchtrace_converters::{
    CameraData, LightData, LightKind, MaterialData, MeshData, NurbsData, ObjectData, PatchData,
    SceneData, SurfaceData,
};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

/// A fresh empty directory for one test.
fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("patchtrace-formats-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bpt_error(text: &str) -> LoadError {
    let e = parse_bpt(text, "bad.bpt").expect_err("must fail");
    let msg = e.to_string();
    let Location::Line(line) = e.location else {
        panic!("no line in {msg}")
    };
    assert!(msg.starts_with(&format!("bad.bpt:{line}: ")), "{msg}");
    e
}

fn line_of(e: &LoadError) -> usize {
    match e.location {
        Location::Line(l) => l,
        _ => panic!("{e}"),
    }
}

/// A bilinear patch record, optionally edited.
fn bilinear_lines() -> Vec<String> {
    ["1 1", "0 0 0", "1 0 0", "0 1 0", "1 1 0"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

fn one_patch_file(edit: impl FnOnce(&mut Vec<String>)) -> String {
    let mut l = vec!["1".to_string()];
    l.extend(bilinear_lines());
    edit(&mut l);
    l.join("\n") + "\n"
}

/// A NURBS record: degree (1, 2), 3 × 3 points, one interior u knot.
fn nurbs_file(edit: impl FnOnce(&mut Vec<String>)) -> String {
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

// ---------------------------------------------------------------------------
// Patch files: accepted input
// ---------------------------------------------------------------------------

#[test]
fn bpt_accepts_commas_comments_crlf_blank_lines_and_weights() {
    let text = "# a square\r\n\r\n1\r\n1, 1   # degrees\r\n0,0,0\r\n1 0 0 1\r\n\t0 ,1, 0\r\n1 1 0 2 # weighted\r\n\n";
    let s = parse_bpt(text, "ok.bpt").unwrap();
    assert_eq!(
        s,
        vec![SurfaceData::Bezier(PatchData {
            degree: (1, 1),
            points: vec![
                [0.0, 0.0, 0.0, 1.0],
                [1.0, 0.0, 0.0, 1.0],
                [0.0, 1.0, 0.0, 1.0],
                [1.0, 1.0, 0.0, 2.0]
            ],
        })]
    );
    let n = parse_bpt(&nurbs_file(|_| {}), "ok.bpt").unwrap();
    let SurfaceData::Nurbs(n) = &n[0] else {
        panic!()
    };
    assert_eq!((n.degree, n.count), ((1, 2), (3, 3)));
    assert_eq!(n.knots_u, vec![0.0, 0.0, 0.5, 1.0, 1.0]);
    assert_eq!(n.points[4], [1.0, 1.0, 0.1, 1.0]);
    assert!(parse_bpt("0\n", "empty.bpt").unwrap().is_empty());
}

// ---------------------------------------------------------------------------
// Patch files: malformed input
// ---------------------------------------------------------------------------

#[test]
fn bpt_truncated() {
    let e = bpt_error("1\n3 3\n0 0 0\n");
    assert_eq!(line_of(&e), 4);
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)));
    assert!(
        e.to_string()
            .contains("control point 2 of 16 of surface 1 of 1"),
        "{e}"
    );
    let e = bpt_error("");
    assert_eq!(line_of(&e), 1);
    assert!(e.to_string().contains("the number of surfaces"), "{e}");
    let e = bpt_error("# only a comment\n\n");
    assert_eq!(line_of(&e), 3);
    let e = bpt_error(&nurbs_file(|l| l.truncate(3)));
    assert!(e.to_string().contains("the v knot vector"), "{e}");
}

#[test]
fn bpt_counts_disagreeing_with_content() {
    // Fewer points than declared: the next header is read as a point.
    let mut text = "2\n".to_string() + &bilinear_lines()[..4].join("\n") + "\n";
    text += &bilinear_lines().join("\n");
    let e = bpt_error(&text);
    assert_eq!(line_of(&e), 6);
    assert!(e.to_string().contains("control point 4 of 4"), "{e}");
    assert!(e.to_string().contains("found 2 field(s)"), "{e}");
    // More points than declared, with one surface: trailing data.
    let e = bpt_error(&one_patch_file(|l| l.push("2 2 2".into())));
    assert_eq!((line_of(&e), &e.kind), (7, &LoadErrorKind::TrailingData(1)));
    // More points than declared, with two surfaces: the extra point is not a header.
    let e = bpt_error(&one_patch_file(|l| {
        l[0] = "2".into();
        l.push("2 2 2".into());
        l.extend(bilinear_lines());
    }));
    assert_eq!(line_of(&e), 7);
    assert!(e.to_string().contains("more control points"), "{e}");
    // Trailing garbage.
    let e = bpt_error(&one_patch_file(|l| l.push("garbage".into())));
    assert_eq!((line_of(&e), &e.kind), (7, &LoadErrorKind::TrailingData(1)));
    // More surfaces declared than present.
    let e = bpt_error(&one_patch_file(|l| l[0] = "2".into()));
    assert_eq!(line_of(&e), 7);
    assert!(e.to_string().contains("header of surface 2 of 2"), "{e}");
}

#[test]
fn bpt_non_numeric_tokens() {
    let e = bpt_error(&one_patch_file(|l| l[3] = "1 zero 0".into()));
    assert_eq!(line_of(&e), 4);
    assert!(
        e.to_string().contains("expected a number, found `zero`"),
        "{e}"
    );
    let e = bpt_error(&one_patch_file(|l| l[0] = "one".into()));
    assert_eq!(line_of(&e), 1);
    assert!(e.to_string().contains("non-negative integer"), "{e}");
    for header in ["3.0 3", "-1 3", "a b", "3"] {
        let e = bpt_error(&one_patch_file(|l| l[1] = header.into()));
        assert_eq!(line_of(&e), 2, "{header}");
    }
    let e = bpt_error(&format!("1\n1 1\n0 0 {}\n", "9".repeat(5000) + "x"));
    assert!(e.to_string().len() < 300, "long tokens are shortened: {e}");
    let e = bpt_error(&nurbs_file(|l| l[2] = "0 0 half 1 1".into()));
    assert_eq!(line_of(&e), 3);
    let e = bpt_error(&nurbs_file(|l| l[1] = "nurbs 1 2 3".into()));
    assert_eq!(line_of(&e), 2);
}

#[test]
fn bpt_non_finite_numbers() {
    for bad in ["NaN", "inf", "-infinity", "1e999"] {
        let e = bpt_error(&one_patch_file(|l| l[4] = format!("0 {bad} 0")));
        assert_eq!(line_of(&e), 5, "{bad}");
        assert!(matches!(e.kind, LoadErrorKind::NonFinite(_)), "{bad}: {e}");
        assert!(e.to_string().contains(bad), "{e}");
        let e = bpt_error(&nurbs_file(|l| l[3] = format!("0 0 0 1 1 {bad}")));
        assert_eq!(line_of(&e), 4, "{bad}");
    }
}

#[test]
fn bpt_weights_must_be_positive() {
    for w in ["0", "-1", "-0"] {
        let e = bpt_error(&one_patch_file(|l| l[5] = format!("1 1 0 {w}")));
        assert_eq!(line_of(&e), 6);
        assert!(matches!(e.kind, LoadErrorKind::Weight(_)), "{e}");
        assert!(e.to_string().contains("must be > 0"), "{e}");
    }
    let e = bpt_error(&nurbs_file(|l| l[8] = "1 1 0 0".into()));
    assert_eq!(line_of(&e), 9);
    let e = bpt_error(&one_patch_file(|l| l[5] = "1 1 0 1 1".into()));
    assert!(e.to_string().contains("found 5 field(s)"), "{e}");
}

#[test]
fn bpt_degrees_outside_1_to_15() {
    for (header, d) in [("0 1", 0), ("1 16", 16), ("99999999999 1", 99999999999)] {
        let e = bpt_error(&one_patch_file(|l| l[1] = header.into()));
        assert_eq!(
            (line_of(&e), &e.kind),
            (2, &LoadErrorKind::Degree(d)),
            "{header}"
        );
    }
    let e = bpt_error(&nurbs_file(|l| l[1] = "nurbs 0 2 3 3".into()));
    assert_eq!((line_of(&e), &e.kind), (2, &LoadErrorKind::Degree(0)));
    let e = bpt_error(&nurbs_file(|l| l[1] = "nurbs 1 16 3 3".into()));
    assert_eq!(e.kind, LoadErrorKind::Degree(16));
    // Degree 15 is fine.
    let mut text = "1\n15 1\n".to_string();
    for k in 0..32 {
        text += &format!("{} {} 0\n", k % 16, k / 16);
    }
    assert_eq!(parse_bpt(&text, "ok.bpt").unwrap().len(), 1);
}

#[test]
fn bpt_bad_knot_vectors() {
    let e = bpt_error(&nurbs_file(|l| l[2] = "0 0 1 1".into()));
    assert_eq!(line_of(&e), 3);
    assert!(e.to_string().contains("expected 5 knots in u"), "{e}");
    let e = bpt_error(&nurbs_file(|l| l[3] = "0 0 0 1 1 1 1".into()));
    assert_eq!(line_of(&e), 4);
    let e = bpt_error(&nurbs_file(|l| l[2] = "0 0 0.7 0.5 1".into()));
    assert_eq!(line_of(&e), 3);
    assert!(
        matches!(
            e.kind,
            LoadErrorKind::Surface(SurfaceError::Knots { dir: "u", .. })
        ),
        "{e}"
    );
    assert!(e.to_string().contains("decreases"), "{e}");
    let e = bpt_error(&nurbs_file(|l| l[3] = "0 0 1 0.5 1 1".into()));
    assert_eq!(line_of(&e), 4);
    assert!(
        matches!(
            e.kind,
            LoadErrorKind::Surface(SurfaceError::Knots { dir: "v", .. })
        ),
        "{e}"
    );
    // Too few control points for the degree.
    let e = bpt_error(&nurbs_file(|l| l[1] = "nurbs 3 2 3 3".into()));
    assert_eq!(line_of(&e), 2);
    assert!(e.to_string().contains("too few for degree 3"), "{e}");
}

#[test]
fn bpt_huge_declared_counts_fail_fast_without_allocating() {
    // An allocation sized by any of these counts would abort the test
    // process (capacity overflow or out of memory), so reaching the asserts
    // shows nothing was allocated from them.
    let e = bpt_error(&one_patch_file(|l| l[0] = "1000000000000000".into()));
    assert_eq!(line_of(&e), 7);
    assert!(
        e.to_string().contains("surface 2 of 1000000000000000"),
        "{e}"
    );
    let e = bpt_error("1\nnurbs 3 3 100000000 100000000\n0 0 0 0 1 1 1 1\n");
    assert_eq!(line_of(&e), 3);
    assert!(
        e.to_string().contains("expected 100000004 knots in u"),
        "{e}"
    );
    // Knots fit, the net is 2 × 10¹⁸: reading stops at the end of the text.
    let e = bpt_error("1\nnurbs 1 1 2 1000000000000000000\n0 0 1 1\n0 0 1 1\n");
    assert_eq!(line_of(&e), 4);
    let e = bpt_error("1\nnurbs 1 1 100000000000 100000000000\n");
    assert!(e.to_string().contains("too large"), "{e}");
    let e = bpt_error("18446744073709551616\n");
    assert!(e.to_string().contains("non-negative integer"), "{e}");
}

#[test]
fn read_bpt_names_the_file_when_it_cannot_be_read() {
    let d = tmp_dir("unreadable");
    let missing = d.join("missing.bpt");
    let e = read_bpt(&missing).unwrap_err();
    assert!(
        e.to_string().starts_with(&missing.display().to_string()),
        "{e}"
    );
    assert!(matches!(e.kind, LoadErrorKind::Io(_)));
    let binary = d.join("binary.bpt");
    std::fs::write(&binary, b"1\n1 1\n\xff\xfe\n").unwrap();
    let e = read_bpt(&binary).unwrap_err();
    assert_eq!(e.location, Location::Line(3));
    assert!(e.to_string().contains("UTF-8"), "{e}");
}

#[test]
fn load_scene_rejects_unknown_extensions() {
    let e = load_scene(Path::new("scene.obj"), &LoadOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::UnknownExtension(_)));
    assert!(e.to_string().starts_with("scene.obj: "), "{e}");
}

// ---------------------------------------------------------------------------
// glTF: building test documents
// ---------------------------------------------------------------------------

/// A one-triangle buffer (3 f32 positions, then 3 u16 indices) as a data URI.
fn triangle_buffer() -> (Value, Vec<Value>, Vec<Value>) {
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
fn doc_with_primitives(extras: &[Value]) -> Value {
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

fn bilinear_json() -> Value {
    json!({"type": "bezier", "degree": [1, 1],
           "points": [[0, 0, 0], [1, 0, 0, 1], [0, 1, 0], [1, 1, 0.5, 2]]})
}

fn nurbs_json() -> Value {
    let mut points = Vec::new();
    for j in 0..3 {
        for i in 0..3 {
            points.push(json!([i, j, 0.1 * (i * j) as f64, 1.0 + 0.25 * i as f64]));
        }
    }
    json!({"type": "nurbs", "degree": [1, 2], "count": [3, 3],
           "knots_u": [0, 0, 0.5, 1, 1], "knots_v": [0, 0, 0, 2, 2, 2], "points": points})
}

fn patchtrace(surfaces: Value) -> Value {
    json!({"patchtrace": {"version": 1, "surfaces": surfaces}})
}

fn write_json(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_vec_pretty(v).unwrap()).unwrap();
    p
}

fn load(p: &Path) -> Result<Scene, LoadError> {
    load_scene(p, &LoadOptions::default())
}

/// Load a document that must fail; check the message names the file and
/// `path`, and return the error.
fn gltf_error(name: &str, doc: &Value, path: &str) -> LoadError {
    let d = tmp_dir(name);
    let file = write_json(&d, "bad.gltf", doc);
    let e = load(&file).expect_err("must fail");
    let msg = e.to_string();
    assert_eq!(e.location, Location::JsonPath(path.into()), "{msg}");
    assert!(
        msg.starts_with(&format!("{}: {path}: ", file.display())),
        "{msg}"
    );
    e
}

const P0: &str = "meshes[0].primitives[0].extras.patchtrace";

/// A document with one primitive whose single surface is `s`.
fn doc_with_surface(s: Value) -> Value {
    doc_with_primitives(&[patchtrace(json!([s]))])
}

// ---------------------------------------------------------------------------
// glTF: accepted input
// ---------------------------------------------------------------------------

#[test]
fn gltf_reads_inline_surfaces_and_keeps_plain_meshes() {
    let d = tmp_dir("inline");
    let doc = doc_with_primitives(&[
        patchtrace(json!([bilinear_json(), nurbs_json()])),
        Value::Null,
    ]);
    let s = load(&write_json(&d, "ok.gltf", &doc)).unwrap();
    assert_eq!(s.surfaces.len(), 2);
    let (b, n) = (&s.surfaces[0], &s.surfaces[1]);
    assert_eq!(
        (b.degree, b.domain, b.patch_count, b.first_patch),
        ((1, 1), ((0.0, 1.0), (0.0, 1.0)), 1, 0)
    );
    assert_eq!(
        (n.degree, n.domain, n.patch_count, n.first_patch),
        ((1, 2), ((0.0, 1.0), (0.0, 2.0)), 2, 1)
    );
    assert_eq!(b.name, "thing");
    assert_eq!(s.patches.len(), 3);
    assert_eq!(s.patches[1].u_range, (0.0, 0.5));
    assert_eq!(s.patches[2].u_range, (0.5, 1.0));
    assert_eq!(s.patches[2].v_range, (0.0, 2.0));
    assert_eq!(
        s.patches[0].patch.euclidean_points()[3],
        [1.0, 1.0, 0.5, 2.0]
    );
    // The primitive with extras contributes no triangles; the other one does.
    assert_eq!(s.meshes.len(), 1);
    assert_eq!(s.meshes[0].triangles, vec![[0, 1, 2]]);
    assert_eq!(s.meshes[0].normals.as_ref().unwrap()[0], DVec3::Z);
    assert_eq!(s.materials.len(), 1, "the default material only");
    assert_eq!(s.surfaces[0].material, 0);
}

#[test]
fn gltf_file_surfaces_expand_in_place() {
    let d = tmp_dir("file");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let two = bpt_to_string(&[bezier_square(0.0), bezier_square(1.0)]).unwrap();
    std::fs::write(d.join("sub/two.bpt"), two).unwrap();
    let doc = doc_with_surface_list(json!([
        bilinear_json(),
        {"type": "file", "uri": "sub/two.bpt"},
        {"type": "file", "uri": "sub/../sub/two.bpt"},
    ]));
    let s = load(&write_json(&d, "ok.gltf", &doc)).unwrap();
    assert_eq!(s.surfaces.len(), 5);
    assert_eq!(s.patches[2].patch.eval(0.0, 0.0), DVec3::new(0.0, 0.0, 1.0));
    assert_eq!(s.patches[4].patch.eval(0.0, 0.0), DVec3::new(0.0, 0.0, 1.0));
}

fn doc_with_surface_list(list: Value) -> Value {
    doc_with_primitives(&[patchtrace(list)])
}

fn bezier_square(z: f64) -> SurfaceData {
    SurfaceData::Bezier(PatchData {
        degree: (1, 1),
        points: vec![
            [0.0, 0.0, z, 1.0],
            [1.0, 0.0, z, 1.0],
            [0.0, 1.0, z, 1.0],
            [1.0, 1.0, z, 1.0],
        ],
    })
}

// ---------------------------------------------------------------------------
// glTF: malformed input
// ---------------------------------------------------------------------------

#[test]
fn gltf_malformed_json_names_the_file() {
    let d = tmp_dir("json");
    let f = d.join("broken.gltf");
    std::fs::write(&f, "{\"asset\": {\"version\": \"2.0\"},, }").unwrap();
    let e = load(&f).unwrap_err();
    assert!(e.to_string().starts_with(&f.display().to_string()), "{e}");
    assert!(e.to_string().contains("JSON syntax"), "{e}");
    std::fs::write(&f, "").unwrap();
    assert!(load(&f).is_err());
    // Valid JSON, not glTF.
    std::fs::write(&f, "[1, 2]").unwrap();
    assert!(load(&f).unwrap_err().to_string().contains("invalid glTF"));
    // A GLB header with nothing behind it.
    let g = d.join("short.glb");
    std::fs::write(&g, b"glTF\x02\x00\x00\x00\xff\xff\x00\x00").unwrap();
    let e = load(&g).unwrap_err();
    assert!(e.to_string().starts_with(&g.display().to_string()), "{e}");
}

#[test]
fn gltf_schema_violations_carry_their_json_path() {
    let mut doc = doc_with_primitives(&[Value::Null]);
    doc["nodes"][0]["mesh"] = json!(7);
    gltf_error("schema", &doc, "nodes[0].mesh");
}

#[test]
fn gltf_malformed_extras() {
    gltf_error(
        "x1",
        &doc_with_primitives(&[json!({"patchtrace": "yes"})]),
        P0,
    );
    gltf_error(
        "x2",
        &doc_with_primitives(&[json!({"patchtrace": {"surfaces": []}})]),
        &format!("{P0}.version"),
    );
    let e = gltf_error(
        "x3",
        &doc_with_primitives(&[json!({"patchtrace": {"version": 2, "surfaces": []}})]),
        &format!("{P0}.version"),
    );
    assert!(e.to_string().contains("unsupported version 2"), "{e}");
    gltf_error(
        "x4",
        &doc_with_primitives(&[json!({"patchtrace": {"version": 1}})]),
        &format!("{P0}.surfaces"),
    );
    gltf_error(
        "x5",
        &doc_with_primitives(&[json!({"patchtrace": {"version": 1, "surfaces": {}}})]),
        &format!("{P0}.surfaces"),
    );
    let e = gltf_error(
        "x6",
        &doc_with_surface(json!({"type": "t-spline"})),
        &format!("{P0}.surfaces[0].type"),
    );
    assert!(
        e.to_string().contains("unknown surface type \"t-spline\""),
        "{e}"
    );
    gltf_error(
        "x7",
        &doc_with_surface(json!({"degree": [1, 1]})),
        &format!("{P0}.surfaces[0].type"),
    );
    gltf_error(
        "x8",
        &doc_with_surface(json!(3)),
        &format!("{P0}.surfaces[0]"),
    );
    // The second primitive's path is named.
    let doc = doc_with_primitives(&[Value::Null, json!({"patchtrace": []})]);
    gltf_error("x9", &doc, "meshes[0].primitives[1].extras.patchtrace");
    // Extras that are not ours are ignored.
    let d = tmp_dir("x10");
    let doc = doc_with_primitives(&[json!({"other": 1}), json!("just a string")]);
    assert_eq!(
        load(&write_json(&d, "ok.gltf", &doc)).unwrap().meshes.len(),
        2
    );
}

#[test]
fn gltf_bad_bezier_numbers() {
    let s = format!("{P0}.surfaces[0]");
    let with = |f: &dyn Fn(&mut Value)| {
        let mut b = bilinear_json();
        f(&mut b);
        doc_with_surface(b)
    };
    let e = gltf_error(
        "b1",
        &with(&|b| b["points"][1] = json!([1, 0])),
        &format!("{s}.points[1]"),
    );
    assert!(e.to_string().contains("found 2 number(s)"), "{e}");
    gltf_error(
        "b2",
        &with(&|b| b["points"][3][2] = json!("z")),
        &format!("{s}.points[3][2]"),
    );
    gltf_error(
        "b3",
        &with(&|b| b["points"][3][1] = Value::Null),
        &format!("{s}.points[3][1]"),
    );
    let e = gltf_error(
        "b4",
        &with(&|b| b["points"][3][3] = json!(-1)),
        &format!("{s}.points[3][3]"),
    );
    assert_eq!(e.kind, LoadErrorKind::Weight(-1.0));
    gltf_error(
        "b5",
        &with(&|b| b["points"][2] = json!([0, 1, 0, 0.0])),
        &format!("{s}.points[2][3]"),
    );
    let e = gltf_error(
        "b6",
        &with(&|b| b["degree"] = json!([0, 1])),
        &format!("{s}.degree[0]"),
    );
    assert_eq!(e.kind, LoadErrorKind::Degree(0));
    gltf_error(
        "b7",
        &with(&|b| b["degree"] = json!([1, 16])),
        &format!("{s}.degree[1]"),
    );
    gltf_error(
        "b8",
        &with(&|b| b["degree"] = json!([1.5, 1])),
        &format!("{s}.degree[0]"),
    );
    gltf_error(
        "b9",
        &with(&|b| b["degree"] = json!([1])),
        &format!("{s}.degree"),
    );
    let e = gltf_error(
        "b10",
        &with(&|b| b["degree"] = json!([2, 1])),
        &format!("{s}.points"),
    );
    assert!(
        e.to_string().contains("expected 6 control points, found 4"),
        "{e}"
    );
    let e = gltf_error(
        "b11",
        &with(&|b| b["points"].as_array_mut().unwrap().push(json!([0, 0, 0]))),
        &format!("{s}.points"),
    );
    assert!(e.to_string().contains("found 5"), "{e}");
    gltf_error(
        "b12",
        &with(&|b| b["points"] = json!("many")),
        &format!("{s}.points"),
    );
}

#[test]
fn gltf_non_finite_numbers_are_refused() {
    // JSON cannot spell NaN; an overflowing literal is refused at parse time
    // with the file named.
    let d = tmp_dir("overflow");
    let doc = serde_json::to_string(&doc_with_surface(bilinear_json()))
        .unwrap()
        .replace("[1,1,0.5,2]", "[1,1,1e999,2]");
    assert!(doc.contains("1e999"));
    let f = d.join("big.gltf");
    std::fs::write(&f, doc).unwrap();
    let e = load(&f).unwrap_err();
    assert!(e.to_string().starts_with(&f.display().to_string()), "{e}");
}

#[test]
fn gltf_bad_nurbs() {
    let s = format!("{P0}.surfaces[0]");
    let with = |f: &dyn Fn(&mut Value)| {
        let mut n = nurbs_json();
        f(&mut n);
        doc_with_surface(n)
    };
    let e = gltf_error(
        "n1",
        &with(&|n| n["knots_u"] = json!([0, 0, 1, 1])),
        &format!("{s}.knots_u"),
    );
    assert!(e.to_string().contains("expected 5 knots, found 4"), "{e}");
    let e = gltf_error(
        "n2",
        &with(&|n| n["knots_v"] = json!([0, 0, 0, 3, 2, 2])),
        &format!("{s}.knots_v"),
    );
    assert!(
        matches!(
            e.kind,
            LoadErrorKind::Surface(SurfaceError::Knots { dir: "v", .. })
        ),
        "{e}"
    );
    gltf_error(
        "n3",
        &with(&|n| n["knots_u"][2] = json!("x")),
        &format!("{s}.knots_u[2]"),
    );
    gltf_error(
        "n4",
        &with(&|n| n["count"] = json!([3])),
        &format!("{s}.count"),
    );
    gltf_error(
        "n5",
        &with(&|n| n["count"] = json!([3, -3])),
        &format!("{s}.count[1]"),
    );
    let e = gltf_error(
        "n6",
        &with(&|n| n["count"] = json!([1, 3])),
        &format!("{s}.count[0]"),
    );
    assert!(e.to_string().contains("too few"), "{e}");
    gltf_error(
        "n7",
        &with(&|n| n["points"][8][3] = json!(-2)),
        &format!("{s}.points[8][3]"),
    );
    gltf_error(
        "n8",
        &with(&|n| n["degree"] = json!([0, 2])),
        &format!("{s}.degree[0]"),
    );
    gltf_error(
        "n9",
        &with(&|n| drop(n.as_object_mut().unwrap().remove("knots_v"))),
        &format!("{s}.knots_v"),
    );
    // Huge declared counts fail on the lengths, before anything is allocated
    // (an allocation of that size would abort the test process).
    let e = gltf_error(
        "n10",
        &with(&|n| n["count"] = json!([100000000, 100000000])),
        &format!("{s}.knots_u"),
    );
    assert!(e.to_string().contains("expected 100000002 knots"), "{e}");
    gltf_error(
        "n11",
        &with(&|n| n["count"] = json!([10000000000u64, 10000000000u64])),
        &format!("{s}.count"),
    );
}

#[test]
fn gltf_file_uris_leaving_the_folder_are_refused_unless_allowed() {
    let d = tmp_dir("escape");
    let scene_dir = d.join("scene");
    std::fs::create_dir_all(scene_dir.join("sub")).unwrap();
    std::fs::write(
        d.join("outside.bpt"),
        bpt_to_string(&[bezier_square(3.0)]).unwrap(),
    )
    .unwrap();
    let uri_path = format!("{P0}.surfaces[0].uri");
    let abs = d.join("outside.bpt").display().to_string();
    for uri in [
        "../outside.bpt",
        "sub/../../outside.bpt",
        "%2E%2E/outside.bpt",
        abs.as_str(),
    ] {
        let doc = doc_with_surface(json!({"type": "file", "uri": uri}));
        let f = write_json(&scene_dir, "s.gltf", &doc);
        let e = load(&f).unwrap_err();
        assert_eq!(e.location, Location::JsonPath(uri_path.clone()), "{uri}");
        assert!(
            matches!(e.kind, LoadErrorKind::UnsafePath { .. }),
            "{uri}: {e}"
        );
        assert!(e.to_string().contains("--allow-external-files"), "{e}");
        let allowed = load_scene(
            &f,
            &LoadOptions {
                allow_external_files: true,
            },
        )
        .unwrap();
        assert_eq!(allowed.patches[0].patch.eval(0.0, 0.0).z, 3.0, "{uri}");
    }
    for uri in [
        "/etc/passwd",
        "http://example.com/teapot.bpt",
        "file:///etc/passwd",
    ] {
        let doc = doc_with_surface(json!({"type": "file", "uri": uri}));
        let f = write_json(&scene_dir, "s.gltf", &doc);
        let e = load(&f).unwrap_err();
        assert_eq!(e.location, Location::JsonPath(uri_path.clone()), "{uri}");
        assert!(e.to_string().contains(uri), "{e}");
        if uri.starts_with("http") {
            // Never fetched, even when allowed.
            assert!(load_scene(
                &f,
                &LoadOptions {
                    allow_external_files: true
                }
            )
            .is_err());
        }
    }
    // External buffers follow the same rule.
    let mut doc = doc_with_primitives(&[Value::Null]);
    std::fs::write(d.join("outside.bin"), [0u8; 78]).unwrap();
    doc["buffers"][0]["uri"] = json!("../outside.bin");
    let e = load(&write_json(&scene_dir, "b.gltf", &doc)).unwrap_err();
    assert_eq!(
        e.location,
        Location::JsonPath("buffers[0].uri".into()),
        "{e}"
    );
    assert!(matches!(e.kind, LoadErrorKind::UnsafePath { .. }));
}

#[test]
fn gltf_errors_inside_a_referenced_patch_file_name_both_files() {
    let d = tmp_dir("nested");
    std::fs::write(d.join("broken.bpt"), "1\n1 1\n0 0 0\n1 x 0\n").unwrap();
    let doc =
        doc_with_surface_list(json!([bilinear_json(), {"type": "file", "uri": "broken.bpt"}]));
    let f = write_json(&d, "s.gltf", &doc);
    let e = load(&f).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: {P0}.surfaces[1].uri: ", f.display())),
        "{msg}"
    );
    assert!(
        msg.contains(&format!(
            "{}:4: expected a number, found `x`",
            d.join("broken.bpt").display()
        )),
        "{msg}"
    );
    assert_eq!(e.innermost().location, Location::Line(4));
    let doc = doc_with_surface(json!({"type": "file", "uri": "missing.bpt"}));
    let e = load(&write_json(&d, "m.gltf", &doc)).unwrap_err();
    assert!(e.to_string().contains("missing.bpt"), "{e}");
}

#[test]
fn gltf_bad_buffers_and_accessors() {
    // An accessor reaching past its view.
    let mut doc = doc_with_primitives(&[Value::Null]);
    doc["accessors"][0]["count"] = json!(4);
    let e = gltf_error("a1", &doc, "accessors[0]");
    assert!(e.to_string().contains("do not fit"), "{e}");
    // A view reaching past its buffer.
    let mut doc = doc_with_primitives(&[Value::Null]);
    doc["bufferViews"][2]["byteLength"] = json!(600);
    gltf_error("a2", &doc, "bufferViews[2]");
    // Indices out of range.
    let mut doc = doc_with_primitives(&[Value::Null]);
    // u32 indices read from the position bytes: the bits of 1.0f32 come first.
    doc["accessors"][2] = json!({"bufferView": 0, "byteOffset": 12, "componentType": 5125, "count": 3, "type": "SCALAR"});
    let e = gltf_error("a3", &doc, "meshes[0].primitives[0].indices");
    assert!(e.to_string().contains("out of range"), "{e}");
    // Normals of the wrong type.
    let mut doc = doc_with_primitives(&[Value::Null]);
    doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(2);
    gltf_error("a4", &doc, "accessors[2]");
    // A buffer shorter than its byteLength.
    let mut doc = doc_with_primitives(&[Value::Null]);
    doc["buffers"][0]["byteLength"] = json!(1000);
    gltf_error("a5", &doc, "buffers[0].byteLength");
    // Broken base64.
    let mut doc = doc_with_primitives(&[Value::Null]);
    doc["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@");
    gltf_error("a6", &doc, "buffers[0].uri");
    // A missing external buffer.
    let mut doc = doc_with_primitives(&[Value::Null]);
    doc["buffers"][0]["uri"] = json!("nowhere.bin");
    let e = gltf_error("a7", &doc, "buffers[0].uri");
    assert!(e.to_string().contains("nowhere.bin"), "{e}");
}

#[test]
fn gltf_node_cycles_are_refused() {
    let mut doc = doc_with_primitives(&[Value::Null]);
    doc["nodes"] = json!([{"children": [1]}, {"children": [0], "mesh": 0}]);
    let d = tmp_dir("cycle");
    let e = load(&write_json(&d, "c.gltf", &doc)).unwrap_err();
    assert!(matches!(e.location, Location::JsonPath(_)), "{e}");
}

// ---------------------------------------------------------------------------
// glTF: transforms, camera, lights, materials
// ---------------------------------------------------------------------------

#[test]
fn gltf_node_hierarchy_places_patches_exactly() {
    // Parent: translation; child: rotation by 90° about z and scale 2; the
    // grandchild has a matrix. Expected positions are computed by hand.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let mut doc = doc_with_surface(bilinear_json());
    doc["scenes"] = json!([{"nodes": [1]}, {"nodes": [0]}]);
    doc["scene"] = json!(1);
    doc["nodes"] = json!([
        {"name": "parent", "translation": [1.0, 2.0, 3.0], "children": [1]},
        {"name": "child", "rotation": [0.0, 0.0, h, h], "scale": [2.0, 2.0, 2.0], "mesh": 0, "children": [2]},
        {"name": "grandchild", "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 10, 0, 0, 1], "mesh": 0},
    ]);
    let d = tmp_dir("hierarchy");
    let s = load(&write_json(&d, "h.gltf", &doc)).unwrap();
    assert_eq!(s.surfaces.len(), 2);
    assert_eq!(
        (s.surfaces[0].name.as_str(), s.surfaces[1].name.as_str()),
        ("child", "grandchild")
    );
    // Local (x, y, z) → scale 2 → rotate (x, y) ↦ (−y, x) → translate (1, 2, 3).
    let by_hand = |p: DVec3, extra_x: f64| {
        let q = DVec3::new(2.0 * (p.x + extra_x), 2.0 * p.y, 2.0 * p.z);
        DVec3::new(-q.y, q.x, q.z) + DVec3::new(1.0, 2.0, 3.0)
    };
    let corners = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.5)];
    for (k, &c) in corners.iter().enumerate() {
        let (i, j) = (k % 2, k / 2);
        for (surface, extra) in [(0, 0.0), (1, 10.0)] {
            let got = s.patches[surface].patch.euclidean_point(i, j);
            let want = by_hand(c, extra);
            assert!(
                (got - want).length() < 1e-12,
                "surface {surface} corner {k}: {got} vs {want}"
            );
        }
    }
    // The weight survives the affine map.
    assert_eq!(s.patches[0].patch.euclidean_points()[3][3], 2.0);
}

#[test]
fn gltf_meshes_are_in_world_space_with_inverse_transpose_normals() {
    let mut doc = doc_with_primitives(&[Value::Null]);
    // A plain triangle with normal +z under a shear-free non-uniform scale and a mirror.
    doc["nodes"][0]["matrix"] = json!([2, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 5, 0, 0, 1]);
    doc["materials"] = json!([{"name": "a"}, {"name": "b"}]);
    doc["meshes"][0]["primitives"][0]["material"] = json!(1);
    let d = tmp_dir("meshes");
    let s = load(&write_json(&d, "m.gltf", &doc)).unwrap();
    let m = &s.meshes[0];
    assert_eq!(m.positions[1], DVec3::new(7.0, 0.0, 0.0));
    let lin = glam::DMat3::from_cols(
        DVec3::new(2.0, 0.0, 0.0),
        DVec3::Y,
        DVec3::new(0.0, 1.0, 1.0),
    );
    let want = (lin.inverse().transpose() * DVec3::Z).normalize();
    assert!((m.normals.as_ref().unwrap()[0] - want).length() < 1e-15);
    assert_eq!(m.material, 2, "glTF material k is Scene material k + 1");
    assert_eq!(s.materials.len(), 3);
    assert_eq!(s.materials[0].name, "default");
    assert_eq!(s.materials[2].name, "b");
    // glTF defaults for a bare material: white metal, rough.
    assert_eq!(
        (
            s.materials[1].metallic,
            s.materials[1].roughness,
            s.materials[1].ior
        ),
        (1.0, 1.0, 1.5)
    );
}

#[test]
fn gltf_camera_and_lights_follow_their_nodes() {
    let mut doc = doc_with_primitives(&[Value::Null]);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    doc["cameras"] = json!([
        {"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}},
        {"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}}
    ]);
    doc["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [
        {"type": "spot", "name": "s", "intensity": 7, "spot": {"outerConeAngle": 0.5}},
        {"type": "directional", "color": [1, 0.5, 0.25]}
    ]}});
    // Rotation by +90° about y: local −Z looks along −X.
    doc["nodes"] = json!([
        {"mesh": 0, "children": [1, 2, 3, 4]},
        {"camera": 0},
        {"camera": 1, "translation": [0, 1, 5], "rotation": [0, h, 0, h]},
        {"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [1, 2, 3], "rotation": [0, h, 0, h]},
        {"extensions": {"KHR_lights_punctual": {"light": 1}}, "rotation": [h, 0, 0, h]}
    ]);
    let d = tmp_dir("camera");
    let s = load(&write_json(&d, "c.gltf", &doc)).unwrap();
    let c = s.camera.expect("the perspective camera");
    assert_eq!(c.position, DVec3::new(0.0, 1.0, 5.0));
    assert!((c.forward - -DVec3::X).length() < 1e-12, "{}", c.forward);
    assert!((c.up - DVec3::Y).length() < 1e-12);
    assert_eq!((c.yfov, c.aspect), (0.5, None));
    assert_eq!(s.lights.len(), 2);
    let SceneLight::Spot {
        position,
        direction,
        inner_cone,
        outer_cone,
    } = &s.lights[0].kind
    else {
        panic!("{:?}", s.lights[0])
    };
    assert_eq!(*position, DVec3::new(1.0, 2.0, 3.0));
    assert!((*direction - -DVec3::X).length() < 1e-12);
    assert_eq!(
        (*inner_cone, *outer_cone, s.lights[0].intensity),
        (0.0, 0.5, 7.0)
    );
    // +90° about x turns −Z into +Y.
    let SceneLight::Directional { direction } = &s.lights[1].kind else {
        panic!()
    };
    assert!((*direction - DVec3::Y).length() < 1e-12, "{direction}");
    assert_eq!(s.lights[1].color, DVec3::new(1.0, 0.5, 0.25));
}

// ---------------------------------------------------------------------------
// Round trips
// ---------------------------------------------------------------------------

/// Awkward numbers: thirds, tiny, huge, negative zero.
fn awkward_surfaces() -> Vec<SurfaceData> {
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
    });
    let polynomial = bezier_square(0.1 + 0.2);
    let nurbs = SurfaceData::Nurbs(NurbsData {
        degree: (2, 1),
        count: (4, 3),
        knots_u: vec![0.0, 0.0, 0.0, 1.0 / 3.0, 1.0, 1.0, 1.0],
        knots_v: vec![-1.5, -1.5, 0.1, 2.0, 2.0],
        points,
    });
    vec![bezier, polynomial, nurbs]
}

#[test]
fn bpt_round_trip_is_exact() {
    let s = awkward_surfaces();
    let d = tmp_dir("bpt-rt");
    let f = d.join("rt.bpt");
    write_bpt(&f, &s).unwrap();
    assert_eq!(read_bpt(&f).unwrap(), s);
    // Bit-exact, including the sign of zero.
    let back = read_bpt(&f).unwrap();
    let SurfaceData::Bezier(b) = &back[0] else {
        panic!()
    };
    assert!(b.points[0][2].is_sign_negative());
    // A polynomial patch is written in the classic three-number form.
    assert!(bpt_to_string(&s[1..2])
        .unwrap()
        .contains("\n1 1 0.30000000000000004\n"));
    // No temporary file is left behind.
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
}

#[test]
fn writers_refuse_invalid_data_and_leave_no_file() {
    let d = tmp_dir("refuse");
    let mut bad = awkward_surfaces();
    if let SurfaceData::Nurbs(n) = &mut bad[2] {
        n.knots_u[3] = 5.0; // decreasing
    }
    assert!(write_bpt(&d.join("x.bpt"), &bad).is_err());
    let scene = SceneData {
        objects: vec![ObjectData {
            name: "o".into(),
            surfaces: bad,
            material: 0,
            transform: IDENTITY,
        }],
        materials: vec![MaterialData::diffuse("m", [0.5; 3], 0.5)],
        ..SceneData::default()
    };
    assert!(write_gltf(&d.join("x.gltf"), &scene).is_err());
    let mut s2 = sample_scene();
    s2.objects[0].material = 99;
    assert!(write_gltf(&d.join("x.gltf"), &s2)
        .unwrap_err()
        .to_string()
        .contains("material 99"));
    assert!(write_gltf(&d.join("x.obj"), &sample_scene()).is_err());
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0);
}

fn rot_scale_translate() -> [f64; 16] {
    let m = DMat4::from_scale_rotation_translation(
        DVec3::new(0.5, 2.0, 1.25),
        DQuat::from_rotation_y(0.3) * DQuat::from_rotation_x(-1.1),
        DVec3::new(1.0 / 3.0, -2.0, 7.5),
    );
    m.to_cols_array()
}

fn sample_scene() -> SceneData {
    SceneData {
        objects: vec![
            ObjectData {
                name: "awkward".into(),
                surfaces: awkward_surfaces(),
                material: 1,
                transform: rot_scale_translate(),
            },
            ObjectData {
                name: "plain".into(),
                surfaces: vec![bezier_square(-1.0)],
                material: 0,
                transform: IDENTITY,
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

/// World-space pieces computed independently of the scene loader.
fn expected_patches(scene: &SceneData) -> Vec<RationalBezierPatch> {
    let mut out = Vec::new();
    for o in &scene.objects {
        let m = DMat4::from_cols_array(&o.transform);
        for s in &o.surfaces {
            let pieces: Vec<RationalBezierPatch> = match s {
                SurfaceData::Bezier(b) => {
                    vec![
                        RationalBezierPatch::from_euclidean(b.degree.0, b.degree.1, &b.points)
                            .unwrap(),
                    ]
                }
                SurfaceData::Nurbs(n) => NurbsSurface::from_euclidean(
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
            };
            for p in pieces {
                let h: Vec<DVec4> = p.homogeneous_points().iter().map(|&q| m * q).collect();
                let (n, mm) = p.degree();
                out.push(RationalBezierPatch::new(n, mm, h).unwrap());
            }
        }
    }
    out
}

fn check_round_trip(file: &Path, data: &SceneData) {
    let s = load(file).unwrap();
    let want = expected_patches(data);
    let got: Vec<RationalBezierPatch> = s.patches.iter().map(|p| p.patch.clone()).collect();
    assert_eq!(got.len(), want.len());
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g, w, "patch {k}");
    }
    assert_eq!(s.surfaces.len(), 4);
    assert_eq!(
        s.surfaces[0].material, 2,
        "object material 1 is Scene material 2"
    );
    assert_eq!(s.surfaces[2].domain, ((0.0, 1.0), (-1.5, 2.0)));
    assert_eq!(s.surfaces[3].name, "plain");
    for (k, m) in data.materials.iter().enumerate() {
        let l = &s.materials[k + 1];
        assert_eq!(l.name, m.name);
        assert_eq!(l.base_color.to_array(), m.base_color);
        assert_eq!(
            (l.metallic, l.roughness, l.transmission, l.ior, l.thickness),
            (m.metallic, m.roughness, m.transmission, m.ior, m.thickness)
        );
    }
    // The fallback triangles of the objects are not part of the scene.
    assert_eq!(s.meshes.len(), 1);
    assert_eq!(s.meshes[0].triangles, data.meshes[0].triangles);
    assert_eq!(s.meshes[0].positions[2], DVec3::new(5.0, 0.0, 5.0));
    assert_eq!(s.meshes[0].material, 3);
    let c = s.camera.as_ref().unwrap();
    let cd = data.camera.as_ref().unwrap();
    assert_eq!(c.position.to_array(), cd.eye);
    let fwd = (DVec3::from_array(cd.target) - DVec3::from_array(cd.eye)).normalize();
    assert!((c.forward - fwd).length() < 1e-15);
    assert!(c.up.dot(c.forward).abs() < 1e-15 && c.up.y > 0.9);
    assert_eq!((c.yfov, c.aspect), (0.6, Some(1.5)));
    assert_eq!(s.lights.len(), 3);
    assert_eq!(
        s.lights[0].kind,
        SceneLight::Point {
            position: DVec3::new(1.0, 4.0, 2.0)
        }
    );
    let SceneLight::Directional { direction } = s.lights[1].kind else {
        panic!()
    };
    assert!((direction - DVec3::new(0.0, -1.0, -1.0).normalize()).length() < 1e-15);
    let SceneLight::Spot {
        position,
        direction,
        inner_cone,
        outer_cone,
    } = s.lights[2].kind
    else {
        panic!()
    };
    assert_eq!(
        (position, inner_cone, outer_cone),
        (DVec3::new(0.0, 3.0, 0.0), 0.2, 0.4)
    );
    assert!((direction + DVec3::Y).length() < 1e-15);
    assert_eq!(
        (s.lights[2].color, s.lights[2].intensity),
        (DVec3::splat(0.5), 9.0)
    );
}

#[test]
fn gltf_round_trip_gives_the_same_world_patches_materials_camera_and_lights() {
    let data = sample_scene();
    let d = tmp_dir("gltf-rt");
    for name in ["rt.gltf", "rt.glb"] {
        let f = d.join(name);
        write_gltf(&f, &data).unwrap();
        check_round_trip(&f, &data);
    }
    // Deterministic bytes.
    assert_eq!(
        gltf_to_bytes(&data, false).unwrap(),
        std::fs::read(d.join("rt.gltf")).unwrap()
    );
    assert_eq!(
        gltf_to_bytes(&data, true).unwrap(),
        std::fs::read(d.join("rt.glb")).unwrap()
    );
    // Extensions are used, never required.
    let v: Value = serde_json::from_slice(&gltf_to_bytes(&data, false).unwrap()).unwrap();
    assert!(v.get("extensionsRequired").is_none());
    let used: Vec<&str> = v["extensionsUsed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert_eq!(
        used,
        [
            "KHR_lights_punctual",
            "KHR_materials_ior",
            "KHR_materials_transmission",
            "KHR_materials_volume"
        ]
    );
    assert_eq!(v["asset"]["generator"], "patchtrace");
    assert!(v["cameras"][0]["perspective"].get("zfar").is_none());
}

// ---------------------------------------------------------------------------
// Through the binary
// ---------------------------------------------------------------------------

fn run_cli(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn cli_reports_bad_input_with_file_and_location() {
    let d = tmp_dir("cli");
    let bpt = d.join("bad.bpt");
    std::fs::write(&bpt, one_patch_file(|l| l[3] = "1 0 NaN".into())).unwrap();
    let gltf = write_json(
        &d,
        "bad.gltf",
        &doc_with_surface(json!({"type": "bezier", "degree": [1, 1], "points": []})),
    );
    let huge = d.join("huge.bpt");
    std::fs::write(&huge, "1000000000000000\n").unwrap();
    let cases = [
        (bpt.clone(), format!("{}:4: ", bpt.display())),
        (
            gltf.clone(),
            format!("{}: {P0}.surfaces[0].points: ", gltf.display()),
        ),
        (
            huge.clone(),
            format!("{}:2: unexpected end of file", huge.display()),
        ),
        (d.join("none.gltf"), "cannot read".to_string()),
        (
            d.join("scene.stl"),
            "unknown scene file extension".to_string(),
        ),
    ];
    for (file, expected) in cases {
        let out = run_cli(&["info", file.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{}", file.display());
        assert!(stderr.contains(&expected), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let out = run_cli(&[
        "convert",
        "bpt",
        bpt.to_str().unwrap(),
        "-o",
        d.join("o.gltf").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains(":4: "));
    assert!(!d.join("o.gltf").exists());
}

#[test]
fn cli_info_lists_every_surface_and_the_allow_option_works() {
    let d = tmp_dir("cli-info");
    let scene = d.join("scene");
    std::fs::create_dir_all(&scene).unwrap();
    std::fs::write(
        d.join("ext.bpt"),
        bpt_to_string(&awkward_surfaces()).unwrap(),
    )
    .unwrap();
    let f = write_json(
        &scene,
        "s.gltf",
        &doc_with_surface(json!({"type": "file", "uri": "../ext.bpt"})),
    );
    let out = run_cli(&["info", f.to_str().unwrap()]);
    assert!(!out.status.success());
    let out = run_cli(&["info", "--allow-external-files", f.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("surfaces: 3\n"), "{stdout}");
    assert!(stdout.contains("bezier patches: 6\n"), "{stdout}");
    assert!(
        stdout.contains("degrees: 1x1: 1, 2x1: 4, 3x2: 1\n"),
        "{stdout}"
    );
    assert!(
        stdout.contains("nurbs   degree 2x1  pieces   4  domain [0, 1]x[-1.5, 2]"),
        "{stdout}"
    );
}

// ---------------------------------------------------------------------------
// The worked examples of docs/formats.md
// ---------------------------------------------------------------------------

/// The first fenced block of `docs/formats.md` with info string `lang` whose
/// text contains `needle`.
fn doc_block(lang: &str, needle: &str) -> String {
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

#[test]
fn docs_examples_load_as_described() {
    let d = tmp_dir("docs");
    std::fs::write(d.join("example.bpt"), doc_block("bpt", "nurbs")).unwrap();
    std::fs::write(d.join("example.gltf"), doc_block("json", "\"asset\"")).unwrap();
    let bpt = load(&d.join("example.bpt")).unwrap();
    assert_eq!(bpt.surfaces.len(), 2);
    assert_eq!(bpt.surfaces[1].domain, ((0.0, 2.0), (0.0, 1.0)));
    assert_eq!(bpt.surfaces[1].patch_count, 2);
    // The NURBS is an exact half cylinder of radius 1 about z.
    for p in &bpt.patches[1..] {
        for k in 0..=10 {
            let q = p.patch.eval(k as f64 / 10.0, 0.5);
            assert!((q.truncate().length() - 1.0).abs() < 1e-15, "{q}");
            assert!(q.y >= 0.0 && (q.z - 1.0).abs() < 1e-15);
        }
    }
    let s = load(&d.join("example.gltf")).unwrap();
    assert_eq!(s.surfaces.len(), 3);
    assert_eq!(s.patches.len(), 4);
    assert_eq!(s.surfaces[2].patch_count, 2);
    assert!(s
        .surfaces
        .iter()
        .all(|i| i.material == 1 && i.name == "example"));
    assert!(s.meshes.is_empty());
    assert_eq!(
        s.patches[0].patch.eval(0.0, 0.0),
        DVec3::new(0.0, 0.0, -3.0)
    );
    assert_eq!(s.materials[1].name, "red plastic");
}

// ---------------------------------------------------------------------------
// Robustness: mutated valid files give errors or scenes, never panics
// ---------------------------------------------------------------------------

/// Small deterministic generator (xorshift), so failures reproduce.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// JSON pointers of every value in `v`.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                pointers(x, format!("{at}/{k}"), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                pointers(x, format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
    out.push(at);
}

#[test]
fn mutated_inputs_never_panic() {
    let d = tmp_dir("mutate");
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let junk = [
        json!(null),
        json!(-1),
        json!(0),
        json!(1e300),
        json!(18446744073709551615u64),
        json!(4294967295u64),
        json!("x"),
        json!("../../etc/passwd"),
        json!([]),
        json!({}),
        json!([1, 2, 3]),
        json!(0.5),
    ];
    // Structural mutations of a valid document (one to three values replaced).
    let base: Value =
        serde_json::from_slice(&gltf_to_bytes(&sample_scene(), false).unwrap()).unwrap();
    let mut ptrs = Vec::new();
    pointers(&base, String::new(), &mut ptrs);
    for k in 0..400 {
        let mut doc = base.clone();
        for _ in 0..1 + rng.below(3) {
            let p = &ptrs[rng.below(ptrs.len())];
            if let Some(slot) = doc.pointer_mut(p) {
                *slot = junk[rng.below(junk.len())].clone();
            }
        }
        let f = write_json(&d, &format!("m{}.gltf", k % 8), &doc);
        let _ = load(&f);
    }
    // Byte mutations and truncations of .glb and .bpt files.
    let glb = gltf_to_bytes(&sample_scene(), true).unwrap();
    let bpt = bpt_to_string(&awkward_surfaces()).unwrap().into_bytes();
    for (name, bytes) in [("m.glb", glb), ("m.bpt", bpt)] {
        for _ in 0..300 {
            let mut b = bytes.clone();
            match rng.below(3) {
                0 => b.truncate(rng.below(b.len())),
                1 => {
                    for _ in 0..1 + rng.below(4) {
                        let i = rng.below(b.len());
                        b[i] = rng.next() as u8;
                    }
                }
                _ => {
                    let i = rng.below(b.len());
                    let digits = b"9999999999999999999 0 -1 1e999 nurbs 15 ";
                    let j = rng.below(digits.len());
                    b.splice(i..i, digits[j..].iter().copied());
                }
            }
            let f = d.join(name);
            std::fs::write(&f, &b).unwrap();
            if let Err(e) = load(&f) {
                assert!(e.to_string().starts_with(&f.display().to_string()), "{e}");
            }
        }
    }
}
