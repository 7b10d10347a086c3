//! What a glTF scene becomes in world space: the node hierarchy's transforms
//! applied exactly to patches, meshes with inverse-transpose normals and
//! their materials, the camera and the lights following their nodes; and a
//! node graph with a cycle refused.

use crate::common;
use common::formats::*;
use glam::DVec3;
use patchtrace::scene::{LightKind, Location};
use serde_json::{json, Value};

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
    let placed = load(&write_json(&d, "h.gltf", &doc)).unwrap();
    // The mesh is used twice: one instanced object, placed per node.
    assert_eq!(placed.instanced.len(), 1);
    assert_eq!(placed.instanced[0].placements.len(), 2);
    let s = placed.flattened().unwrap();
    assert_eq!(s.surfaces.len(), 2);
    // A shared mesh's surfaces are the mesh's, named by it in every placement.
    let mesh_name = doc["meshes"][0]["name"].as_str().unwrap_or("");
    assert_eq!(
        (s.surfaces[0].name.as_str(), s.surfaces[1].name.as_str()),
        (mesh_name, mesh_name)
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
    // Both cameras, in traversal order; the first (orthographic) is the
    // default.
    assert_eq!(s.cameras.len(), 2);
    let o = s.camera.as_ref().expect("the orthographic camera");
    assert_eq!(o, &s.cameras[0]);
    assert_eq!(
        o.projection,
        patchtrace::scene::Projection::Orthographic { half_height: 1.0 }
    );
    assert_eq!(
        (o.position, o.forward, o.aspect),
        (DVec3::ZERO, -DVec3::Z, Some(1.0))
    );
    let c = s.cameras[1].clone();
    assert_eq!(c.position, DVec3::new(0.0, 1.0, 5.0));
    assert!((c.forward - -DVec3::X).length() < 1e-12, "{}", c.forward);
    assert!((c.up - DVec3::Y).length() < 1e-12);
    assert_eq!((c.yfov(), c.aspect), (Some(0.5), None));
    assert_eq!(s.lights.len(), 2);
    let LightKind::Spot {
        position,
        direction,
        inner_cone,
        outer_cone,
    } = &s.lights[0].kind
    else {
        panic!("{:?}", s.lights[0])
    };
    assert_eq!(*position, [1.0, 2.0, 3.0]);
    assert!((DVec3::from_array(*direction) - -DVec3::X).length() < 1e-12);
    assert_eq!(
        (*inner_cone, *outer_cone, s.lights[0].intensity),
        (0.0, 0.5, 7.0)
    );
    // +90° about x turns −Z into +Y.
    let LightKind::Directional { direction } = &s.lights[1].kind else {
        panic!()
    };
    let direction = DVec3::from_array(*direction);
    assert!((direction - DVec3::Y).length() < 1e-12, "{direction}");
    assert_eq!(s.lights[1].color, DVec3::new(1.0, 0.5, 0.25));
}

#[test]
fn gltf_node_cycles_are_refused() {
    let mut doc = doc_with_primitives(&[Value::Null]);
    doc["nodes"] = json!([{"children": [1]}, {"children": [0], "mesh": 0}]);
    let d = tmp_dir("cycle");
    let e = load(&write_json(&d, "c.gltf", &doc)).unwrap_err();
    assert!(matches!(e.location, Location::JsonPath(_)), "{e}");
}
