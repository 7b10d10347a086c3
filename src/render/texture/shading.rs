//! A textured material's inputs at one shading point.

use super::sample::{sample, Encoding};
use crate::accel::SurfaceInteraction;
use crate::render::material::Bsdf;
use crate::scene::Material;
use glam::{DVec3, DVec4};

/// What a textured material gives at a shading point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexturedInputs {
    /// The BSDF of the textured factors.
    pub bsdf: Bsdf,
    /// Linear emitted radiance.
    pub emissive: DVec3,
    /// The unit shading normal, perturbed by the normal texture (on the
    /// side of the unperturbed one).
    pub normal: DVec3,
}

/// The material `m` at the hit `si`, whose unit shading normal (not yet
/// turned towards the ray) is `ns`: base colour, metallic, roughness and
/// emission times their textures, and the normal texture's normal.
pub fn textured_inputs(m: &Material, si: &SurfaceInteraction, ns: DVec3) -> TexturedInputs {
    let t = &m.textures;
    let st = si.st;
    let mut base = m.base_color;
    if let Some(tex) = &t.base_color {
        base *= sample(tex, st, Encoding::Srgb).truncate();
    }
    let (mut metallic, mut roughness) = (m.metallic, m.roughness);
    if let Some(tex) = &t.metallic_roughness {
        let v = sample(tex, st, Encoding::Linear);
        roughness *= v.y;
        metallic *= v.z;
    }
    let mut emissive = m.emissive;
    if let Some(tex) = &t.emissive {
        emissive *= sample(tex, st, Encoding::Srgb).truncate();
    }
    let normal = match &t.normal {
        Some(tex) => perturbed_normal(
            ns,
            si.dpds,
            si.dpdt,
            sample(tex, st, Encoding::Linear),
            tex.scale,
        ),
        None => ns,
    };
    TexturedInputs {
        bsdf: Bsdf::from_factors(
            base,
            metallic,
            roughness,
            m.transmission,
            m.ior,
            m.thickness,
        ),
        emissive,
        normal,
    }
}

/// The shading normal a normal texture's value `texel` (linear RGB in
/// `[0, 1]`) gives at a point with unit normal `ns` and texture-coordinate
/// derivatives `dpds`, `dpdt`, as glTF defines it: the tangent-space normal
/// `normalize((2·rgb − 1) · (scale, scale, 1))` in the frame of the tangent
/// `T` (`dpds` made orthogonal to `ns`), the bitangent `B = ±ns × T` (the
/// sign making `B` point along `−dpdt`, image up) and `ns`. Without a frame
/// (`dpds` zero or along `ns`) the normal stays `ns`.
pub fn perturbed_normal(ns: DVec3, dpds: DVec3, dpdt: DVec3, texel: DVec4, scale: f64) -> DVec3 {
    let t = (dpds - ns * ns.dot(dpds)).normalize_or_zero();
    if t == DVec3::ZERO || !t.is_finite() {
        return ns;
    }
    let b = ns.cross(t);
    let b = if b.dot(dpdt) > 0.0 { -b } else { b };
    let local = ((2.0 * texel.truncate() - DVec3::ONE) * DVec3::new(scale, scale, 1.0))
        .normalize_or(DVec3::Z);
    (local.x * t + local.y * b + local.z * ns).normalize_or(ns)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::material::MIN_ROUGHNESS;
    use crate::scene::texture::{Sampler, Texels, TextureImage, TextureRef};
    use glam::{DAffine2, DVec2};
    use std::sync::Arc;

    fn one_texel(rgba: [u8; 4]) -> TextureRef {
        TextureRef {
            image: Arc::new(TextureImage {
                width: 1,
                height: 1,
                texels: Texels::Bits8(vec![rgba]),
            }),
            sampler: Sampler::default(),
            transform: DAffine2::IDENTITY,
            scale: 1.0,
        }
    }

    fn hit() -> SurfaceInteraction {
        SurfaceInteraction {
            p: DVec3::ZERO,
            ng: DVec3::Z,
            ns: DVec3::Z,
            material: 0,
            surface: None,
            uv: (0.0, 0.0),
            p_error: 0.0,
            st: DVec2::new(0.3, 0.6),
            dpds: DVec3::X,
            dpdt: DVec3::Y,
        }
    }

    /// glTF's channels: green scales roughness, blue metallic (red, the
    /// occlusion of packed textures, and alpha are ignored).
    #[test]
    fn metallic_roughness_channels() {
        let mut m = Material {
            metallic: 0.8,
            roughness: 0.5,
            ..Material::default()
        };
        m.textures.metallic_roughness = Some(one_texel([255, 153, 51, 0]));
        let t = textured_inputs(&m, &hit(), DVec3::Z);
        // metallic 0.8 · 0.2, roughness 0.5 · 0.6 (α its square).
        assert!((t.bsdf.metal - 0.16).abs() < 1e-15, "{:?}", t.bsdf);
        assert!((t.bsdf.alpha - 0.09).abs() < 1e-15, "{:?}", t.bsdf);
        assert!(t.bsdf.alpha > MIN_ROUGHNESS * MIN_ROUGHNESS);
        assert_eq!(t.bsdf.base, m.base_color);
        assert_eq!((t.emissive, t.normal), (DVec3::ZERO, DVec3::Z));
    }
}
