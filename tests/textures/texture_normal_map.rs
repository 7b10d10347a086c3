//! Normal textures on a plane, against the normal glTF's definition gives:
//! `n = normalize(T·x + B·y + N·z)` for the texel's
//! `(x, y, z) = (2·rgb − 1) · (scale, scale, 1)`, with `T` the direction of
//! increasing s, `B` the bitangent (up the image, i.e. decreasing t, unless
//! the mesh's TANGENT says otherwise through its sign) and `N` the normal.

use crate::common;

use common::textures::{document, exact, load, png_uri, probe_points, temp_dir, HeadOn, MESH_X};
use glam::DVec3;
use serde_json::{json, Value};

const TEXEL: [u8; 3] = [200, 90, 230];
const SCALE: f64 = 0.7;

/// The texel's tangent-space normal, scaled and normalised.
fn tangent_space() -> DVec3 {
    let c = |k: usize| 2.0 * TEXEL[k] as f64 / 255.0 - 1.0;
    DVec3::new(SCALE * c(0), SCALE * c(1), c(2)).normalize()
}

fn scene_doc(mesh_st: [[f32; 2]; 4], tangents: Option<[f32; 4]>) -> Value {
    let material = json!({"pbrMetallicRoughness": {"metallicFactor": 0},
        "normalTexture": {"index": 0, "scale": SCALE}});
    document(
        json!([material, material]),
        json!([{"source": 0}]),
        json!([{"uri": png_uri(1, 1, &[TEXEL])}]),
        Value::Null,
        Value::Null,
        mesh_st,
        tangents,
    )
}

fn assert_normals(doc: &Value, name: &str, square: Option<DVec3>, mesh: DVec3) {
    let dir = temp_dir(name);
    let mut scene = load(&dir, doc).unwrap();
    HeadOn::prepare(&mut scene);
    let accel = exact(&scene);
    let mut view = HeadOn::new(&scene, &accel, 0.0);
    for p in probe_points(2) {
        if let Some(want) = square {
            let got = view.at(p.x, p.y).normal;
            assert!(
                (got - want).length() < 1e-12,
                "{name}: square at {p}: {got} vs {want}"
            );
        }
        let got = view.at(MESH_X + p.x, p.y).normal;
        assert!(
            (got - mesh).length() < 1e-12,
            "{name}: mesh at {p}: {got} vs {mesh}"
        );
    }
}

/// The exact square (s = u = x, t = v = y) and the quad with the same
/// texture coordinates: T = +x, t grows along +y so B = −y.
#[test]
fn normal_map_frame_from_dp_du_dv_and_from_uvs() {
    let n = tangent_space();
    let want = (n.x * DVec3::X - n.y * DVec3::Y + n.z * DVec3::Z).normalize();
    let doc = scene_doc([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], None);
    assert_normals(&doc, "normal-map-uv", Some(want), want);
}

/// Texture coordinates mirrored in s on the quad (s = 3 − x): T = −x, and
/// the frame keeps B up the image (−y), so the bitangent is not simply
/// N × T.
#[test]
fn normal_map_on_mirrored_texture_coordinates() {
    let n = tangent_space();
    let want = (-n.x * DVec3::X - n.y * DVec3::Y + n.z * DVec3::Z).normalize();
    let doc = scene_doc([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0], [1.0, 1.0]], None);
    assert_normals(&doc, "normal-map-mirrored", None, want);
}

/// A mesh with TANGENTs: T from the attribute, B = w · N × T whatever the
/// texture coordinates say.
#[test]
fn normal_map_frame_from_mesh_tangents() {
    let n = tangent_space();
    let st = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    for (w, b) in [(1.0, DVec3::Y), (-1.0, -DVec3::Y)] {
        let want = (n.x * DVec3::X + n.y * b + n.z * DVec3::Z).normalize();
        let doc = scene_doc(st, Some([1.0, 0.0, 0.0, w]));
        assert_normals(&doc, &format!("normal-map-tangent-{w}"), None, want);
    }
}

/// A flat texel (128, 128, 255) leaves the normal as it is, up to the
/// 8-bit quantisation of 0 (128/255 ≠ ½).
#[test]
fn a_flat_normal_texel_keeps_the_geometric_normal() {
    let material = json!({"normalTexture": {"index": 0}});
    let doc = document(
        json!([material, material]),
        json!([{"source": 0}]),
        json!([{"uri": png_uri(1, 1, &[[128, 128, 255]])}]),
        Value::Null,
        Value::Null,
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        None,
    );
    let dir = temp_dir("normal-map-flat");
    let mut scene = load(&dir, &doc).unwrap();
    HeadOn::prepare(&mut scene);
    let accel = exact(&scene);
    let mut view = HeadOn::new(&scene, &accel, 0.0);
    for x in [0.3, MESH_X + 0.3] {
        let n = view.at(x, 0.4).normal;
        assert!(n.dot(DVec3::Z) > 1.0 - 1e-4, "{n}");
    }
}

/// The square placed twice (an instanced object), the second copy turned a
/// quarter about z and moved to x ∈ [4, 5]: the same texel, the frame
/// turned with it (T = R·x = +y, B = R·(−y) = +x), texture coordinates
/// from the object's own (u, v).
#[test]
fn normal_map_on_an_instanced_surface_turns_with_its_placement() {
    let mut doc = scene_doc([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], None);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    doc["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"mesh": 0, "rotation": [0, 0, h, h], "translation": [5, 0, 0]}));
    doc["scenes"][0]["nodes"] = json!([0, 1, 2]);
    let dir = temp_dir("normal-map-instanced");
    let mut scene = load(&dir, &doc).unwrap();
    assert_eq!(
        scene.instanced.len(),
        1,
        "the square is one instanced object"
    );
    HeadOn::prepare(&mut scene);
    let accel = exact(&scene);
    let mut view = HeadOn::new(&scene, &accel, 0.0);
    let n = tangent_space();
    let first = (n.x * DVec3::X - n.y * DVec3::Y + n.z * DVec3::Z).normalize();
    let turned = (n.x * DVec3::Y + n.y * DVec3::X + n.z * DVec3::Z).normalize();
    for p in probe_points(2) {
        let got = view.at(p.x, p.y).normal;
        assert!((got - first).length() < 1e-12, "first copy at {p}: {got}");
        // (x', y') = (5 − y, x) for the object's (x, y).
        let got = view.at(5.0 - p.y, p.x).normal;
        assert!((got - turned).length() < 1e-12, "turned copy at {p}: {got}");
    }
}
