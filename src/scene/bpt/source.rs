//! Where the parser's lines come from: a text in memory, or a file read in
//! blocks. Either way the text is taken a block of whole lines at a time and
//! prepared in parallel ([`prepare`]); the parser then walks the prepared
//! lines in file order.
//!
//! Lines are counted as `str::lines` counts them: split at `\n`, a final
//! line without `\n` counted when it is not empty.

use super::tokens::{prepare, Line, Prepared};
use crate::scene::error::{LoadError, LoadErrorKind};
use crate::scene::Location;
use std::path::Path;

/// How much text is prepared at once, and in pieces of what size.
#[derive(Clone, Copy, Debug)]
pub(super) struct Sizes {
    /// Bytes of text per block (a block holds whole lines, so it may be
    /// longer by a line).
    pub block: usize,
    /// Bytes per piece prepared on one thread.
    pub piece: usize,
}

impl Sizes {
    /// What the readers use: blocks of 1 MiB in pieces of 64 KiB, so that
    /// 16 threads have work. A prepared line takes 64 bytes, so a block's
    /// prepared lines take at most 32 MiB (a block of two-byte lines), about
    /// as much as its text for control points.
    pub const DEFAULT: Sizes = Sizes {
        block: 1 << 20,
        piece: 64 << 10,
    };
}

/// A non-blank line as the parser sees it.
pub(super) struct LineRef<'a> {
    /// Its 1-based number.
    pub number: usize,
    /// Its text, without the `\n`.
    pub text: &'a str,
    /// The control point it reads as, if it is one (see [`Line::point`]).
    pub point: Option<[f64; 4]>,
}

/// The next non-blank line, or the end.
pub(super) enum Next<'a> {
    /// A line with at least one token.
    Line(LineRef<'a>),
    /// No more lines; how many there were.
    End(usize),
}

/// The lines of a patch file, prepared.
pub(super) trait Source {
    /// The next non-blank line.
    ///
    /// # Errors
    /// An I/O error, or bytes that are not UTF-8.
    fn next_line(&mut self) -> Result<Next<'_>, LoadError>;

    /// Check what is left of the input after the parser stopped at an
    /// error: the whole input must be UTF-8 text, so an invalid byte further
    /// on is the error to report, as if the input had been checked first.
    ///
    /// # Errors
    /// As [`Source::next_line`].
    fn finish(&mut self) -> Result<(), LoadError>;
}

/// A prepared line as the parser sees it, its text out of `text` (the
/// text of the block it is from).
#[inline]
fn line_ref(l: Line, text: &str) -> LineRef<'_> {
    LineRef {
        number: l.number,
        text: &text[l.start..l.end],
        point: l.point,
    }
}

/// The lines of a text in memory.
pub(super) struct TextLines<'a> {
    text: &'a str,
    /// Where the next block starts.
    pos: usize,
    /// Lines in the blocks prepared so far.
    lines: usize,
    block: Prepared,
    /// Start of the current block in `text`.
    base: usize,
    sizes: Sizes,
}

impl<'a> TextLines<'a> {
    /// The lines of `text`, prepared a block of `sizes` at a time.
    pub(super) fn new(text: &'a str, sizes: Sizes) -> Self {
        TextLines {
            text,
            pos: 0,
            lines: 0,
            block: Prepared::default(),
            base: 0,
            sizes,
        }
    }
}

/// Just past the `\n` of the line holding byte `at` of `b`, or its end.
fn past_line(b: &[u8], at: usize) -> usize {
    if at >= b.len() {
        return b.len();
    }
    b[at..]
        .iter()
        .position(|&c| c == b'\n')
        .map_or(b.len(), |i| at + i + 1)
}

impl Source for TextLines<'_> {
    #[inline]
    fn next_line(&mut self) -> Result<Next<'_>, LoadError> {
        loop {
            if let Some(l) = self.block.next_line() {
                return Ok(Next::Line(line_ref(l, &self.text[self.base..])));
            }
            if self.pos >= self.text.len() {
                return Ok(Next::End(self.lines));
            }
            let end = past_line(self.text.as_bytes(), self.pos + self.sizes.block.max(1) - 1);
            let (block, n) = prepare(&self.text[self.pos..end], self.lines, self.sizes.piece);
            self.block = block;
            self.base = self.pos;
            self.lines += n;
            self.pos = end;
        }
    }

    fn finish(&mut self) -> Result<(), LoadError> {
        Ok(())
    }
}

/// The lines of a file, read `chunk` bytes at a time. Only whole lines are
/// taken into a block, checked to be UTF-8 a block at a time; a line longer
/// than a block is read on until its end (it is there in the file).
pub(super) struct ReadLines<'p, R> {
    reader: R,
    path: &'p Path,
    /// The current block's text: whole lines, checked.
    text: String,
    block: Prepared,
    /// Bytes read but not yet taken: the start of a line.
    raw: Vec<u8>,
    eof: bool,
    chunk: usize,
    sizes: Sizes,
    /// Lines in the blocks taken so far.
    lines: usize,
}

impl<'p, R: std::io::Read> ReadLines<'p, R> {
    /// The lines of `reader` (the file at `path`, named in errors), read
    /// `chunk` bytes at a time and prepared in blocks of `sizes`.
    pub(super) fn new(reader: R, path: &'p Path, chunk: usize, sizes: Sizes) -> Self {
        ReadLines {
            reader,
            path,
            text: String::new(),
            block: Prepared::default(),
            raw: Vec::new(),
            eof: false,
            chunk: chunk.max(1),
            sizes,
            lines: 0,
        }
    }

    /// Read on until `raw` holds at least `want` bytes and a `\n` past them
    /// (or the file ends); then take the whole lines (all that is left at
    /// the end) into `text`, checked to be UTF-8. False at the end of the
    /// file with nothing left.
    fn take(&mut self, want: usize) -> Result<bool, LoadError> {
        let mut searched = 0;
        let complete = loop {
            if self.raw.len() >= want {
                let from = searched.max(want.saturating_sub(1));
                if let Some(i) = self.raw[from..].iter().rposition(|&b| b == b'\n') {
                    break from + i + 1;
                }
                searched = self.raw.len();
            }
            if self.eof {
                break self.raw.len();
            }
            self.read_chunk()?;
        };
        if complete == 0 {
            return Ok(false);
        }
        // The block's bytes become the text (no copy); the start of the
        // next line moves to the old text's buffer, which reads on.
        let mut next = std::mem::take(&mut self.text).into_bytes();
        next.clear();
        next.extend_from_slice(&self.raw[complete..]);
        self.raw.truncate(complete);
        let block = std::mem::replace(&mut self.raw, next);
        match String::from_utf8(block) {
            Ok(s) => self.text = s,
            Err(e) => {
                // The line of the first invalid byte: the lines taken
                // before, then those before it here.
                let before = &e.as_bytes()[..e.utf8_error().valid_up_to()];
                let line = self.lines + 1 + before.iter().filter(|&&b| b == b'\n').count();
                return Err(LoadError::at_line(
                    self.path,
                    line,
                    LoadErrorKind::Io("the file is not valid UTF-8 text".into()),
                ));
            }
        }
        Ok(true)
    }

    /// Append up to `chunk` bytes of the file to `raw`.
    fn read_chunk(&mut self) -> Result<(), LoadError> {
        let old = self.raw.len();
        self.raw.resize(old + self.chunk, 0);
        let n = loop {
            match self.reader.read(&mut self.raw[old..]) {
                Ok(n) => break n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    return Err(LoadError::new(
                        self.path,
                        Location::File,
                        LoadErrorKind::Io(e.to_string()),
                    ))
                }
            }
        };
        self.raw.truncate(old + n);
        self.eof = n == 0;
        Ok(())
    }

    /// The number of lines in `text` (whole lines, or the file's last).
    fn count_lines(&self) -> usize {
        let newlines = self.text.bytes().filter(|&b| b == b'\n').count();
        newlines + usize::from(!self.text.is_empty() && !self.text.ends_with('\n'))
    }
}

impl<R: std::io::Read> Source for ReadLines<'_, R> {
    #[inline]
    fn next_line(&mut self) -> Result<Next<'_>, LoadError> {
        loop {
            if let Some(l) = self.block.next_line() {
                return Ok(Next::Line(line_ref(l, &self.text)));
            }
            if !self.take(self.sizes.block.max(1))? {
                return Ok(Next::End(self.lines));
            }
            let (block, n) = prepare(&self.text, self.lines, self.sizes.piece);
            self.block = block;
            self.lines += n;
        }
    }

    fn finish(&mut self) -> Result<(), LoadError> {
        self.block = Prepared::default();
        while self.take(self.sizes.block.max(1))? {
            self.lines += self.count_lines();
        }
        Ok(())
    }
}
