//! Fields of many copies of one patch object (the teapot): the scale
//! benchmark's scenes, from thousands to millions of patches, with every copy
//! stored (distinct patches, as a user's large model is) or one object placed
//! many times (instancing).

use super::pieces::{ceramic, fill_light, point_light, Z_UP};
use glam::{DMat4, DQuat, DVec3};
use patchtrace_model::{CameraData, ObjectData, PatchData, SceneData, SurfaceData};

/// How the copies of a field are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FieldLayout {
    /// Every copy's patches in world space, one object holding them all.
    Distinct,
    /// The object once, placed per copy ([`ObjectData::instances`]).
    Instanced,
}

/// `count` copies of `object` (z-up patches, as Newell's teapot is) on a
/// cubic lattice, each turned by its own rotation and scaled by 0.5–1.5.
///
/// The rotations and scales come from a hash of the copy's index (no state,
/// no randomness): the same `count` gives the same scene, and copy `k` has
/// the same turn and scale in a field of any size. The lattice
/// spacing keeps any two copies apart whatever their turn (each fits in a
/// ball of 1.5 × its radius). The scene is turned y-up and framed by a camera
/// in a 3/4 view from above, lit by a point light and a directional fill.
///
/// # Panics
/// If `count` is zero or `object` has no finite control point.
pub fn field_scene(object: &[PatchData], count: usize, layout: FieldLayout) -> SceneData {
    assert!(count > 0, "a field needs at least one copy");
    let (centre, radius) = bounding_ball(object).expect("the object has a finite control point");
    let side = lattice_side(count);
    let spacing = 2.0 * MAX_SCALE * radius * 1.05;
    // Every copy's ball inside [0, size]³ (z-up), so nothing is below y = 0.
    let reach = MAX_SCALE * radius;
    let size = (side - 1) as f64 * spacing + 2.0 * reach;
    let placements: Vec<DMat4> = (0..count)
        .map(|k| Z_UP * copy_transform(k, side, spacing, reach, centre))
        .collect();

    // Store the copies.
    let objects = match layout {
        FieldLayout::Distinct => {
            let mut surfaces = Vec::with_capacity(count * object.len());
            for m in &placements {
                surfaces.extend(
                    object
                        .iter()
                        .map(|p| SurfaceData::Bezier(transformed(p, m))),
                );
            }
            vec![ObjectData {
                name: "field".to_string(),
                surfaces,
                material: 0,
                transform: DMat4::IDENTITY.to_cols_array(),
                instances: Vec::new(),
            }]
        }
        FieldLayout::Instanced => vec![ObjectData {
            name: "copy".to_string(),
            surfaces: object.iter().cloned().map(SurfaceData::Bezier).collect(),
            material: 0,
            transform: placements[0].to_cols_array(),
            instances: placements[1..].iter().map(|m| m.to_cols_array()).collect(),
        }],
    };

    // Frame the lattice's cube from front-left-above.
    let mut corners = Vec::with_capacity(8);
    for c in 0..8 {
        let pick = |bit: usize| if c & bit == 0 { 0.0 } else { size };
        corners.push(Z_UP.transform_point3(DVec3::new(pick(1), pick(2), pick(4))));
    }
    let middle = Z_UP.transform_point3(DVec3::splat(0.5 * size));
    let (azimuth, elevation) = (35f64.to_radians(), 25f64.to_radians());
    let towards_eye = DVec3::new(
        -azimuth.sin() * elevation.cos(),
        elevation.sin(),
        azimuth.cos() * elevation.cos(),
    );
    let camera = CameraData::fit(&corners, middle, towards_eye, 0.6, 1.0, 1.05);
    let key = middle + DVec3::new(-0.6, 1.5, 1.2) * size;

    SceneData {
        objects,
        meshes: Vec::new(),
        materials: vec![ceramic()],
        camera: Some(camera),
        lights: vec![
            point_light("key", key.to_array(), middle.to_array(), 1.0),
            fill_light(),
        ],
    }
}

/// The largest scale of a copy (the smallest is 0.5).
const MAX_SCALE: f64 = 1.5;

/// Copies along each edge of the smallest cube holding `count` of them.
fn lattice_side(count: usize) -> usize {
    let mut side = (count as f64).cbrt().round().max(1.0) as usize;
    while side * side * side < count {
        side += 1;
    }
    side
}

/// Copy `k`: about `centre`, turned and scaled, moved to its lattice cell
/// (cells `spacing` apart, the first `offset` from the origin on each axis).
fn copy_transform(k: usize, side: usize, spacing: f64, offset: f64, centre: DVec3) -> DMat4 {
    let cell = DVec3::new(
        (k % side) as f64,
        ((k / side) % side) as f64,
        (k / (side * side)) as f64,
    ) * spacing
        + DVec3::splat(offset);
    let mut h = Hash(k as u64);
    // Uniform rotation from three uniforms (Shoemake).
    let (u1, u2, u3) = (h.next(), h.next(), h.next());
    let tau = std::f64::consts::TAU;
    let q = DQuat::from_xyzw(
        (1.0 - u1).sqrt() * (tau * u2).sin(),
        (1.0 - u1).sqrt() * (tau * u2).cos(),
        u1.sqrt() * (tau * u3).sin(),
        u1.sqrt() * (tau * u3).cos(),
    )
    .normalize();
    let scale = 0.5 + (MAX_SCALE - 0.5) * h.next();
    DMat4::from_translation(cell)
        * DMat4::from_scale_rotation_translation(DVec3::splat(scale), q, DVec3::ZERO)
        * DMat4::from_translation(-centre)
}

/// A patch with every control point mapped by the affine `m` (weights kept).
fn transformed(p: &PatchData, m: &DMat4) -> PatchData {
    PatchData {
        degree: p.degree,
        points: p
            .points
            .iter()
            .map(|q| {
                let x = m.transform_point3(DVec3::new(q[0], q[1], q[2]));
                [x.x, x.y, x.z, q[3]]
            })
            .collect(),
        trim: p.trim.clone(),
    }
}

/// Centre of the control points' box and the radius of the ball about it
/// holding them all; `None` without a finite control point.
fn bounding_ball(patches: &[PatchData]) -> Option<(DVec3, f64)> {
    let points = || {
        patches
            .iter()
            .flat_map(|p| &p.points)
            .map(|q| DVec3::new(q[0], q[1], q[2]))
            .filter(|p| p.is_finite())
    };
    let (lo, hi) = points().fold(None, |acc: Option<(DVec3, DVec3)>, p| {
        Some(acc.map_or((p, p), |(lo, hi)| (lo.min(p), hi.max(p))))
    })?;
    let centre = 0.5 * (lo + hi);
    let radius = points().map(|p| p.distance(centre)).fold(0.0, f64::max);
    Some((centre, radius))
}

/// SplitMix64: a well-mixed hash of a counter, as uniforms in [0, 1).
struct Hash(u64);

impl Hash {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}
