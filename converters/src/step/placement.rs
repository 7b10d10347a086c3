//! Points, directions, vectors and placements (`CARTESIAN_POINT`,
//! `DIRECTION`, `VECTOR`, `AXIS1_PLACEMENT`, `AXIS2_PLACEMENT_2D/3D`), and
//! the length and angle units of a representation context.

use super::error::{EResult, EntityError};
use super::graph::Graph;
use glam::{DMat4, DVec3, DVec4};

/// Coordinates beyond this (in the file's unit) are refused: patchtrace
/// traces coordinates within ±1e100.
pub const MAX_COORDINATE: f64 = 1e100;

/// A right-handed orthonormal frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Origin.
    pub origin: DVec3,
    /// Unit axes.
    pub x: DVec3,
    /// Unit axes.
    pub y: DVec3,
    /// Unit axes.
    pub z: DVec3,
}

impl Frame {
    /// The matrix taking frame coordinates to the enclosing space.
    pub fn matrix(&self) -> DMat4 {
        DMat4::from_cols(
            self.x.extend(0.0),
            self.y.extend(0.0),
            self.z.extend(0.0),
            DVec4::new(self.origin.x, self.origin.y, self.origin.z, 1.0),
        )
    }
}

/// A `CARTESIAN_POINT` of 2 or 3 coordinates (a 2D point has z = 0).
pub fn point(g: &Graph, id: u64, from: u64) -> EResult<DVec3> {
    let a = g.args(id, "CARTESIAN_POINT", from)?;
    let c = a.reals(1)?;
    if !(2..=3).contains(&c.len()) {
        return Err(EntityError::new(
            id,
            format!("a point of {} coordinates (2 or 3 expected)", c.len()),
        ));
    }
    if c.iter().any(|x| x.abs() > MAX_COORDINATE) {
        return Err(EntityError::new(
            id,
            format!("coordinates {c:?} are outside ±{MAX_COORDINATE:e}"),
        ));
    }
    Ok(DVec3::new(c[0], c[1], c.get(2).copied().unwrap_or(0.0)))
}

/// A `DIRECTION`, normalised.
pub fn direction(g: &Graph, id: u64, from: u64) -> EResult<DVec3> {
    let a = g.args(id, "DIRECTION", from)?;
    let c = a.reals(1)?;
    if !(2..=3).contains(&c.len()) {
        return Err(EntityError::new(
            id,
            format!("a direction of {} ratios (2 or 3 expected)", c.len()),
        ));
    }
    let d = DVec3::new(c[0], c[1], c.get(2).copied().unwrap_or(0.0));
    let n = d.length();
    if !(n > 0.0) || !n.is_finite() {
        return Err(EntityError::new(id, "a zero (or not finite) direction"));
    }
    Ok(d / n)
}

/// A `VECTOR`: its direction times its magnitude.
pub fn vector(g: &Graph, id: u64, from: u64) -> EResult<DVec3> {
    let a = g.args(id, "VECTOR", from)?;
    let d = direction(g, a.reference(1)?, id)?;
    let m = a.real(2)?;
    if m.abs() > MAX_COORDINATE {
        return Err(EntityError::new(
            id,
            format!("magnitude {m} is outside ±{MAX_COORDINATE:e}"),
        ));
    }
    Ok(d * m)
}

/// An `AXIS1_PLACEMENT`: origin and unit axis (default +z).
pub fn axis1(g: &Graph, id: u64, from: u64) -> EResult<(DVec3, DVec3)> {
    let a = g.args(id, "AXIS1_PLACEMENT", from)?;
    let o = point(g, a.reference(1)?, id)?;
    let z = match a.opt_reference(2)? {
        Some(d) => direction(g, d, id)?,
        None => DVec3::Z,
    };
    Ok((o, z))
}

/// An `AXIS2_PLACEMENT_3D` (or `_2D`, in the z = 0 plane) as a frame:
/// `z` the axis (default +z), `x` the reference direction made
/// perpendicular to it (default +x, or another axis when +x is parallel).
pub fn axis2(g: &Graph, id: u64, from: u64) -> EResult<Frame> {
    if g.is(id, "AXIS2_PLACEMENT_2D") {
        let a = g.args(id, "AXIS2_PLACEMENT_2D", from)?;
        let o = point(g, a.reference(1)?, id)?;
        let x = match a.opt_reference(2)? {
            Some(d) => direction(g, d, id)?,
            None => DVec3::X,
        };
        let x = DVec3::new(x.x, x.y, 0.0).normalize_or(DVec3::X);
        return Ok(Frame {
            origin: o,
            x,
            y: DVec3::Z.cross(x),
            z: DVec3::Z,
        });
    }
    let a = g.args(id, "AXIS2_PLACEMENT_3D", from)?;
    let o = point(g, a.reference(1)?, id)?;
    let z = match a.opt_reference(2)? {
        Some(d) => direction(g, d, id)?,
        None => DVec3::Z,
    };
    let r = match a.opt_reference(3)? {
        Some(d) => direction(g, d, id)?,
        None => {
            if z.x.abs() < 0.9 {
                DVec3::X
            } else {
                DVec3::Y
            }
        }
    };
    let x = r - z * r.dot(z);
    let n = x.length();
    if !(n > 1e-12) {
        return Err(EntityError::new(
            id,
            "the reference direction is parallel to the axis",
        ));
    }
    let x = x / n;
    Ok(Frame {
        origin: o,
        x,
        y: z.cross(x),
        z,
    })
}

/// The units of a representation context: metres per length unit, radians
/// per angle unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// Metres per length unit (0.001 for millimetres).
    pub metres: f64,
    /// Radians per plane-angle unit (1, or π/180 for degrees).
    pub radians: f64,
}

impl Units {
    /// Millimetres and radians: what a context without unit assignment is
    /// taken to mean.
    pub const DEFAULT: Units = Units {
        metres: 1e-3,
        radians: 1.0,
    };
}

/// The units of the context `#ctx` (a `GLOBAL_UNIT_ASSIGNED_CONTEXT`, simple
/// or in a complex instance); defaults for what it does not assign.
pub fn context_units(g: &Graph, ctx: u64, from: u64) -> EResult<Units> {
    let mut units = Units::DEFAULT;
    g.records(ctx, from)?;
    let Some(a) = g.try_args(ctx, "GLOBAL_UNIT_ASSIGNED_CONTEXT") else {
        return Ok(units);
    };
    for u in a.references(0)? {
        if g.is(u, "LENGTH_UNIT") {
            units.metres = unit_factor(g, u, ctx, "METRE", 0)?;
        } else if g.is(u, "PLANE_ANGLE_UNIT") {
            units.radians = unit_factor(g, u, ctx, "RADIAN", 0)?;
        }
    }
    Ok(units)
}

/// SI units of `#u` (metres or radians) per unit.
fn unit_factor(g: &Graph, u: u64, from: u64, base: &str, depth: usize) -> EResult<f64> {
    if depth > 8 {
        return Err(EntityError::new(
            u,
            "units defined in terms of each other too deeply (a cycle?)",
        ));
    }
    if let Some(si) = g.try_args(u, "SI_UNIT") {
        let prefix = si.enumeration(0)?;
        let name = si.enumeration(1)?.unwrap_or_default();
        if name != base {
            return Err(EntityError::new(
                u,
                format!("SI unit .{name}. where .{base}. was expected"),
            ));
        }
        let f = match prefix.as_deref() {
            None => 1.0,
            Some("EXA") => 1e18,
            Some("PETA") => 1e15,
            Some("TERA") => 1e12,
            Some("GIGA") => 1e9,
            Some("MEGA") => 1e6,
            Some("KILO") => 1e3,
            Some("HECTO") => 1e2,
            Some("DECA") => 1e1,
            Some("DECI") => 1e-1,
            Some("CENTI") => 1e-2,
            Some("MILLI") => 1e-3,
            Some("MICRO") => 1e-6,
            Some("NANO") => 1e-9,
            Some("PICO") => 1e-12,
            Some(p) => return Err(EntityError::new(u, format!("unknown SI prefix .{p}."))),
        };
        return Ok(f);
    }
    if let Some(c) = g.try_args(u, "CONVERSION_BASED_UNIT") {
        let m = c.reference(1)?;
        let recs = g.records(m, u)?;
        let mw = recs
            .iter()
            .find(|r| r.name.ends_with("MEASURE_WITH_UNIT"))
            .ok_or_else(|| EntityError::new(m, "expected a MEASURE_WITH_UNIT"))?;
        let args = super::graph::Args {
            id: m,
            name: "MEASURE_WITH_UNIT",
            params: &mw.params,
        };
        let value = args.real(0)?;
        let base_unit = args.reference(1)?;
        let f = value * unit_factor(g, base_unit, m, base, depth + 1)?;
        if !(f > 0.0) || !f.is_finite() {
            return Err(EntityError::new(
                u,
                format!("conversion factor {f} must be > 0"),
            ));
        }
        return Ok(f);
    }
    Err(EntityError::new(
        u,
        format!(
            "is a {}, not a unit understood (SI_UNIT or CONVERSION_BASED_UNIT)",
            g.kind(u, from)?
        ),
    ))
}
