//! Punctual lights (KHR_lights_punctual) as seen from a shading point.
//!
//! Units follow glTF: point and spot intensities are in candela (so the
//! irradiance at distance `r` facing the light is `I / r²`), directional ones
//! in lux (irradiance directly). Spot cones fall off smoothly between the
//! inner and outer angle, with glTF's reference formula (the square of a
//! linear ramp in the cosine).

use crate::scene::{Camera, Light, LightKind};
use glam::DVec3;

/// What a light delivers at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the point towards the light.
    pub wi: DVec3,
    /// Where a shadow ray must end: the light's position, or `None` for a
    /// directional light (shadow rays then run to infinity).
    pub position: Option<DVec3>,
    /// Irradiance on a surface facing the light (colour × intensity ×
    /// falloff).
    pub irradiance: DVec3,
}

/// The light arriving at `p` from `light`; `None` when none arrives (outside
/// a spot's cone, at the light's own position, zero or invalid intensity).
pub fn sample_light(light: &Light, p: DVec3) -> Option<LightSample> {
    if light.intensity.is_nan()
        || light.intensity <= 0.0
        || !light.intensity.is_finite()
        || !light.color.is_finite()
    {
        return None;
    }
    let power = light.color.max(DVec3::ZERO) * light.intensity;
    let (wi, position, irradiance) = match &light.kind {
        LightKind::Directional { direction } => {
            let wi = (-DVec3::from_array(*direction)).try_normalize()?;
            (wi, None, power)
        }
        LightKind::Point { position } => {
            let position = DVec3::from_array(*position);
            let to = position - p;
            let r2 = to.length_squared();
            let wi = to.try_normalize()?;
            (wi, Some(position), power / r2)
        }
        LightKind::Spot {
            position,
            direction,
            inner_cone,
            outer_cone,
        } => {
            let position = DVec3::from_array(*position);
            let to = position - p;
            let r2 = to.length_squared();
            let wi = to.try_normalize()?;
            let axis = DVec3::from_array(*direction).try_normalize()?;
            let falloff = spot_falloff(axis.dot(-wi), *inner_cone, *outer_cone);
            if falloff <= 0.0 {
                return None;
            }
            (wi, Some(position), power * (falloff / r2))
        }
    };
    irradiance.is_finite().then_some(LightSample {
        wi,
        position,
        irradiance,
    })
}

/// Irradiance (lux) of the [`headlight`].
pub const HEADLIGHT_LUX: f64 = 2.5;

/// The light used for scenes that have none (patch files carry no lights): a
/// white directional light over the camera's left shoulder, so shapes read
/// with shading and shadows falling down and to the right.
pub fn headlight(camera: &Camera) -> Light {
    let right = camera.forward.cross(camera.up);
    let towards_light = -camera.forward + 0.8 * camera.up - 0.5 * right;
    let direction = (-towards_light).try_normalize().unwrap_or(-DVec3::Y);
    Light {
        name: "headlight".into(),
        kind: LightKind::Directional {
            direction: direction.to_array(),
        },
        color: DVec3::ONE,
        intensity: HEADLIGHT_LUX,
    }
}

/// glTF's spot attenuation for a direction at `cos_angle` from the axis.
pub fn spot_falloff(cos_angle: f64, inner: f64, outer: f64) -> f64 {
    let (ci, co) = (inner.cos(), outer.cos());
    let scale = 1.0 / (ci - co).max(1e-3);
    let x = ((cos_angle - co) * scale).clamp(0.0, 1.0);
    x * x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(kind: LightKind, intensity: f64) -> Light {
        Light {
            name: String::new(),
            kind,
            color: DVec3::ONE,
            intensity,
        }
    }

    #[test]
    fn point_light_inverse_square() {
        let l = light(
            LightKind::Point {
                position: [0.0, 2.0, 0.0],
            },
            8.0,
        );
        let s = sample_light(&l, DVec3::ZERO).unwrap();
        assert_eq!(s.wi, DVec3::Y);
        assert_eq!(s.irradiance, DVec3::splat(2.0));
        assert_eq!(s.position, Some(DVec3::new(0.0, 2.0, 0.0)));
        assert!(sample_light(&l, DVec3::new(0.0, 2.0, 0.0)).is_none());
    }

    #[test]
    fn directional_and_spot() {
        let d = light(
            LightKind::Directional {
                direction: [0.0, -2.0, 0.0],
            },
            3.0,
        );
        let s = sample_light(&d, DVec3::new(5.0, 1.0, 2.0)).unwrap();
        assert_eq!(
            (s.wi, s.position, s.irradiance),
            (DVec3::Y, None, DVec3::splat(3.0))
        );
        let spot = light(
            LightKind::Spot {
                position: [0.0, 1.0, 0.0],
                direction: [0.0, -1.0, 0.0],
                inner_cone: 0.2,
                outer_cone: 0.4,
            },
            1.0,
        );
        assert_eq!(
            sample_light(&spot, DVec3::ZERO).unwrap().irradiance,
            DVec3::ONE
        );
        // 0.3 rad off axis: partly lit; 0.5 rad: dark.
        let p = DVec3::new(0.3f64.tan(), 0.0, 0.0);
        let e = sample_light(&spot, p).unwrap().irradiance.x;
        assert!(e > 0.0 && e < 1.0);
        assert!(sample_light(&spot, DVec3::new(0.5f64.tan(), 0.0, 0.0)).is_none());
    }
}
