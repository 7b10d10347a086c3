//! The checked-in STEP models through the command line: each converts to
//! `.gltf` and `.glb` without a warning, passes the Khronos glTF validator
//! with no error, loads back with its faces, renders, and `compare` runs
//! on it (the Embree baseline on the fallback tessellation of the trimmed
//! faces); and `scenes/step-assembly.gltf` is the assembly converted.

use crate::common;
use common::cli::run;
use common::formats::khronos_validator_report;
use patchtrace::scene::{load_scene, LoadOptions};

const MODELS: [(&str, usize); 5] = [
    ("filleted_box", 26),
    ("holed_part", 13),
    ("loft", 3),
    ("revolved", 8),
    // 6 plate faces and 4 post faces, the post placed twice.
    ("assembly", 14),
];

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("patchtrace-step-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn every_model_converts_validates_loads_and_renders() {
    let d = dir();
    for (name, faces) in MODELS {
        let input = format!("tests/fixtures/step/{name}.step");
        for ext in ["gltf", "glb"] {
            let out = d.join(format!("{name}.{ext}"));
            let o = run(&["convert", "step", &input, "-o", out.to_str().unwrap()]);
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert!(o.status.success(), "{name}: {stderr}");
            assert!(!stderr.contains("warning"), "{name}: {stderr}");
            if let Some(report) = khronos_validator_report(&[&out]) {
                assert!(
                    report.contains(" 0 error(s), 0 warning(s)"),
                    "{name}.{ext}: {report}"
                );
            }
            let scene = load_scene(&out, &LoadOptions::default()).unwrap();
            assert_eq!(scene.surface_count(), faces, "{name}.{ext}");
            assert!(scene.camera.is_some() && !scene.lights.is_empty());
        }
        let png = d.join(format!("{name}.png"));
        let gltf = d.join(format!("{name}.gltf"));
        let o = run(&[
            "render",
            gltf.to_str().unwrap(),
            "-o",
            png.to_str().unwrap(),
            "--width",
            "48",
            "--height",
            "36",
            "--spp",
            "1",
        ]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        // Something was hit: not every pixel is the background.
        let img = image::open(&png).unwrap().to_rgb8();
        let first = *img.get_pixel(0, 0);
        let centre = *img.get_pixel(24, 18);
        assert_ne!(first, centre, "{name}: the model is not in the picture");
    }
}

#[cfg(feature = "embree")]
#[test]
fn compare_runs_on_a_converted_model() {
    let d = dir();
    let gltf = d.join("holed_part-compare.gltf");
    let o = run(&[
        "convert",
        "step",
        "tests/fixtures/step/holed_part.step",
        "-o",
        gltf.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let report = d.join("holed_part-report.json");
    let o = run(&[
        "compare",
        gltf.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
        "--width",
        "48",
        "--height",
        "36",
        "--tolerances",
        "1e-4",
        "--tess-tolerances",
        "1e-3",
        "--threads",
        "2",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(report.exists());
}

/// `scenes/step-assembly.gltf` is the checked-in assembly converted: the
/// command reproduces its bytes, and the Khronos validator finds it clean.
#[test]
fn the_checked_in_step_scene_regenerates_exactly() {
    let d = dir();
    let out = d.join("step-assembly.gltf");
    let o = run(&[
        "convert",
        "step",
        "tests/fixtures/step/assembly.step",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let checked_in = common::cli::root().join("scenes/step-assembly.gltf");
    assert!(
        std::fs::read(&out).unwrap() == std::fs::read(&checked_in).unwrap(),
        "scenes/step-assembly.gltf differs from its regeneration; rerun `patchtrace convert step tests/fixtures/step/assembly.step -o scenes/step-assembly.gltf`"
    );
    if let Some(report) = khronos_validator_report(&[&checked_in]) {
        assert!(report.contains(" 0 error(s), 0 warning(s)"), "{report}");
    }
}
