//! What the tracer cannot honour is refused when the scene loads, naming
//! the JSON path: world coordinates beyond ±1e100 (from the points, a
//! node's scale, or a placement of an instanced mesh), triangle meshes
//! with non-finite world positions, and node matrices that are not affine.

use crate::common;

use common::formats::{
    bilinear_json, doc_with_primitives, doc_with_surface, load, tmp_dir, write_json, P0,
};
use patchtrace::scene::MAX_COORDINATE;
use serde_json::{json, Value};

fn error(name: &str, doc: &Value) -> String {
    let dir = tmp_dir(name);
    let p = write_json(&dir, "s.gltf", doc);
    match load(&p) {
        Ok(_) => panic!("{name}: loaded"),
        Err(e) => e.to_string(),
    }
}

fn loads(name: &str, doc: &Value) -> patchtrace::scene::Scene {
    let dir = tmp_dir(name);
    let p = write_json(&dir, "s.gltf", doc);
    load(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn a_node_scale_of_1e200_is_refused_and_1e99_is_not() {
    let mut d = doc_with_surface(bilinear_json());
    d["nodes"][0]["scale"] = json!([1e200, 1e200, 1e200]);
    let e = error("range-scale", &d);
    assert!(
        e.contains(&format!(
            "{P0}.surfaces[0]: placed by nodes[0], the surface reaches 1e200"
        )) && e.contains("within ±1e100"),
        "{e}"
    );
    d["nodes"][0]["scale"] = json!([1e99, 1e99, 1e99]);
    let s = loads("range-scale-ok", &d);
    let diag = s.bounds().diagonal();
    assert!(diag.is_finite() && diag > 1e99, "{diag}");
    assert!(diag * diag < f64::INFINITY);
}

#[test]
fn points_beyond_the_range_are_refused() {
    let e = error(
        "range-points",
        &doc_with_surface(json!({"type": "bezier", "degree": [1, 1],
            "points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, -3e200]]})),
    );
    assert!(
        e.contains(&format!("{P0}.surfaces[0]")) && e.contains("reaches 3e200"),
        "{e}"
    );
    // The limit itself is in range.
    let s = loads(
        "range-limit",
        &doc_with_surface(json!({"type": "bezier", "degree": [1, 1],
            "points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, MAX_COORDINATE]]})),
    );
    assert_eq!(s.bounds().max.z, MAX_COORDINATE);
}

#[test]
fn triangle_meshes_beyond_the_range_or_not_finite_are_refused() {
    // The plain triangle (0,0,0), (1,0,0), (0,1,0), scaled.
    let mut d = doc_with_primitives(&[Value::Null]);
    d["nodes"][0]["scale"] = json!([1e200, 1.0, 1.0]);
    let e = error("range-mesh", &d);
    assert!(
        e.contains("meshes[0].primitives[0].attributes.POSITION: vertex 1 reaches 1e200"),
        "{e}"
    );
    // Two nested scales of 1e200 overflow: the vertex at the origin becomes
    // 0 · ∞ = NaN in world space, and is named.
    let mut d = doc_with_primitives(&[Value::Null]);
    d["nodes"] = json!([
        {"scale": [1e200, 1e200, 1e200], "children": [1]},
        {"mesh": 0, "scale": [1e200, 1e200, 1e200]}
    ]);
    let e = error("range-overflow", &d);
    assert!(
        e.contains("meshes[0].primitives[0].attributes.POSITION: vertex 0 is not finite"),
        "{e}"
    );
    // A NaN in the file's f32 positions is refused by its accessor.
    let mut bytes = Vec::new();
    for p in [[0.0f32, 0.0, 0.0], [1.0, f32::NAN, 0.0], [0.0, 1.0, 0.0]] {
        for c in p {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    use base64::Engine as _;
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bytes)
    );
    let d = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"byteLength": 36, "uri": uri}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
    });
    let e = error("range-nan", &d);
    assert!(e.contains("accessors[0]: element 1 is not finite"), "{e}");
}

#[test]
fn an_instanced_placement_beyond_the_range_is_refused() {
    let mut d = doc_with_surface(bilinear_json());
    d["nodes"] =
        json!([{"name": "a", "mesh": 0}, {"name": "b", "mesh": 0, "translation": [0, 5e200, 0]}]);
    d["scenes"] = json!([{"nodes": [0, 1]}]);
    let e = error("range-instanced", &d);
    assert!(
        e.contains("nodes[1]: mesh") && e.contains("placed here reaches 5.0"),
        "{e}"
    );
}

#[test]
fn a_node_matrix_that_is_not_affine_is_named() {
    let mut d = doc_with_surface(bilinear_json());
    d["nodes"][0]["matrix"] = json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0]);
    let e = error("range-matrix", &d);
    assert!(
        e.contains("nodes[0].matrix: not an affine transform") && e.contains("[0, 0, 0, 0]"),
        "{e}"
    );
    assert!(!e.contains("weight"), "{e}");
}

#[test]
fn a_patch_file_beyond_the_range_is_refused() {
    let dir = tmp_dir("range-bpt");
    let p = dir.join("far.bpt");
    std::fs::write(&p, "1\n1 1\n0 0 0\n1 0 0\n0 1 0\n1 1 2e150\n").unwrap();
    let e = load(&p).unwrap_err().to_string();
    assert!(e.contains("far.bpt: surface 0 reaches 2e150"), "{e}");
}
