//! Exact data in binary: control points and knots of `extras.patchtrace`
//! surfaces in glTF buffer views (`"points": {"bufferView": k}`). The `.glb`
//! writer puts them there and they read back bit for bit (decoded in the
//! tests themselves); every malformed reference or view gives an error at its
//! JSON path; and the Khronos validator finds no error in such a file.

use crate::common;
use common::formats::*;
use common::rng::Rng;
use glam::DVec4;
use patchtrace::scene::{gltf_to_bytes, write_gltf, Location, Scene};
use patchtrace::surface::RationalBezierPatch;
use patchtrace_model::{
    MaterialData, NurbsData, ObjectData, PatchData, SceneData, SurfaceData, IDENTITY,
};
use serde_json::{json, Value};

// ---------------------------------------------------------------------------
// Round trips through the writer
// ---------------------------------------------------------------------------

/// An awkward f64: thirds, tiny, huge (within the ±1e100 a scene may
/// span), subnormal, negative zero.
fn awkward(rng: &mut Rng) -> f64 {
    match rng.below(8) {
        0 => -0.0,
        1 => 5e-324 * (1 + rng.below(9)) as f64,
        2 => rng.range(-1.0, 1.0) * 1e-300,
        3 => rng.range(-1.0, 1.0) * 1e99,
        4 => (rng.below(100) as f64) / 3.0,
        _ => rng.range(-10.0, 10.0),
    }
}

/// Many surfaces: Bézier patches of varied degrees and NURBS with interior
/// knots, rational, with awkward numbers.
fn many_surfaces(n: usize) -> Vec<SurfaceData> {
    let mut rng = Rng(0x5eed_b1a5_0000_0001);
    (0..n)
        .map(|k| {
            let point = |rng: &mut Rng| {
                [
                    awkward(rng),
                    awkward(rng),
                    awkward(rng),
                    rng.log_range(0.25, 4.0),
                ]
            };
            if k % 4 == 3 {
                let (p, q) = (1 + rng.below(3), 1 + rng.below(3));
                let (nu, nv) = (p + 1 + rng.below(4), q + 1 + rng.below(3));
                let knots = |rng: &mut Rng, n: usize, d: usize| {
                    let mut v = vec![-0.0; d + 1];
                    let mut t = 0.0;
                    for _ in 0..n - d - 1 {
                        t += rng.range(0.1, 1.0) / 3.0;
                        v.push(t);
                    }
                    v.extend(vec![t + 1.0 / 7.0; d + 1]);
                    v
                };
                SurfaceData::Nurbs(NurbsData {
                    degree: (p, q),
                    count: (nu, nv),
                    knots_u: knots(&mut rng, nu, p),
                    knots_v: knots(&mut rng, nv, q),
                    points: (0..nu * nv).map(|_| point(&mut rng)).collect(),
                    trim: Vec::new(),
                })
            } else {
                let (n, m) = (1 + rng.below(5), 1 + rng.below(5));
                SurfaceData::Bezier(PatchData {
                    degree: (n, m),
                    points: (0..(n + 1) * (m + 1)).map(|_| point(&mut rng)).collect(),
                    trim: Vec::new(),
                })
            }
        })
        .collect()
}

fn scene_of(surfaces: Vec<SurfaceData>) -> SceneData {
    SceneData {
        objects: vec![ObjectData {
            name: "many".into(),
            surfaces,
            material: 0,
            transform: IDENTITY,
            instances: Vec::new(),
        }],
        materials: vec![MaterialData::diffuse("grey", [0.5; 3], 0.5)],
        ..SceneData::default()
    }
}

fn bits(p: &RationalBezierPatch) -> Vec<[u64; 4]> {
    p.homogeneous_points()
        .iter()
        .map(|q: &DVec4| q.to_array().map(f64::to_bits))
        .collect()
}

fn scene_bits(s: &Scene) -> Vec<Vec<[u64; 4]>> {
    s.patches.iter().map(|p| bits(&p.patch)).collect()
}

#[test]
fn glb_writes_control_points_and_knots_in_binary_and_reads_them_back_bit_for_bit() {
    let surfaces = many_surfaces(300);
    assert!(surfaces.iter().any(|s| matches!(s, SurfaceData::Nurbs(_))));
    let data = scene_of(surfaces.clone());
    let d = tmp_dir("binary-rt");
    let glb = d.join("many.glb");
    write_gltf(&glb, &data).unwrap();
    let bytes = std::fs::read(&glb).unwrap();
    assert_eq!(bytes, gltf_to_bytes(&data, true).unwrap(), "deterministic");

    // The file's own bytes, decoded here: every number array of every
    // surface is a buffer view of f64s equal, bit for bit, to the data; a
    // run of Bézier patches of one degree is one entry ("patches": N) with
    // their points one after the other in one view.
    let (json, bin) = glb_chunks(&bytes);
    let written = json["meshes"][0]["primitives"][0]["extras"]["patchtrace"]["surfaces"]
        .as_array()
        .unwrap();
    let same = |a: &[f64], b: &[f64]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    };
    let mut k = 0;
    let mut batched = 0;
    for w in written {
        let view = |key: &str| le_f64s(glb_view(&json, &bin, &w[key]["bufferView"]));
        let points = view("points");
        match &surfaces[k] {
            SurfaceData::Bezier(_) => {
                assert_eq!(w["type"], "bezier");
                let run = w["patches"].as_u64().unwrap_or(1) as usize;
                assert!(
                    w.get("patches").is_none() || run >= 2,
                    "a run of one is a plain entry"
                );
                batched += (run > 1) as usize;
                let want: Vec<f64> = surfaces[k..k + run]
                    .iter()
                    .flat_map(|s| match s {
                        SurfaceData::Bezier(b) => b.points.as_flattened().to_vec(),
                        SurfaceData::Nurbs(_) => panic!("surface of a Bézier run is NURBS"),
                    })
                    .collect();
                assert!(same(&points, &want), "surfaces {k}..{}", k + run);
                k += run;
            }
            SurfaceData::Nurbs(n) => {
                assert_eq!(w["type"], "nurbs");
                assert!(same(&points, n.points.as_flattened()), "surface {k}");
                assert!(same(&view("knots_u"), &n.knots_u), "surface {k}");
                assert!(same(&view("knots_v"), &n.knots_v), "surface {k}");
                k += 1;
            }
        }
    }
    assert_eq!(k, surfaces.len());
    assert!(batched > 0 || !surfaces.windows(2).any(|w| matches!(w, [SurfaceData::Bezier(a), SurfaceData::Bezier(b)] if a.degree == b.degree)));

    // Read back: the same pieces, bit for bit, as built from the data here
    // and as read from the JSON-number form.
    let s = load(&glb).unwrap();
    assert_eq!(s.surfaces.len(), surfaces.len());
    let want: Vec<Vec<[u64; 4]>> = pieces(&surfaces).iter().map(bits).collect();
    assert_eq!(scene_bits(&s), want);
    let gltf = d.join("many.gltf");
    write_gltf(&gltf, &data).unwrap();
    let text: Value = serde_json::from_slice(&std::fs::read(&gltf).unwrap()).unwrap();
    assert!(
        text["meshes"][0]["primitives"][0]["extras"]["patchtrace"]["surfaces"][0]["points"]
            .is_array(),
        ".gltf keeps JSON numbers"
    );
    assert_eq!(scene_bits(&load(&gltf).unwrap()), want);
}

#[test]
fn a_glb_with_binary_points_passes_the_khronos_validator() {
    let d = tmp_dir("binary-validator");
    let f = d.join("many.glb");
    let mut data = sample_scene();
    data.objects[0].surfaces.extend(many_surfaces(40));
    write_gltf(&f, &data).unwrap();
    let Some(report) = khronos_validator_report(&[&f]) else {
        return;
    };
    // Clean: not even warnings (the exact data's views, which no accessor
    // reads, are at most infos).
    assert!(report.contains(" 0 error(s), 0 warning(s)"), "{report}");
}

// ---------------------------------------------------------------------------
// Malformed binary references: one test per case, each at its JSON path
// ---------------------------------------------------------------------------

/// A weighted bilinear patch's points.
const SQUARE: [[f64; 4]; 4] = [
    [0.0, 0.0, 0.0, 1.0],
    [1.0, 0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0, 1.0],
    [1.0, 1.0, 0.5, 2.0],
];

/// A document whose surface `s` may refer to buffer view 3: the bytes
/// `data` in a second buffer (buffer 1), viewed whole. Views 0..=2 are the
/// fallback triangle's.
fn doc_with_view(s: Value, data: &[u8]) -> Value {
    let mut doc = doc_with_surface(s);
    use base64::Engine as _;
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(data)
    );
    doc["buffers"]
        .as_array_mut()
        .unwrap()
        .push(json!({"byteLength": data.len(), "uri": uri}));
    doc["bufferViews"]
        .as_array_mut()
        .unwrap()
        .push(json!({"buffer": 1, "byteOffset": 0, "byteLength": data.len()}));
    doc
}

fn le_bytes(xs: &[f64]) -> Vec<u8> {
    xs.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn binary_square() -> Value {
    json!({"type": "bezier", "degree": [1, 1], "points": {"bufferView": 3}})
}

/// Load `doc`, which must fail at `path` with a message containing `what`.
fn binary_error(name: &str, doc: &Value, path: &str, what: &str) {
    let d = tmp_dir(name);
    let file = write_json(&d, "bad.gltf", doc);
    let e = load(&file).expect_err("must fail");
    let msg = e.to_string();
    assert_eq!(e.location, Location::JsonPath(path.into()), "{msg}");
    assert_eq!(msg, format!("{}: {path}: {what}", file.display()));
}

const S0: &str = "meshes[0].primitives[0].extras.patchtrace.surfaces[0]";

#[test]
fn binary_points_read_from_a_gltf_buffer_view() {
    // The accepted form, hand-made: the reader's half of the round trip.
    let doc = doc_with_view(binary_square(), &le_bytes(SQUARE.as_flattened()));
    let d = tmp_dir("binary-ok");
    let s = load(&write_json(&d, "ok.gltf", &doc)).unwrap();
    assert_eq!(s.patches[0].patch.euclidean_points(), SQUARE.to_vec());
}

#[test]
fn binary_points_buffer_view_index_out_of_range() {
    let doc = doc_with_view(
        json!({"type": "bezier", "degree": [1, 1], "points": {"bufferView": 9}}),
        &le_bytes(SQUARE.as_flattened()),
    );
    binary_error(
        "bin-index",
        &doc,
        &format!("{S0}.points.bufferView"),
        "buffer view 9 does not exist (the file has 4 buffer view(s))",
    );
}

#[test]
fn binary_points_reference_without_an_index() {
    let doc = doc_with_view(
        json!({"type": "bezier", "degree": [1, 1], "points": {"bufferView": -1}}),
        &le_bytes(SQUARE.as_flattened()),
    );
    binary_error(
        "bin-index-neg",
        &doc,
        &format!("{S0}.points.bufferView"),
        "expected a buffer view index, found the number -1",
    );
    let doc = doc_with_view(
        json!({"type": "bezier", "degree": [1, 1], "points": {"view": 3}}),
        &le_bytes(SQUARE.as_flattened()),
    );
    binary_error(
        "bin-index-missing",
        &doc,
        &format!("{S0}.points.bufferView"),
        "missing",
    );
}

#[test]
fn binary_points_byte_length_not_a_multiple_of_32() {
    let mut doc = doc_with_view(binary_square(), &le_bytes(SQUARE.as_flattened()));
    doc["bufferViews"][3]["byteLength"] = json!(120);
    binary_error(
        "bin-multiple",
        &doc,
        &format!("{S0}.points"),
        "buffer view 3 holds 120 bytes, not a multiple of 32 (a control point is x, y, z, w as four f64)",
    );
}

#[test]
fn binary_points_count_not_what_the_degrees_call_for() {
    // Degrees (1, 2) call for 6 points; the view holds 4.
    let doc = doc_with_view(
        json!({"type": "bezier", "degree": [1, 2], "points": {"bufferView": 3}}),
        &le_bytes(SQUARE.as_flattened()),
    );
    binary_error(
        "bin-count",
        &doc,
        &format!("{S0}.points"),
        "expected 6 control points (192 bytes), buffer view 3 holds 4 (128 bytes)",
    );
    // NURBS: counts 3 × 2 call for 6 too.
    let doc = doc_with_view(
        json!({"type": "nurbs", "degree": [1, 1], "count": [3, 2],
               "knots_u": [0, 0, 0.5, 1, 1], "knots_v": [0, 0, 1, 1],
               "points": {"bufferView": 3}}),
        &le_bytes(SQUARE.as_flattened()),
    );
    binary_error(
        "bin-count-nurbs",
        &doc,
        &format!("{S0}.points"),
        "expected 6 control points (192 bytes), buffer view 3 holds 4 (128 bytes)",
    );
}

#[test]
fn binary_points_misaligned_offset() {
    let mut data = vec![0u8; 4];
    data.extend(le_bytes(SQUARE.as_flattened()));
    let mut doc = doc_with_view(binary_square(), &data);
    doc["bufferViews"][3]["byteOffset"] = json!(4);
    doc["bufferViews"][3]["byteLength"] = json!(128);
    binary_error(
        "bin-align",
        &doc,
        &format!("{S0}.points"),
        "buffer view 3 starts at byte 4 of buffer 1, not at a multiple of 8 (f64 data must be 8-byte aligned)",
    );
}

#[test]
fn binary_points_view_past_the_end_of_its_buffer() {
    let mut doc = doc_with_view(binary_square(), &le_bytes(SQUARE.as_flattened()));
    doc["bufferViews"][3]["byteOffset"] = json!(32);
    binary_error(
        "bin-short",
        &doc,
        &format!("{S0}.points"),
        "buffer view 3 (bytes 32..160) runs past the end of buffer 1 (128 bytes)",
    );
}

#[test]
fn binary_points_with_a_byte_stride() {
    let mut doc = doc_with_view(binary_square(), &le_bytes(SQUARE.as_flattened()));
    doc["bufferViews"][3]["byteStride"] = json!(32);
    binary_error(
        "bin-stride",
        &doc,
        &format!("{S0}.points"),
        "buffer view 3 has a byteStride, but exact data must be tightly packed (no byteStride)",
    );
}

#[test]
fn binary_points_non_finite() {
    for (k, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
        .into_iter()
        .enumerate()
    {
        let mut p = SQUARE;
        p[2][1] = bad;
        let doc = doc_with_view(binary_square(), &le_bytes(p.as_flattened()));
        binary_error(
            &format!("bin-nan{k}"),
            &doc,
            &format!("{S0}.points"),
            "control point 2 has a NaN or infinite coordinate",
        );
    }
}

#[test]
fn binary_points_weight_not_positive() {
    for (k, w) in [0.0, -0.0, -1.0].into_iter().enumerate() {
        let mut p = SQUARE;
        p[3][3] = w;
        let doc = doc_with_view(binary_square(), &le_bytes(p.as_flattened()));
        binary_error(
            &format!("bin-weight{k}"),
            &doc,
            &format!("{S0}.points"),
            &format!("control point 3 has weight {w}; weights must be > 0"),
        );
    }
}

#[test]
fn binary_points_premultiplied_overflow() {
    let mut p = SQUARE;
    p[1] = [1e300, 0.0, 0.0, 1e10];
    let doc = doc_with_view(binary_square(), &le_bytes(p.as_flattened()));
    binary_error(
        "bin-overflow",
        &doc,
        &format!("{S0}.points"),
        "control point 1 has a NaN or infinite coordinate",
    );
}

/// A NURBS surface, degree (1, 1), 3 × 2 points, with its u knots in
/// buffer view 3 (`knots`) and everything else inline.
fn nurbs_with_binary_knots(knots: &[f64]) -> Value {
    let points: Vec<Value> = (0..6).map(|k| json!([k % 3, k / 3, 0])).collect();
    doc_with_view(
        json!({"type": "nurbs", "degree": [1, 1], "count": [3, 2],
               "knots_u": {"bufferView": 3}, "knots_v": [0, 0, 1, 1], "points": points}),
        &le_bytes(knots),
    )
}

#[test]
fn binary_knots_read_and_are_checked() {
    let d = tmp_dir("bin-knots");
    let s = load(&write_json(
        &d,
        "ok.gltf",
        &nurbs_with_binary_knots(&[0.0, 0.0, 0.25, 1.0, 1.0]),
    ))
    .unwrap();
    assert_eq!(s.surfaces[0].patch_count, 2);
    assert_eq!(s.patches[0].u_range, (0.0, 0.25));
    binary_error(
        "bin-knots-count",
        &nurbs_with_binary_knots(&[0.0, 0.0, 1.0, 1.0]),
        &format!("{S0}.knots_u"),
        "expected 5 knots (40 bytes), buffer view 3 holds 4 (32 bytes)",
    );
    let mut doc = nurbs_with_binary_knots(&[0.0, 0.0, 0.25, 1.0, 1.0]);
    doc["bufferViews"][3]["byteLength"] = json!(12);
    binary_error(
        "bin-knots-multiple",
        &doc,
        &format!("{S0}.knots_u"),
        "buffer view 3 holds 12 bytes, not a multiple of 8 (a knot is one f64)",
    );
    binary_error(
        "bin-knots-nan",
        &nurbs_with_binary_knots(&[0.0, 0.0, f64::NAN, 1.0, 1.0]),
        &format!("{S0}.knots_u"),
        "knot vector in u: knot 2 is not finite",
    );
    binary_error(
        "bin-knots-decrease",
        &nurbs_with_binary_knots(&[0.0, 0.0, 0.5, 0.25, 1.0]),
        &format!("{S0}.knots_u"),
        "knot vector in u: decreases at knot 3 (0.25 < 0.5)",
    );
}

#[test]
fn binary_points_in_a_glb_bin_chunk_with_a_bad_view() {
    // The writer's own .glb, its first surface's view pointed past the BIN
    // chunk: refused at that surface, no panic.
    let data = scene_of(many_surfaces(3));
    let (mut json, bin) = glb_chunks(&gltf_to_bytes(&data, true).unwrap());
    let view = json["meshes"][0]["primitives"][0]["extras"]["patchtrace"]["surfaces"][0]["points"]
        ["bufferView"]
        .as_u64()
        .unwrap() as usize;
    json["bufferViews"][view]["byteOffset"] = json!(bin.len());
    let glb = glb_bytes(&json, &bin);
    let d = tmp_dir("bin-glb");
    let f = d.join("bad.glb");
    std::fs::write(&f, &glb).unwrap();
    let e = load(&f).unwrap_err();
    assert_eq!(e.location, Location::JsonPath(format!("{S0}.points")));
    assert!(
        e.to_string().contains(&format!(
            "runs past the end of buffer 0 ({} bytes)",
            bin.len()
        )),
        "{e}"
    );
}

/// A Bézier entry holding several patches ("patches": N): read inline as
/// well as from binary, and refused with its JSON path when the count is
/// wrong, is not a count, or names a NURBS entry.
#[test]
fn a_bezier_entry_with_several_patches() {
    let d = tmp_dir("batch");
    let s = "meshes[0].primitives[0].extras.patchtrace.surfaces[0]";
    // Two bilinear patches inline, the second lifted by 1 in z.
    let mut two = bilinear_json();
    let mut pts = two["points"].as_array().unwrap().clone();
    for p in two["points"].as_array().unwrap() {
        let mut q = p.as_array().unwrap().clone();
        q[2] = json!(q[2].as_f64().unwrap() + 1.0);
        pts.push(json!(q));
    }
    two["points"] = json!(pts);
    two["patches"] = json!(2);
    let scene = load(&write_json(&d, "two.gltf", &doc_with_surface(two.clone()))).unwrap();
    assert_eq!(scene.surfaces.len(), 2);
    let z = |k: usize, i: usize, j: usize| scene.patches[k].patch.euclidean_point(i, j).z;
    assert_eq!((z(0, 1, 1), z(1, 1, 1), z(1, 0, 0)), (0.5, 1.5, 1.0));
    for (patches, what) in [
        (json!(3), "expected 12 control points, found 8"),
        (json!(0), "expected a patch count of at least 1"),
        (json!("2"), "expected a patch count of at least 1"),
    ] {
        let mut bad = two.clone();
        bad["patches"] = patches;
        let e = load(&write_json(&d, "bad.gltf", &doc_with_surface(bad))).unwrap_err();
        assert!(e.to_string().contains(what), "{e}");
        assert!(e.to_string().contains(s), "{e}");
    }
    let mut nurbs = nurbs_json();
    nurbs["patches"] = json!(2);
    let e = load(&write_json(&d, "n.gltf", &doc_with_surface(nurbs))).unwrap_err();
    assert!(
        e.to_string()
            .contains("only \"bezier\" entries hold several patches"),
        "{e}"
    );
}
