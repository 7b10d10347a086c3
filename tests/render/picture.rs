//! The picture options through the binary: `--exposure` scales linear EXR
//! values by 2^stops, `--tonemap reinhard` maps PNG codes by x / (1 + x)
//! (checked against the EXR's values with this file's own sRGB formula),
//! `--background` as a colour fills the misses exactly, and as an
//! equirectangular EXR it shows the texels the documented mapping names.

use crate::common;

use common::cli::{exr_channel, ok, png_rgb, refused};
use common::formats::tmp_dir;
use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Render the teapot (small, 1 sample per pixel) with `extra`.
fn teapot(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "render",
        "scenes/teapot.gltf",
        "-o",
        s(out),
        "--width",
        "40",
        "--spp",
        "1",
    ];
    args.extend_from_slice(extra);
    ok(&args);
}

#[test]
fn exposure_doubles_linear_values_per_stop() {
    let dir = tmp_dir("pic-exposure");
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    teapot(&a, &[]);
    teapot(&b, &["--exposure", "1"]);
    for c in ["R", "G", "B"] {
        let (x, y) = (exr_channel(&a, c), exr_channel(&b, c));
        assert!(x.iter().any(|v| *v > 0.0));
        for (k, (x, y)) in x.iter().zip(&y).enumerate() {
            assert_eq!(2.0 * x, *y, "{c} at {k}");
        }
    }
    assert_eq!(
        exr_channel(&a, "Z"),
        exr_channel(&b, "Z"),
        "depth untouched"
    );
    refused(
        &[
            "render",
            "scenes/teapot.gltf",
            "-o",
            s(&a),
            "--exposure",
            "100",
        ],
        "--exposure must be a number of stops",
    );
}

/// The sRGB code of linear `v` in [0, 1], written out here.
fn srgb8(v: f64) -> u8 {
    let e = if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (e * 255.0 + 0.5).floor() as u8
}

#[test]
fn reinhard_codes_follow_the_linear_values() {
    let dir = tmp_dir("pic-tonemap");
    let (exr, png, clamp) = (dir.join("a.exr"), dir.join("a.png"), dir.join("c.png"));
    // 3 stops up: the lit side of the teapot goes well above 1.
    teapot(&exr, &["--exposure", "3"]);
    teapot(&png, &["--exposure", "3", "--tonemap", "reinhard"]);
    teapot(&clamp, &["--exposure", "3"]);
    let (_, _, codes) = png_rgb(&std::fs::read(&png).unwrap());
    let (_, _, clamped) = png_rgb(&std::fs::read(&clamp).unwrap());
    let rgb = [
        exr_channel(&exr, "R"),
        exr_channel(&exr, "G"),
        exr_channel(&exr, "B"),
    ];
    let mut above = 0;
    for (k, code) in codes.iter().enumerate() {
        let v = rgb[k % 3][k / 3] as f64;
        above += (v > 1.0) as usize;
        assert_eq!(
            *code,
            srgb8(v / (1.0 + v)),
            "channel {} of pixel {}: {v}",
            k % 3,
            k / 3
        );
        assert_eq!(clamped[k], srgb8(v.min(1.0)), "clamped, at {k}");
    }
    assert!(above > 100, "only {above} values above 1");
}

#[test]
fn a_background_colour_fills_the_misses() {
    let dir = tmp_dir("pic-colour");
    let out = dir.join("a.exr");
    // The patch file: no floor, so the framed teapot leaves misses around.
    ok(&[
        "render",
        "scenes/teapot.bpt",
        "-o",
        s(&out),
        "--width",
        "40",
        "--spp",
        "1",
        "--background",
        "0.25,0.5,1",
    ]);
    let id = exr_channel(&out, "surface_id");
    let z = exr_channel(&out, "Z");
    let rgb = [
        exr_channel(&out, "R"),
        exr_channel(&out, "G"),
        exr_channel(&out, "B"),
    ];
    let mut misses = 0;
    for k in 0..id.len() {
        if z[k].is_infinite() {
            misses += 1;
            assert_eq!(
                [rgb[0][k], rgb[1][k], rgb[2][k]],
                [0.25, 0.5, 1.0],
                "pixel {k}"
            );
        }
    }
    assert!(misses > 100, "{misses} misses");
    refused(
        &[
            "render",
            "scenes/teapot.gltf",
            "-o",
            s(&out),
            "--background",
            "1,2",
        ],
        "expected a linear colour R,G,B",
    );
}

/// A 32 × 16 environment whose red is its column centre and green its row
/// centre (in texels): bilinear filtering gives red `32 u` and green
/// `16 v` at image coordinates `(u, v)`. A camera at the origin looking
/// down −Z (yfov 0.6) with the scene's only patch behind it sees, through
/// pixel centre `(i, j)`, the direction `d = −Z + x·tan(0.3)·a·X +
/// y·tan(0.3)·Y`, so red `32 (½ + atan2(d.x, −d.z) / 2π)` and green
/// `16 acos(d.y / |d|) / π`.
#[test]
fn an_environment_shows_the_documented_texels() {
    let dir = tmp_dir("pic-env");
    let (w, h) = (32usize, 16usize);
    let env = dir.join("sky.exr");
    exr::prelude::write_rgb_file(&env, w, h, |x, y| (x as f32 + 0.5, y as f32 + 0.5, 0.0f32))
        .unwrap();
    let mut scene = common::formats::doc_with_surface(serde_json::json!({
        "type": "bezier", "degree": [1, 1],
        "points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]}));
    scene["nodes"] = serde_json::json!([{"mesh": 0, "translation": [0, 0, 50]}, {"camera": 0}]);
    scene["scenes"] = serde_json::json!([{"nodes": [0, 1]}]);
    scene["cameras"] =
        serde_json::json!([{"type": "perspective", "perspective": {"yfov": 0.6, "znear": 0.01}}]);
    let file = common::formats::write_json(&dir, "env.gltf", &scene);
    let out = dir.join("a.exr");
    let (iw, ih) = (48usize, 30usize);
    ok(&[
        "render",
        s(&file),
        "-o",
        s(&out),
        "--width",
        "48",
        "--height",
        "30",
        "--spp",
        "1",
        "--background",
        s(&env),
    ]);
    let (r, g) = (exr_channel(&out, "R"), exr_channel(&out, "G"));
    let (t, a) = ((0.3f64).tan(), iw as f64 / ih as f64);
    for j in 0..ih {
        for i in 0..iw {
            let x = 2.0 * (i as f64 + 0.5) / iw as f64 - 1.0;
            let y = 1.0 - 2.0 * (j as f64 + 0.5) / ih as f64;
            let (dx, dy, dz) = (x * t * a, y * t, -1.0f64);
            let len = (dx * dx + dy * dy + dz * dz).sqrt();
            let u = 0.5 + dx.atan2(-dz) / std::f64::consts::TAU;
            let v = (dy / len).acos() / std::f64::consts::PI;
            let k = j * iw + i;
            assert!(
                (r[k] as f64 - w as f64 * u).abs() < 1e-4,
                "red at ({i}, {j}): {}",
                r[k]
            );
            assert!(
                (g[k] as f64 - h as f64 * v).abs() < 1e-4,
                "green at ({i}, {j}): {}",
                g[k]
            );
        }
    }
    let missing = dir.join("none.exr");
    refused(
        &[
            "render",
            s(&file),
            "-o",
            s(&out),
            "--background",
            s(&missing),
        ],
        "cannot use it as an environment",
    );
}
