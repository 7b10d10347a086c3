//! The patch file format (.bpt) reader: the syntax it accepts (commas,
//! comments, CRLF, blank lines, weights, NURBS records), and for every kind
//! of malformed input an error naming the file, the line and what is wrong,
//! never a panic and never an allocation sized by an unchecked count.

use crate::common;
use common::formats::*;
use patchtrace::scene::{parse_bpt, read_bpt, LoadError, LoadErrorKind, Location};
use patchtrace::surface::SurfaceError;
use patchtrace_model::{PatchData, SurfaceData};

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

fn bpt_error(text: &str) -> LoadError {
    let e = parse_bpt(text, "bad.bpt").expect_err("must fail");
    let msg = e.to_string();
    let Location::Line(line) = e.location else {
        panic!("no line in {msg}")
    };
    assert!(msg.starts_with(&format!("bad.bpt:{line}: ")), "{msg}");
    e
}

fn line_of(e: &LoadError) -> usize {
    match e.location {
        Location::Line(l) => l,
        _ => panic!("{e}"),
    }
}

// ---------------------------------------------------------------------------
// Accepted input
// ---------------------------------------------------------------------------

#[test]
fn bpt_accepts_commas_comments_crlf_blank_lines_and_weights() {
    let text = "# a square\r\n\r\n1\r\n1, 1   # degrees\r\n0,0,0\r\n1 0 0 1\r\n\t0 ,1, 0\r\n1 1 0 2 # weighted\r\n\n";
    let s = parse_bpt(text, "ok.bpt").unwrap();
    assert_eq!(
        s,
        vec![SurfaceData::Bezier(PatchData {
            degree: (1, 1),
            points: vec![
                [0.0, 0.0, 0.0, 1.0],
                [1.0, 0.0, 0.0, 1.0],
                [0.0, 1.0, 0.0, 1.0],
                [1.0, 1.0, 0.0, 2.0]
            ],
            trim: Vec::new(),
        })]
    );
    let n = parse_bpt(&nurbs_file(|_| {}), "ok.bpt").unwrap();
    let SurfaceData::Nurbs(n) = &n[0] else {
        panic!()
    };
    assert_eq!((n.degree, n.count), ((1, 2), (3, 3)));
    assert_eq!(n.knots_u, vec![0.0, 0.0, 0.5, 1.0, 1.0]);
    assert_eq!(n.points[4], [1.0, 1.0, 0.1, 1.0]);
    assert!(parse_bpt("0\n", "empty.bpt").unwrap().is_empty());
}

// ---------------------------------------------------------------------------
// Malformed input
// ---------------------------------------------------------------------------

#[test]
fn bpt_truncated() {
    let e = bpt_error("1\n3 3\n0 0 0\n");
    assert_eq!(line_of(&e), 4);
    assert!(matches!(e.kind, LoadErrorKind::Truncated(_)));
    assert!(
        e.to_string()
            .contains("control point 2 of 16 of surface 1 of 1"),
        "{e}"
    );
    let e = bpt_error("");
    assert_eq!(line_of(&e), 1);
    assert!(e.to_string().contains("the number of surfaces"), "{e}");
    let e = bpt_error("# only a comment\n\n");
    assert_eq!(line_of(&e), 3);
    let e = bpt_error(&nurbs_file(|l| l.truncate(3)));
    assert!(e.to_string().contains("the v knot vector"), "{e}");
}

#[test]
fn bpt_counts_disagreeing_with_content() {
    // Fewer points than declared: the next header is read as a point.
    let mut text = "2\n".to_string() + &bilinear_lines()[..4].join("\n") + "\n";
    text += &bilinear_lines().join("\n");
    let e = bpt_error(&text);
    assert_eq!(line_of(&e), 6);
    assert!(e.to_string().contains("control point 4 of 4"), "{e}");
    assert!(e.to_string().contains("found 2 field(s)"), "{e}");
    // More points than declared, with one surface: trailing data.
    let e = bpt_error(&one_patch_file(|l| l.push("2 2 2".into())));
    assert_eq!((line_of(&e), &e.kind), (7, &LoadErrorKind::TrailingData(1)));
    // More points than declared, with two surfaces: the extra point is not a header.
    let e = bpt_error(&one_patch_file(|l| {
        l[0] = "2".into();
        l.push("2 2 2".into());
        l.extend(bilinear_lines());
    }));
    assert_eq!(line_of(&e), 7);
    assert!(e.to_string().contains("more control points"), "{e}");
    // Trailing garbage.
    let e = bpt_error(&one_patch_file(|l| l.push("garbage".into())));
    assert_eq!((line_of(&e), &e.kind), (7, &LoadErrorKind::TrailingData(1)));
    // More surfaces declared than present.
    let e = bpt_error(&one_patch_file(|l| l[0] = "2".into()));
    assert_eq!(line_of(&e), 7);
    assert!(e.to_string().contains("header of surface 2 of 2"), "{e}");
}

#[test]
fn bpt_non_numeric_tokens() {
    let e = bpt_error(&one_patch_file(|l| l[3] = "1 zero 0".into()));
    assert_eq!(line_of(&e), 4);
    assert!(
        e.to_string().contains("expected a number, found `zero`"),
        "{e}"
    );
    let e = bpt_error(&one_patch_file(|l| l[0] = "one".into()));
    assert_eq!(line_of(&e), 1);
    assert!(e.to_string().contains("non-negative integer"), "{e}");
    for header in ["3.0 3", "-1 3", "a b", "3"] {
        let e = bpt_error(&one_patch_file(|l| l[1] = header.into()));
        assert_eq!(line_of(&e), 2, "{header}");
    }
    let e = bpt_error(&format!("1\n1 1\n0 0 {}\n", "9".repeat(5000) + "x"));
    assert!(e.to_string().len() < 300, "long tokens are shortened: {e}");
    let e = bpt_error(&nurbs_file(|l| l[2] = "0 0 half 1 1".into()));
    assert_eq!(line_of(&e), 3);
    let e = bpt_error(&nurbs_file(|l| l[1] = "nurbs 1 2 3".into()));
    assert_eq!(line_of(&e), 2);
}

#[test]
fn bpt_non_finite_numbers() {
    for bad in ["NaN", "inf", "-infinity", "1e999"] {
        let e = bpt_error(&one_patch_file(|l| l[4] = format!("0 {bad} 0")));
        assert_eq!(line_of(&e), 5, "{bad}");
        assert!(matches!(e.kind, LoadErrorKind::NonFinite(_)), "{bad}: {e}");
        assert!(e.to_string().contains(bad), "{e}");
        let e = bpt_error(&nurbs_file(|l| l[3] = format!("0 0 0 1 1 {bad}")));
        assert_eq!(line_of(&e), 4, "{bad}");
    }
}

#[test]
fn bpt_weights_must_be_positive() {
    for w in ["0", "-1", "-0"] {
        let e = bpt_error(&one_patch_file(|l| l[5] = format!("1 1 0 {w}")));
        assert_eq!(line_of(&e), 6);
        assert!(matches!(e.kind, LoadErrorKind::Weight(_)), "{e}");
        assert!(e.to_string().contains("must be > 0"), "{e}");
    }
    let e = bpt_error(&nurbs_file(|l| l[8] = "1 1 0 0".into()));
    assert_eq!(line_of(&e), 9);
    let e = bpt_error(&one_patch_file(|l| l[5] = "1 1 0 1 1".into()));
    assert!(e.to_string().contains("found 5 field(s)"), "{e}");
}

#[test]
fn bpt_degrees_outside_1_to_15() {
    for (header, d) in [("0 1", 0), ("1 16", 16), ("99999999999 1", 99999999999)] {
        let e = bpt_error(&one_patch_file(|l| l[1] = header.into()));
        assert_eq!(
            (line_of(&e), &e.kind),
            (2, &LoadErrorKind::Degree(d)),
            "{header}"
        );
    }
    let e = bpt_error(&nurbs_file(|l| l[1] = "nurbs 0 2 3 3".into()));
    assert_eq!((line_of(&e), &e.kind), (2, &LoadErrorKind::Degree(0)));
    let e = bpt_error(&nurbs_file(|l| l[1] = "nurbs 1 16 3 3".into()));
    assert_eq!(e.kind, LoadErrorKind::Degree(16));
    // Degree 15 is fine.
    let mut text = "1\n15 1\n".to_string();
    for k in 0..32 {
        text += &format!("{} {} 0\n", k % 16, k / 16);
    }
    assert_eq!(parse_bpt(&text, "ok.bpt").unwrap().len(), 1);
}

#[test]
fn bpt_bad_knot_vectors() {
    let e = bpt_error(&nurbs_file(|l| l[2] = "0 0 1 1".into()));
    assert_eq!(line_of(&e), 3);
    assert!(e.to_string().contains("expected 5 knots in u"), "{e}");
    let e = bpt_error(&nurbs_file(|l| l[3] = "0 0 0 1 1 1 1".into()));
    assert_eq!(line_of(&e), 4);
    let e = bpt_error(&nurbs_file(|l| l[2] = "0 0 0.7 0.5 1".into()));
    assert_eq!(line_of(&e), 3);
    assert!(
        matches!(
            e.kind,
            LoadErrorKind::Surface(SurfaceError::Knots { dir: "u", .. })
        ),
        "{e}"
    );
    assert!(e.to_string().contains("decreases"), "{e}");
    let e = bpt_error(&nurbs_file(|l| l[3] = "0 0 1 0.5 1 1".into()));
    assert_eq!(line_of(&e), 4);
    assert!(
        matches!(
            e.kind,
            LoadErrorKind::Surface(SurfaceError::Knots { dir: "v", .. })
        ),
        "{e}"
    );
    // Too few control points for the degree.
    let e = bpt_error(&nurbs_file(|l| l[1] = "nurbs 3 2 3 3".into()));
    assert_eq!(line_of(&e), 2);
    assert!(e.to_string().contains("too few for degree 3"), "{e}");
}

#[test]
fn bpt_huge_declared_counts_fail_fast_without_allocating() {
    // An allocation sized by any of these counts would abort the test
    // process (capacity overflow or out of memory), so reaching the asserts
    // shows nothing was allocated from them.
    let e = bpt_error(&one_patch_file(|l| l[0] = "1000000000000000".into()));
    assert_eq!(line_of(&e), 7);
    assert!(
        e.to_string().contains("surface 2 of 1000000000000000"),
        "{e}"
    );
    let e = bpt_error("1\nnurbs 3 3 100000000 100000000\n0 0 0 0 1 1 1 1\n");
    assert_eq!(line_of(&e), 3);
    assert!(
        e.to_string().contains("expected 100000004 knots in u"),
        "{e}"
    );
    // Knots fit, the net is 2 × 10¹⁸: reading stops at the end of the text.
    let e = bpt_error("1\nnurbs 1 1 2 1000000000000000000\n0 0 1 1\n0 0 1 1\n");
    assert_eq!(line_of(&e), 4);
    let e = bpt_error("1\nnurbs 1 1 100000000000 100000000000\n");
    assert!(e.to_string().contains("too large"), "{e}");
    let e = bpt_error("18446744073709551616\n");
    assert!(e.to_string().contains("non-negative integer"), "{e}");
}

// ---------------------------------------------------------------------------
// Files that cannot be read
// ---------------------------------------------------------------------------

#[test]
fn read_bpt_names_the_file_when_it_cannot_be_read() {
    let d = tmp_dir("unreadable");
    let missing = d.join("missing.bpt");
    let e = read_bpt(&missing).unwrap_err();
    assert!(
        e.to_string().starts_with(&missing.display().to_string()),
        "{e}"
    );
    assert!(matches!(e.kind, LoadErrorKind::Io(_)));
    let binary = d.join("binary.bpt");
    std::fs::write(&binary, b"1\n1 1\n\xff\xfe\n").unwrap();
    let e = read_bpt(&binary).unwrap_err();
    assert_eq!(e.location, Location::Line(3));
    assert!(e.to_string().contains("UTF-8"), "{e}");
}
