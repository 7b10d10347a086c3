//! `patchtrace compare` through the binary on the teapot at a tiny size:
//! both files written, every field present, the hybrid exact, Embree's error
//! falling with its tessellation tolerance. (FLIP and PSNR have unit tests in
//! `src/compare/metrics.rs`; a few more here through the public API.)

use patchtrace::compare::metrics::{flip_mean, psnr_db, DEFAULT_PPD};
use serde_json::Value;
use std::process::Command;

#[test]
fn flip_and_psnr_through_the_public_api() {
    let a: Vec<[f32; 3]> = (0..24 * 24)
        .map(|i| [(i % 24) as f32 / 24.0, 0.5, 0.2])
        .collect();
    assert_eq!(flip_mean(&a, &a, 24, 24, DEFAULT_PPD), 0.0);
    assert_eq!(psnr_db(&a, &a), f64::INFINITY);
    let b = vec![[0.0f32; 3]; 24 * 24];
    let w = vec![[1.0f32; 3]; 24 * 24];
    let f = flip_mean(&b, &w, 24, 24, DEFAULT_PPD);
    assert!(f > 0.9 && f <= 1.0, "{f}");
}

#[test]
fn compare_writes_a_complete_report_and_plot() {
    let dir = std::env::temp_dir().join(format!("pt-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("report.json");
    let svg = dir.join("report.svg");
    let o = Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .args(["compare", "scenes/teapot.gltf", "--report"])
        .arg(&json)
        .arg("--plot")
        .arg(&svg)
        .args(["--width", "48", "--height", "48"])
        .args([
            "--tolerances",
            "1e-4,1e-10",
            "--tess-tolerances",
            "1e-2,1e-4",
        ])
        .args(["--threads", "2"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("| hybrid |"), "{stdout}");

    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.starts_with("<svg") && plot.contains("</svg>"));
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for k in [
        "version",
        "scene",
        "width",
        "height",
        "machine",
        "reference",
        "exact",
        "embree",
    ] {
        assert!(r.get(k).is_some(), "missing {k}");
    }
    assert_eq!(r["width"], 48);
    assert!(r["machine"]["nproc"].as_u64().unwrap() >= 1);
    assert!(r["machine"]["cpu"].is_string());
    let common = [
        "setup_seconds",
        "trace_seconds",
        "memory_bytes",
        "hit_error_max",
        "hit_error_mean",
        "hit_error_p99",
        "normal_error_max_deg",
        "silhouette_mismatch_pixels",
        "flip_mean",
        "psnr_db",
        "render_seconds",
        "render_4spp_seconds",
    ];
    let exact = r["exact"].as_array().unwrap();
    assert_eq!(exact.len(), 2);
    for e in exact {
        for k in common.iter().chain(&["method", "tolerance"]) {
            assert!(e.get(k).is_some(), "exact entry lacks {k}: {e}");
        }
        assert_eq!(e["method"], "hybrid");
    }
    // Both renders were timed.
    for e in exact {
        for k in ["render_seconds", "render_4spp_seconds"] {
            assert!(e[k].as_f64().unwrap() > 0.0, "{k}: {e}");
        }
    }
    let e10 = exact.iter().find(|e| e["tolerance"] == 1e-10).unwrap();
    assert!(e10["hit_error_max"].as_f64().unwrap() <= 1e-9, "{e10}");
    assert_eq!(e10["silhouette_mismatch_pixels"], 0);

    let embree = r["embree"].as_array().unwrap();
    if cfg!(feature = "embree") {
        assert_eq!(embree.len(), 2);
        for e in embree {
            for k in common.iter().chain(&["tess_tolerance", "triangles"]) {
                assert!(e.get(k).is_some(), "embree entry lacks {k}: {e}");
            }
        }
        let (coarse, fine) = (&embree[0], &embree[1]);
        assert!(fine["triangles"].as_u64() > coarse["triangles"].as_u64());
        for k in [
            "hit_error_mean",
            "hit_error_p99",
            "hit_error_max_same_surface",
        ] {
            assert!(
                fine[k].as_f64().unwrap() < coarse[k].as_f64().unwrap(),
                "{k}: {fine} against {coarse}"
            );
        }
    } else {
        assert!(embree.is_empty());
        assert!(r["embree_note"]
            .as_str()
            .unwrap()
            .contains("--features embree"));
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn render_method_embree_without_the_feature_fails_cleanly() {
    if cfg!(feature = "embree") {
        return;
    }
    let out = std::env::temp_dir().join(format!("pt-embree-{}.png", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .args([
            "render",
            "scenes/teapot.gltf",
            "--method",
            "embree",
            "--width",
            "8",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        stderr.contains(patchtrace::accel::EMBREE_MISSING),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}
