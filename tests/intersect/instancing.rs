//! Objects placed more than once: a glTF mesh that several nodes share (or
//! one node's `EXT_mesh_gpu_instancing`) is stored once and traced through
//! its placements, and must look exactly like the same scene with every
//! placement's surfaces copied out (the flattened scene, traced as before).

use glam::{DAffine3, DMat4, DQuat, DVec3};
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, Method, Prim, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::render::{render, RenderCamera, RenderOptions};
use patchtrace::scene::{load_gltf_bytes, LoadOptions, Scene};
use serde_json::{json, Value};
use std::path::Path;

/// The teapot scene's JSON.
fn teapot_json() -> Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.gltf");
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// A node's `matrix`.
fn node_matrix(node: &Value) -> DMat4 {
    let m: Vec<f64> = node["matrix"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    DMat4::from_cols_slice(&m)
}

/// Three placements of the teapot's node 0: as it is, turned and moved,
/// and mirrored and shrunk (a placement that turns the surface over).
fn placements() -> [DMat4; 3] {
    [
        DMat4::IDENTITY,
        DMat4::from_rotation_translation(DQuat::from_rotation_y(0.7), DVec3::new(0.9, 0.0, -0.4)),
        DMat4::from_scale_rotation_translation(
            DVec3::new(-0.6, 0.6, 0.6),
            DQuat::from_rotation_y(-0.4),
            DVec3::new(-0.8, 0.0, 0.3),
        ),
    ]
}

/// The teapot scene with its teapot node placed three times: sharing its
/// mesh (`shared`), or each node with its own copy of it.
fn three_teapots(shared: bool) -> Vec<u8> {
    let mut d = teapot_json();
    let node0 = d["nodes"][0].clone();
    let local = node_matrix(&node0);
    let mesh = d["meshes"][0].clone();
    let mut roots: Vec<Value> = d["scenes"][0]["nodes"].as_array().unwrap().clone();
    for (k, m) in placements().iter().enumerate().skip(1) {
        let mut node = node0.clone();
        node["matrix"] = json!((*m * local).to_cols_array());
        node["name"] = json!(format!("teapot{k}"));
        if !shared {
            let meshes = d["meshes"].as_array_mut().unwrap();
            meshes.push(mesh.clone());
            node["mesh"] = json!(meshes.len() - 1);
        }
        let nodes = d["nodes"].as_array_mut().unwrap();
        nodes.push(node);
        roots.push(json!(nodes.len() - 1));
    }
    d["scenes"][0]["nodes"] = json!(roots);
    serde_json::to_vec(&d).unwrap()
}

fn load(bytes: &[u8]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.gltf");
    load_gltf_bytes(bytes, &path, &LoadOptions::default()).unwrap()
}

fn hybrid() -> ExactOptions {
    ExactOptions {
        method: Method::Hybrid,
        ..ExactOptions::default()
    }
}

/// A shared mesh becomes one instanced object with a placement per node;
/// copies of it are flattened as before; both hold the same surfaces.
#[test]
fn a_shared_mesh_is_stored_once_and_placed_per_node() {
    let inst = load(&three_teapots(true));
    let flat = load(&three_teapots(false));
    assert_eq!(flat.instanced.len(), 0);
    assert_eq!(inst.instanced.len(), 1);
    let o = &inst.instanced[0];
    assert_eq!(o.placements.len(), 3);
    assert_eq!(o.surfaces.len(), 32);
    assert_eq!(
        inst.surfaces.len(),
        0,
        "the teapot is all there is of exact surfaces"
    );
    assert_eq!(inst.surface_count(), flat.surfaces.len());
    assert_eq!(inst.patch_count(), flat.patches.len());
    // Placement k numbers its surfaces as the k-th copy does, and places
    // every control point where the copy has it (within rounding).
    for (k, pl) in o.placements.iter().enumerate() {
        assert_eq!(pl.first_surface, 32 * k);
        for (j, sp) in o.patches.iter().enumerate() {
            let copy = &flat.patches[32 * k + j];
            assert_eq!(copy.surface, pl.first_surface + sp.surface);
            for (a, b) in sp
                .patch
                .euclidean_points()
                .iter()
                .zip(copy.patch.euclidean_points())
            {
                let placed = pl.to_world.transform_point3(DVec3::new(a[0], a[1], a[2]));
                let want = DVec3::new(b[0], b[1], b[2]);
                assert!((placed - want).length() < 1e-14 * 4.0, "{placed} vs {want}");
            }
        }
    }
    assert!((inst.bounds().min - flat.bounds().min).length() < 1e-12);
    assert!((inst.bounds().max - flat.bounds().max).length() < 1e-12);
}

/// The same rays find the same hits in both: the same t (to 1e-9
/// relative), surface, point and normals, and the instanced hits name their
/// placement.
#[test]
fn instanced_and_flattened_scenes_have_the_same_hits() {
    let inst_scene = load(&three_teapots(true));
    let flat_scene = load(&three_teapots(false));
    let inst = ExactAccel::new(&inst_scene, hybrid());
    let flat = ExactAccel::new(&flat_scene, hybrid());
    let cam = RenderCamera::new(&flat_scene.camera_or_framing(), 96, 72);
    let (mut ci, mut cf) = (TraceContext::default(), TraceContext::default());
    let mut placed = [0usize; 3];
    for row in cam.pixel_centre_rows() {
        let mut hi = vec![None; row.len()];
        let mut hf = vec![None; row.len()];
        inst.closest_hits(&row, &mut hi, &mut ci);
        flat.closest_hits(&row, &mut hf, &mut cf);
        for ((r, a), b) in row.iter().zip(&hi).zip(&hf) {
            match (a, b) {
                (None, None) => {}
                (Some(a), Some(b)) => {
                    assert!((a.t - b.t).abs() <= 1e-9 * b.t, "{a:?} vs {b:?}");
                    let (sa, sb) = (inst.interaction(r, a), flat.interaction(r, b));
                    assert_eq!(sa.surface, sb.surface);
                    assert_eq!(sa.material, sb.material);
                    assert!((sa.p - sb.p).length() < 1e-9, "{:?} vs {:?}", sa.p, sb.p);
                    assert!(sa.ng.dot(sb.ng) > 1.0 - 1e-9, "{:?} vs {:?}", sa.ng, sb.ng);
                    assert!(sa.ns.dot(sb.ns) > 1.0 - 1e-9);
                    assert!(sa.p_error >= 0.0 && sa.p_error < 1e-9);
                    if let Prim::Placed { instance, .. } = a.prim {
                        placed[instance as usize] += 1;
                    }
                }
                _ => panic!("instanced {a:?}, flattened {b:?} for {r:?}"),
            }
        }
    }
    assert!(
        placed.iter().all(|&n| n > 100),
        "hits per placement {placed:?}"
    );
}

/// Rendered, both give the same image (shading, shadows and reflections of
/// the same hits; the few last-bit differences of the hit points stay far
/// below one 8-bit level), for one and for two threads.
#[test]
fn instanced_and_flattened_scenes_render_the_same_image() {
    let inst_scene = load(&three_teapots(true));
    let flat_scene = load(&three_teapots(false));
    let camera = flat_scene.camera_or_framing();
    for threads in [1, 2] {
        let opts = RenderOptions {
            width: 64,
            height: 48,
            spp: 1,
            max_depth: 3,
            threads: Some(threads),
            ..RenderOptions::default()
        };
        let a = render(
            &inst_scene,
            &ExactAccel::new(&inst_scene, hybrid()),
            &camera,
            &opts,
            None,
        )
        .unwrap();
        let b = render(
            &flat_scene,
            &ExactAccel::new(&flat_scene, hybrid()),
            &camera,
            &opts,
            None,
        )
        .unwrap();
        let worst = a
            .film
            .rgb
            .iter()
            .zip(&b.film.rgb)
            .map(|(x, y)| (0..3).map(|c| (x[c] - y[c]).abs()).fold(0.0f32, f32::max))
            .fold(0.0f32, f32::max);
        assert!(
            worst < 1e-6,
            "{threads} threads: radiance differs by {worst}"
        );
    }
}

/// Shadow rays leaving an instanced patch skip its self-test as on the
/// flattened copy, and occlusion by another placement is found.
#[test]
fn occlusion_by_and_from_placements() {
    let inst_scene = load(&three_teapots(true));
    let flat_scene = load(&three_teapots(false));
    let inst = ExactAccel::new(&inst_scene, hybrid());
    let flat = ExactAccel::new(&flat_scene, hybrid());
    let b = flat_scene.bounds();
    let (mut ci, mut cf) = (TraceContext::default(), TraceContext::default());
    let mut blocked = 0;
    // Rays between pairs of points around the teapots, both ways.
    for i in 0..400 {
        let f = |k: u32| ((i * 7919 + k * 104729) % 1000) as f64 / 1000.0;
        let at = |x: f64, y: f64, z: f64| {
            b.min + (b.max - b.min) * DVec3::new(x, y, z) * 1.6 - 0.3 * (b.max - b.min)
        };
        let o = at(f(1), f(2), f(3));
        let e = at(f(4), f(5), f(6));
        let ray = Ray::with_range(o, e - o, 0.0, 1.0);
        let x = inst.occluded(&ray, &mut ci);
        assert_eq!(x, flat.occluded(&ray, &mut cf), "{ray:?}");
        blocked += x as usize;
        // From the first surface the ray meets, onwards.
        if let (Some(hi), Some(hf)) = (
            inst.closest_hit(&Ray::new(o, e - o), &mut ci),
            flat.closest_hit(&Ray::new(o, e - o), &mut cf),
        ) {
            let si = inst.interaction(&Ray::new(o, e - o), &hi);
            let off = 1e-6 * (e - o).length();
            let on = Ray::with_range(si.p, e - o, off, 1.0);
            assert_eq!(
                inst.occluded_from(&on, &hi, &mut ci),
                flat.occluded_from(&on, &hf, &mut cf),
                "from {hi:?}"
            );
        }
    }
    assert!(blocked > 20 && blocked < 380, "{blocked} of 400 blocked");
}

/// `EXT_mesh_gpu_instancing`: one node placing its mesh at each of the
/// extension's translations, rotations and scales.
#[test]
fn gpu_instancing_places_the_mesh_per_instance() {
    let mut d = teapot_json();
    let trs = [
        (DVec3::new(0.0, 0.0, 0.0), DQuat::IDENTITY, DVec3::ONE),
        (
            DVec3::new(0.5, 0.1, -0.2),
            DQuat::from_rotation_y(0.3),
            DVec3::splat(0.5),
        ),
    ];
    // f32 accessors in a data: URI buffer appended to the file's.
    let mut bytes: Vec<u8> = Vec::new();
    for (t, _, _) in &trs {
        for c in t.to_array() {
            bytes.extend((c as f32).to_le_bytes());
        }
    }
    let rot_at = bytes.len();
    for (_, r, _) in &trs {
        for c in r.to_array() {
            bytes.extend((c as f32).to_le_bytes());
        }
    }
    let scale_at = bytes.len();
    for (_, _, s) in &trs {
        for c in s.to_array() {
            bytes.extend((c as f32).to_le_bytes());
        }
    }
    use base64::Engine as _;
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bytes)
    );
    let buffer = d["buffers"].as_array().unwrap().len();
    d["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"byteLength": bytes.len(), "uri": uri}));
    let mut accessor = |offset: usize, len: usize, kind: &str| {
        let views = d["bufferViews"].as_array_mut().unwrap();
        views.push(json!({"buffer": buffer, "byteOffset": offset, "byteLength": len}));
        let v = views.len() - 1;
        let accs = d["accessors"].as_array_mut().unwrap();
        accs.push(json!({"bufferView": v, "componentType": 5126, "count": 2, "type": kind}));
        accs.len() - 1
    };
    let t = accessor(0, rot_at, "VEC3");
    let r = accessor(rot_at, scale_at - rot_at, "VEC4");
    let s = accessor(scale_at, bytes.len() - scale_at, "VEC3");
    d["nodes"][0]["extensions"] = json!({"EXT_mesh_gpu_instancing": {
        "attributes": {"TRANSLATION": t, "ROTATION": r, "SCALE": s}
    }});
    d["extensionsUsed"]
        .as_array_mut()
        .unwrap()
        .push(json!("EXT_mesh_gpu_instancing"));
    let scene = load(&serde_json::to_vec(&d).unwrap());
    assert_eq!(scene.instanced.len(), 1);
    let o = &scene.instanced[0];
    assert_eq!(o.placements.len(), 2);
    let node = node_matrix(&d["nodes"][0]);
    for (pl, (t, r, s)) in o.placements.iter().zip(&trs) {
        // The accessors hold f32: the placement is the node's matrix times
        // the f32-rounded TRS.
        let f = |v: DVec3| v.as_vec3().as_dvec3();
        let q = DQuat::from_array(r.to_array().map(|c| c as f32 as f64)).normalize();
        let want =
            DAffine3::from_mat4(node * DMat4::from_scale_rotation_translation(f(*s), q, f(*t)));
        assert!(
            pl.to_world.abs_diff_eq(want, 1e-12),
            "{:?} vs {want:?}",
            pl.to_world
        );
    }
}

/// Embree gets the same placements: one tessellation of the teapot under
/// instance geometry. Against the exact tracer on the flattened scene, its
/// hits name the same surface and material, lie within the tessellation
/// tolerance along the normal, face the same way (the mirrored placement
/// included), and its occlusion answers match the flattened Embree scene's.
#[cfg(feature = "embree")]
#[test]
fn embree_instances_match_the_exact_flattened_scene() {
    use patchtrace::accel::EmbreeAccel;
    let inst_scene = load(&three_teapots(true));
    let flat_scene = load(&three_teapots(false));
    let tol = 1e-4;
    let e_inst = EmbreeAccel::new(&inst_scene, tol).unwrap();
    let e_flat = EmbreeAccel::new(&flat_scene, tol).unwrap();
    let exact = ExactAccel::new(
        &flat_scene,
        ExactOptions {
            method: Method::Clip,
            tolerance: 1e-10,
            ..ExactOptions::default()
        },
    );
    // Stored once: well under the flattened tessellation (floor aside).
    assert!(
        2 * e_inst.triangle_count() < e_flat.triangle_count(),
        "{} vs {} triangles",
        e_inst.triangle_count(),
        e_flat.triangle_count()
    );
    assert!(e_inst.placed_triangle_count() > e_inst.triangle_count());
    let diag = flat_scene.bounds().diagonal();
    let cam = RenderCamera::new(&flat_scene.camera_or_framing(), 120, 90);
    let mut ctx = TraceContext::default();
    let (mut compared, mut hit_miss, mut rays, mut placed) = (0usize, 0usize, 0usize, [0usize; 3]);
    let light = flat_scene.bounds().max + DVec3::new(0.5, 2.0, 0.7) * diag;
    let (mut shadow_differs, mut other_surface) = (0usize, 0usize);
    for row in cam.pixel_centre_rows() {
        for r in &row {
            rays += 1;
            let (x, e) = (
                exact.closest_hit(r, &mut ctx),
                e_inst.closest_hit(r, &mut ctx),
            );
            let (Some(x), Some(e)) = (x, e) else {
                hit_miss += (x.is_some() != e.is_some()) as usize;
                continue;
            };
            let (sx, se) = (exact.interaction(r, &x), e_inst.interaction(r, &e));
            let cos = sx.ng.dot(r.d.normalize()).abs();
            if cos < 0.2 {
                continue; // near a silhouette: the tessellation may differ
            }
            if se.surface != sx.surface {
                // Just past the silhouette of a surface in front, whose
                // tessellated outline differs from the exact one.
                other_surface += 1;
                continue;
            }
            compared += 1;
            if let Prim::Placed { instance, .. } = e.prim {
                placed[instance as usize] += 1;
            }
            assert_eq!(se.material, sx.material);
            let along_normal = (se.p - sx.p).dot(sx.ng).abs();
            assert!(
                along_normal <= tol * diag,
                "{r:?}: {along_normal:e} off the surface"
            );
            assert!(
                se.ng.dot(sx.ng) > 0.9,
                "{r:?}: normal {:?} vs {:?}",
                se.ng,
                sx.ng
            );
            // Facing the same way (interpolated vertex normals of a 1e-4
            // tessellation are measured up to 15° off where the curvature is
            // high, so only the orientation is checked closely).
            assert!(
                se.ns.dot(sx.ns) > 0.9,
                "{r:?}: shading normal {:?} vs {:?}",
                se.ns,
                sx.ns
            );
            assert!(se.p_error >= 0.0 && se.p_error < 1e-4 * diag);
            // A shadow ray from the exact point, lifted off the surface.
            let lift = sx.ng * sx.ng.dot(-r.d).signum() * 1e-5 * diag;
            let s = Ray::with_range(sx.p + lift, light - sx.p, 0.0, 1.0);
            shadow_differs +=
                (e_inst.occluded(&s, &mut ctx) != e_flat.occluded(&s, &mut ctx)) as usize;
        }
    }
    assert!(compared > rays / 5, "{compared} of {rays} compared");
    assert!(
        placed.iter().all(|&n| n > 50),
        "hits per placement {placed:?}"
    );
    assert!(
        hit_miss <= rays / 100,
        "{hit_miss} hit/miss differences of {rays}"
    );
    assert!(
        other_surface <= rays / 100,
        "{other_surface} hits on other surfaces of {rays}"
    );
    assert!(
        shadow_differs <= compared / 200,
        "{shadow_differs} shadow rays differ"
    );
}
