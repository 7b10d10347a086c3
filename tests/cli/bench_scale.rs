//! `patchtrace bench-scale` end to end on tiny fields: it generates the
//! scenes it is asked for, measures each backend in a process of its own,
//! and reports what the renderer counted (not what it was asked for).

use serde_json::Value;
use std::process::Command;

#[test]
fn bench_scale_generates_measures_and_reports_each_run() {
    let dir = std::env::temp_dir().join(format!("patchtrace-bench-scale-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let report = dir.join("report.json");
    let plot = dir.join("plot.svg");
    let o = Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .arg("bench-scale")
        .arg("--dir")
        .arg(&dir)
        .args([
            "--sizes",
            "64,200",
            "--instances",
            "5",
            "--resolution",
            "24",
        ])
        .args(["--tess-tolerances", "1e-2", "--threads", "2"])
        .arg("--json")
        .arg(&report)
        .arg("--plot")
        .arg(&plot)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let runs = v["runs"].as_array().unwrap();
    let backends = if patchtrace::accel::embree_available() {
        2
    } else {
        1
    };
    assert_eq!(runs.len(), 3 * backends);
    // 64 and 200 patches are 2 and 7 teapots of 32; 5 instanced teapots.
    let want = [(64, 64, false), (224, 224, false), (160, 32, true)];
    for (k, &(placed, stored, instanced)) in want.iter().enumerate() {
        for r in &runs[k * backends..(k + 1) * backends] {
            assert_eq!(r["patches_placed"], placed, "{r}");
            assert_eq!(r["instanced"], instanced);
            assert!(r["skipped"].is_null());
            let t = |key: &str| r[key].as_f64().unwrap();
            // The process's whole life holds its parts.
            assert!(
                t("first_image_seconds")
                    >= t("load_seconds") + t("setup_seconds") + t("render_seconds")
            );
            if r["backend"] == "exact hybrid" {
                assert_eq!(r["patches_stored"], stored);
                assert!(r["accel_bytes"].as_u64().unwrap() > 0);
            }
            if cfg!(target_os = "linux") {
                assert!(r["peak_rss_bytes"].as_u64().unwrap() > 1 << 20);
            }
        }
    }
    assert!(
        stdout.contains("| field-64 | 64 | exact hybrid |"),
        "{stdout}"
    );
    assert!(std::fs::read_to_string(&plot).unwrap().starts_with("<svg"));
    // The scenes stay for the next run: nothing is generated again.
    assert!(dir.join("field-200.glb").exists() && dir.join("field-5-instanced.glb").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
