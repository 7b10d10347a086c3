//! Scene pieces the generated scenes share: the z-up to y-up turn, the
//! teapot's scale and placement, the clearance between touching objects,
//! point lights, the floor, Bézier objects and the materials (glazed ceramic,
//! polished metals).

use glam::{DMat4, DVec3};
use patchtrace_model::{
    LightData, LightKind, MaterialData, MeshData, ObjectData, PatchData, SurfaceData, Z_UP_TO_Y_UP,
};

// Transforms are glam's column-major f64 matrices.

/// Turns Newell's z-up data y-up: (x, y, z) → (x, z, −y).
pub(super) const Z_UP: DMat4 = DMat4::from_cols_array(&Z_UP_TO_Y_UP);

/// The teapot's scale in the scenes: Newell's data is about 6.5 units wide,
/// so a quarter gives a (large) teapot of 1.6 m × 0.8 m.
const TEAPOT_SCALE: f64 = 0.25;

/// Tiny clearance between touching objects, so that nothing is exactly
/// tangent (or inside another) after rounding.
pub(super) const GAP: f64 = 0.002;

/// A white point light giving an illuminance of about 2 lux at `aim`
/// (intensity = 2 × distance², in candela), times `strength`.
pub(super) fn point_light(
    name: &str,
    position: [f64; 3],
    aim: [f64; 3],
    strength: f64,
) -> LightData {
    LightData {
        name: name.to_string(),
        kind: LightKind::Point { position },
        color: [1.0, 1.0, 1.0],
        intensity: 2.0
            * strength
            * DVec3::from_array(position)
                .distance(DVec3::from_array(aim))
                .powi(2),
    }
}

/// The weak white directional fill light of the teapot scenes.
pub(super) fn fill_light() -> LightData {
    LightData {
        name: "fill".to_string(),
        kind: LightKind::Directional {
            direction: [0.4, -0.8, -0.45],
        },
        color: [1.0, 1.0, 1.0],
        intensity: 0.4,
    }
}

/// A square floor at height `y`, centred at (`cx`, `cz`): two triangles facing +y.
pub(super) fn floor(name: &str, half: f64, cx: f64, cz: f64, y: f64, material: usize) -> MeshData {
    MeshData {
        name: name.to_string(),
        positions: vec![
            [cx - half, y, cz - half],
            [cx - half, y, cz + half],
            [cx + half, y, cz + half],
            [cx + half, y, cz - half],
        ],
        normals: vec![[0.0, 1.0, 0.0]; 4],
        texcoords: Vec::new(),
        // Counter-clockwise seen from above (+y).
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        material,
    }
}

pub(super) fn bezier_object(
    name: &str,
    patches: Vec<PatchData>,
    material: usize,
    transform: DMat4,
) -> ObjectData {
    ObjectData {
        name: name.to_string(),
        surfaces: patches.into_iter().map(SurfaceData::Bezier).collect(),
        material,
        transform: transform.to_cols_array(),
        instances: Vec::new(),
    }
}

/// The teapot transform: z-up data scaled by [`TEAPOT_SCALE`], turned y-up,
/// turned by `yaw` about the vertical and its base (data z = 0) put at `base`.
pub(super) fn teapot_transform(base: [f64; 3], yaw: f64) -> DMat4 {
    DMat4::from_translation(DVec3::from_array(base))
        * DMat4::from_rotation_y(yaw)
        * DMat4::from_scale(DVec3::splat(TEAPOT_SCALE))
        * Z_UP
}

/// Glazed ceramic for the teapots.
pub(super) fn ceramic() -> MaterialData {
    MaterialData::diffuse("ceramic", [0.8, 0.22, 0.16], 0.3)
}

// Linear-RGB reflectances (F0) of polished metals, as usual in glTF.
pub(super) fn gold() -> MaterialData {
    MaterialData::mirror("gold", [1.0, 0.766, 0.336])
}
pub(super) fn silver() -> MaterialData {
    MaterialData::mirror("silver", [0.972, 0.960, 0.915])
}
pub(super) fn copper() -> MaterialData {
    MaterialData::mirror("copper", [0.955, 0.638, 0.538])
}
