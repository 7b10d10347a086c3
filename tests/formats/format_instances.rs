//! Objects placed more than once (`ObjectData::instances`) in the glTF
//! writer: one mesh (exact surfaces and fallback written once) referenced
//! by one node per placement, or, in `.glb` with many placements that are
//! all translation · rotation · scale, one node with
//! `EXT_mesh_gpu_instancing`. The placements are checked from the file's own
//! bytes (matrices applied and accessors decoded in the tests), the
//! Khronos validator finds no error in either form, and today's reader loads
//! both.

use crate::common;
use common::formats::*;
use common::rng::Rng;
use glam::{DMat4, DQuat, DVec3, DVec4};
use patchtrace::scene::{gltf_to_bytes, write_gltf};
use patchtrace::surface::RationalBezierPatch;
use patchtrace_model::{ObjectData, SceneData};
use serde_json::Value;
use std::path::Path;

/// `n` placements: random rotations, scales (one mirrored) and
/// translations; `shear` makes the last one a shear, which is no TRS.
fn placements(n: usize, shear: bool) -> Vec<[f64; 16]> {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut out: Vec<[f64; 16]> = (0..n)
        .map(|k| {
            let axis = rng.unit();
            let mut scale = DVec3::new(
                rng.log_range(0.5, 2.0),
                rng.log_range(0.5, 2.0),
                rng.log_range(0.5, 2.0),
            );
            if k == 2 {
                scale.y = -scale.y;
            }
            DMat4::from_scale_rotation_translation(
                scale,
                DQuat::from_axis_angle(axis, rng.range(-3.0, 3.0)),
                DVec3::new(rng.range(-50.0, 50.0), rng.range(-5.0, 5.0), k as f64 / 3.0),
            )
            .to_cols_array()
        })
        .collect();
    if shear {
        let last = out.last_mut().unwrap();
        last[4] += 0.5; // column 1 gains an x component: columns not orthogonal
    }
    out
}

/// One object with Bézier and NURBS surfaces placed `placements.len()`
/// times (the first is its transform), and a plain mesh.
fn instanced_scene(placements: &[[f64; 16]]) -> SceneData {
    let mut data = sample_scene();
    data.objects = vec![ObjectData {
        name: "crowd".into(),
        surfaces: awkward_surfaces(),
        material: 1,
        transform: placements[0],
        instances: placements[1..].to_vec(),
    }];
    data
}

/// World-space pieces of the object at `m`, computed here: the loader's
/// object-space pieces mapped by the matrix applied in the test.
fn placed(object_space: &[RationalBezierPatch], m: &[f64; 16]) -> Vec<RationalBezierPatch> {
    let m = DMat4::from_cols_array(m);
    object_space
        .iter()
        .map(|p| {
            let h: Vec<DVec4> = p.homogeneous_points().iter().map(|&q| m * q).collect();
            let (n, mm) = p.degree();
            RationalBezierPatch::new(n, mm, h).unwrap()
        })
        .collect()
}

/// The object's pieces in object space, as the loader makes them (from a
/// file `one.gltf` written in the calling test's own folder `dir`).
fn object_space_pieces(data: &SceneData, dir: &Path) -> Vec<RationalBezierPatch> {
    let mut one = data.clone();
    one.objects[0].transform = patchtrace_model::IDENTITY;
    one.objects[0].instances.clear();
    let f = dir.join("one.gltf");
    write_gltf(&f, &one).unwrap();
    load(&f)
        .unwrap()
        .patches
        .iter()
        .map(|p| p.patch.clone())
        .collect()
}

fn nodes_with_mesh(json: &Value, mesh: u64) -> Vec<&Value> {
    json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|n| n["mesh"].as_u64() == Some(mesh))
        .collect()
}

fn matrix_of(node: &Value) -> [f64; 16] {
    match node.get("matrix") {
        None => patchtrace_model::IDENTITY,
        Some(m) => {
            let v: Vec<f64> = m
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            v.try_into().unwrap()
        }
    }
}

#[test]
fn an_object_with_instances_is_one_mesh_placed_by_one_node_each() {
    let ps = placements(5, true); // a shear is fine for nodes
    let data = instanced_scene(&ps);
    let d = tmp_dir("instances-nodes");
    let object_space = object_space_pieces(&data, &d);
    for name in ["crowd.gltf", "crowd.glb"] {
        let f = d.join(name);
        write_gltf(&f, &data).unwrap();
        let bytes = std::fs::read(&f).unwrap();
        let json: Value = if name.ends_with(".glb") {
            glb_chunks(&bytes).0
        } else {
            serde_json::from_slice(&bytes).unwrap()
        };
        // One mesh for the object (then the floor's), with the surfaces once.
        let meshes = json["meshes"].as_array().unwrap();
        assert_eq!(meshes.len(), 2, "{name}");
        assert_eq!(meshes[0]["name"], "crowd");
        assert_eq!(
            meshes[0]["primitives"][0]["extras"]["patchtrace"]["surfaces"]
                .as_array()
                .unwrap()
                .len(),
            3
        );
        // Five nodes share it, in placement order, each with its matrix.
        let nodes = nodes_with_mesh(&json, 0);
        assert_eq!(nodes.len(), 5, "{name}");
        for (n, p) in nodes.iter().zip(&ps) {
            assert_eq!(n["name"], "crowd");
            assert_eq!(&matrix_of(n), p, "{name}");
        }
        assert!(json
            .get("extensionsUsed")
            .is_none_or(|u| !u.to_string().contains("EXT_mesh_gpu_instancing")));
        // The reader keeps the shared mesh as one object placed per node;
        // copied out, each copy is placed by its node's matrix.
        let shared = load(&f).unwrap();
        assert_eq!(shared.instanced.len(), 1, "{name}");
        assert_eq!(shared.instanced[0].placements.len(), 5, "{name}");
        let s = shared.flattened().unwrap();
        assert_eq!(s.surfaces.len(), 5 * 3, "{name}");
        let got: Vec<RationalBezierPatch> = s.patches.iter().map(|p| p.patch.clone()).collect();
        let want: Vec<RationalBezierPatch> =
            ps.iter().flat_map(|m| placed(&object_space, m)).collect();
        assert_eq!(got.len(), want.len());
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g, w, "{name}: patch {k}");
        }
        assert!(s
            .surfaces
            .iter()
            .all(|i| i.name == "crowd" && i.material == 2));
    }
}

#[test]
fn many_placements_in_a_glb_use_ext_mesh_gpu_instancing() {
    let ps = placements(20, false);
    let data = instanced_scene(&ps);
    let bytes = gltf_to_bytes(&data, true).unwrap();
    let (json, bin) = glb_chunks(&bytes);
    assert_eq!(json["meshes"].as_array().unwrap().len(), 2);
    let nodes = nodes_with_mesh(&json, 0);
    assert_eq!(nodes.len(), 1, "one node for all placements");
    let node = nodes[0];
    assert!(
        node.get("matrix").is_none(),
        "placements are in the accessors"
    );
    let used = json["extensionsUsed"].to_string();
    assert!(used.contains("EXT_mesh_gpu_instancing"), "{used}");
    assert!(json.get("extensionsRequired").is_none());
    // The accessors, decoded here, hold f32 TRS whose product is each
    // placement (to f32 precision).
    let attrs = &node["extensions"]["EXT_mesh_gpu_instancing"]["attributes"];
    let accessor = |key: &str, width: usize| -> Vec<Vec<f64>> {
        let a = &json["accessors"][attrs[key].as_u64().unwrap() as usize];
        assert_eq!(a["componentType"], 5126, "{key}: FLOAT");
        assert_eq!(a["count"], ps.len(), "{key}");
        let v = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let at = v["byteOffset"].as_u64().unwrap() as usize
            + a["byteOffset"].as_u64().unwrap_or(0) as usize;
        (0..ps.len())
            .map(|i| {
                (0..width)
                    .map(|c| {
                        let o = at + 4 * (i * width + c);
                        f32::from_le_bytes(bin[o..o + 4].try_into().unwrap()) as f64
                    })
                    .collect()
            })
            .collect()
    };
    let (t, r, s) = (
        accessor("TRANSLATION", 3),
        accessor("ROTATION", 4),
        accessor("SCALE", 3),
    );
    for (k, p) in ps.iter().enumerate() {
        let q = DQuat::from_xyzw(r[k][0], r[k][1], r[k][2], r[k][3]);
        assert!((q.length() - 1.0).abs() < 1e-6, "unit quaternion");
        let m = DMat4::from_translation(DVec3::new(t[k][0], t[k][1], t[k][2]))
            * DMat4::from_quat(q)
            * DMat4::from_scale(DVec3::new(s[k][0], s[k][1], s[k][2]));
        for (a, b) in m.to_cols_array().iter().zip(p) {
            assert!(
                (a - b).abs() < 1e-5 * (1.0 + b.abs()),
                "placement {k}: {a} vs {b}"
            );
        }
    }
    // The exact placements, f64, beside them.
    let exact = le_f64s(glb_view(
        &json,
        &bin,
        &node["extras"]["patchtrace"]["placements"]["bufferView"],
    ));
    assert_eq!(exact.len(), 16 * ps.len());
    for (k, p) in ps.iter().enumerate() {
        assert!(
            exact[16 * k..16 * k + 16]
                .iter()
                .zip(p)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "placement {k}"
        );
    }
    // The reader places the mesh by the exact placements, not their f32
    // approximations: copied out, every patch is the object's mapped by its
    // f64 matrix.
    let d = tmp_dir("instances-ext");
    let f = d.join("crowd.glb");
    write_gltf(&f, &data).unwrap();
    let scene = load(&f).unwrap();
    assert_eq!(scene.instanced.len(), 1);
    assert_eq!(scene.instanced[0].placements.len(), ps.len());
    let flat = scene.flattened().unwrap();
    let got: Vec<RationalBezierPatch> = flat.patches.iter().map(|p| p.patch.clone()).collect();
    let object_space = object_space_pieces(&data, &d);
    let want: Vec<RationalBezierPatch> = ps.iter().flat_map(|m| placed(&object_space, m)).collect();
    assert_eq!(got, want);
}

#[test]
fn many_placements_fall_back_to_nodes_when_one_is_no_trs_or_the_output_is_text() {
    // A shear among them: one node each, no extension.
    let sheared = instanced_scene(&placements(20, true));
    let (json, _) = glb_chunks(&gltf_to_bytes(&sheared, true).unwrap());
    assert_eq!(nodes_with_mesh(&json, 0).len(), 20);
    assert!(!json.to_string().contains("EXT_mesh_gpu_instancing"));
    // A projective placement too.
    let mut ps = placements(20, false);
    ps[7][3] = 0.25;
    let (json, _) = glb_chunks(&gltf_to_bytes(&instanced_scene(&ps), true).unwrap());
    assert_eq!(nodes_with_mesh(&json, 0).len(), 20);
    // .gltf: always one node each.
    let data = instanced_scene(&placements(20, false));
    let json: Value = serde_json::from_slice(&gltf_to_bytes(&data, false).unwrap()).unwrap();
    let nodes = nodes_with_mesh(&json, 0);
    assert_eq!(nodes.len(), 20);
    for (n, p) in nodes.iter().zip(&placements(20, false)) {
        assert_eq!(&matrix_of(n), p);
    }
    // Exactly 16 placements in a .glb are still nodes.
    let (json, _) =
        glb_chunks(&gltf_to_bytes(&instanced_scene(&placements(16, false)), true).unwrap());
    assert_eq!(nodes_with_mesh(&json, 0).len(), 16);
}

#[test]
fn both_instancing_forms_pass_the_khronos_validator() {
    let d = tmp_dir("instances-validator");
    let nodes = d.join("nodes.glb");
    let ext = d.join("ext.glb");
    let text = d.join("nodes.gltf");
    write_gltf(&nodes, &instanced_scene(&placements(5, true))).unwrap();
    write_gltf(&ext, &instanced_scene(&placements(20, false))).unwrap();
    write_gltf(&text, &instanced_scene(&placements(20, false))).unwrap();
    let ext_json = glb_chunks(&std::fs::read(&ext).unwrap()).0;
    assert!(ext_json["extensionsUsed"]
        .to_string()
        .contains("EXT_mesh_gpu_instancing"));
    let Some(report) = khronos_validator_report(&[&nodes, &ext, &text]) else {
        return;
    };
    assert_eq!(
        report.matches(" 0 error(s), 0 warning(s)").count(),
        3,
        "{report}"
    );
}

#[test]
fn an_object_with_instances_but_no_surfaces_is_nodes_without_a_mesh() {
    let mut data = instanced_scene(&placements(3, false));
    data.objects[0].surfaces.clear();
    let json: Value = serde_json::from_slice(&gltf_to_bytes(&data, false).unwrap()).unwrap();
    let crowd: Vec<&Value> = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|n| n["name"] == "crowd")
        .collect();
    assert_eq!(crowd.len(), 3);
    assert!(crowd.iter().all(|n| n.get("mesh").is_none()));
}

#[test]
fn a_bad_exact_placements_view_is_refused_with_its_path() {
    let data = instanced_scene(&placements(20, false));
    let (mut json, bin) = glb_chunks(&gltf_to_bytes(&data, true).unwrap());
    let node = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .position(|n| n.get("extensions").is_some())
        .unwrap();
    let d = tmp_dir("instances-bad-view");
    for (value, what) in [
        (serde_json::json!(999), "does not exist"),
        (serde_json::json!("x"), "expected a buffer view index"),
    ] {
        json["nodes"][node]["extras"]["patchtrace"]["placements"]["bufferView"] = value;
        let f = d.join("bad.glb");
        std::fs::write(&f, glb_bytes(&json, &bin)).unwrap();
        let e = load(&f).unwrap_err().to_string();
        assert!(
            e.contains(&format!(
                "nodes[{node}].extras.patchtrace.placements.bufferView"
            )) && e.contains(what),
            "{e}"
        );
    }
}
