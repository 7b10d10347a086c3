//! The glTF reader (JSON .gltf; the same code reads .glb) and the patchtrace
//! extras on mesh primitives: inline Bézier and NURBS surfaces next to plain
//! meshes, and for every malformed document (JSON syntax, glTF schema,
//! extras, surface numbers, NURBS knots and counts, buffers and accessors)
//! an error naming the file and the JSON path, never a panic.

use crate::common;
use common::formats::*;
use glam::DVec3;
use patchtrace::scene::{LoadError, LoadErrorKind, Location};
use patchtrace::surface::SurfaceError;
use serde_json::{json, Value};

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------
// Accepted input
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

// ---------------------------------------------------------------------------
// Malformed documents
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

// ---------------------------------------------------------------------------
// Buffers, buffer views and accessors
// ---------------------------------------------------------------------------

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
