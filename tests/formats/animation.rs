//! glTF animations at a scene time: nodes' translation, rotation and scale
//! from STEP, LINEAR (slerp for rotations) and CUBICSPLINE samplers, moving
//! exact surfaces, instanced placements, the camera and lights; the
//! checked-in orbit at its keys rendering exactly as the scene posed by hand;
//! malformed animations refused with their JSON path.
//!
//! Expected values are analytic (positions under the transforms written by
//! hand, a cubic polynomial the Hermite spline must reproduce, rotations by
//! known angles), never the loader's own interpolation.

use crate::common;
use base64::Engine as _;
use common::animation::{add_channel, f32_of};
use common::formats::*;
use glam::DVec3;
use patchtrace::accel::{ExactAccel, ExactOptions};
use patchtrace::render::{render, Film, RenderOptions};
use patchtrace::scene::{load_scene, LightKind, LoadOptions, Scene};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn at(path: &Path, time: f64) -> Scene {
    load_scene(
        path,
        &LoadOptions {
            time: Some(time),
            ..LoadOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn load_err(path: &Path, time: f64) -> String {
    load_scene(
        path,
        &LoadOptions {
            time: Some(time),
            ..LoadOptions::default()
        },
    )
    .unwrap_err()
    .to_string()
}

/// Node 0: the unit square (z = 0) as a bilinear patch; node 1: a camera at
/// (0, 0, 5); node 2: a point light at (0, 3, 0).
fn doc() -> Value {
    let mut d = doc_with_surface(json!({"type": "bezier", "degree": [1, 1],
        "points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]}));
    d["scenes"] = json!([{"nodes": [0, 1, 2]}]);
    d["nodes"] = json!([
        {"name": "thing", "mesh": 0},
        {"name": "camera", "camera": 0, "translation": [0.0, 0.0, 5.0]},
        {"name": "lamp", "translation": [0.0, 3.0, 0.0], "extensions": {"KHR_lights_punctual": {"light": 0}}},
    ]);
    d["cameras"] = json!([{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}]);
    d["extensions"] =
        json!({"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 1.0}]}});
    d["extensionsUsed"] = json!(["KHR_lights_punctual"]);
    d
}

/// The world position of the square's corner `(u, v)`.
fn corner(s: &Scene, u: f64, v: f64) -> DVec3 {
    s.patches[0].patch.eval(u, v)
}

fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).abs().max_element() <= tol * (1.0 + b.abs().max_element())
}

#[test]
fn linear_translation_and_step_scale_between_and_beyond_keys() {
    let mut d = doc();
    add_channel(
        &mut d,
        0,
        "translation",
        "LINEAR",
        &[0.0, 2.0],
        &[vec![0.0, 0.0, 0.0], vec![2.0, 4.0, -6.0]],
    );
    add_channel(
        &mut d,
        0,
        "scale",
        "STEP",
        &[0.0, 1.0],
        &[vec![1.0; 3], vec![3.0; 3]],
    );
    let dir = tmp_dir("anim-linear");
    let f = write_json(&dir, "a.gltf", &d);
    // t = 0.5: a quarter of the way, scale still 1.
    let s = at(&f, 0.5);
    assert_eq!(corner(&s, 0.0, 0.0), DVec3::new(0.5, 1.0, -1.5));
    assert_eq!(corner(&s, 1.0, 1.0), DVec3::new(1.5, 2.0, -1.5));
    // t = 1.5: three quarters, scale 3 from its key at 1 on.
    let s = at(&f, 1.5);
    assert_eq!(corner(&s, 1.0, 1.0), DVec3::new(1.5 + 3.0, 3.0 + 3.0, -4.5));
    // Before the first key and after the last: held.
    assert_eq!(corner(&at(&f, -1.0), 1.0, 0.0), DVec3::new(1.0, 0.0, 0.0));
    assert_eq!(corner(&at(&f, 7.0), 0.0, 0.0), DVec3::new(2.0, 4.0, -6.0));
    // Without a time: the node as it stands (no translation, scale 1).
    assert_eq!(
        corner(&load(&f).unwrap(), 1.0, 1.0),
        DVec3::new(1.0, 1.0, 0.0)
    );
}

#[test]
fn rotations_slerp_at_constant_speed_the_short_way() {
    let h = std::f64::consts::FRAC_PI_4; // half of 90°
    for sign in [1.0, -1.0] {
        // To 90° about z; −q is the same rotation, and the short way too.
        let mut d = doc();
        let q90 = vec![0.0, 0.0, sign * h.sin(), sign * h.cos()];
        add_channel(
            &mut d,
            0,
            "rotation",
            "LINEAR",
            &[0.0, 1.0],
            &[vec![0.0, 0.0, 0.0, 1.0], q90],
        );
        let dir = tmp_dir(&format!("anim-slerp-{sign}"));
        let f = write_json(&dir, "r.gltf", &d);
        for (t, degrees) in [(0.25, 22.5f64), (0.5, 45.0), (0.8, 72.0)] {
            let a = degrees.to_radians();
            let got = corner(&at(&f, t), 1.0, 0.0);
            // f32 keys: the end angle is 90° to about 1e-7.
            assert!(
                close(got, DVec3::new(a.cos(), a.sin(), 0.0), 1e-7),
                "t {t}: {got}"
            );
        }
    }
}

#[test]
fn cubic_splines_follow_their_hermite_curve() {
    // p(t) = (t³ − 2t, t²/2, 5 + t), keys at 0, 1, 3 with tangents p'(t): the
    // Hermite spline through a cubic's values and slopes is that cubic.
    let p = |t: f64| DVec3::new(t * t * t - 2.0 * t, 0.5 * t * t, 5.0 + t);
    let dp = |t: f64| DVec3::new(3.0 * t * t - 2.0, t, 1.0);
    let times = [0.0, 1.0, 3.0];
    let mut values = Vec::new();
    for &t in &times {
        for v in [dp(t), p(t), dp(t)] {
            values.push(v.to_array().to_vec());
        }
    }
    let mut d = doc();
    add_channel(&mut d, 1, "translation", "CUBICSPLINE", &times, &values);
    let dir = tmp_dir("anim-cubic");
    let f = write_json(&dir, "c.gltf", &d);
    for t in [0.4, 1.0, 2.2, 2.9] {
        let cam = at(&f, t).camera.unwrap();
        // Only the keys' rounding to f32 separates the two.
        assert!(
            close(cam.position, p(t), 2e-7),
            "t {t}: {} vs {}",
            cam.position,
            p(t)
        );
        assert_eq!(cam.forward, -DVec3::Z);
    }
}

#[test]
fn lights_and_instanced_placements_move_with_their_nodes() {
    let mut d = doc();
    // Node 3 places the same mesh again: an instanced object, two placements.
    d["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "again", "mesh": 0, "translation": [10.0, 0.0, 0.0]}));
    d["scenes"] = json!([{"nodes": [0, 1, 2, 3]}]);
    add_channel(
        &mut d,
        2,
        "translation",
        "LINEAR",
        &[0.0, 1.0],
        &[vec![0.0, 3.0, 0.0], vec![4.0, 3.0, 0.0]],
    );
    add_channel(
        &mut d,
        3,
        "translation",
        "STEP",
        &[0.0, 2.0],
        &[vec![10.0, 0.0, 0.0], vec![20.0, 1.0, 0.0]],
    );
    let dir = tmp_dir("anim-instances");
    let f = write_json(&dir, "i.gltf", &d);
    let s = at(&f, 2.5);
    match s.lights[0].kind {
        LightKind::Point { position } => assert_eq!(position, [4.0, 3.0, 0.0]),
        ref k => panic!("{k:?}"),
    }
    let placements = &s.instanced[0].placements;
    assert_eq!(placements.len(), 2);
    assert_eq!(placements[0].to_world.translation, DVec3::ZERO);
    assert_eq!(
        placements[1].to_world.translation,
        DVec3::new(20.0, 1.0, 0.0)
    );
    let s = at(&f, 0.25);
    match s.lights[0].kind {
        LightKind::Point { position } => assert_eq!(position, [1.0, 3.0, 0.0]),
        ref k => panic!("{k:?}"),
    }
    assert_eq!(
        s.instanced[0].placements[1].to_world.translation,
        DVec3::new(10.0, 0.0, 0.0)
    );
}

// ---------------------------------------------------------------------------
// The checked-in orbit, at its keys, against the scene posed by hand
// ---------------------------------------------------------------------------

/// Accessor `k` of a `.gltf` with one embedded buffer, as f32 numbers read
/// straight from its bytes.
fn accessor_f32s(doc: &Value, k: usize) -> Vec<f64> {
    let uri = doc["buffers"][0]["uri"].as_str().unwrap();
    let b64 = uri.split_once(",").unwrap().1;
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(b64)
        .unwrap();
    let acc = &doc["accessors"][k];
    let view = &doc["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap_or(0) + acc["byteOffset"].as_u64().unwrap_or(0);
    let width = match acc["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC3" => 3,
        _ => 4,
    };
    let n = acc["count"].as_u64().unwrap() as usize * width;
    (0..n)
        .map(|i| {
            let at = start as usize + 4 * i;
            f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as f64
        })
        .collect()
}

fn film_of(path: &Path, time: Option<f64>) -> Film {
    let scene = load_scene(
        path,
        &LoadOptions {
            time,
            ..LoadOptions::default()
        },
    )
    .unwrap();
    let opts = RenderOptions {
        width: 40,
        height: 30,
        spp: 1,
        max_depth: 2,
        threads: Some(2),
        ..RenderOptions::default()
    };
    let accel = ExactAccel::new(&scene, ExactOptions::default());
    render(&scene, &accel, &scene.camera_or_framing(), &opts, None)
        .unwrap()
        .film
}

fn same_bits(a: &Film, b: &Film) -> bool {
    common::film::film_bits(a) == common::film::film_bits(b)
}

#[test]
fn orbit_keyframes_render_as_the_scene_posed_by_hand() {
    let path = repo("scenes/teapot-orbit.gltf");
    let doc: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let anim = &doc["animations"][0];
    let dir = tmp_dir("anim-orbit");
    let mut films = Vec::new();
    for key in [0usize, 3, 8] {
        // The static scene: every channel's node set to its key value.
        let mut posed = doc.clone();
        posed.as_object_mut().unwrap().remove("animations");
        let mut time = 0.0;
        for ch in anim["channels"].as_array().unwrap() {
            let sampler = &anim["samplers"][ch["sampler"].as_u64().unwrap() as usize];
            let times = accessor_f32s(&doc, sampler["input"].as_u64().unwrap() as usize);
            let values = accessor_f32s(&doc, sampler["output"].as_u64().unwrap() as usize);
            let path = ch["target"]["path"].as_str().unwrap();
            let width = if path == "rotation" { 4 } else { 3 };
            let per_key = if sampler["interpolation"] == "CUBICSPLINE" {
                3
            } else {
                1
            };
            // The value: the middle of a cubic key's three elements.
            let at = (per_key * key + per_key / 2) * width;
            let node = ch["target"]["node"].as_u64().unwrap() as usize;
            posed["nodes"][node][path] = json!(values[at..at + width]);
            time = times[key];
        }
        let f = write_json(&dir, &format!("posed-{key}.gltf"), &posed);
        let animated = film_of(&path, Some(time));
        assert!(
            same_bits(&animated, &film_of(&f, None)),
            "key {key} at {time} s differs from its pose"
        );
        films.push(animated);
    }
    // The camera moves: the keys' images differ; unanimated is the first key.
    assert!(!same_bits(&films[0], &films[1]));
    assert!(same_bits(&films[0], &film_of(&path, None)));
    // Frame 1 at 2 frames per second is the key at 0.5 s (f32 time).
    assert!(same_bits(
        &film_of(&path, Some(1.0 / 2.0)),
        &film_of(&path, Some(f32_of(0.5)))
    ));
}

#[test]
fn orbit_stays_on_its_circle_between_keys() {
    // The eye turns about the y axis: its distance from the axis and its
    // height are the still scene's at every time, and it has turned by the
    // time's share of a full turn.
    let path = repo("scenes/teapot-orbit.gltf");
    let start = load(&path).unwrap().camera.unwrap();
    let radius = start.position.truncate_y();
    let angle0 = start.position.z.atan2(start.position.x);
    for t in [0.3, 1.1, 2.0, 3.7] {
        let cam = at(&path, t).camera.unwrap();
        let r = cam.position.truncate_y();
        assert!(
            (r - radius).abs() <= 5e-6 * radius,
            "t {t}: radius {r} vs {radius}"
        );
        assert!((cam.position.y - start.position.y).abs() <= 1e-6 * radius);
        // Turned by 2π t / 4 about +y (x → −z): the angle in the xz plane falls.
        let turned = angle0 - cam.position.z.atan2(cam.position.x);
        let want = std::f64::consts::TAU * t / 4.0;
        let diff = (turned - want).rem_euclid(std::f64::consts::TAU);
        assert!(
            diff.min(std::f64::consts::TAU - diff) < 1e-3,
            "t {t}: turned {turned} vs {want}"
        );
    }
}

trait XzLength {
    fn truncate_y(self) -> f64;
}

impl XzLength for DVec3 {
    /// The distance from the y axis.
    fn truncate_y(self) -> f64 {
        (self.x * self.x + self.z * self.z).sqrt()
    }
}

// ---------------------------------------------------------------------------
// Malformed animations
// ---------------------------------------------------------------------------

#[test]
fn malformed_animations_are_refused_with_their_path() {
    let dir = tmp_dir("anim-errors");
    let case = |name: &str, edit: &dyn Fn(&mut Value)| -> String {
        let mut d = doc();
        edit(&mut d);
        let f = write_json(&dir, &format!("{name}.gltf"), &d);
        // Without a time animations are not read at all.
        load(&f).unwrap_or_else(|e| panic!("{name} without a time: {e}"));
        load_err(&f, 0.5)
    };
    let e = case("matrix", &|d| {
        d["nodes"][0]["matrix"] = json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
        add_channel(
            d,
            0,
            "translation",
            "LINEAR",
            &[0.0, 1.0],
            &[vec![0.0; 3], vec![1.0; 3]],
        );
    });
    assert!(
        e.contains("animations[0].channels[0].target.node: nodes[0] has a matrix"),
        "{e}"
    );
    let e = case("decreasing", &|d| {
        add_channel(
            d,
            0,
            "translation",
            "LINEAR",
            &[1.0, 0.5],
            &[vec![0.0; 3], vec![1.0; 3]],
        );
    });
    assert!(e.contains("animations[0].samplers[0].input: key times must increase strictly: key 1 at 0.5 follows 1"), "{e}");
    let e = case("cubic-count", &|d| {
        add_channel(
            d,
            0,
            "scale",
            "CUBICSPLINE",
            &[0.0, 1.0],
            &[vec![1.0; 3], vec![2.0; 3]],
        );
    });
    assert!(
        e.contains("animations[0].samplers[0].output: 2 elements for 2 key times (3 a key"),
        "{e}"
    );
    let e = case("twice", &|d| {
        add_channel(
            d,
            1,
            "rotation",
            "STEP",
            &[0.0],
            &[vec![0.0, 0.0, 0.0, 1.0]],
        );
        add_channel(
            d,
            1,
            "rotation",
            "LINEAR",
            &[0.0],
            &[vec![0.0, 0.0, 0.0, 1.0]],
        );
    });
    assert!(e.contains("animations[0].channels[1]: the rotation of nodes[1] is animated by animations[0].channels[0] too"), "{e}");
    let e = case("zero-rotation", &|d| {
        add_channel(d, 1, "rotation", "STEP", &[0.0], &[vec![0.0; 4]]);
    });
    assert!(
        e.contains("animations[0].samplers[0].output") && e.contains("zero quaternion"),
        "{e}"
    );
    let e = case("vec3-rotation", &|d| {
        add_channel(d, 1, "rotation", "STEP", &[0.0], &[vec![0.0; 3]]);
    });
    assert!(e.contains("expected a Vec4, found Vec3"), "{e}");
    // Every message names the file.
    assert!(e.contains("vec3-rotation.gltf"), "{e}");
}
