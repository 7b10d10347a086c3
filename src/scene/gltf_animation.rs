//! glTF animations: the translation, rotation and scale of nodes at one
//! scene time, which then place the nodes' cameras, lights, meshes and exact
//! surfaces (and their children) as static transforms would.
//!
//! Every animation of the file plays at once, from time 0; before a
//! channel's first key it holds the first value, after its last key the
//! last. Samplers interpolate as glTF 2.0 says (Appendix C of the
//! specification):
//! * `STEP`: the value of the key at or before the time;
//! * `LINEAR`: linear for translation and scale, spherical linear along
//!   the shorter arc for rotation;
//! * `CUBICSPLINE`: the cubic Hermite spline through the keys with their
//!   in- and out-tangents (scaled by the key interval), rotations
//!   normalised afterwards.
//!
//! Key times are f32 in glTF: a time that rounds to a key's f32 time is that
//! key, exactly (so frame `F` at `R` frames per second lands on the key
//! written as `F / R`). Morph-target `weights` channels and channels without
//! a target node are ignored (patchtrace has no morph targets).

use super::error::LoadError;
use super::gltf_buffers::{self, Buffer, Context};
use glam::{DQuat, DVec3, DVec4};
use serde_json::Value;
use std::collections::HashMap;

/// What the animations set of one node at the time asked for; `None` keeps
/// the node's own value.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct NodePose {
    /// Animated translation.
    pub translation: Option<DVec3>,
    /// Animated rotation (unit).
    pub rotation: Option<DQuat>,
    /// Animated scale.
    pub scale: Option<DVec3>,
}

/// A node property a channel animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Property {
    Translation,
    Rotation,
    Scale,
}

impl Property {
    /// The glTF name.
    fn name(self) -> &'static str {
        match self {
            Property::Translation => "translation",
            Property::Rotation => "rotation",
            Property::Scale => "scale",
        }
    }
}

/// How a sampler interpolates between its keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Interpolation {
    Step,
    Linear,
    CubicSpline,
}

/// A sampler's keys: strictly increasing times and their output elements
/// (three per key for `CUBICSPLINE`: in-tangent, value, out-tangent).
struct Keys {
    times: Vec<f64>,
    values: Vec<DVec4>,
    interpolation: Interpolation,
}

/// The pose of every animated node at `time`, keyed by node index.
///
/// # Errors
/// A malformed animation, named by its JSON path: an unknown interpolation,
/// key times that are not strictly increasing, an output of the wrong type
/// or count, a zero rotation, an animated node that has a `matrix`, or a
/// node property animated by two channels.
pub(crate) fn poses_at(
    raw: &Value,
    doc: &gltf::Document,
    buffers: &[Buffer<'_>],
    cx: &Context<'_>,
    time: f64,
) -> Result<HashMap<usize, NodePose>, LoadError> {
    let mut poses: HashMap<usize, NodePose> = HashMap::new();
    // Which channel set each (node, property), to name both on a conflict.
    let mut set_by: HashMap<(usize, Property), String> = HashMap::new();
    let accessors: Vec<gltf::Accessor> = doc.accessors().collect();
    let empty = Vec::new();
    let animations = raw["animations"].as_array().unwrap_or(&empty);
    for (a, anim) in animations.iter().enumerate() {
        let channels = anim["channels"].as_array().unwrap_or(&empty);
        for (c, ch) in channels.iter().enumerate() {
            let cpath = format!("animations[{a}].channels[{c}]");
            let property = match ch["target"]["path"].as_str() {
                Some("translation") => Property::Translation,
                Some("rotation") => Property::Rotation,
                Some("scale") => Property::Scale,
                _ => continue, // weights, or an extension's pointer
            };
            let Some(node) = ch["target"]["node"].as_u64().map(|n| n as usize) else {
                continue;
            };
            if raw["nodes"][node].is_null() {
                return Err(cx.invalid(format!("{cpath}.target.node"), "no such node"));
            }
            if raw["nodes"][node].get("matrix").is_some() {
                return Err(cx.invalid(
                    format!("{cpath}.target.node"),
                    format!(
                        "nodes[{node}] has a matrix; glTF animates only nodes placed by \
                         translation, rotation and scale"
                    ),
                ));
            }
            if let Some(other) = set_by.insert((node, property), cpath.clone()) {
                return Err(cx.invalid(
                    &cpath,
                    format!(
                        "the {} of nodes[{node}] is animated by {other} too \
                         (patchtrace plays every animation at once)",
                        property.name()
                    ),
                ));
            }
            let s = ch["sampler"].as_u64().unwrap_or(u64::MAX);
            let spath = format!("animations[{a}].samplers[{s}]");
            let sampler = &anim["samplers"][s as usize];
            if sampler.is_null() {
                return Err(cx.invalid(format!("{cpath}.sampler"), "no such sampler"));
            }
            let keys = read_keys(sampler, &spath, property, &accessors, buffers, cx)?;
            let v = keys.at(time, property == Property::Rotation);
            let pose = poses.entry(node).or_default();
            match property {
                Property::Translation => pose.translation = Some(v.truncate()),
                Property::Scale => pose.scale = Some(v.truncate()),
                Property::Rotation => {
                    let q = DQuat::from_vec4(v);
                    if !(q.length() > 0.0) {
                        return Err(cx.invalid(
                            format!("{spath}.output"),
                            format!("the rotation at time {time} is the zero quaternion"),
                        ));
                    }
                    pose.rotation = Some(q.normalize());
                }
            }
        }
    }
    Ok(poses)
}

/// Read and check a sampler's keys for `property`.
fn read_keys(
    sampler: &Value,
    spath: &str,
    property: Property,
    accessors: &[gltf::Accessor],
    buffers: &[Buffer<'_>],
    cx: &Context<'_>,
) -> Result<Keys, LoadError> {
    let interpolation = match sampler.get("interpolation").map(|v| v.as_str()) {
        None | Some(Some("LINEAR")) => Interpolation::Linear,
        Some(Some("STEP")) => Interpolation::Step,
        Some(Some("CUBICSPLINE")) => Interpolation::CubicSpline,
        Some(other) => {
            return Err(cx.invalid(
                format!("{spath}.interpolation"),
                format!(
                    "{} is not LINEAR, STEP or CUBICSPLINE",
                    other.map_or(sampler["interpolation"].to_string(), |s| format!("\"{s}\""))
                ),
            ))
        }
    };
    let accessor = |key: &str| {
        sampler[key]
            .as_u64()
            .and_then(|k| accessors.get(k as usize))
            .ok_or_else(|| cx.invalid(format!("{spath}.{key}"), "expected an accessor index"))
    };
    let times = gltf_buffers::read_f32_scalars(accessor("input")?, buffers, cx)?;
    if times.is_empty() {
        return Err(cx.invalid(format!("{spath}.input"), "no key times"));
    }
    if let Some(k) = (1..times.len()).find(|&k| !(times[k] > times[k - 1])) {
        return Err(cx.invalid(
            format!("{spath}.input"),
            format!(
                "key times must increase strictly: key {k} at {} follows {}",
                times[k],
                times[k - 1]
            ),
        ));
    }
    let width = if property == Property::Rotation { 4 } else { 3 };
    let values = gltf_buffers::read_vec_n(accessor("output")?, width, buffers, cx)?;
    let per_key = if interpolation == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    if values.len() != per_key * times.len() {
        return Err(cx.invalid(
            format!("{spath}.output"),
            format!(
                "{} elements for {} key times ({per_key} a key for {interpolation:?})",
                values.len(),
                times.len()
            ),
        ));
    }
    Ok(Keys {
        times,
        values,
        interpolation,
    })
}

impl Keys {
    /// Element `i` of key `k`'s outputs (0 in-tangent, 1 value, 2
    /// out-tangent for `CUBICSPLINE`; the value otherwise).
    fn out(&self, k: usize, i: usize) -> DVec4 {
        match self.interpolation {
            Interpolation::CubicSpline => self.values[3 * k + i],
            _ => self.values[k],
        }
    }

    /// The value at `time` (`rotation`: quaternions, slerped).
    fn at(&self, time: f64, rotation: bool) -> DVec4 {
        let n = self.times.len();
        // A time within f32 rounding of a key is that key.
        let t32 = time as f32 as f64;
        if let Ok(k) = self.times.binary_search_by(|t| t.total_cmp(&t32)) {
            return self.out(k, 1);
        }
        if time <= self.times[0] {
            return self.out(0, 1);
        }
        if time >= self.times[n - 1] {
            return self.out(n - 1, 1);
        }
        // The key at or before `time`, and the fraction of its interval.
        let k = self.times.partition_point(|&t| t <= time) - 1;
        let td = self.times[k + 1] - self.times[k];
        let s = (time - self.times[k]) / td;
        let (a, b) = (self.out(k, 1), self.out(k + 1, 1));
        match self.interpolation {
            Interpolation::Step => a,
            Interpolation::Linear if rotation => slerp(a, b, s),
            Interpolation::Linear => a * (1.0 - s) + b * s,
            Interpolation::CubicSpline => {
                hermite(a, td * self.out(k, 2), b, td * self.out(k + 1, 0), s)
            }
        }
    }
}

/// The cubic Hermite spline from `p0` (outgoing tangent `m0`) to `p1`
/// (incoming tangent `m1`) at `s` in `[0, 1]`, tangents already scaled by
/// the interval.
fn hermite(p0: DVec4, m0: DVec4, p1: DVec4, m1: DVec4, s: f64) -> DVec4 {
    let (s2, s3) = (s * s, s * s * s);
    p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + m0 * (s3 - 2.0 * s2 + s)
        + p1 * (-2.0 * s3 + 3.0 * s2)
        + m1 * (s3 - s2)
}

/// Spherical linear interpolation of quaternions `a` and `b` (as 4-vectors)
/// at `s`, along the shorter arc. The angle comes from `atan2`, accurate for
/// nearly equal quaternions, so no threshold switches to a linear blend.
fn slerp(a: DVec4, b: DVec4, s: f64) -> DVec4 {
    let (a, b) = (a.normalize(), b.normalize());
    let b = if a.dot(b) < 0.0 { -b } else { b };
    // The angle between a and b on the unit sphere of R⁴.
    let theta = 2.0 * (a - b).length().atan2((a + b).length());
    let sin = theta.sin();
    if sin == 0.0 {
        return a;
    }
    a * (((1.0 - s) * theta).sin() / sin) + b * ((s * theta).sin() / sin)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(times: &[f64], values: &[[f64; 4]], interpolation: Interpolation) -> Keys {
        Keys {
            times: times.to_vec(),
            values: values.iter().map(|v| DVec4::from_array(*v)).collect(),
            interpolation,
        }
    }

    #[test]
    fn cubic_splines_reproduce_a_cubic_polynomial() {
        // p(t) = t³ − 2t on keys 0, 1, 3 with tangents p'(t) = 3t² − 2: the
        // Hermite spline of a cubic's values and derivatives is the cubic.
        let p = |t: f64| t * t * t - 2.0 * t;
        let dp = |t: f64| 3.0 * t * t - 2.0;
        let times = [0.0, 1.0, 3.0];
        let mut values = Vec::new();
        for &t in &times {
            values.extend([
                [dp(t), 0.0, 0.0, 0.0],
                [p(t), 1.0, 0.0, 0.0],
                [dp(t), 0.0, 0.0, 0.0],
            ]);
        }
        let k = keys(&times, &values, Interpolation::CubicSpline);
        for t in [0.25, 0.5, 0.9, 1.5, 2.2, 2.999] {
            let v = k.at(t, false);
            assert!(
                (v.x - p(t)).abs() < 1e-12 * (1.0 + p(t).abs()),
                "t {t}: {} vs {}",
                v.x,
                p(t)
            );
            assert!((v.y - 1.0).abs() < 1e-15);
        }
        // Clamped outside the keys.
        assert_eq!(k.at(-1.0, false).x, p(0.0));
        assert_eq!(k.at(9.0, false).x, p(3.0));
    }

    #[test]
    fn step_holds_and_linear_blends() {
        let v = [[0.0, 0.0, 0.0, 0.0], [4.0, -2.0, 8.0, 0.0]];
        let step = keys(&[1.0, 2.0], &v, Interpolation::Step);
        assert_eq!(step.at(1.75, false).x, 0.0);
        assert_eq!(step.at(2.0, false).x, 4.0);
        let lin = keys(&[1.0, 2.0], &v, Interpolation::Linear);
        assert_eq!(lin.at(1.25, false), DVec4::new(1.0, -0.5, 2.0, 0.0));
    }

    #[test]
    fn slerp_turns_at_constant_speed_the_short_way() {
        // From the identity to 90° about y: at s, the rotation by s·90°.
        let half = std::f64::consts::FRAC_PI_4;
        let a = DVec4::new(0.0, 0.0, 0.0, 1.0);
        let b = DVec4::new(0.0, half.sin(), 0.0, half.cos());
        for s in [0.1, 0.5, 0.8] {
            let q = slerp(a, b, s);
            let want = DVec4::new(0.0, (s * half).sin(), 0.0, (s * half).cos());
            assert!((q - want).length() < 1e-15, "{s}: {q} vs {want}");
        }
        // −b is the same rotation: the shorter arc is taken.
        let q = slerp(a, -b, 0.5);
        let want = DVec4::new(0.0, (0.5 * half).sin(), 0.0, (0.5 * half).cos());
        assert!((q - want).length() < 1e-15);
        // Nearly equal quaternions blend without a threshold.
        let c = DVec4::new(0.0, 1e-12, 0.0, 1.0).normalize();
        let q = slerp(a, c, 0.5);
        assert!((q.y - 0.5e-12).abs() < 1e-24 && (q.length() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn times_rounding_to_a_key_are_the_key() {
        // The key at f32(1/24); frame 1 at 24 frames per second is that key.
        let t1 = (1.0f64 / 24.0) as f32 as f64;
        let k = keys(
            &[0.0, t1],
            &[[0.0; 4], [1.0, 0.0, 0.0, 0.0]],
            Interpolation::Linear,
        );
        assert_ne!(1.0 / 24.0, t1);
        assert_eq!(k.at(1.0 / 24.0, false).x, 1.0);
    }
}
