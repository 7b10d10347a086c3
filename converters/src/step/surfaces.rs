//! Surfaces: `PLANE`, `CYLINDRICAL_SURFACE`, `CONICAL_SURFACE`,
//! `SPHERICAL_SURFACE`, `TOROIDAL_SURFACE`, `SURFACE_OF_REVOLUTION`,
//! `SURFACE_OF_LINEAR_EXTRUSION` and B-spline surfaces (rational or not),
//! each evaluated in STEP's own parametrisation and written exactly as a
//! rational NURBS surface over a bounded parameter range.
//!
//! The NURBS keeps STEP's parameters where they are linear (planes, heights
//! along an axis, B-spline parameters). An angle `θ` (a circle's) becomes
//! the parameter of equal rational quadratic arcs of at most 90° whose knots
//! are the arcs' end angles ([`AngularSpans`]): `θ` itself at the knots and
//! a monotone, closed-form function of it in between.

use super::curves::{curve, Curve, Parsed};
use super::error::{EResult, EntityError};
use super::graph::Graph;
use super::placement::{axis1, axis2, point, vector, Frame, Units};
use super::spline::{euclid, expand_knots, homogeneous, Spline, H};
use glam::DVec3;
use patchtrace_model::NurbsData;
use std::f64::consts::FRAC_PI_2;

/// A surface in STEP's parametrisation (angles in radians).
#[derive(Clone, Debug, PartialEq)]
pub enum Surface {
    /// `origin + u·x + v·y`.
    Plane(Frame),
    /// `origin + r·(cos u·x + sin u·y) + v·z`.
    Cylinder(Frame, f64),
    /// `origin + (r + v·tan α)·(cos u·x + sin u·y) + v·z`: radius, tan α.
    Cone(Frame, f64, f64),
    /// `origin + r·cos v·(cos u·x + sin u·y) + r·sin v·z`.
    Sphere(Frame, f64),
    /// `origin + (R + r·cos v)·(cos u·x + sin u·y) + r·sin v·z`.
    Torus(Frame, f64, f64),
    /// The profile `C(v)` turned by `u` about the axis through `origin`
    /// along the unit `axis`.
    Revolution {
        /// A point of the axis.
        origin: DVec3,
        /// The unit axis.
        axis: DVec3,
        /// The profile.
        profile: Curve,
    },
    /// `C(u) + v·V`.
    Extrusion {
        /// The profile.
        profile: Curve,
        /// The extrusion vector (per unit v).
        vector: DVec3,
    },
    /// A B-spline surface, control points `j·nu + i`, homogeneous.
    Spline(SplineSurface),
}

/// A B-spline surface with homogeneous control points.
#[derive(Clone, Debug, PartialEq)]
pub struct SplineSurface {
    /// Degrees in u and v.
    pub degree: (usize, usize),
    /// Counts in u and v.
    pub count: (usize, usize),
    /// Knots in u.
    pub knots_u: Vec<f64>,
    /// Knots in v.
    pub knots_v: Vec<f64>,
    /// Homogeneous points, `j·nu + i`.
    pub points: Vec<H>,
}

/// How one parameter of a surface maps to the NURBS written for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Param {
    /// Kept as is; the range comes from the face.
    Linear,
    /// An angle; `periodic` unless it is a sphere's latitude.
    Angle {
        /// Whether the angle wraps at 2π.
        periodic: bool,
    },
    /// Kept as is over a fixed range (a B-spline's knot domain).
    Fixed(f64, f64),
}

/// The arcs an angular range `[a, b]` is cut into: `k` equal arcs of at
/// most 90°.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngularSpans {
    /// Start angle.
    pub start: f64,
    /// Each arc's angle.
    pub step: f64,
    /// Number of arcs.
    pub count: usize,
}

impl AngularSpans {
    /// The arcs of `[a, b]` (`a < b`).
    pub fn new(a: f64, b: f64) -> Self {
        let count = ((b - a) / FRAC_PI_2).ceil().max(1.0) as usize;
        AngularSpans {
            start: a,
            step: (b - a) / count as f64,
            count,
        }
    }

    /// The NURBS parameter of angle `θ`: on arc `i`, from `θ_i` to
    /// `θ_i + step`, a rational quadratic arc with symmetric weights has
    /// `tan((θ − θ_mid)/2) = tan(step/4)·(2s − 1)` at local `s`.
    pub fn param(&self, theta: f64) -> f64 {
        let i = (((theta - self.start) / self.step).floor().max(0.0) as usize).min(self.count - 1);
        let t0 = self.start + self.step * i as f64;
        let mid = t0 + 0.5 * self.step;
        let s = 0.5 * (((theta - mid) * 0.5).tan() / (self.step * 0.25).tan() + 1.0);
        t0 + s * self.step
    }

    /// The knots of the arcs (each interior knot twice).
    pub fn knots(&self) -> Vec<f64> {
        let mut k = vec![self.start; 3];
        for i in 1..self.count {
            let t = self.start + self.step * i as f64;
            k.extend([t, t]);
        }
        let end = self.start + self.step * self.count as f64;
        k.extend([end; 3]);
        k
    }
}

/// The surface `#id`, angles read in `units`; `Ok(Err(reason))` when its
/// type is not supported.
///
/// # Errors
/// Data of a supported surface that is wrong (radii ≤ 0, a cone's angle
/// outside (−90°, 90°), bad knots or weights, a ragged control net).
pub fn surface(g: &Graph, id: u64, from: u64, units: Units) -> EResult<Parsed<Surface>> {
    let kind = g.kind(id, from)?;
    let positive = |x: f64, what: &str| {
        if x > 0.0 {
            Ok(x)
        } else {
            Err(EntityError::new(id, format!("{what} {x} must be > 0")))
        }
    };
    let s = if let Some(a) = g.try_args(id, "PLANE") {
        Surface::Plane(axis2(g, a.reference(1)?, id)?)
    } else if let Some(a) = g.try_args(id, "CYLINDRICAL_SURFACE") {
        Surface::Cylinder(
            axis2(g, a.reference(1)?, id)?,
            positive(a.real(2)?, "radius")?,
        )
    } else if let Some(a) = g.try_args(id, "CONICAL_SURFACE") {
        let f = axis2(g, a.reference(1)?, id)?;
        let r = a.real(2)?;
        if !(r >= 0.0) {
            return Err(EntityError::new(id, format!("radius {r} must be ≥ 0")));
        }
        let angle = a.real(3)? * units.radians;
        if !(angle.abs() < FRAC_PI_2 && angle != 0.0) {
            return Err(EntityError::new(
                id,
                format!(
                    "semi-angle {} (in the file's angle unit) must be in (−90°, 90°) and not 0",
                    a.real(3)?
                ),
            ));
        }
        Surface::Cone(f, r, angle.tan())
    } else if let Some(a) = g.try_args(id, "SPHERICAL_SURFACE") {
        Surface::Sphere(
            axis2(g, a.reference(1)?, id)?,
            positive(a.real(2)?, "radius")?,
        )
    } else if let Some(a) = g.try_args(id, "TOROIDAL_SURFACE") {
        if g.is(id, "DEGENERATE_TOROIDAL_SURFACE") {
            return Ok(Err(format!("{kind} is not supported")));
        }
        let major = positive(a.real(2)?, "major radius")?;
        let minor = positive(a.real(3)?, "minor radius")?;
        if minor >= major {
            return Ok(Err(format!(
                "a torus whose minor radius {minor} is not below its major radius {major} is not supported"
            )));
        }
        Surface::Torus(axis2(g, a.reference(1)?, id)?, major, minor)
    } else if let Some(a) = g.try_args(id, "SURFACE_OF_REVOLUTION") {
        let c = a.reference(1)?;
        let profile = match curve(g, c, id)? {
            Ok(p) => p,
            Err(why) => return Ok(Err(format!("its profile #{c}: {why}"))),
        };
        let (origin, axis) = axis1(g, a.reference(2)?, id)?;
        Surface::Revolution {
            origin,
            axis,
            profile,
        }
    } else if let Some(a) = g.try_args(id, "SURFACE_OF_LINEAR_EXTRUSION") {
        let c = a.reference(1)?;
        let profile = match curve(g, c, id)? {
            Ok(p) => p,
            Err(why) => return Ok(Err(format!("its profile #{c}: {why}"))),
        };
        let v = vector(g, a.reference(2)?, id)?;
        if !(v.length() > 0.0) {
            return Err(EntityError::new(id, "a zero extrusion vector"));
        }
        Surface::Extrusion { profile, vector: v }
    } else if g.is(id, "B_SPLINE_SURFACE_WITH_KNOTS")
        || g.is(id, "B_SPLINE_SURFACE")
        || g.is(id, "BEZIER_SURFACE")
    {
        match spline_surface(g, id, from)? {
            Ok(s) => Surface::Spline(s),
            Err(why) => return Ok(Err(why)),
        }
    } else {
        return Ok(Err(format!("{kind} surfaces are not supported")));
    };
    Ok(Ok(s))
}

/// A B-spline surface, simple or complex (rational).
fn spline_surface(g: &Graph, id: u64, from: u64) -> EResult<Parsed<SplineSurface>> {
    type Knots = (Vec<i64>, Vec<i64>, Vec<f64>, Vec<f64>);
    let bez = |p: i64, q: i64| -> Knots {
        let (mp, mq) = (p.clamp(0, 15) + 1, q.clamp(0, 15) + 1);
        (vec![mp, mp], vec![mq, mq], vec![0.0, 1.0], vec![0.0, 1.0])
    };
    let (p, q, grid, (mu, mv, ku, kv)) = if let Some(b) = g.try_args(id, "B_SPLINE_SURFACE") {
        let (p, q) = (b.int(0)?, b.int(1)?);
        let grid = b.reference_grid(2)?;
        let knots = if let Some(k) = g.try_args(id, "B_SPLINE_SURFACE_WITH_KNOTS") {
            (k.ints(0)?, k.ints(1)?, k.reals(2)?, k.reals(3)?)
        } else if g.is(id, "BEZIER_SURFACE") {
            bez(p, q)
        } else {
            return Ok(Err(format!(
                "{} surfaces are not supported (uniform and quasi-uniform knots are not read)",
                g.kind(id, from)?
            )));
        };
        (p, q, grid, knots)
    } else if let Some(a) = g.try_args(id, "B_SPLINE_SURFACE_WITH_KNOTS") {
        (
            a.int(1)?,
            a.int(2)?,
            a.reference_grid(3)?,
            (a.ints(8)?, a.ints(9)?, a.reals(10)?, a.reals(11)?),
        )
    } else if let Some(a) = g.try_args(id, "BEZIER_SURFACE") {
        let (p, q) = (a.int(1)?, a.int(2)?);
        (p, q, a.reference_grid(3)?, bez(p, q))
    } else {
        return Ok(Err(format!(
            "{} surfaces are not supported",
            g.kind(id, from)?
        )));
    };
    let nu = grid.len();
    let nv = grid.first().map_or(0, |r| r.len());
    if let Some((i, r)) = grid.iter().enumerate().find(|(_, r)| r.len() != nv) {
        return Err(EntityError::new(
            id,
            format!(
                "the control net is ragged: row {} has {} points, row 1 has {nv}",
                i + 1,
                r.len()
            ),
        ));
    }
    let knots_u = expand_knots(id, p, &mu, &ku, nu)?;
    let knots_v = expand_knots(id, q, &mv, &kv, nv)?;
    let weights = match g.try_args(id, "RATIONAL_B_SPLINE_SURFACE") {
        Some(r) => {
            let w = r.real_grid(0)?;
            if w.len() != nu || w.iter().any(|row| row.len() != nv) {
                return Err(EntityError::new(
                    id,
                    format!("the weights are not a {nu} × {nv} grid like the control points"),
                ));
            }
            w
        }
        None => vec![vec![1.0; nv]; nu],
    };
    let mut points = vec![[0.0; 4]; nu * nv];
    for i in 0..nu {
        for j in 0..nv {
            let w = weights[i][j];
            if !(w > 0.0) {
                return Err(EntityError::new(
                    id,
                    format!(
                        "weight {w} of control point ({}, {}) must be > 0",
                        i + 1,
                        j + 1
                    ),
                ));
            }
            points[j * nu + i] = homogeneous(point(g, grid[i][j], id)?.to_array(), w);
        }
    }
    Ok(Ok(SplineSurface {
        degree: (p as usize, q as usize),
        count: (nu, nv),
        knots_u,
        knots_v,
        points,
    }))
}

/// A curve's parameter kind.
fn curve_param(c: &Curve) -> Param {
    match c {
        Curve::Line { .. } => Param::Linear,
        Curve::Conic { .. } => Param::Angle { periodic: true },
        Curve::Spline(s) => {
            let (a, b) = s.domain();
            Param::Fixed(a, b)
        }
    }
}

/// A curve as a NURBS over `[a, b]` of its parameter: degree, knots, and
/// Euclidean points with weights.
fn curve_nurbs(c: &Curve, a: f64, b: f64) -> (usize, Vec<f64>, Vec<(DVec3, f64)>) {
    match c {
        Curve::Line { .. } => (
            1,
            vec![a, a, b, b],
            vec![(c.eval(a), 1.0), (c.eval(b), 1.0)],
        ),
        Curve::Conic { .. } => {
            let spans = AngularSpans::new(a, b);
            let mut pts = vec![];
            for i in 0..spans.count {
                let ta = spans.start + spans.step * i as f64;
                let arc = c.beziers(ta, ta + spans.step);
                let arc = &arc[0];
                if i == 0 {
                    pts.push(to_euclid(arc[0]));
                }
                pts.push(to_euclid(arc[1]));
                pts.push(to_euclid(arc[2]));
            }
            (2, spans.knots(), pts)
        }
        Curve::Spline(s) => (
            s.degree,
            s.knots.clone(),
            s.points.iter().map(|&h| to_euclid(h)).collect(),
        ),
    }
}

fn to_euclid(h: H) -> (DVec3, f64) {
    (DVec3::from_array(euclid(h)), h[3])
}

impl Surface {
    /// How u and v map to the NURBS written.
    pub fn params(&self) -> [Param; 2] {
        let angle = Param::Angle { periodic: true };
        match self {
            Surface::Plane(_) => [Param::Linear, Param::Linear],
            Surface::Cylinder(..) | Surface::Cone(..) => [angle, Param::Linear],
            Surface::Sphere(..) => [angle, Param::Angle { periodic: false }],
            Surface::Torus(..) => [angle, angle],
            Surface::Revolution { profile, .. } => [angle, curve_param(profile)],
            Surface::Extrusion { profile, .. } => [curve_param(profile), Param::Linear],
            Surface::Spline(s) => {
                let (p, q) = s.degree;
                [
                    Param::Fixed(s.knots_u[p], s.knots_u[s.count.0]),
                    Param::Fixed(s.knots_v[q], s.knots_v[s.count.1]),
                ]
            }
        }
    }

    /// The point at STEP parameters `(u, v)`.
    pub fn eval(&self, u: f64, v: f64) -> DVec3 {
        match self {
            Surface::Plane(f) => f.origin + f.x * u + f.y * v,
            Surface::Cylinder(f, r) => f.origin + (f.x * u.cos() + f.y * u.sin()) * *r + f.z * v,
            Surface::Cone(f, r, tan) => {
                f.origin + (f.x * u.cos() + f.y * u.sin()) * (r + v * tan) + f.z * v
            }
            Surface::Sphere(f, r) => {
                f.origin + (f.x * u.cos() + f.y * u.sin()) * (r * v.cos()) + f.z * (r * v.sin())
            }
            Surface::Torus(f, big, r) => {
                f.origin
                    + (f.x * u.cos() + f.y * u.sin()) * (big + r * v.cos())
                    + f.z * (r * v.sin())
            }
            Surface::Revolution {
                origin,
                axis,
                profile,
            } => {
                let q = profile.eval(v) - *origin;
                let a = q.dot(*axis);
                let rho = q - *axis * a;
                *origin + *axis * a + rho * u.cos() + axis.cross(rho) * u.sin()
            }
            Surface::Extrusion { profile, vector } => profile.eval(u) + *vector * v,
            Surface::Spline(s) => DVec3::from_array(euclid(s.eval(u, v))),
        }
    }

    /// STEP parameters of `p` in closed form (angles in `(−π, π]`), for the
    /// elementary surfaces; `None` for the others. The second value is
    /// whether the angle u is undefined at `p` (on the axis: a sphere's
    /// pole, a cone's apex), within `eps`.
    pub fn invert(&self, p: DVec3, eps: f64) -> Option<((f64, f64), bool)> {
        let frame = match self {
            Surface::Plane(f)
            | Surface::Cylinder(f, _)
            | Surface::Cone(f, ..)
            | Surface::Sphere(f, _)
            | Surface::Torus(f, ..) => f,
            _ => return None,
        };
        let d = p - frame.origin;
        let (x, y, z) = (d.dot(frame.x), d.dot(frame.y), d.dot(frame.z));
        if let Surface::Plane(_) = self {
            return Some(((x, y), false));
        }
        let radial = x.hypot(y);
        let u = y.atan2(x);
        let v = match self {
            Surface::Cylinder(..) | Surface::Cone(..) => z,
            Surface::Sphere(..) => z.atan2(radial),
            Surface::Torus(_, big, _) => z.atan2(radial - big),
            _ => unreachable_v(),
        };
        Some(((u, v), radial <= eps))
    }

    /// The NURBS of the surface over `domain` (its STEP parameter ranges,
    /// except for fixed ranges, which it keeps), `∂u × ∂v` along STEP's
    /// normal.
    pub fn to_nurbs(&self, domain: [(f64, f64); 2]) -> NurbsData {
        let [(u0, u1), (v0, v1)] = domain;
        match self {
            Surface::Plane(f) => {
                let p = |u: f64, v: f64| {
                    let q = f.origin + f.x * u + f.y * v;
                    [q.x, q.y, q.z, 1.0]
                };
                NurbsData {
                    degree: (1, 1),
                    count: (2, 2),
                    knots_u: vec![u0, u0, u1, u1],
                    knots_v: vec![v0, v0, v1, v1],
                    points: vec![p(u0, v0), p(u1, v0), p(u0, v1), p(u1, v1)],
                    trim: Vec::new(),
                }
            }
            Surface::Cylinder(f, r) => {
                let profile = Curve::Line {
                    p: f.origin + f.x * *r,
                    d: f.z,
                };
                revolve(f.origin, f.z, &profile, domain)
            }
            Surface::Cone(f, r, tan) => {
                let profile = Curve::Line {
                    p: f.origin + f.x * *r,
                    d: f.z + f.x * *tan,
                };
                revolve(f.origin, f.z, &profile, domain)
            }
            Surface::Sphere(f, r) => {
                let profile = Curve::Conic {
                    frame: Frame {
                        origin: f.origin,
                        x: f.x,
                        y: f.z,
                        z: -f.y,
                    },
                    a: *r,
                    b: *r,
                };
                revolve(f.origin, f.z, &profile, domain)
            }
            Surface::Torus(f, big, r) => {
                let profile = Curve::Conic {
                    frame: Frame {
                        origin: f.origin + f.x * *big,
                        x: f.x,
                        y: f.z,
                        z: -f.y,
                    },
                    a: *r,
                    b: *r,
                };
                revolve(f.origin, f.z, &profile, domain)
            }
            Surface::Revolution {
                origin,
                axis,
                profile,
            } => revolve(*origin, *axis, profile, domain),
            Surface::Extrusion { profile, vector } => {
                let (p, knots_u, prof) = curve_nurbs(profile, u0, u1);
                let nu = prof.len();
                let mut points = Vec::with_capacity(2 * nu);
                for v in [v0, v1] {
                    for (q, w) in &prof {
                        let x = *q + *vector * v;
                        points.push([x.x, x.y, x.z, *w]);
                    }
                }
                NurbsData {
                    degree: (p, 1),
                    count: (nu, 2),
                    knots_u,
                    knots_v: vec![v0, v0, v1, v1],
                    points,
                    trim: Vec::new(),
                }
            }
            Surface::Spline(s) => NurbsData {
                degree: s.degree,
                count: s.count,
                knots_u: s.knots_u.clone(),
                knots_v: s.knots_v.clone(),
                points: s
                    .points
                    .iter()
                    .map(|&h| {
                        let e = euclid(h);
                        [e[0], e[1], e[2], h[3]]
                    })
                    .collect(),
                trim: Vec::new(),
            },
        }
    }
}

fn unreachable_v() -> f64 {
    f64::NAN
}

/// The unit circle about the origin in the xy plane (angle 0 on +x).
fn unit_circle() -> Curve {
    Curve::Conic {
        frame: Frame {
            origin: DVec3::ZERO,
            x: DVec3::X,
            y: DVec3::Y,
            z: DVec3::Z,
        },
        a: 1.0,
        b: 1.0,
    }
}

/// The profile (over `domain[1]`) turned about the axis over the angles
/// `domain[0]`: point `(i, j)` is profile point `j` turned by circle point
/// `i`, with the product of their weights.
fn revolve(origin: DVec3, axis: DVec3, profile: &Curve, domain: [(f64, f64); 2]) -> NurbsData {
    let [(u0, u1), (v0, v1)] = domain;
    let unit = unit_circle();
    let (_, knots_u, circle) = curve_nurbs(&unit, u0, u1);
    let (q, knots_v, prof) = curve_nurbs(profile, v0, v1);
    let (nu, nv) = (circle.len(), prof.len());
    let mut points = Vec::with_capacity(nu * nv);
    for (pj, wj) in &prof {
        let d = *pj - origin;
        let a = d.dot(axis);
        let rho = d - axis * a;
        let side = axis.cross(rho);
        for (ci, wi) in &circle {
            let x = origin + axis * a + rho * ci.x + side * ci.y;
            points.push([x.x, x.y, x.z, wi * wj]);
        }
    }
    NurbsData {
        degree: (2, q),
        count: (nu, nv),
        knots_u,
        knots_v,
        points,
        trim: Vec::new(),
    }
}

impl SplineSurface {
    /// The homogeneous point at `(u, v)`: rows in u first, then along v.
    pub fn eval(&self, u: f64, v: f64) -> H {
        let (nu, nv) = self.count;
        let column: Vec<H> = (0..nv)
            .map(|j| {
                Spline {
                    degree: self.degree.0,
                    knots: self.knots_u.clone(),
                    points: self.points[j * nu..(j + 1) * nu].to_vec(),
                }
                .eval(u)
            })
            .collect();
        Spline {
            degree: self.degree.1,
            knots: self.knots_v.clone(),
            points: column,
        }
        .eval(v)
    }
}

/// The point of a NURBS surface at `(u, v)` (for checks of what is
/// written).
pub fn nurbs_point(n: &NurbsData, u: f64, v: f64) -> DVec3 {
    let s = SplineSurface {
        degree: n.degree,
        count: n.count,
        knots_u: n.knots_u.clone(),
        knots_v: n.knots_v.clone(),
        points: n
            .points
            .iter()
            .map(|p| homogeneous([p[0], p[1], p[2]], p[3]))
            .collect(),
    };
    DVec3::from_array(euclid(s.eval(u, v)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> Frame {
        let z = DVec3::new(0.3, -0.2, 0.9).normalize();
        let x = DVec3::new(1.0, 0.5, 0.0);
        let x = (x - z * x.dot(z)).normalize();
        Frame {
            origin: DVec3::new(1.0, 2.0, -3.0),
            x,
            y: z.cross(x),
            z,
        }
    }

    #[test]
    fn angular_parameters_land_on_the_circle() {
        let spans = AngularSpans::new(-0.4, 4.0);
        let unit = unit_circle();
        let (_, knots, pts) = curve_nurbs(&unit, -0.4, 4.0);
        let n = NurbsData {
            degree: (2, 1),
            count: (pts.len(), 2),
            knots_u: knots,
            knots_v: vec![0.0, 0.0, 1.0, 1.0],
            points: [0.0, 1.0]
                .iter()
                .flat_map(|&z| pts.iter().map(move |(p, w)| [p.x, p.y, z, *w]))
                .collect(),
            trim: Vec::new(),
        };
        for k in 0..=50 {
            let theta = -0.4 + 4.4 * k as f64 / 50.0;
            let p = nurbs_point(&n, spans.param(theta), 0.5);
            assert!(
                (p - DVec3::new(theta.cos(), theta.sin(), 0.5)).length() < 1e-14,
                "{theta}"
            );
        }
    }

    #[test]
    fn every_surface_is_its_nurbs() {
        let f = frame();
        let surfaces = [
            Surface::Plane(f),
            Surface::Cylinder(f, 2.0),
            Surface::Cone(f, 1.5, 0.4),
            Surface::Sphere(f, 2.5),
            Surface::Torus(f, 3.0, 0.7),
        ];
        let domain = [(-1.0, 2.5), (-0.9, 1.2)];
        for s in &surfaces {
            let n = s.to_nurbs(domain);
            let [pu, pv] = s.params();
            let map = |p: Param, (a, b): (f64, f64), t: f64| match p {
                Param::Angle { .. } => AngularSpans::new(a, b).param(t),
                _ => t,
            };
            for i in 0..=8 {
                for j in 0..=8 {
                    let u = -1.0 + 3.5 * i as f64 / 8.0;
                    let v = -0.9 + 2.1 * j as f64 / 8.0;
                    let a = s.eval(u, v);
                    let b = nurbs_point(&n, map(pu, domain[0], u), map(pv, domain[1], v));
                    assert!((a - b).length() < 1e-13, "{s:?} at {u}, {v}: {a} vs {b}");
                    // And the closed-form inverse returns the parameters.
                    let ((iu, iv), _) = s.invert(a, 1e-12).unwrap();
                    assert!(
                        (iu - u).abs() < 1e-12 && (iv - v).abs() < 1e-12,
                        "{s:?}: {iu}, {iv}"
                    );
                }
            }
        }
    }
}
