//! Limits every command applies before it starts work, through the binary:
//! absurd thread counts and image sizes are refused at once (they used to
//! hang with thousands of threads, or abort on a 75 GB allocation), the
//! tolerance has one rule everywhere, and a bench of a scene without
//! reflections prints no NaN speed-ups.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// Run the binary with `args`, killed (and the test failed) after 120 s.
fn run(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .args(args)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("patchtrace {args:?} still running after 120 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn refused(args: &[&str], message: &str) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(err.contains(message), "{args:?}: {err}");
}

fn out(name: &str) -> String {
    std::env::temp_dir()
        .join(format!("patchtrace-limits-{}-{name}", std::process::id()))
        .display()
        .to_string()
}

#[test]
fn absurd_thread_counts_are_refused_by_every_command() {
    let png = out("t.png");
    let hits = out("t.jsonl");
    let rays = out("rays.jsonl");
    std::fs::write(&rays, "{\"o\":[0,10,0],\"d\":[0,-1,0]}\n").unwrap();
    let msg = "--threads 100000 is more than";
    refused(
        &[
            "render",
            "scenes/teapot.gltf",
            "-o",
            &png,
            "--width",
            "96",
            "--threads",
            "100000",
        ],
        msg,
    );
    refused(
        &[
            "bench",
            "scenes/teapot.gltf",
            "--width",
            "16",
            "--height",
            "16",
            "--threads",
            "100000",
        ],
        msg,
    );
    refused(
        &[
            "trace-rays",
            "scenes/teapot.bpt",
            "--rays",
            &rays,
            "-o",
            &hits,
            "--threads",
            "100000",
        ],
        msg,
    );
    let report = out("r.json");
    refused(
        &[
            "compare",
            "scenes/teapot.gltf",
            "--report",
            &report,
            "--width",
            "16",
            "--threads",
            "100000",
        ],
        msg,
    );
    assert!(!Path::new(&report).exists());
    assert!(!Path::new(&png).exists() && !Path::new(&hits).exists());
}

#[test]
fn images_too_large_to_hold_are_refused_before_any_allocation() {
    let png = out("big.png");
    let msg = "is larger than the 67108864 pixels (8192 × 8192) allowed";
    refused(
        &[
            "render",
            "scenes/teapot.gltf",
            "-o",
            &png,
            "--width",
            "100000000",
            "--height",
            "100000000",
        ],
        msg,
    );
    // One side given: the other follows from the camera's aspect.
    refused(
        &[
            "render",
            "scenes/teapot.gltf",
            "-o",
            &png,
            "--width",
            "100000000",
        ],
        msg,
    );
    refused(
        &[
            "bench",
            "scenes/teapot.gltf",
            "--width",
            "100000",
            "--height",
            "100000",
        ],
        msg,
    );
    assert!(!Path::new(&png).exists());
}

#[test]
fn the_tolerance_has_one_rule_everywhere() {
    let png = out("tol.png");
    let hits = out("tol.jsonl");
    let rays = out("tol-rays.jsonl");
    std::fs::write(&rays, "{\"o\":[0,10,0],\"d\":[0,-1,0]}\n").unwrap();
    for bad in ["10", "1", "0", "NaN"] {
        let msg = format!(
            "--tolerance must be in (0, 1) (Cv on |Δu| + |Δv|), not {}",
            bad.parse::<f64>().unwrap()
        );
        refused(
            &[
                "render",
                "scenes/teapot.gltf",
                "-o",
                &png,
                "--width",
                "8",
                "--tolerance",
                bad,
            ],
            &msg,
        );
        refused(
            &[
                "bench",
                "scenes/teapot.gltf",
                "--width",
                "8",
                "--height",
                "8",
                "--tolerance",
                bad,
            ],
            &msg,
        );
        refused(
            &[
                "trace-rays",
                "scenes/teapot.bpt",
                "--rays",
                &rays,
                "-o",
                &hits,
                "--tolerance",
                bad,
            ],
            &msg,
        );
    }
}

#[test]
fn bench_without_reflections_prints_no_nan() {
    // The teapot scene has no mirrors: no rays of depth 2 or 3.
    let o = run(&[
        "bench",
        "scenes/teapot.gltf",
        "--width",
        "24",
        "--height",
        "24",
        "--reps",
        "1",
        "--secondary",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("speed-up"), "{text}");
    assert!(!text.contains("NaN"), "{text}");
}

/// Output folders are checked before any work: a missing one is named at
/// once, for every output of every command (a bad `--stats` path used to
/// fail only after the whole render).
#[test]
fn a_missing_output_folder_is_refused_before_any_work() {
    let missing = out("no-such-dir");
    let rays = out("out-rays.jsonl");
    std::fs::write(&rays, "{\"o\":[0,10,0],\"d\":[0,-1,0]}\n").unwrap();
    let png = out("ok.png");
    let cases: Vec<Vec<String>> = vec![
        vec![
            "render".into(),
            "scenes/teapot.gltf".into(),
            "-o".into(),
            format!("{missing}/x.png"),
        ],
        vec![
            "render".into(),
            "scenes/teapot.gltf".into(),
            "-o".into(),
            png.clone(),
            "--stats".into(),
            format!("{missing}/s.json"),
        ],
        vec![
            "convert".into(),
            "generate".into(),
            "rings".into(),
            "-o".into(),
            format!("{missing}/r.gltf"),
        ],
        vec![
            "trace-rays".into(),
            "scenes/teapot.bpt".into(),
            "--rays".into(),
            rays.clone(),
            "-o".into(),
            format!("{missing}/h.jsonl"),
        ],
        vec![
            "bench".into(),
            "scenes/teapot.gltf".into(),
            "--json".into(),
            format!("{missing}/b.json"),
        ],
        vec![
            "compare".into(),
            "scenes/teapot.gltf".into(),
            "--report".into(),
            format!("{missing}/c.json"),
        ],
    ];
    for args in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&args, &format!("the folder {missing} does not exist"));
    }
    assert!(
        !Path::new(&png).exists(),
        "nothing rendered before the refusal"
    );
}

/// An error from the system names the file and its cause once (the cause
/// used to be printed twice). (The OS message is Linux's.)
#[cfg(target_os = "linux")]
#[test]
fn an_output_error_names_the_file_and_the_cause_once() {
    // /proc takes no new files, even from root.
    let o = run(&[
        "render",
        "scenes/teapot.gltf",
        "-o",
        "/proc/patchtrace-x.png",
        "--width",
        "8",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("/proc/patchtrace-x.png"), "{err}");
    assert_eq!(err.matches("(os error").count(), 1, "{err}");
}
