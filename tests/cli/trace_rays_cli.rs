//! `patchtrace trace-rays` through the binary: output format, order, the
//! surface's own parameters, and bad input naming the line.

use std::process::Command;

fn run(rays: &str, method: &str) -> (bool, String, String) {
    // One folder per call: tests run in parallel.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = CALLS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("pt-trace-{}-{k}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rin = dir.join("rays.jsonl");
    let out = dir.join("hits.jsonl");
    std::fs::write(&rin, rays).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .args(["trace-rays", "scenes/teapot.bpt", "--rays"])
        .arg(&rin)
        .arg("-o")
        .arg(&out)
        .args(["--method", method])
        .output()
        .unwrap();
    let hits = std::fs::read_to_string(&out).unwrap_or_default();
    (
        o.status.success(),
        hits,
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn rays_at_the_knob_top_and_a_miss() {
    // The knob's top is the collapsed point (0, 0, 3.15) of the data (z up):
    // a ray straight down hits it with normal +z. A ray far to the side misses.
    let rays = "{\"o\": [0, 0, 10], \"d\": [0, 0, -1], \"line\": 0}\n\
                {\"o\": [50, 0, 10], \"d\": [0, 0, -1]}\n\
                {\"o\": [0, 0, 10], \"d\": [0, 0, -2], \"tmax\": 3.0}\n";
    for method in ["clip", "hybrid"] {
        let (ok, hits, err) = run(rays, method);
        assert!(ok, "{err}");
        assert!(err.contains("Mrays/s"), "rays/s on stderr: {err}");
        let lines: Vec<serde_json::Value> = hits
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 3);
        let h = &lines[0];
        assert_eq!(h["hit"], true);
        let t = h["t"].as_f64().unwrap();
        assert!((t - (10.0 - 3.15)).abs() < 1e-9, "t = {t}");
        let n: Vec<f64> = h["n"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!((n[2] - 1.0).abs() < 1e-9, "normal {n:?}");
        let s = h["surface"].as_u64().unwrap();
        assert!((20..=23).contains(&s), "a knob patch, got {s}");
        assert_eq!(lines[1]["hit"], false);
        // d has length 2, so t halves; tmax 3 < 3.425 excludes the knob.
        assert_eq!(lines[2]["hit"], false);
    }
}

#[test]
fn a_bad_line_is_an_error_naming_it() {
    let rays = "{\"o\": [0, 0, 10], \"d\": [0, 0, -1]}\n{\"o\": [0, 0], \"d\": [0, 0, -1]}\n";
    let (ok, _, err) = run(rays, "clip");
    assert!(!ok);
    assert!(err.contains("rays.jsonl:2"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let (ok, _, err) = run("{\"o\": [0, 0, 10], \"d\": [0, 0, 0]}\n", "clip");
    assert!(
        !ok && err.contains(":1:") && err.contains("non-zero"),
        "{err}"
    );
}
