//! Unit tests of the teaset parser: the shipped teapot (counts, point order,
//! bounds, collapsed rows, outward normals) against an independent bicubic
//! evaluator, and every way a small file can be malformed.

use super::*;

fn teapot_text() -> String {
    TEAPOT_TEXT.to_string()
}

/// Cubic Bernstein polynomials at t.
fn bernstein3(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t]
}

/// Independent evaluation of a bicubic patch (w = 1) at (u, v).
fn eval(p: &PatchData, u: f64, v: f64) -> [f64; 3] {
    let (bu, bv) = (bernstein3(u), bernstein3(v));
    let mut out = [0.0; 3];
    for j in 0..4 {
        for i in 0..4 {
            let q = p.points[j * 4 + i];
            for c in 0..3 {
                out[c] += bu[i] * bv[j] * q[c];
            }
        }
    }
    out
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// ∂P/∂u × ∂P/∂v by central differences.
fn fd_normal(p: &PatchData, u: f64, v: f64) -> [f64; 3] {
    let h = 1e-5;
    let du = sub(eval(p, u + h, v), eval(p, u - h, v));
    let dv = sub(eval(p, u, v + h), eval(p, u, v - h));
    cross(du, dv)
}

fn transpose(p: &PatchData) -> PatchData {
    let mut points = p.points.clone();
    for j in 0..4 {
        for i in 0..4 {
            points[j * 4 + i] = p.points[i * 4 + j];
        }
    }
    PatchData {
        degree: p.degree,
        points,
        trim: Vec::new(),
    }
}

/// Where the "inside" reference point of a part lies.
#[derive(Clone, Copy)]
enum Inside {
    /// The centroid of the part's closed loop of patches at v = 0.5,
    /// lowered by the given amount.
    LoopCentre(f64),
    /// A fixed point.
    Point([f64; 3]),
}

/// Cosines between the normal and the direction away from an "inside"
/// reference point at (u, 0.5), u ∈ {0.25, 0.5, 0.75}, for every teapot
/// patch.
///
/// Each part is a loop of patches closed in u (4 around the z axis for the
/// surfaces of revolution, 2 around the tube for handle and spout). The
/// reference point depends on the part's shape:
/// - handle, lower spout, knob: the centroid of the closed loop v = 0.5
///   (the tube centre, resp. a point on the axis at the same height);
/// - spout tip: a lip curling over (its top faces up), so the loop centroid
///   lowered by 0.3, inside the spout below the lip;
/// - rim, body, lid, bottom: a point well inside the pot, (0, 0, 1.2)
///   (the rim lip's top faces up and the bottom faces down, so a point at
///   the same height would not do).
///
/// With `transposed`, the patches are taken to follow the other convention
/// (u across rows): the same surface points are then sampled at swapped
/// parameters, and the normal is the one a renderer would compute.
fn outward_cosines(patches: &[PatchData], transposed: bool) -> Vec<(usize, f64)> {
    // (u, v) in the file's convention -> the patch's own parameters.
    let param = |u: f64, v: f64| if transposed { (v, u) } else { (u, v) };
    let pot = Inside::Point([0.0, 0.0, 1.2]);
    let groups: [(std::ops::Range<usize>, usize, Inside); 8] = [
        (0..4, 4, pot),                       // rim
        (4..12, 4, pot),                      // body, two loops of 4
        (12..16, 2, Inside::LoopCentre(0.0)), // handle, two loops of 2
        (16..18, 2, Inside::LoopCentre(0.0)), // spout
        (18..20, 2, Inside::LoopCentre(0.3)), // spout tip (lip)
        (20..24, 4, Inside::LoopCentre(0.0)), // knob
        (24..28, 4, pot),                     // lid
        (28..32, 4, pot),                     // bottom
    ];
    let mut out = Vec::new();
    for (range, loop_len, inside) in groups {
        for first in range.step_by(loop_len) {
            let members = &patches[first..first + loop_len];
            let centre = match inside {
                Inside::Point(c) => c,
                Inside::LoopCentre(drop) => {
                    let mut c = [0.0; 3];
                    let samples = 64;
                    for p in members {
                        for s in 0..samples {
                            let (a, b) = param((s as f64 + 0.5) / samples as f64, 0.5);
                            let q = eval(p, a, b);
                            for k in 0..3 {
                                c[k] += q[k] / (samples * loop_len) as f64;
                            }
                        }
                    }
                    c[2] -= drop;
                    c
                }
            };
            for (k, p) in members.iter().enumerate() {
                for u in [0.25, 0.5, 0.75] {
                    let (a, b) = param(u, 0.5);
                    let n = fd_normal(p, a, b);
                    let d = sub(eval(p, a, b), centre);
                    let cos = dot(n, d) / (dot(n, n) * dot(d, d)).sqrt();
                    out.push((first + k, cos));
                }
            }
        }
    }
    out
}

#[test]
fn teapot_counts_and_unused_vertices() {
    let net = parse_newell_net(&teapot_text(), "teapot").expect("teapot parses");
    assert_eq!(net.patches().len(), 32);
    assert_eq!(net.vertices().len(), 306);
    // 1-based 205, 206, 216, 223 per the data README.
    assert_eq!(net.unused_vertices(), vec![204, 205, 215, 222]);
    let patches = net.to_patches();
    assert_eq!(patches, parse_newell(&teapot_text(), "teapot").unwrap());
    for p in &patches {
        assert_eq!(p.degree, (3, 3));
        assert_eq!(p.points.len(), 16);
        assert!(p.points.iter().all(|q| q[3] == 1.0));
    }
}

#[test]
fn teapot_point_order_is_file_order() {
    // Patch 0 starts with vertices 1, 2, 3, 4 (one row) then 5 (next row).
    let patches = parse_newell(&teapot_text(), "teapot").unwrap();
    assert_eq!(patches[0].points[0], [1.4, 0.0, 2.4, 1.0]);
    assert_eq!(patches[0].points[1], [1.4, -0.784, 2.4, 1.0]);
    assert_eq!(patches[0].points[3], [0.0, -1.4, 2.4, 1.0]);
    assert_eq!(patches[0].points[4], [1.3375, 0.0, 2.53125, 1.0]);
}

#[test]
fn teapot_bounds() {
    let patches = parse_newell(&teapot_text(), "teapot").unwrap();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for q in patches.iter().flat_map(|p| &p.points) {
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    assert_eq!(lo, [-3.0, -2.0, 0.0]);
    assert_eq!(hi, [3.525, 2.0, 3.15]);
}

#[test]
fn teapot_collapsed_rows() {
    let patches = parse_newell(&teapot_text(), "teapot").unwrap();
    for p in &patches[20..24] {
        for i in 0..4 {
            assert_eq!(p.points[i], [0.0, 0.0, 3.15, 1.0]);
            assert_eq!(p.points[8 + i], [0.0, 0.0, 2.85, 1.0]);
        }
    }
    for p in &patches[28..32] {
        for i in 0..4 {
            assert_eq!(p.points[i], [0.0, 0.0, 0.0, 1.0]);
        }
    }
    // No other patch has a collapsed first row.
    for (k, p) in patches.iter().enumerate() {
        if !(20..24).contains(&k) && !(28..32).contains(&k) {
            assert_ne!(p.points[0], p.points[3], "patch {k}");
        }
    }
}

#[test]
fn teapot_normals_point_outward() {
    let patches = parse_newell(&teapot_text(), "teapot").unwrap();
    let cosines = outward_cosines(&patches, false);
    assert_eq!(cosines.len(), 32 * 3);
    for &(k, cos) in &cosines {
        assert!(cos > 0.1, "patch {k}: normal not outward (cos {cos})");
    }
    // The check has teeth: had the parser swapped u and v, every sample
    // would fail.
    let swapped: Vec<PatchData> = patches.iter().map(transpose).collect();
    for (k, cos) in outward_cosines(&swapped, true) {
        assert!(cos < -0.1, "swapped patch {k} still passes (cos {cos})");
    }
}

#[test]
fn teapot_bottom_faces_down_and_rim_lip_faces_up() {
    // Direct analytic checks on the two parts whose outward is vertical.
    let patches = parse_newell(&teapot_text(), "teapot").unwrap();
    for p in &patches[28..32] {
        assert!(fd_normal(p, 0.5, 0.5)[2] < 0.0);
    }
    for p in &patches[0..4] {
        assert!(fd_normal(p, 0.5, 0.5)[2] > 0.0);
    }
}

#[test]
fn accepts_whitespace_separation_blank_lines_and_trailing_commas() {
    let text = "\n 1 \n\n1 2 3 4  5 6 7 8\t9 10 11 12 13 14 15 16,\n\n 17\n";
    let mut text = text.to_string();
    for k in 0..17 {
        text.push_str(&format!("{k}.0, {}  ,{}\r\n", k * 2, -k));
    }
    text.push_str("\n  \n");
    let net = parse_newell_net(&text, "t").unwrap();
    assert_eq!(net.patches().len(), 1);
    assert_eq!(net.vertices().len(), 17);
    assert_eq!(net.unused_vertices(), vec![16]);
    let p = &net.to_patches()[0];
    assert_eq!(p.points[5], [5.0, 10.0, -5.0, 1.0]);
}

#[test]
fn accepts_zero_patches() {
    let net = parse_newell_net("0\n1\n1,2,3\n", "t").unwrap();
    assert!(net.patches().is_empty());
    assert_eq!(net.unused_vertices(), vec![0]);
}

/// A valid one-patch file with 16 vertices; `edit` changes it.
fn small_file(edit: impl FnOnce(&mut Vec<String>)) -> String {
    let mut lines = vec!["1".to_string()];
    lines.push(
        (1..=16)
            .map(|k| k.to_string())
            .collect::<Vec<_>>()
            .join(","),
    );
    lines.push("16".to_string());
    for k in 0..16 {
        lines.push(format!("{},{},0", k % 4, k / 4));
    }
    edit(&mut lines);
    lines.join("\n")
}

fn error_of(text: &str) -> NewellError {
    parse_newell(text, "bad.txt").expect_err("must fail")
}

#[test]
fn small_file_is_valid() {
    let patches = parse_newell(&small_file(|_| {}), "ok").unwrap();
    assert_eq!(patches[0].points[6], [2.0, 1.0, 0.0, 1.0]);
}

#[test]
fn error_names_file_and_line() {
    let e = error_of(&small_file(|l| l[5] = "1,x,0".into()));
    assert_eq!(e.line, 6);
    assert_eq!(e.kind, NewellErrorKind::InvalidNumber { token: "x".into() });
    let msg = e.to_string();
    assert!(msg.starts_with("bad.txt:6:"), "{msg}");
    assert!(msg.contains("`x`"), "{msg}");
}

#[test]
fn truncated_file() {
    let e = error_of(&small_file(|l| l.truncate(10)));
    assert_eq!(e.line, 11);
    assert!(matches!(e.kind, NewellErrorKind::Truncated { .. }));
    assert!(e.to_string().contains("vertex line 8 of 16"), "{e}");
    let e = error_of("");
    assert_eq!(e.line, 1);
    assert!(matches!(e.kind, NewellErrorKind::Truncated { .. }));
}

#[test]
fn huge_declared_counts_fail_without_allocating() {
    let e = error_of("1000000000000\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n\n");
    assert_eq!(e.line, 4);
    assert!(
        e.to_string().contains("patch line 2 of 1000000000000"),
        "{e}"
    );
    let e = error_of(&small_file(|l| l[2] = "18446744073709551615".into()));
    assert!(matches!(e.kind, NewellErrorKind::Truncated { .. }));
    // Beyond u64: not a valid integer, not a crash.
    let e = error_of("99999999999999999999999\n");
    assert!(matches!(e.kind, NewellErrorKind::InvalidInteger { .. }));
}

#[test]
fn non_numeric_tokens() {
    let e = error_of(&small_file(|l| l[0] = "one".into()));
    assert_eq!(
        (e.line, e.kind.clone()),
        (
            1,
            NewellErrorKind::InvalidInteger {
                token: "one".into()
            }
        )
    );
    let e = error_of(&small_file(|l| l[1] = l[1].replacen("3", "3.0", 1)));
    assert_eq!(e.line, 2);
    assert!(matches!(e.kind, NewellErrorKind::InvalidInteger { .. }));
    let e = error_of(&small_file(|l| l[1] = l[1].replacen("3", "-3", 1)));
    assert!(matches!(e.kind, NewellErrorKind::InvalidInteger { .. }));
    let e = error_of(&small_file(|l| l[2] = "sixteen".into()));
    assert_eq!(e.line, 3);
    let e = error_of(&small_file(|l| l[3] = "0,0,1e".into()));
    assert_eq!(e.line, 4);
    assert!(matches!(e.kind, NewellErrorKind::InvalidNumber { .. }));
    let long = "z".repeat(1000);
    let e = error_of(&small_file(|l| l[3] = format!("0,0,{long}")));
    assert!(e.to_string().len() < 200, "long tokens are shortened");
}

#[test]
fn empty_fields() {
    let e = error_of(&small_file(|l| l[4] = "1,,0".into()));
    assert_eq!((e.line, e.kind), (5, NewellErrorKind::EmptyField));
    let e = error_of(&small_file(|l| l[4] = ",1,1,0".into()));
    assert_eq!((e.line, e.kind), (5, NewellErrorKind::EmptyField));
}

#[test]
fn bad_indices() {
    let e = error_of(&small_file(|l| l[1] = l[1].replacen("1,", "0,", 1)));
    assert_eq!((e.line, e.kind), (2, NewellErrorKind::IndexZero));
    let e = error_of(&small_file(|l| l[1] = l[1].replace(",16", ",17")));
    assert_eq!(
        (e.line, e.kind),
        (
            2,
            NewellErrorKind::IndexOutOfRange {
                index: 17,
                count: 16
            }
        )
    );
    let e = error_of(&small_file(|l| {
        l[1] = l[1].replace(",16", ",18446744073709551615")
    }));
    assert!(matches!(e.kind, NewellErrorKind::IndexOutOfRange { .. }));
}

#[test]
fn wrong_field_counts() {
    let e = error_of(&small_file(|l| l[1] = l[1].replace(",16", "")));
    assert_eq!(
        (e.line, e.kind),
        (
            2,
            NewellErrorKind::FieldCount {
                what: "vertex indices",
                expected: 16,
                found: 15
            }
        )
    );
    let e = error_of(&small_file(|l| l[1].push_str(",1")));
    assert!(matches!(
        e.kind,
        NewellErrorKind::FieldCount { found: 17, .. }
    ));
    let e = error_of(&small_file(|l| l[7] = "1,2".into()));
    assert_eq!(e.line, 8);
    assert!(matches!(
        e.kind,
        NewellErrorKind::FieldCount {
            expected: 3,
            found: 2,
            ..
        }
    ));
    let e = error_of(&small_file(|l| l[0] = "1 2".into()));
    assert!(matches!(
        e.kind,
        NewellErrorKind::FieldCount {
            expected: 1,
            found: 2,
            ..
        }
    ));
}

#[test]
fn non_finite_coordinates() {
    for bad in ["inf", "NaN", "-infinity", "1e999"] {
        let e = error_of(&small_file(|l| l[9] = format!("0,{bad},0")));
        assert_eq!(e.line, 10, "{bad}");
        assert!(matches!(e.kind, NewellErrorKind::NonFinite { .. }), "{bad}");
    }
}

#[test]
fn counts_disagreeing_with_content() {
    // An extra vertex line after the declared 16.
    let e = error_of(&small_file(|l| l.push("1,1,1".into())));
    assert_eq!((e.line, e.kind), (20, NewellErrorKind::TrailingData));
    // Too few patches declared: the second patch line is read as the vertex count.
    let e = error_of(&small_file(|l| {
        let again = l[1].clone();
        l.insert(2, again);
    }));
    assert_eq!(e.line, 3);
    assert!(matches!(
        e.kind,
        NewellErrorKind::FieldCount {
            expected: 1,
            found: 16,
            ..
        }
    ));
    // Too many vertices declared.
    let e = error_of(&small_file(|l| l[2] = "17".into()));
    assert!(matches!(e.kind, NewellErrorKind::Truncated { .. }));
    assert_eq!(e.line, 20);
}
