//! The writers (.bpt, .gltf, .glb): what they write, the readers read back
//! exactly (bit for bit, including the sign of zero; world-space patches
//! computed independently of the loader), with deterministic bytes; invalid
//! data is refused and leaves no file behind.

use crate::common;
use common::formats::*;
use glam::{DMat4, DVec3, DVec4};
use patchtrace::scene::{bpt_to_string, gltf_to_bytes, read_bpt, write_bpt, write_gltf};
use patchtrace::surface::RationalBezierPatch;
use patchtrace_model::{LightKind, MaterialData, ObjectData, SceneData, SurfaceData, IDENTITY};
use serde_json::Value;
use std::path::Path;

// ---------------------------------------------------------------------------
// Patch files
// ---------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------
// glTF and GLB
// ---------------------------------------------------------------------------

/// World-space pieces computed independently of the scene loader.
fn expected_patches(scene: &SceneData) -> Vec<RationalBezierPatch> {
    let mut out = Vec::new();
    for o in &scene.objects {
        let m = DMat4::from_cols_array(&o.transform);
        for s in &o.surfaces {
            for p in pieces(std::slice::from_ref(s)) {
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
    assert_eq!((c.yfov(), c.aspect), (Some(0.6), Some(1.5)));
    assert_eq!(s.lights.len(), 3);
    // The data's light kind, read back in world space with unit directions.
    assert_eq!(
        s.lights[0].kind,
        LightKind::Point {
            position: [1.0, 4.0, 2.0]
        }
    );
    let LightKind::Directional { direction } = s.lights[1].kind else {
        panic!()
    };
    let direction = DVec3::from_array(direction);
    assert!((direction - DVec3::new(0.0, -1.0, -1.0).normalize()).length() < 1e-15);
    let LightKind::Spot {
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
        ([0.0, 3.0, 0.0], 0.2, 0.4)
    );
    assert!((DVec3::from_array(direction) + DVec3::Y).length() < 1e-15);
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
// Invalid data
// ---------------------------------------------------------------------------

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
            instances: Vec::new(),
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
