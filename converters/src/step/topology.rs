//! Topology: the solids and shells of a representation, their faces, the
//! faces' bounds and the bounds' oriented edges, into trimmed NURBS
//! surfaces oriented so that normals point out of the solid.

use super::assembly::{rep_items, Placed};
use super::curves::{curve, edge_range, Curve};
use super::error::{EResult, EntityError, StepWarning};
use super::graph::Graph;
use super::placement::{point, Units};
use super::surfaces::surface;
use super::trims::{trimmed_nurbs, Bound, EdgeUse, FaceInput};
use glam::DVec3;
use patchtrace_model::{NurbsData, SurfaceData, TrimCurveData};
use std::collections::HashMap;

/// The faces of one solid (or shell model), grouped by colour.
pub struct Solid {
    /// Its name (the product's, else the solid's, else `solid #N`).
    pub name: String,
    /// Faces converted.
    pub faces: usize,
    /// Surfaces by colour, in face order.
    pub by_colour: Vec<(Option<[f64; 3]>, Vec<SurfaceData>)>,
}

/// The diagonal of the box of every 3D `CARTESIAN_POINT` (1 for none).
pub fn model_size(g: &Graph) -> f64 {
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for id in g.all_of("CARTESIAN_POINT") {
        if let Some(a) = g.try_args(id, "CARTESIAN_POINT") {
            if let Ok(c) = a.reals(1) {
                if c.len() == 3 && c.iter().all(|x| x.abs() <= 1e100) {
                    let p = DVec3::new(c[0], c[1], c[2]);
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
            }
        }
    }
    let d = (hi - lo).length();
    if d.is_finite() && d > 0.0 {
        d
    } else {
        1.0
    }
}

/// The solids of a placed representation.
pub fn solids(
    g: &Graph,
    p: &Placed,
    size: f64,
    colours: &HashMap<u64, [f64; 3]>,
    warnings: &mut Vec<StepWarning>,
) -> EResult<Vec<Solid>> {
    let (items, _) = rep_items(g, p.rep)?;
    let mut out = Vec::new();
    for item in items {
        // Shells with whether their faces turn inside out (voids).
        let (name, shells): (String, Vec<(u64, bool)>) = if let Some(a) =
            g.try_args(item, "MANIFOLD_SOLID_BREP")
        {
            (a.string(0)?, vec![(a.reference(1)?, false)])
        } else if let Some(a) = g.try_args(item, "BREP_WITH_VOIDS") {
            let mut s = vec![(a.reference(1)?, false)];
            for v in a.references(2)? {
                s.push((v, true));
            }
            (a.string(0)?, s)
        } else if let Some(a) = g.try_args(item, "SHELL_BASED_SURFACE_MODEL") {
            (
                a.string(0)?,
                a.references(1)?.into_iter().map(|s| (s, false)).collect(),
            )
        } else if g.is(item, "AXIS2_PLACEMENT_3D") {
            continue;
        } else {
            warnings.push(StepWarning {
                entity: item,
                what: format!("a {} in representation #{} is not supported (only B-rep solids and shell models)", g.kind(item, p.rep)?, p.rep),
            });
            continue;
        };
        let solid_colour = colours.get(&item).copied();
        let mut by_colour: Vec<(Option<[f64; 3]>, Vec<SurfaceData>)> = Vec::new();
        let mut faces = 0;
        for (shell, void) in shells {
            let (shell, flip_shell) = if let Some(o) = g.try_args(shell, "ORIENTED_CLOSED_SHELL") {
                (o.reference(2)?, !o.boolean(3)?)
            } else {
                (shell, false)
            };
            let a = g
                .try_args(shell, "CLOSED_SHELL")
                .or_else(|| g.try_args(shell, "OPEN_SHELL"))
                .ok_or_else(|| {
                    EntityError::new(
                        shell,
                        format!(
                            "is a {}, expected a CLOSED_SHELL or OPEN_SHELL",
                            g.kind(shell, item).unwrap_or_default()
                        ),
                    )
                })?;
            let shell_colour = colours.get(&shell).copied().or(solid_colour);
            for face in a.references(1)? {
                let (face, flip_face) = if let Some(o) = g.try_args(face, "ORIENTED_FACE") {
                    (o.reference(2)?, !o.boolean(3)?)
                } else {
                    (face, false)
                };
                let flip = flip_face ^ flip_shell ^ void;
                match convert_face(g, face, flip, p.units, size)? {
                    Ok(s) => {
                        faces += 1;
                        let c = colours.get(&face).copied().or(shell_colour);
                        match by_colour.iter_mut().find(|(k, _)| *k == c) {
                            Some((_, v)) => v.push(s),
                            None => by_colour.push((c, vec![s])),
                        }
                    }
                    Err(why) => warnings.push(StepWarning {
                        entity: face,
                        what: format!("face left out: {why}"),
                    }),
                }
            }
        }
        let name = if p.name.starts_with("representation #") {
            if name.is_empty() {
                format!("solid #{item}")
            } else {
                name
            }
        } else {
            p.name.clone()
        };
        out.push(Solid {
            name,
            faces,
            by_colour,
        });
    }
    Ok(out)
}

/// One face as a trimmed NURBS, normals out of the solid (`flip` turns it
/// over once more); `Ok(Err(why))` when it is not supported.
fn convert_face(
    g: &Graph,
    face: u64,
    flip: bool,
    units: Units,
    size: f64,
) -> EResult<Result<SurfaceData, String>> {
    let a = g
        .try_args(face, "ADVANCED_FACE")
        .or_else(|| g.try_args(face, "FACE_SURFACE"))
        .ok_or_else(|| {
            EntityError::new(
                face,
                format!(
                    "is a {}, expected an ADVANCED_FACE",
                    g.kind(face, face).unwrap_or_default()
                ),
            )
        })?;
    let sid = a.reference(2)?;
    let same_sense = a.boolean(3)?;
    let surf = match surface(g, sid, face, units)? {
        Ok(s) => s,
        Err(why) => return Ok(Err(format!("its surface #{sid}: {why}"))),
    };
    let mut bounds = Vec::new();
    for b in a.references(1)? {
        let ba = g
            .try_args(b, "FACE_OUTER_BOUND")
            .or_else(|| g.try_args(b, "FACE_BOUND"))
            .ok_or_else(|| {
                EntityError::new(
                    b,
                    format!(
                        "is a {}, expected a FACE_BOUND",
                        g.kind(b, face).unwrap_or_default()
                    ),
                )
            })?;
        let lp = ba.reference(1)?;
        if g.is(lp, "VERTEX_LOOP") {
            continue;
        }
        let edges = if let Some(pl) = g.try_args(lp, "POLY_LOOP") {
            let pts: Vec<DVec3> = pl
                .references(1)?
                .into_iter()
                .map(|q| point(g, q, lp))
                .collect::<EResult<_>>()?;
            (0..pts.len())
                .map(|k| {
                    let (p0, p1) = (pts[k], pts[(k + 1) % pts.len()]);
                    EdgeUse {
                        edge: lp,
                        curve: Curve::Line { p: p0, d: p1 - p0 },
                        range: (0.0, 1.0),
                        pcurves: Vec::new(),
                    }
                })
                .collect()
        } else {
            let el = g.args(lp, "EDGE_LOOP", b)?;
            let mut edges = Vec::new();
            for oe in el.references(1)? {
                match oriented_edge(g, oe)? {
                    Ok(e) => edges.push(e),
                    Err(why) => return Ok(Err(why)),
                }
            }
            edges
        };
        bounds.push(Bound { id: b, edges });
    }
    let input = FaceInput {
        surface: &surf,
        surface_id: sid,
        bounds: &bounds,
        size,
        radians: units.radians,
    };
    let mut nurbs = match trimmed_nurbs(&input) {
        Ok(n) => n,
        Err(why) => return Ok(Err(why)),
    };
    if same_sense == flip {
        transpose(&mut nurbs);
    }
    let s = SurfaceData::Nurbs(nurbs);
    if let Err(e) = s.validate() {
        return Ok(Err(format!("the converted surface is not valid: {e}")));
    }
    Ok(Ok(s))
}

/// An `ORIENTED_EDGE` of an `EDGE_CURVE`: its curve, range in travel order
/// and PCURVEs; `Ok(Err(why))` for an unsupported curve.
fn oriented_edge(g: &Graph, oe: u64) -> EResult<Result<EdgeUse, String>> {
    let o = g.args(oe, "ORIENTED_EDGE", oe)?;
    let ec = o.reference(3)?;
    let orientation = o.boolean(4)?;
    let e = g.args(ec, "EDGE_CURVE", oe)?;
    let (v0, v1) = (e.reference(1)?, e.reference(2)?);
    let start = point(g, g.args(v0, "VERTEX_POINT", ec)?.reference(1)?, v0)?;
    let end = point(g, g.args(v1, "VERTEX_POINT", ec)?.reference(1)?, v1)?;
    let geometry = e.reference(3)?;
    let same_sense = e.boolean(4)?;
    // A surface curve: its 3D curve and PCURVEs.
    let mut pcurves = Vec::new();
    let curve_id = if let Some(sc) = g
        .try_args(geometry, "SURFACE_CURVE")
        .or_else(|| g.try_args(geometry, "SEAM_CURVE"))
        .or_else(|| g.try_args(geometry, "INTERSECTION_CURVE"))
    {
        for pc in sc.references(2)? {
            if let Some(pa) = g.try_args(pc, "PCURVE") {
                let basis = pa.reference(1)?;
                let dr = pa.reference(2)?;
                let items = g
                    .args(dr, "DEFINITIONAL_REPRESENTATION", pc)?
                    .references(1)?;
                if let Some(&c2) = items.first() {
                    if let Ok(c) = curve(g, c2, dr)? {
                        pcurves.push((basis, c));
                    }
                }
            }
        }
        sc.reference(1)?
    } else {
        geometry
    };
    let c = match curve(g, curve_id, ec)? {
        Ok(c) => c,
        Err(why) => return Ok(Err(format!("edge #{ec}'s curve #{curve_id}: {why}"))),
    };
    let (t0, t1) = edge_range(&c, start, end, same_sense, v0 == v1, ec)?;
    let range = if orientation { (t0, t1) } else { (t1, t0) };
    Ok(Ok(EdgeUse {
        edge: ec,
        curve: c,
        range,
        pcurves,
    }))
}

/// Swap u and v (turning the normal over), trims with them.
fn transpose(n: &mut NurbsData) {
    let (nu, nv) = n.count;
    let mut points = Vec::with_capacity(n.points.len());
    for i in 0..nu {
        for j in 0..nv {
            points.push(n.points[j * nu + i]);
        }
    }
    n.points = points;
    n.count = (nv, nu);
    n.degree = (n.degree.1, n.degree.0);
    std::mem::swap(&mut n.knots_u, &mut n.knots_v);
    for l in &mut n.trim {
        for c in l.iter_mut() {
            let TrimCurveData { points, .. } = c;
            for q in points.iter_mut() {
                q.swap(0, 1);
            }
        }
    }
}
