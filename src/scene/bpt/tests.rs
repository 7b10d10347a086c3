//! Tests of the patch-file reader and writer, and of the fast reader against
//! the old one (`reference`).

use super::write::fmt_f64;
use super::*;
use crate::surface::SurfaceError;
use crate::test_rng::Lcg;
use patchtrace_model::PatchData;

/// Valid patch files of every feature: commas, comments, CRLF, blank
/// lines, weights, NURBS records, the teapot.
fn bases() -> Vec<String> {
    let teapot =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.bpt"))
            .unwrap();
    vec![
        "# a square\r\n\r\n1\r\n1, 1   # degrees\r\n0,0,0\r\n1 0 0 1\r\n\t0 ,1, 0\r\n1 1 0 2 # weighted\r\n\n".into(),
        "2\n1 1\n0 0 0\n1 0 0\n0 1 0\n1 1 0.5 2\nnurbs 2 1 5 2\n0 0 0 1 1 2 2 2\n0 0 1 1\n1 0 0\n1 1 0 0.7071067811865476\n0 1 0\n-1 1 0 0.7071067811865476\n-1 0 0\n1 0 2\n1 1 2 0.7071067811865476\n0 1 2\n-1 1 2 0.7071067811865476\n-1 0 2".into(),
        "1\nNURBS 1 2 3 3\n0 0 0.5 1 1\n0 0 0 1 1 1\n0 0 0\n1 0 0\n2 0 0\n0 1 0\n1 1 0.1\n2 1 0.2\n0 2 0\n1 2 0.2\n2 2 0.4\n".into(),
        teapot[..teapot.len().min(4000)].to_string(),
        teapot,
    ]
}

/// Tokens that exercise the tokenizer and the number rules: Unicode
/// whitespace (no-break space, em space, NEL) and what is not (BOM),
/// overflowing and special literals, separators, comments, line ends.
const JUNK: &[&str] = &[
    "1e999",
    "nan",
    "inf",
    "-inf",
    "-0",
    "+1",
    ".5",
    "5.",
    "0x10",
    "1_0",
    "nurbs",
    "NURBS",
    "#",
    ",",
    ", ,",
    " ",
    "\t",
    "\r",
    "\n",
    "\r\n",
    "\u{a0}",
    "\u{2003}",
    "\u{85}",
    "\u{feff}",
    "é",
    "99999999999999999999",
    "18446744073709551616",
    "15",
    "16",
    "0",
    "-1",
    "1e-400",
    "4 4",
    "3 3\n",
    "1 1\n",
    "\x0b",
    "\x0c",
    "2.5e-3",
    "x",
];

/// `text` with one to three random edits at character boundaries.
fn mutate(text: &str, rng: &mut Lcg) -> String {
    let mut t = text.to_string();
    for _ in 0..1 + (rng.next() * 3.0) as usize {
        let cut = |t: &str, x: f64| {
            let mut i = (x * t.len() as f64) as usize;
            while !t.is_char_boundary(i) {
                i -= 1;
            }
            i
        };
        let i = cut(&t, rng.next());
        match (rng.next() * 4.0) as usize {
            0 => t.truncate(i),
            1 => {
                let j = cut(&t, rng.next());
                let (a, b) = (i.min(j), i.max(j));
                let mut b = b.min(a + 20);
                while !t.is_char_boundary(b) {
                    b -= 1;
                }
                t.replace_range(a..b, "");
            }
            _ => {
                let junk = JUNK[(rng.next() * JUNK.len() as f64) as usize];
                t.insert_str(i, junk);
            }
        }
    }
    t
}

/// Block and piece sizes down to a byte, so that every line boundary is
/// also a block and a piece boundary somewhere, and what the readers use.
const SIZES: [Sizes; 4] = [
    Sizes { block: 1, piece: 1 },
    Sizes { block: 7, piece: 3 },
    Sizes {
        block: 200,
        piece: 16,
    },
    Sizes::DEFAULT,
];

/// The fast parser gives exactly what the old one gave: the same
/// surfaces, or the same error (line, kind, message).
#[test]
fn the_fast_parser_agrees_with_the_old_one() {
    let mut rng = Lcg(0xb17e_5eed);
    let file = Path::new("m.bpt");
    for (k, base) in bases().iter().enumerate() {
        let want = reference::parse_bpt(base, file);
        // Base 3 is the teapot cut short.
        match &want {
            Err(e) => assert!(
                k == 3 && matches!(e.kind, LoadErrorKind::Truncated(_)),
                "{e}"
            ),
            Ok(_) => assert!(k != 3),
        }
        for sizes in SIZES {
            assert_eq!(parse_text(base, file, sizes), want, "base {k}, {sizes:?}");
        }
        let n = if base.len() > 10_000 { 150 } else { 1500 };
        for _ in 0..n {
            let t = mutate(base, &mut rng);
            let want = reference::parse_bpt(&t, file);
            for sizes in SIZES {
                assert_eq!(parse_text(&t, file, sizes), want, "{sizes:?}: {t:?}");
            }
        }
    }
}

/// `n` bicubic patches of random full-precision numbers, some weighted.
fn random_patches(n: usize, rng: &mut Lcg) -> String {
    let mut s = format!("{n}\n");
    for k in 0..n {
        s.push_str("3 3\n");
        for i in 0..16 {
            let (x, y, z) = (rng.next() - 0.5, 1e3 * rng.next(), -1e-3 * rng.next());
            if (k + i) % 5 == 0 {
                s.push_str(&format!("{x} {y} {z} {}\n", 0.5 + rng.next()));
            } else {
                s.push_str(&format!("{x},{y},{z}\n"));
            }
        }
    }
    s
}

/// Lines are prepared a piece at a time, pieces in parallel, yet a file with
/// two errors in different pieces reports the first, at its line (counted
/// here by hand), as the old reader did; without errors, the numbers are
/// those `str::parse` gives.
#[test]
fn many_pieces_report_the_first_error_in_file_order() {
    let mut rng = Lcg(42);
    let text = random_patches(2000, &mut rng);
    assert!(text.len() > 8 * Sizes::DEFAULT.piece, "{}", text.len());
    let file = Path::new("p.bpt");
    let surfaces = parse_bpt(&text, file).unwrap();
    assert_eq!(surfaces.len(), 2000);
    // The 1-based line of point `j` (from 1) of patch `k` (from 0): after
    // the count, 17 lines a patch, a header then 16 points.
    let point_line = |k: usize, j: usize| 1 + 17 * k + 1 + j;
    let SurfaceData::Bezier(p) = &surfaces[1500] else {
        panic!()
    };
    let line: Vec<f64> = text
        .lines()
        .nth(point_line(1500, 5) - 1)
        .unwrap()
        .split([' ', ','])
        .map(|t| t.parse().unwrap())
        .collect();
    assert_eq!(p.points[4][..line.len()], line[..]);
    let mut lines: Vec<&str> = text.lines().collect();
    let (first, second) = (point_line(1200, 3), point_line(1800, 7));
    lines[first - 1] = "1 2 oops";
    lines[second - 1] = "1 2 3 -1";
    let bad = lines.join("\n");
    let e = parse_bpt(&bad, file).unwrap_err();
    assert_eq!(e.location, crate::scene::Location::Line(first));
    assert_eq!(
        e.to_string(),
        format!("p.bpt:{first}: expected a number, found `oops`")
    );
    assert_eq!(Err(e), reference::parse_bpt(&bad, file));
    lines[first - 1] = "1 2 3";
    let e = parse_bpt(&lines.join("\n"), file).unwrap_err();
    assert_eq!(e.location, crate::scene::Location::Line(second));
    assert_eq!(e.kind, LoadErrorKind::Weight(-1.0));
}

/// Reading a file in chunks of any size gives what the old reader gave,
/// also for bytes that are not UTF-8 (that error first, wherever it is).
#[test]
fn reading_in_chunks_agrees_with_the_old_reader() {
    let dir = std::env::temp_dir().join(format!("patchtrace-bpt-chunks-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("c.bpt");
    let mut rng = Lcg(0xc4u64 << 32);
    let bases = bases();
    for round in 0..400 {
        let base = &bases[round % 4];
        let mut bytes = mutate(base, &mut rng).into_bytes();
        if round % 3 == 0 && !bytes.is_empty() {
            // An invalid byte somewhere: a lone continuation byte, an
            // unfinished sequence, or 0xff.
            let i = (rng.next() * bytes.len() as f64) as usize;
            let bad: &[u8] = [&[0x80u8][..], &[0xc3], &[0xff], &[0xe2, 0x80]][round % 4];
            bytes.splice(i..i, bad.iter().copied());
        }
        std::fs::write(&f, &bytes).unwrap();
        let want = reference::read_bpt(&f);
        for chunk in [1, 2, 3, 7, 64, 1 << 20] {
            for sizes in SIZES {
                assert_eq!(
                    read_file(&f, chunk, sizes),
                    want,
                    "chunk {chunk}, {sizes:?}: {bytes:?}"
                );
            }
        }
    }
    // A missing file, and a folder.
    let missing = dir.join("missing.bpt");
    assert_eq!(read_bpt(&missing), reference::read_bpt(&missing));
    assert_eq!(read_bpt(&dir), reference::read_bpt(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn numbers_round_trip() {
    for x in [
        0.0,
        -0.0,
        1.0,
        0.1,
        1.0 / 3.0,
        1e-300,
        5e-324,
        1.7976931348623157e308,
        -2.5e17,
        123456.789,
    ] {
        let s = fmt_f64(x);
        assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
    }
    assert_eq!(fmt_f64(3.0), "3");
    assert_eq!(fmt_f64(1e-300), "1e-300");
}

/// Every token is fine, but `w·x` overflows: the reader's validation
/// catches it, at the record's first point line, before any builder.
#[test]
fn premultiplied_overflow_is_a_located_read_error() {
    let text = "1\n1 1\n0 0 0\n1e300 0 0 1e10\n0 1 0\n1 1 0\n";
    let e = parse_bpt(text, "o.bpt").unwrap_err();
    assert_eq!(e.location, crate::scene::Location::Line(3));
    assert_eq!(
        e.kind,
        LoadErrorKind::Surface(SurfaceError::NonFinite { index: 1 })
    );
    assert_eq!(
        e.to_string(),
        "o.bpt:3: control point 1 has a NaN or infinite coordinate"
    );
    let nurbs = "1\nnurbs 1 1 2 2\n0 0 1 1\n0 0 1 1\n0 0 0\n1 0 0\n0 1 0\n1 1 -1e300 1e300\n";
    let e = parse_bpt(nurbs, "n.bpt").unwrap_err();
    assert_eq!(e.location, crate::scene::Location::Line(5));
    assert_eq!(
        e.kind,
        LoadErrorKind::Surface(SurfaceError::NonFinite { index: 3 })
    );
    // Without the overflow both read.
    assert!(parse_bpt(&text.replace("1e10", "1"), "o.bpt").is_ok());
    assert!(parse_bpt(&nurbs.replace("1e300\n", "1\n"), "n.bpt").is_ok());
}

#[test]
fn the_writer_refuses_what_does_not_validate() {
    let bad = SurfaceData::Bezier(PatchData {
        degree: (1, 1),
        points: vec![[0.0, 0.0, 0.0, 1.0]; 3],
        trim: Vec::new(),
    });
    let e = bpt_to_string(&[bad]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "surface 0: expected 4 control points, found 3"
    );
}
