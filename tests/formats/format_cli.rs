//! The formats through the binary: `info` and `convert` report bad input
//! with the file and the line or JSON path (never a panic, no output file
//! left), `info` lists every surface, and `--allow-external-files` works.

use crate::common;
use common::formats::*;
use patchtrace::scene::bpt_to_string;
use serde_json::json;

fn run_cli(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .args(args)
        .output()
        .expect("the binary runs")
}

#[test]
fn cli_reports_bad_input_with_file_and_location() {
    let d = tmp_dir("cli");
    let bpt = d.join("bad.bpt");
    std::fs::write(&bpt, one_patch_file(|l| l[3] = "1 0 NaN".into())).unwrap();
    let gltf = write_json(
        &d,
        "bad.gltf",
        &doc_with_surface(json!({"type": "bezier", "degree": [1, 1], "points": []})),
    );
    let huge = d.join("huge.bpt");
    std::fs::write(&huge, "1000000000000000\n").unwrap();
    let cases = [
        (bpt.clone(), format!("{}:4: ", bpt.display())),
        (
            gltf.clone(),
            format!("{}: {P0}.surfaces[0].points: ", gltf.display()),
        ),
        (
            huge.clone(),
            format!("{}:2: unexpected end of file", huge.display()),
        ),
        (d.join("none.gltf"), "cannot read".to_string()),
        (
            d.join("scene.stl"),
            "unknown scene file extension".to_string(),
        ),
    ];
    for (file, expected) in cases {
        let out = run_cli(&["info", file.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{}", file.display());
        assert!(stderr.contains(&expected), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let out = run_cli(&[
        "convert",
        "bpt",
        bpt.to_str().unwrap(),
        "-o",
        d.join("o.gltf").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains(":4: "));
    assert!(!d.join("o.gltf").exists());
}

#[test]
fn cli_info_lists_every_surface_and_the_allow_option_works() {
    let d = tmp_dir("cli-info");
    let scene = d.join("scene");
    std::fs::create_dir_all(&scene).unwrap();
    std::fs::write(
        d.join("ext.bpt"),
        bpt_to_string(&awkward_surfaces()).unwrap(),
    )
    .unwrap();
    let f = write_json(
        &scene,
        "s.gltf",
        &doc_with_surface(json!({"type": "file", "uri": "../ext.bpt"})),
    );
    let out = run_cli(&["info", f.to_str().unwrap()]);
    assert!(!out.status.success());
    let out = run_cli(&["info", "--allow-external-files", f.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("surfaces: 3\n"), "{stdout}");
    assert!(stdout.contains("bezier patches: 6\n"), "{stdout}");
    assert!(
        stdout.contains("degrees: 1x1: 1, 2x1: 4, 3x2: 1\n"),
        "{stdout}"
    );
    assert!(
        stdout.contains("nurbs   degree 2x1  pieces   4  domain [0, 1]x[-1.5, 2]"),
        "{stdout}"
    );
}
