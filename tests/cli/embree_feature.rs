//! `patchtrace render --method embree` through the binary, on the teapot at
//! 8×8 pixels. Without the `embree` cargo feature the command fails, writes
//! no image and says how to get the feature (install `libembree-dev`, build
//! with `--features embree`); with the feature it renders through Embree and
//! writes a PNG of the requested size showing the teapot.

use std::path::{Path, PathBuf};
use std::process::Output;

/// The output image of one test, in a fresh folder (tests run in parallel).
fn fresh_png(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "patchtrace-embree-feature-{}-{test}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join("teapot.png")
}

/// `patchtrace render scenes/teapot.bpt --width 8 --height 8 --method embree
/// -o <png>`.
fn render_teapot_with_embree(png: &Path) -> Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "render",
            "scenes/teapot.bpt",
            "--width",
            "8",
            "--height",
            "8",
        ])
        .args(["--method", "embree", "-o"])
        .arg(png)
        .output()
        .expect("the binary runs")
}

#[cfg(not(feature = "embree"))]
#[test]
fn without_the_feature_render_method_embree_fails_and_says_how_to_get_it() {
    let png = fresh_png("without");
    let out = render_teapot_with_embree(&png);
    let stderr = String::from_utf8_lossy(&out.stderr);
    // An error exit (1), not a panic (101) or a signal.
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("apt-get install libembree-dev"), "{stderr}");
    assert!(stderr.contains("--features embree"), "{stderr}");
    assert!(!png.exists(), "no image without a backend");
}

#[cfg(feature = "embree")]
#[test]
fn with_the_feature_render_method_embree_writes_a_png() {
    let png = fresh_png("with");
    let out = render_teapot_with_embree(&png);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    // Embree did the tracing: the CLI reports its tessellation.
    assert!(
        stderr.contains("embree: ") && stderr.contains(" triangles"),
        "{stderr}"
    );
    let bytes = std::fs::read(&png).expect("the image is written");
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "not a PNG signature"
    );
    let image = image::load_from_memory(&bytes)
        .expect("a readable PNG")
        .to_rgb8();
    assert_eq!(image.dimensions(), (8, 8));
    // Something was traced: the teapot fills part of the frame, so not every
    // pixel is the background's colour.
    let first = image.get_pixel(0, 0);
    assert!(
        image.pixels().any(|p| p != first),
        "a uniform image: {first:?} everywhere"
    );
}
