//! The trimmed region of one surface and its point test: the even-odd rule
//! on the exact trim curves, made fast by a flattening with a proven bound
//! and horizontal bands over the flattened pieces.
//!
//! **Flattening.** Every Bézier segment of every trim curve is halved until
//! its control polygon lies within [`FLATNESS`] of its chord and its box is
//! at most [`SPAN`] of the domain; the pieces ("elements") keep their exact
//! control points. By the convex-hull property (weights > 0) each element's
//! curve lies in the hull of its control points, hence in its box and in the
//! band around its chord that the control points span.
//!
//! **The test.** A point `q` is in when a half-line from `q` towards `+u`
//! crosses the loops an odd number of times. The chords of the elements,
//! with short chords closing any gap between curves, form closed polygons.
//! For an element whose hull `q` lies outside, the curve and the chord
//! together bound a region inside that hull, so the half-line crosses the
//! curve as often as the chord, modulo 2: the chord decides. Only for an
//! element whose box and band (widened by the boundary band ε) hold `q` is
//! the exact curve consulted: it is halved, and each half decides the same
//! way, until the halves near `q` are smaller than ε.
//!
//! **The boundary rule.** A point within ε (in max-norm, `(u, v)` units) of
//! a trim curve is in: so is every point of the curve itself, computed with
//! whatever rounding. ε is [`BOUNDARY`] times the domain's size. (Points
//! that are within 2ε may count as in too; beyond 2ε the even-odd rule on
//! the exact curves decides.) Why this makes faces that share an edge leave
//! no crack: `docs/trims.md`.
//!
//! **Bands.** The domain's `v` range is cut into horizontal bands; each
//! lists the elements whose widened boxes reach into it, by decreasing
//! right edge, so a test reads only the elements of its band to its right.

use super::curve::{euclid, halve, segments, Segment, MAX_POINTS};
use glam::{DVec2, DVec3};
use patchtrace_model::TrimLoopData;

/// The boundary band ε, times the domain's size (its larger side): the
/// same as the tolerance of a loop's joints
/// ([`patchtrace_model::trim::TRIM_JOIN_TOLERANCE`]).
pub const BOUNDARY: f64 = patchtrace_model::trim::TRIM_JOIN_TOLERANCE;

/// Flattening: an element's control points lie within this fraction of the
/// domain's size of its chord. Coarser means fewer elements but more
/// points whose answer needs the exact curve; 1e-3 keeps a circle of a
/// tenth of the domain to about 20 elements.
const FLATNESS: f64 = 1e-3;

/// Flattening: an element's box is at most this fraction of the domain's
/// size, so the bands stay selective.
const SPAN: f64 = 0.125;

/// Halvings of a segment while flattening, at most (then it is kept as it
/// is: still exact, only slower to test).
const MAX_FLATTEN_DEPTH: usize = 20;

/// Halvings of an element while testing a point near it, at most: beyond
/// that the point counts as on the curve.
const MAX_TEST_DEPTH: usize = 64;

/// Where a rectangle of the domain lies against the trimmed region.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RectClass {
    /// Wholly inside: no trim curve comes within ε of it.
    In,
    /// Wholly trimmed away: no trim curve comes within ε of it.
    Out,
    /// A trim curve may pass through it.
    Mixed,
}

/// A flattened piece of a trim curve.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Element {
    /// Its control points in [`Trim::points`]: `first .. first + count`.
    first: u32,
    count: u32,
    /// Box of its Euclidean control points.
    lo: DVec2,
    hi: DVec2,
}

/// The trimmed region of one surface: its loops, flattened, in bands.
#[derive(Clone, Debug, PartialEq)]
pub struct Trim {
    /// `((u0, u1), (v0, v1))`.
    domain: ((f64, f64), (f64, f64)),
    /// The boundary band ε.
    eps: f64,
    /// Homogeneous control points of the elements.
    points: Vec<DVec3>,
    elements: Vec<Element>,
    /// The exact segments of each loop, gap-closing chords included, in
    /// order: what the tessellator flattens.
    loops: Vec<Vec<Segment>>,
    /// Bottom of the bands and their height.
    band_v0: f64,
    band_height: f64,
    /// Band `b` lists `band_items[band_start[b] .. band_start[b + 1]]`.
    band_start: Vec<u32>,
    band_items: Vec<u32>,
}

/// Whether a half-line from `q` towards `+u` crosses chord `a → b`: the
/// half-open rule on `v` (a vertex shared by two chords counts once).
#[inline]
fn chord_crosses(a: DVec2, b: DVec2, q: DVec2) -> bool {
    if (a.y > q.y) == (b.y > q.y) {
        return false;
    }
    let o = (b - a).perp_dot(q - a);
    if b.y > a.y {
        o > 0.0
    } else {
        o < 0.0
    }
}

/// What the half-line from a point crosses of one piece of curve.
enum Crossing {
    /// The point is within the boundary band of the piece.
    On,
    /// Whether it crosses an odd number of times.
    Odd(bool),
}

/// Box of the Euclidean points of `pts`.
fn bounds(pts: &[DVec3]) -> (DVec2, DVec2) {
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for &h in pts {
        let e = euclid(h);
        lo = lo.min(e);
        hi = hi.max(e);
    }
    (lo, hi)
}

/// The range of signed distances of `pts` from the line through their
/// chord (first to last point), and the chord's unit normal; `None` for a
/// chord of length zero.
fn chord_band(pts: &[DVec3]) -> Option<(DVec2, DVec2, f64, f64)> {
    let a = euclid(pts[0]);
    let b = euclid(pts[pts.len() - 1]);
    let d = b - a;
    let len = d.length();
    if !(len > 0.0) {
        return None;
    }
    let n = d.perp() / len;
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for &h in pts {
        let s = n.dot(euclid(h) - a);
        lo = lo.min(s);
        hi = hi.max(s);
    }
    Some((a, n, lo, hi))
}

impl Trim {
    /// The region of `loops` over `domain` (`((u0, u1), (v0, v1))`).
    /// `loops` must be valid ([`patchtrace_model::trim::validate_trim`]);
    /// an empty list is the whole domain.
    pub fn new(loops: &[TrimLoopData], domain: ((f64, f64), (f64, f64))) -> Self {
        let ((u0, u1), (v0, v1)) = domain;
        let size = (u1 - u0).max(v1 - v0);
        let eps = BOUNDARY * size;
        let mut t = Trim {
            domain,
            eps,
            points: Vec::new(),
            elements: Vec::new(),
            loops: Vec::new(),
            band_v0: v0 - eps,
            band_height: 1.0,
            band_start: Vec::new(),
            band_items: Vec::new(),
        };
        // Each loop: its curves' segments, closed by chords where a curve's
        // end is not bit for bit the next one's start.
        for lp in loops {
            let mut segs: Vec<Segment> = Vec::new();
            for curve in lp {
                for s in segments(curve) {
                    if let Some(end) = segs.last().map(Segment::end) {
                        push_gap(&mut segs, end, s.start());
                    }
                    segs.push(s);
                }
            }
            if let (Some(first), Some(last)) = (segs.first(), segs.last()) {
                let (a, b) = (last.end(), first.start());
                push_gap(&mut segs, a, b);
            }
            t.loops.push(segs);
        }
        // Flatten every segment into elements.
        let loops = std::mem::take(&mut t.loops);
        for s in loops.iter().flatten() {
            t.flatten(&s.points, size, 0);
        }
        t.loops = loops;
        t.make_bands();
        t
    }

    /// Halve `pts` until flat and small, appending the elements.
    fn flatten(&mut self, pts: &[DVec3], size: f64, depth: usize) {
        let (lo, hi) = bounds(pts);
        let thin = match chord_band(pts) {
            Some((_, _, dlo, dhi)) => dhi - dlo <= FLATNESS * size,
            None => (hi - lo).max_element() <= FLATNESS * size,
        };
        let small = (hi - lo).max_element() <= SPAN * size;
        if (thin && small) || depth >= MAX_FLATTEN_DEPTH {
            self.elements.push(Element {
                first: self.points.len() as u32,
                count: pts.len() as u32,
                lo,
                hi,
            });
            self.points.extend_from_slice(pts);
            return;
        }
        let n = pts.len();
        let (mut l, mut r) = ([DVec3::ZERO; MAX_POINTS], [DVec3::ZERO; MAX_POINTS]);
        halve(pts, &mut l[..n], &mut r[..n]);
        self.flatten(&l[..n], size, depth + 1);
        self.flatten(&r[..n], size, depth + 1);
    }

    /// Sort the elements into horizontal bands.
    fn make_bands(&mut self) {
        let ((_, _), (v0, v1)) = self.domain;
        let eps = self.eps;
        let nb = self.elements.len().clamp(1, 512);
        let height = ((v1 - v0) + 2.0 * eps) / nb as f64;
        self.band_v0 = v0 - eps;
        self.band_height = if height > 0.0 { height } else { 1.0 };
        // band_of reads the band count from band_start: set it first.
        self.band_start = vec![0; nb + 1];
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nb];
        for (i, e) in self.elements.iter().enumerate() {
            let (b0, b1) = (self.band_of(e.lo.y - eps), self.band_of(e.hi.y + eps));
            for list in &mut lists[b0..=b1] {
                list.push(i as u32);
            }
        }
        self.band_start.clear();
        self.band_items.clear();
        self.band_start.push(0);
        for mut list in lists {
            // By decreasing right edge: a test stops at the first element
            // wholly to its left.
            list.sort_by(|&a, &b| {
                let (ea, eb) = (&self.elements[a as usize], &self.elements[b as usize]);
                eb.hi.x.total_cmp(&ea.hi.x)
            });
            self.band_items.extend(list);
            self.band_start.push(self.band_items.len() as u32);
        }
    }

    /// The band holding `v` (clamped to the bands).
    #[inline]
    fn band_of(&self, v: f64) -> usize {
        let nb = self.band_start.len().saturating_sub(1).max(1);
        let x = (v - self.band_v0) / self.band_height;
        // Truncation is the floor once clamped at 0 (NaN goes to 0 too).
        (x.max(0.0) as usize).min(nb - 1)
    }

    /// The elements of band `b`.
    #[inline]
    fn band(&self, b: usize) -> &[u32] {
        let lo = self.band_start[b] as usize;
        let hi = self.band_start[b + 1] as usize;
        &self.band_items[lo..hi]
    }

    /// The surface's parameter domain `((u0, u1), (v0, v1))`.
    pub fn domain(&self) -> ((f64, f64), (f64, f64)) {
        self.domain
    }

    /// The boundary band ε, in `(u, v)` units.
    pub fn boundary_band(&self) -> f64 {
        self.eps
    }

    /// Number of loops.
    pub fn loop_count(&self) -> usize {
        self.loops.len()
    }

    /// Number of flattened elements (the test's unit of work).
    pub fn element_count(&self) -> usize {
        self.elements.len()
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        size_of::<Self>()
            + self.points.len() * size_of::<DVec3>()
            + self.elements.len() * size_of::<Element>()
            + self
                .loops
                .iter()
                .flatten()
                .map(|s| size_of::<Segment>() + s.points.len() * size_of::<DVec3>())
                .sum::<usize>()
            + (self.band_start.len() + self.band_items.len()) * size_of::<u32>()
    }

    /// Whether `(u, v)` belongs to the trimmed surface: an odd number of
    /// crossings of the loops by the half-line towards `+u`, or within ε of a
    /// trim curve (the boundary rule of this module's documentation).
    pub fn contains(&self, u: f64, v: f64) -> bool {
        let q = DVec2::new(u, v);
        let eps = self.eps;
        let mut odd = false;
        for &i in self.band(self.band_of(v)) {
            let e = &self.elements[i as usize];
            if e.hi.x + eps < q.x {
                break;
            }
            if q.y < e.lo.y - eps || q.y > e.hi.y + eps {
                continue;
            }
            let pts = &self.points[e.first as usize..(e.first + e.count) as usize];
            match self.crossing(pts, q, 0) {
                Crossing::On => return true,
                Crossing::Odd(c) => odd ^= c,
            }
        }
        odd
    }

    /// What the half-line from `q` crosses of the curve piece `pts`.
    fn crossing(&self, pts: &[DVec3], q: DVec2, depth: usize) -> Crossing {
        let eps = self.eps;
        let (lo, hi) = bounds(pts);
        let in_box =
            q.x >= lo.x - eps && q.x <= hi.x + eps && q.y >= lo.y - eps && q.y <= hi.y + eps;
        // The band test is widened by √2·ε: a point within ε (max-norm) of
        // the curve is within √2·ε of it along the normal.
        let in_band = in_box
            && chord_band(pts).is_none_or(|(a, n, dlo, dhi)| {
                let s = n.dot(q - a);
                s >= dlo - 1.5 * eps && s <= dhi + 1.5 * eps
            });
        if !in_band {
            let (a, b) = (euclid(pts[0]), euclid(pts[pts.len() - 1]));
            return Crossing::Odd(chord_crosses(a, b, q));
        }
        if (hi - lo).max_element() <= eps || depth >= MAX_TEST_DEPTH {
            return Crossing::On;
        }
        let n = pts.len();
        let (mut l, mut r) = ([DVec3::ZERO; MAX_POINTS], [DVec3::ZERO; MAX_POINTS]);
        halve(pts, &mut l[..n], &mut r[..n]);
        match (
            self.crossing(&l[..n], q, depth + 1),
            self.crossing(&r[..n], q, depth + 1),
        ) {
            (Crossing::Odd(a), Crossing::Odd(b)) => Crossing::Odd(a ^ b),
            _ => Crossing::On,
        }
    }

    /// Where the rectangle `[u0, u1] × [v0, v1]` lies against the region.
    pub fn classify_rect(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> RectClass {
        let eps = self.eps;
        let (b0, b1) = (self.band_of(v0), self.band_of(v1));
        for b in b0..=b1 {
            for &i in self.band(b) {
                let e = &self.elements[i as usize];
                if e.hi.x + eps < u0 {
                    break;
                }
                let overlaps = e.lo.x - eps <= u1 && e.lo.y - eps <= v1 && e.hi.y + eps >= v0;
                if overlaps {
                    return RectClass::Mixed;
                }
            }
        }
        // No curve within ε: the rectangle is all in or all out.
        if self.contains(0.5 * (u0 + u1), 0.5 * (v0 + v1)) {
            RectClass::In
        } else {
            RectClass::Out
        }
    }

    /// Each loop as a closed polyline (first point not repeated) whose
    /// chords stay within `tol` (`(u, v)` units) of the exact curves, each
    /// piece halved until its control polygon lies within `tol` of its
    /// chord (the convex-hull bound).
    pub fn polylines(&self, tol: f64) -> Vec<Vec<DVec2>> {
        let tol = tol.max(self.eps);
        self.loops
            .iter()
            .map(|segs| {
                let mut out = Vec::new();
                for s in segs {
                    polyline(&s.points, tol, 0, &mut out);
                }
                out
            })
            .collect()
    }
}

/// A chord from `a` to `b` when they differ: closes a gap in a loop.
fn push_gap(segs: &mut Vec<Segment>, a: DVec2, b: DVec2) {
    if a != b {
        segs.push(Segment {
            points: vec![a.extend(1.0), b.extend(1.0)],
        });
    }
}

/// Append the flattening of `pts` (all but its last point) to `out`.
fn polyline(pts: &[DVec3], tol: f64, depth: usize, out: &mut Vec<DVec2>) {
    let flat = match chord_band(pts) {
        Some((_, _, lo, hi)) => hi - lo <= tol,
        None => {
            let (lo, hi) = bounds(pts);
            (hi - lo).max_element() <= tol
        }
    };
    if flat || depth >= MAX_FLATTEN_DEPTH {
        out.push(euclid(pts[0]));
        return;
    }
    let n = pts.len();
    let (mut l, mut r) = ([DVec3::ZERO; MAX_POINTS], [DVec3::ZERO; MAX_POINTS]);
    halve(pts, &mut l[..n], &mut r[..n]);
    polyline(&l[..n], tol, depth + 1, out);
    polyline(&r[..n], tol, depth + 1, out);
}
