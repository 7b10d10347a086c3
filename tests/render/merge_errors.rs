//! `patchtrace merge` refusing what is not one render's tiles: overlaps,
//! gaps, tiles of other options, scenes, sizes or formats, images without a
//! description, unreadable files, and EXR from PNG tiles; each with a clear
//! message naming the files, and no output file left behind. Also the
//! render options that choose a window or a time, refused when wrong.

use crate::common;
use common::formats::tmp_dir;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(rel)
        .display()
        .to_string()
}

/// Run patchtrace; (success, stderr).
fn run(args: &[String]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn s(x: &str) -> String {
    x.to_string()
}

/// Render `scene` (8 × 6, 1 spp, depth 1 unless `extra` says otherwise)
/// with `extra` options to `dir/name`.
fn tile(dir: &Path, name: &str, scene: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut args = vec![s("render"), repo(scene), s("-o"), out.display().to_string()];
    // The defaults of these tiles, unless `extra` sets them.
    for (k, v) in [
        ("--width", "8"),
        ("--height", "6"),
        ("--spp", "1"),
        ("--depth", "1"),
    ] {
        if !extra.contains(&k) {
            args.extend([s(k), s(v)]);
        }
    }
    args.extend(extra.iter().map(|a| s(a)));
    let (ok, err) = run(&args);
    assert!(ok, "{args:?}: {err}");
    out
}

/// Merge `tiles` into `dir/out`: must fail with a message holding every
/// one of `want`, and leave no output.
fn refused(dir: &Path, tiles: &[&PathBuf], out: &str, want: &[&str]) {
    let target = dir.join(out);
    let mut args = vec![s("merge")];
    args.extend(tiles.iter().map(|t| t.display().to_string()));
    args.extend([s("-o"), target.display().to_string()]);
    let (ok, err) = run(&args);
    assert!(!ok, "merge {tiles:?} succeeded");
    assert!(err.starts_with("error: "), "{err}");
    for w in want {
        assert!(err.contains(w), "expected `{w}` in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
    assert!(!target.exists(), "{out} was written");
}

#[test]
fn bad_merges_say_what_is_wrong() {
    let d = tmp_dir("merge-errors");
    let teapot = "scenes/teapot.gltf";
    let a = tile(&d, "a.png", teapot, &["--tile", "0/2"]);
    let b = tile(&d, "b.png", teapot, &["--tile", "1/2"]);
    // The good case first: these two make the image.
    let good = d.join("good.png");
    let (ok, err) = run(&[
        s("merge"),
        a.display().to_string(),
        b.display().to_string(),
        s("-o"),
        good.display().to_string(),
    ]);
    assert!(ok, "{err}");

    // Overlap: the same tile twice, and crop windows sharing pixels.
    refused(
        &d,
        &[&a, &b, &a],
        "o.png",
        &["a.png: overlaps", "a.png", "pixel (0, 0)", "rows 0..3"],
    );
    let left = tile(&d, "left.png", teapot, &["--crop", "0,0.6,0,1"]);
    let right = tile(&d, "right.png", teapot, &["--crop", "0.5,1,0,1"]);
    refused(
        &d,
        &[&left, &right],
        "o.png",
        &["right.png: overlaps", "left.png", "pixel (4, 0)"],
    );
    // Gap: one of three strips missing.
    let t0 = tile(&d, "t0.png", teapot, &["--tile", "0/3"]);
    let t2 = tile(&d, "t2.png", teapot, &["--tile", "2/3"]);
    refused(
        &d,
        &[&t0, &t2],
        "o.png",
        &["leave 16 of the 8 × 6 pixels uncovered", "first at (0, 2)"],
    );

    // Another render: other options, scene, size, time.
    let spp2 = tile(&d, "spp2.png", teapot, &["--tile", "1/2", "--spp", "2"]);
    refused(
        &d,
        &[&a, &spp2],
        "o.png",
        &[
            "spp2.png: a tile of another render than",
            "a.png",
            "spp is 2 here, 1 there",
        ],
    );
    let clip = tile(
        &d,
        "clip.png",
        teapot,
        &["--tile", "1/2", "--method", "clip"],
    );
    refused(
        &d,
        &[&a, &clip],
        "o.png",
        &["method is \"clip\" here, \"hybrid\" there"],
    );
    let rings = tile(&d, "rings.png", "scenes/rings.gltf", &["--tile", "1/2"]);
    refused(
        &d,
        &[&a, &rings],
        "o.png",
        &["rings.png: a tile of another render", "scene"],
    );
    let wide = tile(&d, "wide.png", teapot, &["--tile", "1/2", "--width", "9"]);
    refused(
        &d,
        &[&a, &wide],
        "o.png",
        &[
            "wide.png: a tile of a 9 × 6 image, but",
            "a.png is of a 8 × 6 image",
        ],
    );
    let timed = tile(&d, "timed.png", teapot, &["--tile", "1/2", "--time", "0.5"]);
    refused(
        &d,
        &[&a, &timed],
        "o.png",
        &["time is 0.5 here, null there"],
    );

    // Formats: mixed, and EXR asked of PNG tiles.
    let bx = tile(&d, "b.exr", teapot, &["--tile", "1/2"]);
    refused(
        &d,
        &[&a, &bx],
        "o.png",
        &["b.exr: an EXR tile, but", "a.png is a PNG tile"],
    );
    refused(&d, &[&a, &b], "o.exr", &["cannot write EXR from PNG tiles"]);

    // Not patchtrace's, not an image, not there.
    let foreign = d.join("foreign.png");
    image::RgbImage::new(8, 3).save(&foreign).unwrap();
    refused(
        &d,
        &[&a, &foreign],
        "o.png",
        &["foreign.png: no patchtrace description"],
    );
    let junk = d.join("junk.exr");
    std::fs::write(&junk, b"not an exr at all").unwrap();
    refused(&d, &[&junk], "o.png", &["junk.exr: not an OpenEXR file"]);
    let cut = d.join("cut.png");
    let bytes = std::fs::read(&b).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    refused(&d, &[&a, &cut], "o.png", &["cut.png"]);
    let missing = d.join("missing.png");
    refused(&d, &[&a, &missing], "o.png", &["missing.png"]);
    refused(&d, &[&a, &b], "o.jpg", &["o.jpg: unknown image format"]);
}

#[test]
fn window_and_time_options_are_checked_before_rendering() {
    let d = tmp_dir("merge-options");
    let out = d.join("x.png").display().to_string();
    let base = [
        s("render"),
        repo("scenes/teapot.gltf"),
        s("-o"),
        out.clone(),
        s("--width"),
        s("8"),
        s("--height"),
        s("6"),
    ];
    let bad = |extra: &[&str], want: &str| {
        let mut args = base.to_vec();
        args.extend(extra.iter().map(|a| s(a)));
        let (ok, err) = run(&args);
        assert!(!ok, "{extra:?} succeeded");
        assert!(err.contains(want), "{extra:?}: expected `{want}` in: {err}");
        assert!(!Path::new(&out).exists());
    };
    bad(&["--tile", "2/2"], "the index must be below 2");
    bad(&["--tile", "0/49"], "splits into 1 to 48 tiles");
    bad(&["--tile", "1"], "expected I/N");
    bad(&["--crop", "0.5,0.2,0,1"], "expected x0 < x1");
    bad(&["--crop", "0,1,0"], "expected x0,x1,y0,y1");
    // Columns ⌈8 · 0.51⌉ = 5 to ⌈8 · 0.55⌉ = 5: none.
    bad(
        &["--crop", "0.51,0.55,0,1"],
        "holds no pixel of the 8 × 6 image",
    );
    bad(
        &["--crop", "0,1,0,1", "--tile", "0/2"],
        "cannot be used with",
    );
    bad(&["--frame", "3"], "--fps");
    bad(
        &["--frame", "3", "--fps", "0"],
        "--fps must be a positive number",
    );
    bad(&["--time", "inf"], "--time must be a finite number");
    // A time on a scene without animations renders it as it stands.
    let mut args = base.to_vec();
    args.extend([
        s("--time"),
        s("2.5"),
        s("--spp"),
        s("1"),
        s("--depth"),
        s("1"),
    ]);
    let (ok, err) = run(&args);
    assert!(ok, "{err}");
}
