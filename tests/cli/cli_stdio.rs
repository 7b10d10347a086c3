//! `-` on the command line: `render -o -` writes PNG to standard output,
//! `trace-rays --rays - -o -` reads and writes JSON lines through the
//! pipes (the same bytes as through files), and every other `-` is refused
//! with a message saying so. Also `trace-rays` directions of any finite
//! length: `[0, 0, -1e300]` hits where `[0, 0, -1]` does, at `t / 1e300`.

use crate::common;

use common::cli::{ok, png_rgb, refused, run, run_with_input};
use common::formats::tmp_dir;
use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn render_writes_png_to_standard_output() {
    let dir = tmp_dir("stdio-render");
    let file = dir.join("a.png");
    let args = [
        "render",
        "scenes/teapot.gltf",
        "--width",
        "24",
        "--spp",
        "1",
        "-o",
    ];
    let mut to_file = args.to_vec();
    to_file.push(s(&file));
    ok(&to_file);
    let mut to_pipe = args.to_vec();
    to_pipe.push("-");
    let o = run(&to_pipe);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.stdout, std::fs::read(&file).unwrap());
    assert_eq!(png_rgb(&o.stdout).0, 24);
    assert!(!dir.join("-").exists() && !Path::new("-").exists());
}

#[test]
fn other_dashes_are_refused_clearly() {
    let dir = tmp_dir("stdio-refused");
    let png = dir.join("a.png");
    refused(
        &[
            "render",
            "scenes/teapot.gltf",
            "-o",
            s(&png),
            "--stats",
            "-",
        ],
        "-: cannot write the statistics (--stats) to standard output; name a file",
    );
    refused(
        &["render", "-", "-o", s(&png)],
        "-: cannot read a scene from standard input",
    );
    refused(
        &["convert", "bpt", "scenes/teapot.bpt", "-o", "-"],
        "cannot write the converted scene to standard output",
    );
    refused(
        &["compare", "scenes/teapot.gltf", "--report", "-"],
        "cannot write the report (--report) to standard output",
    );
}

const RAYS: &str = "{\"o\": [0, 0, 10], \"d\": [0, 0, -1], \"line\": 0}\n\
                    {\"o\": [0.5, 0, 10], \"d\": [0, 0, -1], \"line\": 0}\n\
                    {\"o\": [50, 0, 10], \"d\": [0, 0, -1]}\n";

#[test]
fn trace_rays_reads_and_writes_the_pipes() {
    let dir = tmp_dir("stdio-trace");
    let (rays, hits) = (dir.join("rays.jsonl"), dir.join("hits.jsonl"));
    std::fs::write(&rays, RAYS).unwrap();
    ok(&[
        "trace-rays",
        "scenes/teapot.bpt",
        "--rays",
        s(&rays),
        "-o",
        s(&hits),
    ]);
    let want = std::fs::read(&hits).unwrap();
    assert_eq!(String::from_utf8_lossy(&want).lines().count(), 3);
    let o = run_with_input(
        &["trace-rays", "scenes/teapot.bpt", "--rays", "-", "-o", "-"],
        RAYS.as_bytes(),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.stdout, want);
}

fn hit(rays: &str) -> serde_json::Value {
    let o = run_with_input(
        &["trace-rays", "scenes/teapot.bpt", "--rays", "-", "-o", "-"],
        rays.as_bytes(),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let text = String::from_utf8(o.stdout).unwrap();
    serde_json::from_str(text.lines().next().unwrap()).unwrap()
}

#[test]
fn directions_of_any_finite_length_are_traced() {
    let unit = hit("{\"o\": [0.3, 0.2, 10], \"d\": [0, 0, -1]}\n");
    let t = unit["t"].as_f64().unwrap();
    let p = |h: &serde_json::Value| -> Vec<f64> {
        h["p"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    for (d, len) in [
        ("-1e300", 1e300),
        ("-1.7e308", 1.7e308),
        ("-1e-300", 1e-300),
    ] {
        let h = hit(&format!("{{\"o\": [0.3, 0.2, 10], \"d\": [0, 0, {d}]}}\n"));
        assert_eq!(h["hit"], true, "{d}");
        assert_eq!(h["surface"], unit["surface"], "{d}");
        for (a, b) in p(&h).iter().zip(p(&unit)) {
            assert!(
                (a - b).abs() <= 1e-12 * 10.0,
                "{d}: {:?} against {:?}",
                p(&h),
                p(&unit)
            );
        }
        let th = h["t"].as_f64().unwrap();
        // t counts in units of |d|: 1e300 times shorter (to rounding of the
        // power-of-two rescaling, which is exact, and of 1e300 itself).
        assert!(
            ((th * len) - t).abs() <= 1e-12 * t,
            "{d}: {th} · {len:e} against {t}"
        );
    }
    let o = run_with_input(
        &["trace-rays", "scenes/teapot.bpt", "--rays", "-", "-o", "-"],
        b"{\"o\": [0, 0, 10], \"d\": [0, 0, 0]}\n",
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("-:1: `d` must be a non-zero direction"));
}
