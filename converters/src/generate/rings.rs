//! The rings scene (the paper's Fig. 9, [`rings_scene`]) and what it is made
//! of: a ring (an exact torus placed by a rigid motion, also used by the
//! mirrors and gallery scenes), the ways rings are put together (interlocked
//! chains, stacking towers, gimbals) and the scene's layout of 24 rings.

use super::pieces::{bezier_object, copper, floor, gold, point_light, silver, GAP, Z_UP};
use super::quadrics::torus_patches;
use glam::{DMat4, DVec3};
use patchtrace_model::{CameraData, MaterialData, ObjectData, SceneData};

/// A ring: an exact torus (axis = object z) placed by a rigid motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Ring {
    pub(super) major: f64,
    pub(super) minor: f64,
    /// World position of the torus centre.
    pub(super) centre: [f64; 3],
    /// Rotation taking the object's z axis to the ring's axis.
    rotation: DMat4,
    material: usize,
}

impl Ring {
    /// Lying flat (axis vertical), its lowest point `GAP` above height `y`.
    pub(super) fn lying(major: f64, minor: f64, x: f64, y: f64, z: f64, material: usize) -> Ring {
        Ring {
            major,
            minor,
            centre: [x, y + minor + GAP, z],
            rotation: Z_UP,
            material,
        }
    }

    /// Standing on edge on the floor, in the vertical plane containing the
    /// horizontal direction (cos yaw, 0, -sin yaw).
    pub(super) fn standing(
        major: f64,
        minor: f64,
        x: f64,
        z: f64,
        yaw: f64,
        material: usize,
    ) -> Ring {
        Ring {
            major,
            minor,
            centre: [x, major + minor + GAP, z],
            rotation: DMat4::from_rotation_y(yaw),
            material,
        }
    }

    pub(super) fn transform(&self) -> DMat4 {
        DMat4::from_translation(DVec3::from_array(self.centre)) * self.rotation
    }

    pub(super) fn object(&self, name: &str) -> ObjectData {
        bezier_object(
            name,
            torus_patches(self.major, self.minor),
            self.material,
            self.transform(),
        )
    }
}

/// A chain of `links` interlocked rings on the floor, starting at (x, z) and
/// running along the horizontal direction (cos yaw, 0, -sin yaw).
///
/// Odd links stand on edge on the floor; even links lie flat, threaded
/// through the standing links' holes and resting against their inner bottom
/// (two flat tubes side by side in each hole, `gap` apart).
fn chain(
    major: f64,
    minor: f64,
    links: usize,
    start: [f64; 2],
    yaw: f64,
    materials: [usize; 2],
) -> Vec<Ring> {
    let (big, r, gap) = (major, minor, 0.01);
    // Distance between neighbouring link centres.
    let half_pitch = big + r + 0.5 * gap;
    let stand_y = big + r + GAP;
    // A flat tube's centre sits in the standing hole, (r + gap/2) off its
    // middle and 2r + GAP from its centre circle.
    let inner = big - 2.0 * r - GAP;
    let flat_y = stand_y - (inner * inner - (r + 0.5 * gap).powi(2)).max(0.0).sqrt();
    let (dx, dz) = (yaw.cos(), -yaw.sin());
    (0..links)
        .map(|k| {
            let t = k as f64 * half_pitch;
            let (x, z) = (start[0] + t * dx, start[1] + t * dz);
            if k % 2 == 1 {
                Ring::standing(big, r, x, z, yaw, materials[1])
            } else {
                Ring {
                    major: big,
                    minor: r,
                    centre: [x, flat_y, z],
                    rotation: DMat4::from_rotation_y(yaw) * Z_UP,
                    material: materials[0],
                }
            }
        })
        .collect()
}

/// A ring-stacking tower: flat rings of decreasing size, each resting on the
/// one below (coaxial tube circles 2r + GAP apart).
fn tower(majors: &[f64], minor: f64, x: f64, z: f64, materials: &[usize]) -> Vec<Ring> {
    let mut rings: Vec<Ring> = Vec::new();
    for (k, &big) in majors.iter().enumerate() {
        let material = materials
            .get(k % materials.len().max(1))
            .copied()
            .unwrap_or(0);
        let ring = match rings.last() {
            None => Ring::lying(big, minor, x, 0.0, z, material),
            Some(below) => {
                let reach = 2.0 * minor + GAP;
                let dy = (reach * reach - (below.major - big).powi(2))
                    .max(0.0)
                    .sqrt();
                Ring {
                    centre: [x, below.centre[1] + dy, z],
                    ..Ring::lying(big, minor, x, 0.0, z, material)
                }
            }
        };
        rings.push(ring);
    }
    rings
}

/// A gimbal: three concentric rings in mutually perpendicular planes, the
/// largest standing on the floor. Concentric perpendicular circles of radii
/// R₁ > R₂ come no closer than R₁ − R₂, which exceeds the two tube radii.
fn gimbal(majors: [f64; 3], minor: f64, x: f64, z: f64, yaw: f64, material: usize) -> Vec<Ring> {
    let centre = [x, majors[0] + minor + GAP, z];
    let rotations = [
        DMat4::from_rotation_y(yaw),                              // vertical
        DMat4::from_rotation_y(yaw + 0.5 * std::f64::consts::PI), // vertical, perpendicular
        DMat4::from_rotation_y(yaw) * Z_UP,                       // horizontal
    ];
    majors
        .iter()
        .zip(rotations)
        .map(|(&big, rotation)| Ring {
            major: big,
            minor,
            centre,
            rotation,
            material,
        })
        .collect()
}

/// Materials of [`rings_scene`], by index.
const RINGS_FLOOR: usize = 0;
const RINGS_GOLD: usize = 1;
const RINGS_SILVER: usize = 2;
const RINGS_COPPER: usize = 3;
const RINGS_RED: usize = 4;
const RINGS_BLUE: usize = 5;

/// The 24 rings of [`rings_scene`].
pub(super) fn rings_layout() -> Vec<Ring> {
    let mut rings = Vec::new();
    // A chain of 9 links across the front.
    rings.extend(chain(
        0.16,
        0.03,
        9,
        [-0.85, 0.45],
        -0.12,
        [RINGS_GOLD, RINGS_SILVER],
    ));
    // A stacking tower of 6 at the back left.
    rings.extend(tower(
        &[0.2, 0.175, 0.15, 0.125, 0.1, 0.075],
        0.035,
        -0.75,
        -0.45,
        &[
            RINGS_RED,
            RINGS_COPPER,
            RINGS_BLUE,
            RINGS_GOLD,
            RINGS_SILVER,
            RINGS_RED,
        ],
    ));
    // A gimbal of 3 at the back right.
    rings.extend(gimbal(
        [0.3, 0.23, 0.16],
        0.025,
        0.55,
        -0.55,
        0.5,
        RINGS_COPPER,
    ));
    // Six loose rings lying on the floor.
    let loose = [
        (0.12, 0.025, 0.05, -0.15, RINGS_BLUE),
        (0.09, 0.02, -0.25, 0.05, RINGS_SILVER),
        (0.1, 0.03, 0.35, 0.05, RINGS_GOLD),
        (0.13, 0.02, 1.05, 0.25, RINGS_RED),
        (0.08, 0.025, -1.2, 0.1, RINGS_COPPER),
        (0.11, 0.03, 0.95, -0.2, RINGS_SILVER),
    ];
    for (big, r, x, z, material) in loose {
        rings.push(Ring::lying(big, r, x, 0.0, z, material));
    }
    rings
}

/// The paper's Fig. 9: 24 rings, each an exact torus of 12 rational
/// biquadratic patches (288 patches), on a floor.
///
/// An interlocked chain of 9 links (flat links threaded through standing
/// ones), a ring-stacking tower of 6, a gimbal of 3 concentric perpendicular
/// rings and 6 loose rings lying on the floor; gold, silver, copper and two
/// lacquered colours. No two rings intersect and none goes through the floor.
/// Camera aspect 4:3; two point lights.
pub fn rings_scene() -> SceneData {
    let objects = rings_layout()
        .iter()
        .enumerate()
        .map(|(k, ring)| ring.object(&format!("ring{k:02}")))
        .collect();
    let target = [0.0, 0.2, 0.0];
    SceneData {
        objects,
        meshes: vec![floor("floor", 8.0, 0.0, 0.0, 0.0, RINGS_FLOOR)],
        materials: vec![
            MaterialData::diffuse("floor", [0.55, 0.55, 0.55], 0.8),
            gold(),
            silver(),
            copper(),
            MaterialData::diffuse("red lacquer", [0.6, 0.05, 0.04], 0.2),
            MaterialData::diffuse("blue lacquer", [0.05, 0.12, 0.5], 0.2),
        ],
        camera: Some(CameraData::y_up(
            [0.3, 1.9, 3.1],
            [0.0, 0.15, -0.05],
            0.6,
            4.0 / 3.0,
        )),
        lights: vec![
            point_light("key", [1.6, 3.0, 2.2], target, 1.0),
            point_light("fill", [-2.6, 2.0, 1.2], target, 0.5),
        ],
    }
}
