//! Trim loops in both formats: the worked examples of `docs/formats.md`
//! load and trace as described (a hole where the circle is), both writers
//! round-trip trims exactly, and bad trims get errors naming the JSON path
//! or the line.

use crate::common;
use common::formats::{doc_block, load, tmp_dir};
use glam::DVec3;
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::scene::{bpt_to_string, gltf_to_bytes, load_gltf_bytes, parse_bpt, LoadOptions};
use patchtrace_converters::generate::{holed_plate, slanted_cylinder, trimmed_scene};
use patchtrace_model::SurfaceData;
use serde_json::Value;
use std::path::Path;

/// Whether a ray straight down onto the unit square at `(x, y)` hits it.
fn hits_at(accel: &ExactAccel, x: f64, y: f64) -> bool {
    let ray = Ray::new(DVec3::new(x, y, 1.0), DVec3::new(0.0, 0.0, -1.0));
    accel
        .closest_hit(&ray, &mut TraceContext::default())
        .is_some()
}

#[test]
fn docs_examples_load_with_their_hole() {
    let d = tmp_dir("trim-docs");
    std::fs::write(d.join("holed.bpt"), doc_block("bpt", "trim 2")).unwrap();
    std::fs::write(d.join("holed.gltf"), doc_block("json", "\"trim\"")).unwrap();
    for f in ["holed.bpt", "holed.gltf"] {
        let s = load(&d.join(f)).unwrap();
        assert_eq!(s.surfaces.len(), 1, "{f}");
        let trim = s.patches[0].trim.as_ref().expect("trimmed");
        assert_eq!(trim.loop_count(), 2, "{f}");
        let accel = ExactAccel::new(&s, ExactOptions::default());
        // The hole is the circle of radius ¼ about the centre.
        for (x, y, hit) in [
            (0.5, 0.5, false),
            (0.7, 0.5, false),
            (0.5, 0.26, false),
            (0.1, 0.1, true),
            (0.76, 0.5, true),
            (0.5, 0.8, true),
        ] {
            assert_eq!(hits_at(&accel, x, y), hit, "{f} at ({x}, {y})");
        }
    }
    // The two files describe the same surface.
    let a = parse_bpt(&doc_block("bpt", "trim 2"), "holed.bpt").unwrap();
    assert_eq!(a[0].trim().len(), 2);
    assert_eq!(a[0].trim()[1][0].knots.as_ref().map(Vec::len), Some(12));
}

#[test]
fn writers_round_trip_trims_exactly() {
    let surfaces: Vec<SurfaceData> =
        std::iter::once(SurfaceData::Bezier(holed_plate(0.0, 0.0, 0.0, 1.0)))
            .chain(slanted_cylinder(0.3, -0.2, 0.5, 0.7, 0.4))
            .collect();
    let text = bpt_to_string(&surfaces).unwrap();
    assert_eq!(parse_bpt(&text, "t.bpt").unwrap(), surfaces);
    let scene = trimmed_scene();
    for binary in [false, true] {
        let bytes = gltf_to_bytes(&scene, binary).unwrap();
        let s = load_gltf_bytes(&bytes, Path::new("t.gltf"), &LoadOptions::default()).unwrap();
        let trimmed = s
            .surfaces
            .iter()
            .filter(|i| s.patches[i.first_patch].trim.is_some())
            .count();
        assert_eq!(trimmed, 4, "binary {binary}");
    }
    // The JSON holds the model's trims number for number.
    let bytes = gltf_to_bytes(&scene, false).unwrap();
    let doc: Value = serde_json::from_slice(&bytes).unwrap();
    let entry = &doc["meshes"][0]["primitives"][0]["extras"]["patchtrace"]["surfaces"][0];
    let SurfaceData::Bezier(plate) = &scene.objects[0].surfaces[0] else {
        panic!("the plate is a Bézier patch")
    };
    let loops = entry["trim"].as_array().unwrap();
    assert_eq!(loops.len(), plate.trim.len());
    let circle = &loops[1][0];
    assert_eq!(circle["degree"], 2);
    for (k, p) in circle["points"].as_array().unwrap().iter().enumerate() {
        let want = plate.trim[1][0].points[k];
        assert_eq!(p[0].as_f64(), Some(want[0]));
        assert_eq!(p[1].as_f64(), Some(want[1]));
        assert_eq!(p.get(2).and_then(Value::as_f64).unwrap_or(1.0), want[2]);
    }
}

/// The error of the glTF doc example with its first surface's trim edited.
fn gltf_error(edit: impl FnOnce(&mut Value)) -> String {
    let mut doc: Value = serde_json::from_str(&doc_block("json", "\"trim\"")).unwrap();
    edit(&mut doc["meshes"][0]["primitives"][0]["extras"]["patchtrace"]["surfaces"][0]["trim"]);
    let bytes = serde_json::to_vec(&doc).unwrap();
    load_gltf_bytes(&bytes, Path::new("bad.gltf"), &LoadOptions::default())
        .expect_err("must fail")
        .to_string()
}

#[test]
fn bad_trims_are_named_by_json_path() {
    let at = "bad.gltf: meshes[0].primitives[0].extras.patchtrace.surfaces[0].trim";
    for (edit, want) in [
        (
            Box::new(|t: &mut Value| t[0][1]["points"][0] = serde_json::json!([1, 0.1]))
                as Box<dyn FnOnce(&mut Value)>,
            format!("{at}[0][1]: trim: the loop is open"),
        ),
        (
            Box::new(|t: &mut Value| t[0][2]["points"][1] = serde_json::json!([1.5, 1])),
            format!("{at}[0][2].points[1]: trim: (1.5, 1) is outside"),
        ),
        (
            Box::new(|t: &mut Value| t[1][0]["points"][1][2] = serde_json::json!(0)),
            format!("{at}[1][0].points[1]: trim: weight 0 must be > 0"),
        ),
        (
            Box::new(|t: &mut Value| t[0][0]["degree"] = serde_json::json!(2)),
            format!("{at}[0][0].points: trim: expected 3 points"),
        ),
        (
            Box::new(|t: &mut Value| t[1][0]["knots"][2] = serde_json::json!(0.5)),
            format!("{at}[1][0].knots: trim: not clamped"),
        ),
        (
            Box::new(|t: &mut Value| t[1][0]["knots"] = serde_json::json!([0, 1])),
            format!("{at}[1][0].knots: trim: has 2 knots"),
        ),
        (
            Box::new(|t: &mut Value| t[1] = serde_json::json!([])),
            format!("{at}[1]: trim: a loop needs at least one curve"),
        ),
        (
            Box::new(|t: &mut Value| t[0][0]["points"][0] = serde_json::json!([0])),
            format!("{at}[0][0].points[0]: expected [u, v] or [u, v, w]"),
        ),
        (
            Box::new(|t: &mut Value| t[0][0]["points"][0][0] = serde_json::json!("x")),
            format!("{at}[0][0].points[0][0]: expected a number"),
        ),
        (
            Box::new(|t: &mut Value| *t = serde_json::json!({})),
            format!("{at}: expected an array"),
        ),
    ] {
        let e = gltf_error(edit);
        assert!(e.starts_with(&want), "got {e}\nwant {want}…");
    }
}

#[test]
fn bad_trim_records_are_named_by_line() {
    let good = doc_block("bpt", "trim 2");
    let lines: Vec<&str> = good.lines().collect();
    let with = |k: usize, new: &str| {
        let mut l = lines.clone();
        l[k - 1] = new;
        l.join("\n") + "\n"
    };
    for (text, want) in [
        // Curve 2 of the outline starts off curve 1's end: its line, 13.
        (with(14, "1 0.1"), "bad.bpt:13: trim: the loop is open"),
        (with(15, "1 1 0"), "bad.bpt:15: trim: weight 0 must be > 0"),
        (with(15, "1 nan"), "bad.bpt:15:"),
        (with(15, "1.5 1"), "bad.bpt:15: trim: (1.5, 1) is outside"),
        (with(15, "1 1 1 1"), "bad.bpt:15: expected `u v` or `u v w`"),
        (with(3, "1 1 trim"), "bad.bpt:3:"),
        (
            with(3, "1 1 trim x"),
            "bad.bpt:3: expected a non-negative integer",
        ),
        (
            with(25, "0 0 0 1 1 2 2 3 3 4 4"),
            "bad.bpt:25: expected 12 knots",
        ),
        (with(9, "lop 4"), "bad.bpt:9: expected `loop C`"),
        (with(10, "curve 0 2"), "bad.bpt:10: degree 0"),
    ] {
        let e = parse_bpt(&text, "bad.bpt")
            .expect_err("must fail")
            .to_string();
        assert!(e.starts_with(want), "got {e}\nwant {want}…");
    }
    // Truncated inside the record: the end of the file, saying what is due.
    let cut: String = lines[..20].join("\n") + "\n";
    let e = parse_bpt(&cut, "cut.bpt").err().unwrap().to_string();
    assert!(
        e.contains("unexpected end of file") && e.contains("trim"),
        "{e}"
    );
}
