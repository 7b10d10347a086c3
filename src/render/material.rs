//! The shading model: glTF metallic-roughness with transmission, reduced to
//! what a Whitted ray tracer can do with point lights and perfect specular
//! rays.
//!
//! A material is a blend of three lobes by the glTF weights:
//!
//! * **metal** (`metallic`): a GGX highlight and a perfect mirror, both with
//!   Schlick's Fresnel, `F0` = base colour;
//! * **dielectric, opaque** (`(1 − metallic)(1 − transmission)`): Lambert
//!   diffuse of the base colour plus a GGX highlight with the dielectric `F0`
//!   of the index of refraction (0.04 for 1.5). Opaque dielectrics cast no
//!   mirror rays (their reflection is left to the highlight);
//! * **glass** (`(1 − metallic)·transmission`): exact dielectric Fresnel
//!   splits a reflected and a refracted ray (tinted by the base colour), total
//!   internal reflection included, plus the dielectric highlight. A positive
//!   `thickness` makes a solid (bending on entry and exit), zero a thin wall
//!   (the transmitted ray goes straight on).
//!
//! Highlights use `α = max(roughness, MIN_ROUGHNESS)²`: a perfectly smooth
//! surface would reflect a point light into a single direction, which no
//! pixel sees.

use crate::scene::Material;
use glam::DVec3;
use std::f64::consts::PI;

/// Smallest roughness used for highlights, so point lights leave a visible
/// spot on mirrors and glass.
pub const MIN_ROUGHNESS: f64 = 0.08;

/// A material prepared for shading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bsdf {
    /// Lambert albedo: base colour × opaque-dielectric weight.
    pub diffuse: DVec3,
    /// Metal weight (`metallic`).
    pub metal: f64,
    /// Glass weight (`(1 − metallic)·transmission`).
    pub glass: f64,
    /// Dielectric weight (opaque and glass) of the dielectric highlight.
    pub dielectric: f64,
    /// Base colour (metal `F0` and glass tint).
    pub base: DVec3,
    /// Dielectric `F0` from the index of refraction.
    pub f0: f64,
    /// Index of refraction (at least 1).
    pub ior: f64,
    /// Thin-walled glass (straight-through transmission).
    pub thin: bool,
    /// GGX `α` of the highlight.
    pub alpha: f64,
}

fn unit_or(x: f64, default: f64) -> f64 {
    if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        default
    }
}

impl Bsdf {
    /// Prepare `m`; out-of-range factors are clamped (non-finite ones take
    /// glTF's defaults), an index of refraction below 1 is taken as 1.
    pub fn new(m: &Material) -> Self {
        Self::from_factors(
            m.base_color,
            m.metallic,
            m.roughness,
            m.transmission,
            m.ior,
            m.thickness,
        )
    }

    /// [`Bsdf::new`] of a material with these factors (the material's own, or
    /// those its textures give at a shading point).
    pub fn from_factors(
        base_color: DVec3,
        metallic: f64,
        roughness: f64,
        transmission: f64,
        ior: f64,
        thickness: f64,
    ) -> Self {
        let metal = unit_or(metallic, 1.0);
        let transmission = unit_or(transmission, 0.0);
        let rough = unit_or(roughness, 1.0).max(MIN_ROUGHNESS);
        let base = DVec3::new(
            unit_or(base_color.x, 1.0),
            unit_or(base_color.y, 1.0),
            unit_or(base_color.z, 1.0),
        );
        let ior = if ior.is_finite() { ior.max(1.0) } else { 1.5 };
        let dielectric = 1.0 - metal;
        Bsdf {
            diffuse: base * dielectric * (1.0 - transmission),
            metal,
            glass: dielectric * transmission,
            dielectric,
            base,
            f0: ((ior - 1.0) / (ior + 1.0)).powi(2),
            ior,
            thin: thickness.is_nan() || thickness <= 0.0,
            alpha: rough * rough,
        }
    }

    /// Reflected radiance per unit irradiance from direction `wi` towards
    /// `wo`, already times `cos θi`: what a light of irradiance `E` (on a
    /// surface facing it) contributes is `E · eval(…)`. `n` is the unit
    /// shading normal on the side of `wo`; zero when `wi` is below it.
    pub fn eval(&self, n: DVec3, wo: DVec3, wi: DVec3) -> DVec3 {
        let nl = n.dot(wi);
        let nv = n.dot(wo);
        if nl <= 0.0 || nv <= 0.0 {
            return DVec3::ZERO;
        }
        let mut f = self.diffuse / PI;
        let h = (wi + wo).normalize_or_zero();
        if h != DVec3::ZERO {
            let nh = n.dot(h).max(0.0);
            let vh = wo.dot(h).max(0.0);
            let dv = ggx_d(nh, self.alpha) * smith_v(nl, nv, self.alpha);
            if self.metal > 0.0 {
                f += self.metal * dv * schlick(self.base, vh);
            }
            if self.dielectric > 0.0 {
                f += DVec3::splat(self.dielectric * dv * schlick_scalar(self.f0, vh));
            }
        }
        f * nl
    }
}

/// The GGX (Trowbridge–Reitz) normal distribution.
pub fn ggx_d(nh: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let d = nh * nh * (a2 - 1.0) + 1.0;
    a2 / (PI * d * d)
}

/// The height-correlated Smith visibility `G / (4 n·l n·v)` for GGX.
pub fn smith_v(nl: f64, nv: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    let gv = nl * (nv * nv * (1.0 - a2) + a2).sqrt();
    let gl = nv * (nl * nl * (1.0 - a2) + a2).sqrt();
    0.5 / (gv + gl)
}

/// Schlick's Fresnel with a coloured `F0`.
pub fn schlick(f0: DVec3, cos: f64) -> DVec3 {
    let m = (1.0 - cos.clamp(0.0, 1.0)).powi(5);
    f0 + (DVec3::ONE - f0) * m
}

/// Schlick's Fresnel with a grey `F0`.
pub fn schlick_scalar(f0: f64, cos: f64) -> f64 {
    let m = (1.0 - cos.clamp(0.0, 1.0)).powi(5);
    f0 + (1.0 - f0) * m
}

/// Exact unpolarised Fresnel reflectance of a dielectric interface for light
/// arriving at `cos_i` (≥ 0) with `eta = n_incident / n_transmitted`, and the
/// cosine of the refracted direction; `(1, 0)` under total internal
/// reflection.
pub fn fresnel_dielectric(cos_i: f64, eta: f64) -> (f64, f64) {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return (1.0, 0.0);
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    // r_s and r_p with n_i / n_t = eta.
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    (0.5 * (rs * rs + rp * rp), cos_t)
}

/// Mirror `d` (travelling towards the surface) about the unit normal `n`.
#[inline]
pub fn reflect(d: DVec3, n: DVec3) -> DVec3 {
    d - 2.0 * d.dot(n) * n
}

/// Refract unit `d` (arriving) through the unit normal `n` facing against
/// `d` (towards where `d` comes from), with `eta = n_i / n_t` and the
/// refracted cosine `cos_t` from [`fresnel_dielectric`].
#[inline]
pub fn refract(d: DVec3, n: DVec3, eta: f64, cos_t: f64) -> DVec3 {
    let cos_i = -d.dot(n);
    (eta * d + (eta * cos_i - cos_t) * n).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_at_normal_incidence_and_tir() {
        let (f, ct) = fresnel_dielectric(1.0, 1.0 / 1.5);
        assert!((f - 0.04).abs() < 1e-12);
        assert!((ct - 1.0).abs() < 1e-12);
        // Grazing light reflects completely.
        assert!(fresnel_dielectric(0.0, 1.0 / 1.5).0 > 0.999);
        // From inside glass beyond the critical angle (41.8°): TIR.
        let c = 50f64.to_radians().cos();
        assert_eq!(fresnel_dielectric(c, 1.5), (1.0, 0.0));
        let c = 30f64.to_radians().cos();
        assert!(fresnel_dielectric(c, 1.5).0 < 1.0);
    }

    #[test]
    fn refraction_obeys_snell() {
        let n = DVec3::Y;
        let d = DVec3::new(0.6, -0.8, 0.0);
        let eta = 1.0 / 1.5;
        let (_, ct) = fresnel_dielectric(0.8, eta);
        let t = refract(d, n, eta, ct);
        assert!((t.length() - 1.0).abs() < 1e-12);
        assert!((t.x - eta * d.x).abs() < 1e-12, "{t}"); // sin θt = η sin θi
        assert!(t.y < 0.0);
        assert_eq!(reflect(d, n), DVec3::new(0.6, 0.8, 0.0));
    }

    #[test]
    fn lambert_and_highlight() {
        let m = Material {
            metallic: 0.0,
            roughness: 0.2,
            ..Material::default()
        };
        let b = Bsdf::new(&m);
        let n = DVec3::Y;
        // Light straight above, viewer at grazing-ish angle: mostly diffuse.
        let wo = DVec3::new(0.8, 0.6, 0.0);
        let f = b.eval(n, wo, n);
        assert!(f.x > 0.8 / PI && f.x < 0.8 / PI + 0.1, "{f}");
        // Below the horizon: nothing.
        assert_eq!(b.eval(n, wo, -n), DVec3::ZERO);
        // Mirror configuration: the highlight dominates.
        let wi = DVec3::new(-0.8, 0.6, 0.0);
        assert!(b.eval(n, wo, wi).x > f.x);
        // A glass has no diffuse lobe; a metal is tinted.
        let g = Bsdf::new(&Material {
            transmission: 1.0,
            ..m.clone()
        });
        assert_eq!(g.diffuse, DVec3::ZERO);
        assert!(g.thin);
    }
}
