//! Trim loops of a face from its bounds: each oriented edge traced in the
//! surface's STEP parameters, the loops closed and placed in one branch of
//! the periodic parameters, the surface's bounded NURBS chosen to contain
//! them, and each edge written in the NURBS's parameters: exactly where the
//! map allows (any curve on a plane or in a B-spline surface's own
//! parameters, iso-parameter lines anywhere), fitted to a checked tolerance
//! otherwise.
//!
//! Where an edge's `(u, v)` come from:
//!
//! * on the elementary surfaces (plane, cylinder, cone, sphere, torus) the
//!   3D edge curve is inverted in closed form. This is exact and does not
//!   depend on how a writer parametrised its PCURVEs (OpenCASCADE's cone
//!   PCURVEs measure v along the generatrix, ISO 10303-42 along the axis);
//! * on B-spline and swept surfaces the edge's PCURVE on that surface is
//!   used (checked against the 3D curve); a B-spline surface edge without
//!   one is projected onto the surface by Newton's method.

use super::curves::Curve;
use super::fit::{fit, FIT_DEGREE};
use super::spline::{euclid, H};
use super::surfaces::{nurbs_point, AngularSpans, Param, SplineSurface, Surface};
use glam::{DVec2, DVec3};
use patchtrace_model::{NurbsData, TrimCurveData, TrimLoopData};
use std::f64::consts::{FRAC_PI_2, TAU};

/// Fitted trim curves keep their surface points within this much times the
/// model's size of the true edge.
pub const FIT_TOLERANCE: f64 = 1e-9;

/// A PCURVE must meet its 3D edge within this much times the model's size
/// to be used.
const PCURVE_CHECK: f64 = 1e-5;

/// Consecutive edges whose parameters miss each other by more than this
/// (times the domain's size) are joined by a line when they meet in 3D
/// (a pole, an apex), refused otherwise.
const JOIN: f64 = 1e-9;

/// One edge of a bound, in travel order.
#[derive(Clone, Debug)]
pub struct EdgeUse {
    /// The `EDGE_CURVE` (for messages).
    pub edge: u64,
    /// Its 3D curve.
    pub curve: Curve,
    /// Where travel starts and ends on the curve.
    pub range: (f64, f64),
    /// The PCURVEs of the edge: the surface each lies on, and the curve in
    /// its parameters.
    pub pcurves: Vec<(u64, Curve)>,
}

/// One bound (`FACE_BOUND` / `FACE_OUTER_BOUND`) of a face.
#[derive(Clone, Debug)]
pub struct Bound {
    /// The bound's entity.
    pub id: u64,
    /// Its edges in travel order.
    pub edges: Vec<EdgeUse>,
}

/// What the trims are made for.
pub struct FaceInput<'a> {
    /// The face's surface.
    pub surface: &'a Surface,
    /// Its entity, to pick the edges' PCURVEs on it.
    pub surface_id: u64,
    /// The face's bounds.
    pub bounds: &'a [Bound],
    /// The model's size (diagonal), for tolerances.
    pub size: f64,
    /// Radians per angle unit of the PCURVEs.
    pub radians: f64,
}

#[derive(Clone, Copy)]
enum Source<'a> {
    Invert,
    Pcurve(&'a Curve),
    Newton,
}

/// An edge traced in STEP parameters (periodic ones shifted into the
/// loop's branch).
struct Trace<'a> {
    edge: &'a EdgeUse,
    source: Source<'a>,
    ts: Vec<f64>,
    uv: Vec<DVec2>,
    /// What was added to the source's raw parameters.
    shift: DVec2,
}

enum Piece<'a> {
    Edge(Trace<'a>),
    Line(DVec2, DVec2),
}

struct Ctx<'a> {
    s: &'a Surface,
    params: [Param; 2],
    periodic: [bool; 2],
    size: f64,
    radians: f64,
}

impl Ctx<'_> {
    /// The raw STEP parameters of 3D point `p` on an elementary surface,
    /// `None` for u where it is undefined (on the axis).
    fn invert(&self, p: DVec3) -> (Option<f64>, f64) {
        let ((u, v), degenerate) = self
            .s
            .invert(p, 1e-12 * self.size)
            .unwrap_or(((f64::NAN, f64::NAN), true));
        (if degenerate { None } else { Some(u) }, v)
    }

    /// A PCURVE's point in radians where the parameter is an angle.
    fn pcurve_uv(&self, c: &Curve, t: f64) -> DVec2 {
        let q = c.eval(t);
        let mut uv = DVec2::new(q.x, q.y);
        for d in 0..2 {
            if matches!(self.params[d], Param::Angle { .. }) {
                uv[d] *= self.radians;
            }
        }
        uv
    }

    /// `x` moved by whole turns (in periodic parameters) nearest `near`.
    fn nearest_branch(&self, x: DVec2, near: DVec2) -> DVec2 {
        let mut y = x;
        for d in 0..2 {
            if self.periodic[d] {
                y[d] += TAU * ((near[d] - x[d]) / TAU).round();
            }
        }
        y
    }
}

/// Newton projection of `p` onto a B-spline surface from `seed` (or from
/// the best point of a coarse grid), clamped to its domain.
fn project(s: &SplineSurface, p: DVec3, seed: Option<DVec2>) -> DVec2 {
    let (p_deg, q_deg) = s.degree;
    let (u0, u1) = (s.knots_u[p_deg], s.knots_u[s.count.0]);
    let (v0, v1) = (s.knots_v[q_deg], s.knots_v[s.count.1]);
    let at = |uv: DVec2| DVec3::from_array(euclid(s.eval(uv.x, uv.y)));
    let mut uv = seed.unwrap_or_else(|| {
        let mut best = (f64::INFINITY, DVec2::new(u0, v0));
        for i in 0..=16 {
            for j in 0..=16 {
                let c = DVec2::new(
                    u0 + (u1 - u0) * i as f64 / 16.0,
                    v0 + (v1 - v0) * j as f64 / 16.0,
                );
                let d = (at(c) - p).length_squared();
                if d < best.0 {
                    best = (d, c);
                }
            }
        }
        best.1
    });
    let (hu, hv) = (1e-7 * (u1 - u0), 1e-7 * (v1 - v0));
    for _ in 0..40 {
        let f = at(uv) - p;
        let su = (at(uv + DVec2::new(hu, 0.0)) - at(uv - DVec2::new(hu, 0.0))) / (2.0 * hu);
        let sv = (at(uv + DVec2::new(0.0, hv)) - at(uv - DVec2::new(0.0, hv))) / (2.0 * hv);
        // Gauss-Newton on the 2 × 2 normal equations.
        let (a, b, c) = (su.dot(su), su.dot(sv), sv.dot(sv));
        let det = a * c - b * b;
        if !(det.abs() > 0.0) {
            break;
        }
        let (g0, g1) = (su.dot(f), sv.dot(f));
        let du = (c * g0 - b * g1) / det;
        let dv = (a * g1 - b * g0) / det;
        let next = DVec2::new((uv.x - du).clamp(u0, u1), (uv.y - dv).clamp(v0, v1));
        let done = (next - uv).abs().max_element() <= 1e-15 * (u1 - u0).max(v1 - v0);
        uv = next;
        if done {
            break;
        }
    }
    uv
}

impl Trace<'_> {
    /// The reference point at `t`: the samples interpolated linearly.
    fn reference(&self, t: f64) -> DVec2 {
        let n = self.ts.len();
        let (a, b) = (self.ts[0], self.ts[n - 1]);
        let f = if b != a {
            ((t - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let x = f * (n - 1) as f64;
        let k = (x.floor() as usize).min(n - 2);
        let s = x - k as f64;
        self.uv[k] * (1.0 - s) + self.uv[k + 1] * s
    }

    /// The STEP parameters at curve parameter `t`, in the trace's branch.
    fn at(&self, ctx: &Ctx, t: f64) -> DVec2 {
        let r = self.reference(t);
        match self.source {
            Source::Invert => {
                let (u, v) = ctx.invert(self.edge.curve.eval(t));
                let raw = DVec2::new(u.unwrap_or(r.x), v);
                ctx.nearest_branch(raw, r)
            }
            Source::Pcurve(c) => ctx.pcurve_uv(c, t) + self.shift,
            Source::Newton => match ctx.s {
                Surface::Spline(s) => project(s, self.edge.curve.eval(t), Some(r)),
                _ => r,
            },
        }
    }

    fn start(&self) -> DVec2 {
        self.uv[0]
    }

    fn end(&self) -> DVec2 {
        self.uv[self.uv.len() - 1]
    }

    fn shift_by(&mut self, d: DVec2) {
        self.shift += d;
        for p in &mut self.uv {
            *p += d;
        }
    }
}

/// How many samples trace an edge.
fn sample_count(c: &Curve, range: (f64, f64)) -> usize {
    match c {
        Curve::Line { .. } => 17,
        Curve::Conic { .. } => 9 + (16.0 * (range.1 - range.0).abs() / FRAC_PI_2).ceil() as usize,
        Curve::Spline(s) => (17 + 8 * s.points.len()).min(1025),
    }
}

/// Trace one edge from a source.
fn trace<'a>(ctx: &Ctx, e: &'a EdgeUse, source: Source<'a>) -> Trace<'a> {
    let n = sample_count(&e.curve, e.range);
    let (t0, t1) = e.range;
    let ts: Vec<f64> = (0..n)
        .map(|k| t0 + (t1 - t0) * k as f64 / (n - 1) as f64)
        .collect();
    let uv = match source {
        Source::Invert => {
            let raw: Vec<(Option<f64>, f64)> =
                ts.iter().map(|&t| ctx.invert(e.curve.eval(t))).collect();
            // Unwrap the defined angles, then give undefined ones (on the
            // axis) their nearest neighbour's.
            let mut us: Vec<Option<f64>> = Vec::with_capacity(n);
            let mut last: Option<f64> = None;
            for (u, _) in &raw {
                let u = u.map(|u| match last {
                    Some(l) if ctx.periodic[0] => u + TAU * ((l - u) / TAU).round(),
                    _ => u,
                });
                if u.is_some() {
                    last = u;
                }
                us.push(u);
            }
            let mut vs: Vec<f64> = raw.iter().map(|r| r.1).collect();
            if ctx.periodic[1] {
                for k in 1..n {
                    vs[k] += TAU * ((vs[k - 1] - vs[k]) / TAU).round();
                }
            }
            (0..n)
                .map(|k| {
                    let u = us[k].or_else(|| {
                        (1..n).find_map(|d| {
                            let a = k.checked_sub(d).and_then(|i| us[i]);
                            a.or_else(|| us.get(k + d).copied().flatten())
                        })
                    });
                    DVec2::new(u.unwrap_or(0.0), vs[k])
                })
                .collect()
        }
        Source::Pcurve(c) => ts.iter().map(|&t| ctx.pcurve_uv(c, t)).collect(),
        Source::Newton => {
            // Newton is chosen only on B-spline surfaces.
            let mut prev: Option<DVec2> = None;
            ts.iter()
                .map(|&t| match ctx.s {
                    Surface::Spline(s) => {
                        let q = project(s, e.curve.eval(t), prev);
                        prev = Some(q);
                        q
                    }
                    _ => DVec2::ZERO,
                })
                .collect()
        }
    };
    Trace {
        edge: e,
        source,
        ts,
        uv,
        shift: DVec2::ZERO,
    }
}

/// The sources an edge can be traced from on this surface, best first.
fn sources<'a>(ctx: &Ctx, surface_id: u64, e: &'a EdgeUse) -> Result<Vec<Source<'a>>, String> {
    if ctx.s.invert(DVec3::ZERO, 0.0).is_some() {
        return Ok(vec![Source::Invert]);
    }
    let (t0, t1) = e.range;
    let checked: Vec<Source> = e
        .pcurves
        .iter()
        .filter(|(s, _)| *s == surface_id)
        .filter(|(_, c)| {
            [t0, 0.5 * (t0 + t1), t1].iter().all(|&t| {
                let uv = ctx.pcurve_uv(c, t);
                (ctx.s.eval(uv.x, uv.y) - e.curve.eval(t)).length() <= PCURVE_CHECK * ctx.size
            })
        })
        .map(|(_, c)| Source::Pcurve(c))
        .collect();
    if !checked.is_empty() {
        return Ok(checked);
    }
    if matches!(ctx.s, Surface::Spline(_)) {
        return Ok(vec![Source::Newton]);
    }
    Err(format!(
        "edge #{} has no PCURVE on the face's surface that meets its 3D curve",
        e.edge
    ))
}

/// The face's surface as a trimmed NURBS in STEP's orientation, or why it
/// cannot be made.
pub fn trimmed_nurbs(input: &FaceInput) -> Result<NurbsData, String> {
    let params = input.surface.params();
    let ctx = Ctx {
        s: input.surface,
        params,
        periodic: params.map(|p| matches!(p, Param::Angle { periodic: true })),
        size: input.size,
        radians: input.radians,
    };
    // Trace every bound's edges, chained into one branch.
    let mut loops: Vec<Vec<Piece>> = Vec::new();
    for b in input.bounds {
        if b.edges.is_empty() {
            continue;
        }
        let options: Vec<Vec<Source>> = b
            .edges
            .iter()
            .map(|e| sources(&ctx, input.surface_id, e))
            .collect::<Result<_, _>>()?;
        // Start at an edge with one source (a seam's two PCURVEs are told
        // apart by continuity).
        let first = options.iter().position(|o| o.len() == 1).unwrap_or(0);
        let n = b.edges.len();
        let mut pieces: Vec<Piece> = Vec::new();
        let mut prev_end: Option<DVec2> = None;
        for k in 0..n {
            let i = (first + k) % n;
            let e = &b.edges[i];
            let mut best: Option<(f64, Trace)> = None;
            for &src in &options[i] {
                let mut tr = trace(&ctx, e, src);
                let gap = match prev_end {
                    Some(p) => {
                        let moved = ctx.nearest_branch(tr.start(), p);
                        tr.shift_by(moved - tr.start());
                        (tr.start() - p).length()
                    }
                    None => 0.0,
                };
                if best.as_ref().is_none_or(|(g, _)| gap < *g) {
                    best = Some((gap, tr));
                }
            }
            let Some((_, tr)) = best else { continue };
            prev_end = Some(tr.end());
            pieces.push(Piece::Edge(tr));
        }
        loops.push(pieces);
    }
    if loops.is_empty() {
        return Err("the face has no edge loop".into());
    }
    // Holes into the outer loop's branch: their mean nearest its mean.
    let mean = |l: &[Piece]| {
        let (mut s, mut n) = (DVec2::ZERO, 0.0f64);
        for p in l {
            if let Piece::Edge(t) = p {
                for q in &t.uv {
                    s += *q;
                    n += 1.0;
                }
            }
        }
        s / n.max(1.0)
    };
    let m0 = mean(&loops[0]);
    for l in loops.iter_mut().skip(1) {
        let m = mean(l);
        let d = ctx.nearest_branch(m, m0) - m;
        if d != DVec2::ZERO {
            for p in l.iter_mut() {
                if let Piece::Edge(t) = p {
                    t.shift_by(d);
                }
            }
        }
    }
    // The domain: the loops' extent (fixed ranges kept).
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for l in &loops {
        for p in l {
            if let Piece::Edge(t) = p {
                for q in &t.uv {
                    lo = lo.min(*q);
                    hi = hi.max(*q);
                }
                for q in exact_points(&ctx, t) {
                    lo = lo.min(q);
                    hi = hi.max(q);
                }
            }
        }
    }
    let mut domain = [(lo.x, hi.x), (lo.y, hi.y)];
    for d in 0..2 {
        match params[d] {
            Param::Fixed(a, b) => domain[d] = (a, b),
            p => {
                let (a, b) = domain[d];
                let extent = b - a;
                let scale = if matches!(p, Param::Angle { .. }) {
                    1.0
                } else {
                    input.size
                };
                if !(extent > 1e-12 * scale) {
                    return Err(format!(
                        "the face's bounds have no extent in {}",
                        ["u", "v"][d]
                    ));
                }
                if matches!(p, Param::Angle { periodic: true }) && extent > TAU * (1.0 + 1e-9) {
                    return Err(format!(
                        "the face's bounds span {extent} radians in {}, more than a full turn",
                        ["u", "v"][d]
                    ));
                }
                let m = 1e-9 * extent;
                domain[d] = (a - m, b + m);
                if matches!(p, Param::Angle { periodic: false }) {
                    domain[d] = (domain[d].0.max(-FRAC_PI_2), domain[d].1.min(FRAC_PI_2));
                }
            }
        }
    }
    let mut nurbs = input.surface.to_nurbs(domain);
    let spans = [0, 1].map(|d| match params[d] {
        Param::Angle { .. } => Some(AngularSpans::new(domain[d].0, domain[d].1)),
        _ => None,
    });
    let map = |q: DVec2| {
        let mut r = q;
        for d in 0..2 {
            if let Some(s) = spans[d] {
                r[d] = s.param(q[d]);
            }
        }
        r
    };
    let dsize = (domain[0].1 - domain[0].0).max(domain[1].1 - domain[1].0);
    // Close each loop: poles and apices get a line; other gaps are errors.
    for (li, l) in loops.iter_mut().enumerate() {
        let mut closed: Vec<Piece> = Vec::new();
        let n = l.len();
        let ends: Vec<(DVec2, DVec2)> = l
            .iter()
            .map(|p| match p {
                Piece::Edge(t) => (t.start(), t.end()),
                Piece::Line(a, b) => (*a, *b),
            })
            .collect();
        for (k, p) in l.drain(..).enumerate() {
            closed.push(p);
            let end = ends[k].1;
            let next = ends[(k + 1) % n].0;
            let gap = (next - end).abs().max_element();
            if gap <= JOIN * dsize {
                continue;
            }
            let wound = ctx.nearest_branch(next, end);
            if (wound - end).abs().max_element() <= JOIN * dsize {
                return Err(format!(
                    "bound #{} winds round the surface's period (a loop without a seam is not supported)",
                    input.bounds[li.min(input.bounds.len() - 1)].id
                ));
            }
            let (a, b) = (
                input.surface.eval(end.x, end.y),
                input.surface.eval(next.x, next.y),
            );
            if (a - b).length() <= 1e-7 * input.size {
                closed.push(Piece::Line(end, next));
            } else {
                return Err(format!(
                    "bound #{} does not close in the surface's parameters: ({}, {}) to ({}, {})",
                    input.bounds[li.min(input.bounds.len() - 1)].id,
                    end.x,
                    end.y,
                    next.x,
                    next.y
                ));
            }
        }
        *l = closed;
    }
    // Each piece in the NURBS's parameters.
    let identity = spans.iter().all(|s| s.is_none());
    let tol = FIT_TOLERANCE * input.size;
    let mut trim: Vec<TrimLoopData> = Vec::new();
    for l in &loops {
        let mut curves: Vec<TrimCurveData> = Vec::new();
        for p in l {
            match p {
                Piece::Line(a, b) => curves.push(line(map(*a), map(*b))),
                Piece::Edge(t) => {
                    if let Some(exact) = exact_curves(&ctx, t, identity) {
                        curves.extend(exact);
                    } else if let Some(iso) = iso_line(&ctx, t) {
                        curves.push(line(map(iso.0), map(iso.1)));
                    } else {
                        let (t0, t1) = t.edge.range;
                        let f = |s: f64| map(t.at(&ctx, t0 + (t1 - t0) * s)).to_array();
                        let err = |a: [f64; 2], b: [f64; 2]| {
                            (nurbs_point(&nurbs, a[0], a[1]) - nurbs_point(&nurbs, b[0], b[1]))
                                .length()
                        };
                        let pieces = fit(&f, &err, tol)
                            .map_err(|w| format!("edge #{}: {w}", t.edge.edge))?;
                        for piece in pieces {
                            curves.push(TrimCurveData {
                                degree: FIT_DEGREE,
                                points: piece.iter().map(|q| [q[0], q[1], 1.0]).collect(),
                                knots: None,
                            });
                        }
                    }
                }
            }
        }
        // Joints exact, control points inside the domain.
        let nc = curves.len();
        for k in 0..nc {
            let prev = curves[(k + nc - 1) % nc]
                .points
                .last()
                .copied()
                .unwrap_or([0.0; 3]);
            let first = &mut curves[k].points[0];
            first[0] = prev[0];
            first[1] = prev[1];
        }
        for c in &mut curves {
            for q in &mut c.points {
                q[0] = q[0].clamp(nurbs_domain(&nurbs).0 .0, nurbs_domain(&nurbs).0 .1);
                q[1] = q[1].clamp(nurbs_domain(&nurbs).1 .0, nurbs_domain(&nurbs).1 .1);
            }
        }
        if !curves.is_empty() {
            trim.push(curves);
        }
    }
    nurbs.trim = trim;
    Ok(nurbs)
}

/// A NURBS's knot domain.
fn nurbs_domain(n: &NurbsData) -> ((f64, f64), (f64, f64)) {
    (
        (n.knots_u[n.degree.0], n.knots_u[n.count.0]),
        (n.knots_v[n.degree.1], n.knots_v[n.count.1]),
    )
}

fn line(a: DVec2, b: DVec2) -> TrimCurveData {
    TrimCurveData {
        degree: 1,
        points: vec![[a.x, a.y, 1.0], [b.x, b.y, 1.0]],
        knots: None,
    }
}

/// The edge as exact homogeneous Bézier segments in STEP parameters, where
/// the source gives them: any curve on a plane (an affine image), a PCURVE
/// (shifted by whole turns).
fn exact_homogeneous(ctx: &Ctx, t: &Trace) -> Option<Vec<Vec<H>>> {
    let (t0, t1) = t.edge.range;
    match (t.source, ctx.s) {
        (Source::Invert, Surface::Plane(f)) => {
            let (ox, oy) = (f.origin.dot(f.x), f.origin.dot(f.y));
            Some(
                t.edge
                    .curve
                    .beziers(t0, t1)
                    .into_iter()
                    .map(|seg| {
                        seg.iter()
                            .map(|h| {
                                let p = DVec3::new(h[0], h[1], h[2]);
                                [p.dot(f.x) - h[3] * ox, p.dot(f.y) - h[3] * oy, 0.0, h[3]]
                            })
                            .collect()
                    })
                    .collect(),
            )
        }
        (Source::Pcurve(c), _) => Some(
            c.beziers(t0, t1)
                .into_iter()
                .map(|seg| {
                    seg.iter()
                        .map(|h| {
                            let mut q = *h;
                            for d in 0..2 {
                                if matches!(ctx.params[d], Param::Angle { .. }) {
                                    q[d] *= ctx.radians;
                                }
                                q[d] += t.shift[d] * h[3];
                            }
                            q
                        })
                        .collect()
                })
                .collect(),
        ),
        _ => None,
    }
}

/// The Euclidean control points of the exact form, for the domain.
fn exact_points(ctx: &Ctx, t: &Trace) -> Vec<DVec2> {
    exact_homogeneous(ctx, t)
        .map(|segs| {
            segs.iter()
                .flatten()
                .map(|h| DVec2::new(h[0] / h[3], h[1] / h[3]))
                .collect()
        })
        .unwrap_or_default()
}

/// Exact trim curves of the edge when the NURBS keeps STEP's parameters.
fn exact_curves(ctx: &Ctx, t: &Trace, identity: bool) -> Option<Vec<TrimCurveData>> {
    if !identity {
        return None;
    }
    let segs = exact_homogeneous(ctx, t)?;
    Some(
        segs.into_iter()
            .map(|seg| TrimCurveData {
                degree: seg.len() - 1,
                points: seg
                    .iter()
                    .map(|h| [h[0] / h[3], h[1] / h[3], h[3]])
                    .collect(),
                knots: None,
            })
            .collect(),
    )
}

/// The edge's ends when it runs along an iso-parameter line (constant u or
/// constant v: a line in the NURBS's parameters too).
fn iso_line(ctx: &Ctx, t: &Trace) -> Option<(DVec2, DVec2)> {
    let (a, b) = (t.start(), t.end());
    for d in 0..2 {
        let scale = match ctx.params[d] {
            Param::Angle { .. } => 1.0,
            _ => ctx.size,
        };
        if t.uv.iter().all(|q| (q[d] - a[d]).abs() <= 1e-11 * scale) {
            let mut b2 = b;
            b2[d] = a[d];
            return Some((a, b2));
        }
    }
    None
}
