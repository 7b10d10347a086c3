//! Tokens of a patch-file line, and lines prepared in parallel: each
//! non-blank line's number and, when it reads as one, its control point.
//!
//! Preparing is the costly part of reading (splitting lines into tokens,
//! parsing numbers) and needs no state from the lines before, so the pieces
//! of a block of text are prepared at once, on all threads. It never fails:
//! a line that does not read as a control point is left to the parser, which
//! reads it again from its text and reports what is wrong in file order.

use rayon::prelude::*;

/// What each byte is to the tokenizer: part of a token, a separator (ASCII
/// whitespace as `char::is_whitespace` has it but `\n`, or a comma), the end
/// of a line, the start of a comment, or a byte of a non-ASCII character
/// (which may be Unicode whitespace).
const TOKEN: u8 = 0;
const SEPARATOR: u8 = 1;
const COMMENT: u8 = 2;
const NON_ASCII: u8 = 3;
const NEWLINE: u8 = 4;

static CLASS: [u8; 256] = {
    let mut c = [TOKEN; 256];
    let mut b = 0x80;
    while b < 256 {
        c[b] = NON_ASCII;
        b += 1;
    }
    // \t \n \v \f \r and space: the ASCII characters `char::is_whitespace`
    // accepts.
    let mut w = 0x09;
    while w <= 0x0d {
        c[w] = SEPARATOR;
        w += 1;
    }
    c[b'\n' as usize] = NEWLINE;
    c[b' ' as usize] = SEPARATOR;
    c[b',' as usize] = SEPARATOR;
    c[b'#' as usize] = COMMENT;
    c
};

/// The tokens of a line: its text before any `#`, split at whitespace and
/// commas, empty tokens dropped.
pub(super) struct Tokens<'a> {
    s: &'a str,
    i: usize,
}

impl<'a> Tokens<'a> {
    /// The tokens of `line` (a line without its `\n`).
    pub(super) fn new(line: &'a str) -> Self {
        Tokens { s: line, i: 0 }
    }
}

/// Whether the non-ASCII character at byte `i` of `s` is whitespace, and its
/// length in bytes (rare in patch files: kept out of the byte loops).
#[cold]
#[inline(never)]
fn non_ascii(s: &str, i: usize) -> (bool, usize) {
    let c = s[i..].chars().next().unwrap_or('\0');
    (c.is_whitespace(), c.len_utf8())
}

impl<'a> Iterator for Tokens<'a> {
    type Item = &'a str;

    #[inline]
    fn next(&mut self) -> Option<&'a str> {
        let b = self.s.as_bytes();
        let n = b.len();
        let mut i = self.i;
        // Skip separators, stopping at a comment.
        loop {
            if i >= n {
                self.i = n;
                return None;
            }
            match CLASS[b[i] as usize] {
                SEPARATOR | NEWLINE => i += 1,
                TOKEN => break,
                COMMENT => {
                    self.i = n;
                    return None;
                }
                _ => match non_ascii(self.s, i) {
                    (true, len) => i += len,
                    (false, _) => break,
                },
            }
        }
        let start = i;
        while i < n {
            match CLASS[b[i] as usize] {
                TOKEN => i += 1,
                NON_ASCII => match non_ascii(self.s, i) {
                    (false, len) => i += len,
                    (true, _) => break,
                },
                _ => break,
            }
        }
        self.i = i;
        Some(&self.s[start..i])
    }
}

/// The first `N` tokens of `line` (empty strings past the last) and how
/// many tokens it has in all.
#[inline]
pub(super) fn first_tokens<const N: usize>(line: &str) -> ([&str; N], usize) {
    let mut out = [""; N];
    let mut count = 0;
    for t in Tokens::new(line) {
        if count < N {
            out[count] = t;
        }
        count += 1;
    }
    (out, count)
}

/// A non-blank line of a block of text, prepared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Line {
    /// Its byte range in the block's text, without the `\n`.
    pub start: usize,
    /// End of that range.
    pub end: usize,
    /// Its 1-based number in the file.
    pub number: usize,
    /// The control point it reads as: three or four tokens, each a finite
    /// number, the fourth (the weight, 1 when missing) > 0. `None` for any
    /// other line, which the parser reads from its text.
    pub point: Option<[f64; 4]>,
}

/// A finite number, or `None` (as the parser's `number` accepts them).
#[inline]
fn finite(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// The control point `line` reads as, if any (see [`Line::point`]).
#[inline]
fn point(line: &str) -> Option<[f64; 4]> {
    let (t, n) = first_tokens::<4>(line);
    if !(3..=4).contains(&n) {
        return None;
    }
    let mut p = [0.0, 0.0, 0.0, 1.0];
    for (c, s) in p.iter_mut().zip(&t[..n]) {
        *c = finite(s)?;
    }
    (p[3] > 0.0).then_some(p)
}

/// Where `text` continues after the line holding byte `at`: just past its
/// `\n`, or the end.
fn line_end_after(text: &str, at: usize) -> usize {
    if at >= text.len() {
        return text.len();
    }
    text.as_bytes()[at..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(text.len(), |i| at + i + 1)
}

/// The line starting at byte `start` of `text`, read with [`Tokens`] (for
/// lines with non-ASCII characters): its end (before the `\n`), where the
/// next line starts, and whether it has a token.
#[cold]
#[inline(never)]
fn slow_line(text: &str, start: usize) -> (usize, usize, bool) {
    let stop = line_end_after(text, start);
    let end = if text.as_bytes()[stop - 1] == b'\n' {
        stop - 1
    } else {
        stop
    };
    (end, stop, Tokens::new(&text[start..end]).next().is_some())
}

/// The non-blank lines of `text` (offsets into it, numbered from
/// `before + 1`), and how many lines it has, blank or not, counted as
/// `str::lines` counts them.
///
/// One pass over the bytes finds both the lines and their tokens, as
/// [`Tokens`] splits them; a line with a non-ASCII byte is left to
/// [`Tokens`] itself.
fn prepare_piece(text: &str, before: usize) -> (Vec<Line>, usize) {
    let b = text.as_bytes();
    let n = b.len();
    let class = |i: usize| CLASS[b[i] as usize];
    // Reserved from the text's length (short lines only grow it).
    let mut out = Vec::with_capacity(n / 64);
    let mut number = before;
    let mut i = 0;
    while i < n {
        let start = i;
        number += 1;
        let mut tokens = [(0, 0); 4];
        let mut count = 0;
        let end = loop {
            while i < n && class(i) == SEPARATOR {
                i += 1;
            }
            if i >= n {
                break n;
            }
            match class(i) {
                NEWLINE => {
                    i += 1;
                    break i - 1;
                }
                TOKEN => {
                    let t = i;
                    while i < n && class(i) == TOKEN {
                        i += 1;
                    }
                    if i < n && class(i) == NON_ASCII {
                        count = usize::MAX;
                        break i;
                    }
                    if count < 4 {
                        tokens[count] = (t, i);
                    }
                    count += 1;
                }
                COMMENT => {
                    // The rest of the line is comment.
                    while i < n && class(i) != NEWLINE {
                        i += 1;
                    }
                }
                _ => {
                    count = usize::MAX;
                    break i;
                }
            }
        };
        if count == usize::MAX {
            let (end, stop, any) = slow_line(text, start);
            i = stop;
            if any {
                let line = &text[start..end];
                out.push(Line {
                    start,
                    end,
                    number,
                    point: point(line),
                });
            }
            continue;
        }
        if count == 0 {
            continue;
        }
        let point = if (3..=4).contains(&count) {
            let mut p = [0.0, 0.0, 0.0, 1.0];
            let mut ok = true;
            for (c, &(a, z)) in p.iter_mut().zip(&tokens[..count]) {
                match finite(&text[a..z]) {
                    Some(x) => *c = x,
                    None => {
                        ok = false;
                        break;
                    }
                }
            }
            (ok && p[3] > 0.0).then_some(p)
        } else {
            None
        };
        out.push(Line {
            start,
            end,
            number,
            point,
        });
    }
    (out, number - before)
}

/// The prepared lines of a block, piece by piece, and which is next.
#[derive(Debug, Default)]
pub(super) struct Prepared {
    /// Each piece's start in the block's text, the lines before it, and
    /// its lines (offsets and numbers within the piece).
    pieces: Vec<(usize, usize, Vec<Line>)>,
    /// The next line: piece, then line in it.
    piece: usize,
    line: usize,
}

impl Prepared {
    /// The next line, with offsets into the block's text and its number in
    /// the file.
    #[inline]
    pub(super) fn next_line(&mut self) -> Option<Line> {
        loop {
            let (offset, before, lines) = self.pieces.get(self.piece)?;
            if let Some(l) = lines.get(self.line) {
                self.line += 1;
                return Some(Line {
                    start: l.start + offset,
                    end: l.end + offset,
                    number: l.number + before,
                    point: l.point,
                });
            }
            self.piece += 1;
            self.line = 0;
        }
    }
}

/// The non-blank lines of `text` (whole lines: it ends with `\n` or at the
/// end of the file), numbered from `before + 1`, prepared in parallel in
/// pieces of about `piece` bytes; and how many lines `text` has.
pub(super) fn prepare(text: &str, before: usize, piece: usize) -> (Prepared, usize) {
    let mut cuts = vec![0];
    while let Some(&last) = cuts.last() {
        if last >= text.len() {
            break;
        }
        cuts.push(line_end_after(text, last + piece.max(1) - 1));
    }
    let parts: Vec<(Vec<Line>, usize)> = if cuts.len() <= 2 {
        vec![prepare_piece(text, 0)]
    } else {
        cuts.par_windows(2)
            .map(|w| prepare_piece(&text[w[0]..w[1]], 0))
            .collect()
    };
    let mut pieces = Vec::with_capacity(parts.len());
    let mut count = before;
    for (&offset, (lines, n)) in cuts.iter().zip(parts) {
        pieces.push((offset, count, lines));
        count += n;
    }
    let prepared = Prepared {
        pieces,
        piece: 0,
        line: 0,
    };
    (prepared, count - before)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line's number, text (without `\r`) and control point.
    type Expected = (usize, String, Option<[f64; 4]>);

    /// Independent of the pieces: the lines as `str::lines` numbers them,
    /// each tokenized on its own.
    fn by_str_lines(text: &str) -> (Vec<Expected>, usize) {
        let mut out = Vec::new();
        let mut n = 0;
        for (i, l) in text.lines().enumerate() {
            n = i + 1;
            let content = l.split('#').next().unwrap_or("");
            let toks: Vec<&str> = content
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .collect();
            if toks.is_empty() {
                continue;
            }
            let nums: Vec<f64> = toks.iter().filter_map(|t| t.parse().ok()).collect();
            let point = ((3..=4).contains(&toks.len())
                && nums.len() == toks.len()
                && nums.iter().all(|x: &f64| x.is_finite())
                && nums.get(3).is_none_or(|&w| w > 0.0))
            .then(|| {
                [
                    nums[0],
                    nums[1],
                    nums[2],
                    nums.get(3).copied().unwrap_or(1.0),
                ]
            });
            out.push((i + 1, l.trim_end_matches('\r').to_string(), point));
        }
        (out, n)
    }

    #[test]
    fn lines_and_points_do_not_depend_on_the_pieces() {
        let text = "2\n\n  # c\n1 1\n0,0,0\n1 0 0 2\r\n0 1 0 -1\n1 1 x\n\u{a0}3\u{2003}4 5\n\
                    nurbs 1 1 2 2\n1e999 0 0\n0 0 0 0 0\n \n1é 2 3\né\n1 2 3#é\n1\u{85}2 3\n\
                    \u{feff}1 2 3\n4 5 6 # c\n7,8,,9,#\n#\n1 2 3";
        let (want, want_n) = by_str_lines(text);
        for piece in [1, 2, 3, 5, 8, 13, 1 << 20] {
            for before in [0, 7] {
                let (mut prepared, n) = prepare(text, before, piece);
                assert_eq!(n, want_n, "piece {piece}");
                let got: Vec<_> = std::iter::from_fn(|| prepared.next_line())
                    .map(|l| {
                        let s = text[l.start..l.end].trim_end_matches('\r').to_string();
                        (l.number - before, s, l.point)
                    })
                    .collect();
                assert_eq!(got, want, "piece {piece}");
            }
        }
        // What the bound on a block's prepared lines in `Sizes` takes.
        assert_eq!(std::mem::size_of::<Line>(), 64);
        let (mut empty, n) = prepare("", 3, 4);
        assert_eq!((empty.next_line(), n), (None, 0));
        assert_eq!(prepare("\n\n", 0, 1).1, 2);
    }
}
