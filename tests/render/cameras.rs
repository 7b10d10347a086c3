//! Cameras through the binary: orthographic cameras against hit depths
//! worked out on a plane, `--camera` by number and name, `--look-at` and
//! `--fov` against glTF cameras posed the same way (pixel for pixel),
//! `--scene`, `--z-up` against points turned by hand, and the warning for
//! an aspect ratio the image does not follow.

use crate::common;

use common::cli::{exr_channel, ok, refused, run};
use common::formats::{doc_with_surface, tmp_dir, write_json};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The plane `z = −5 + x/2` as one flat bilinear patch over `[−10, 10]²`
/// (its corners form a parallelogram, so the patch is exactly the plane).
fn plane() -> Value {
    json!({"type": "bezier", "degree": [1, 1],
           "points": [[-10, -10, -10], [10, -10, 0], [-10, 10, -10], [10, 10, 0]]})
}

/// A document: node 0 the plane (with a fallback triangle glTF viewers show),
/// then one node per `(name, camera index, node fields)` of `cameras`.
fn doc(cameras: &[Value], camera_nodes: &[(&str, usize, Value)]) -> Value {
    let mut nodes = vec![json!({"name": "plane", "mesh": 0})];
    for (name, cam, fields) in camera_nodes {
        let mut n = json!({"name": name, "camera": cam});
        for (k, v) in fields.as_object().unwrap() {
            n[k] = v.clone();
        }
        nodes.push(n);
    }
    let roots: Vec<usize> = (0..nodes.len()).collect();
    let mut d = doc_with_surface(plane());
    d["nodes"] = json!(nodes);
    d["scenes"] = json!([{"nodes": roots}]);
    d["cameras"] = json!(cameras);
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn render(scene: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "render",
        s(scene),
        "-o",
        s(out),
        "--spp",
        "1",
        "--depth",
        "1",
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

fn bytes(p: &PathBuf) -> Vec<u8> {
    // The pixels, not the file: each image's description names its own
    // scene and options.
    image::open(p).unwrap().to_rgb8().into_raw()
}

/// An orthographic camera at the origin looking down −Z, 2 × 1 half
/// extents, at 64 × 32: the ray through pixel centre `(i, j)` leaves
/// `(x, y, 0)` with `x = 2 (2 (i + ½)/64 − 1)`, `y = 1 − 2 (j + ½)/32`, and
/// meets the plane at depth `5 − x/2` from the camera's plane. A perspective
/// camera would see depths growing away from the centre.
#[test]
fn orthographic_depths_match_the_plane() {
    let dir = tmp_dir("cam-ortho");
    let d = doc(
        &[json!({"type": "orthographic",
                 "orthographic": {"xmag": 2.0, "ymag": 1.0, "znear": 0.01, "zfar": 100.0}})],
        &[("ortho", 0, json!({}))],
    );
    let scene = write_json(&dir, "ortho.gltf", &d);
    let out = dir.join("o.exr");
    let err = render(&scene, &out, &["--width", "64"]);
    assert!(!err.contains("warning"), "{err}");
    let z = exr_channel(&out, "Z");
    let id = exr_channel(&out, "surface_id");
    assert_eq!(z.len(), 64 * 32, "the height follows xmag / ymag");
    for j in 0..32 {
        for i in 0..64 {
            let x = 2.0 * (2.0 * (i as f64 + 0.5) / 64.0 - 1.0);
            let want = 5.0 - 0.5 * x;
            let got = z[j * 64 + i] as f64;
            assert!(
                (got - want).abs() < 1e-5 * want,
                "pixel ({i}, {j}): {got} against {want}"
            );
            assert_eq!(id[j * 64 + i], 0.0);
        }
    }
    // `info` lists it as orthographic.
    let o = run(&["info", s(&scene)]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("orthographic half height 1"), "{text}");
    // A zero magnification is refused with its path.
    let mut bad = d.clone();
    bad["cameras"][0]["orthographic"]["ymag"] = json!(0.0);
    let bad = write_json(&dir, "bad.gltf", &bad);
    refused(
        &["render", s(&bad), "-o", s(&out)],
        "cameras[0].orthographic.ymag: must be a number > 0",
    );
}

/// Three cameras: `front` at the origin, `side` at (6, 0, −5) looking down
/// −X (a matrix of exact columns: right −Z, up Y, back X), and `side30`
/// there too with a 30° field of view. `--look-at` from the front camera
/// to that pose, and `--fov 30`, give the same images byte for byte; so do
/// `--camera` by number and by name.
#[test]
fn look_at_and_fov_equal_posed_cameras() {
    let dir = tmp_dir("cam-look-at");
    let side = json!({"matrix": [0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 0, 6, 0, -5, 1]});
    let d = doc(
        &[
            json!({"type": "perspective", "perspective": {"yfov": 0.6, "znear": 0.01}}),
            json!({"type": "perspective",
                   "perspective": {"yfov": 30f64.to_radians(), "znear": 0.01}}),
        ],
        &[
            ("front", 0, json!({})),
            ("side", 0, side.clone()),
            ("side30", 1, side),
        ],
    );
    let scene = write_json(&dir, "cams.gltf", &d);
    let png = |name: &str, extra: &[&str]| {
        let out = dir.join(format!("{name}.png"));
        let mut args = vec!["--width", "48", "--height", "40"];
        args.extend_from_slice(extra);
        render(&scene, &out, &args);
        bytes(&out)
    };
    let side = png("side", &["--camera", "side"]);
    assert_eq!(png("one", &["--camera", "1"]), side, "--camera 1 is `side`");
    let look = "6,0,-5,0,0,-5,0,1,0";
    assert_eq!(png("look", &["--look-at", look]), side);
    assert_eq!(
        png(
            "look30",
            &["--camera", "front", "--look-at", look, "--fov", "30"]
        ),
        png("side30", &["--camera", "side30"])
    );
    // The default is the first camera, and differs from the side view.
    let front = png("front", &[]);
    assert_eq!(png("zero", &["--camera", "0"]), front);
    assert_ne!(front, side);

    let out = dir.join("x.png");
    let o = s(&out);
    refused(
        &["render", s(&scene), "-o", o, "--camera", "7"],
        "the scene has 3 camera(s)",
    );
    refused(
        &["render", s(&scene), "-o", o, "--camera", "top"],
        "no camera has that name",
    );
    refused(
        &["render", s(&scene), "-o", o, "--look-at", "1,2,3"],
        "nine comma-separated",
    );
    refused(
        &[
            "render",
            s(&scene),
            "-o",
            o,
            "--look-at",
            "1,1,1,1,1,1,0,1,0",
        ],
        "must differ",
    );
    refused(
        &["render", s(&scene), "-o", o, "--fov", "180"],
        "--fov must be in (0, 180)",
    );
}

/// `--scene 1` renders the file's second scene: the same image as a file
/// holding only that scene; a scene that does not exist is named.
#[test]
fn scene_index_picks_the_scene() {
    let dir = tmp_dir("cam-scene");
    let cam = json!({"type": "perspective", "perspective": {"yfov": 0.6, "znear": 0.01}});
    let mut two = doc(&[cam], &[("front", 0, json!({}))]);
    // Scene 1 (nodes 0 and 1): the plane moved 12 to the right, half out
    // of view; scene 0 (nodes 2 and 1): the plane where it is; both seen by
    // the same camera.
    two["nodes"][0]["translation"] = json!([12, 0, 0]);
    two["nodes"]
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "plane", "mesh": 0}));
    two["scenes"] = json!([{"nodes": [2, 1]}, {"nodes": [0, 1]}]);
    let both = write_json(&dir, "two.gltf", &two);
    let mut one = two.clone();
    one["scenes"] = json!([{"nodes": [0, 1]}]);
    let only = write_json(&dir, "one.gltf", &one);
    let (a, b, c) = (dir.join("a.png"), dir.join("b.png"), dir.join("c.png"));
    render(&both, &a, &["--width", "32", "--scene", "1"]);
    render(&only, &b, &["--width", "32"]);
    render(&both, &c, &["--width", "32"]);
    assert!(
        bytes(&a) == bytes(&b),
        "scene 1 against the file of scene 1 alone"
    );
    assert!(bytes(&a) != bytes(&c), "the default scene is scene 0");
    refused(
        &["render", s(&both), "-o", s(&a), "--scene", "2"],
        "scenes: no scene 2: the file has 2 (0 to 1)",
    );
}

/// `--z-up` on a patch file: the same image as the file with every point
/// `(x, y, z)` turned to `(x, z, −y)` by the test.
#[test]
fn z_up_equals_points_turned_by_hand() {
    let dir = tmp_dir("cam-z-up");
    let pts = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.3],
        [0.0, 1.0, 0.6],
        [1.0, 1.0, 1.5],
    ];
    let write = |name: &str, f: &dyn Fn([f64; 3]) -> [f64; 3]| {
        let mut text = String::from("1\n1 1\n");
        for p in pts {
            let q = f(p);
            text += &format!("{} {} {}\n", q[0], q[1], q[2]);
        }
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let z_up = write("z.bpt", &|p| p);
    let y_up = write("y.bpt", &|[x, y, z]| [x, z, -y]);
    let (a, b, c) = (dir.join("a.png"), dir.join("b.png"), dir.join("c.png"));
    render(&z_up, &a, &["--width", "40", "--z-up"]);
    render(&y_up, &b, &["--width", "40"]);
    render(&z_up, &c, &["--width", "40"]);
    assert_eq!(bytes(&a), bytes(&b));
    assert_ne!(bytes(&a), bytes(&c));
    refused(
        &["render", "scenes/teapot.gltf", "-o", s(&a), "--z-up"],
        "--z-up is for patch files",
    );
}

/// A camera of aspect ratio 2 rendered at 128 × 128 warns (and says what
/// is done); at 128 × 64, or with the height left to follow, it does not.
#[test]
fn an_aspect_ratio_the_image_does_not_follow_warns() {
    let dir = tmp_dir("cam-aspect");
    let d = doc(
        &[json!({"type": "perspective",
                 "perspective": {"yfov": 0.6, "aspectRatio": 2.0, "znear": 0.01}})],
        &[("front", 0, json!({}))],
    );
    let scene = write_json(&dir, "wide.gltf", &d);
    let out = dir.join("x.png");
    let err = render(&scene, &out, &["--width", "16", "--height", "16"]);
    assert!(
        err.contains("warning: the camera's aspect ratio is 2 but the image is 16 × 16")
            && err.contains("vertical view and square pixels"),
        "{err}"
    );
    for size in [&["--width", "16", "--height", "8"][..], &["--width", "16"]] {
        let err = render(&scene, &out, size);
        assert!(!err.contains("warning"), "{size:?}: {err}");
    }
}
