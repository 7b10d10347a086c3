//! Generators of exact quadric patches and of the paper's test scenes.
//!
//! Everything here is deterministic (no randomness at all), so files written
//! from these scenes are byte-identical from run to run.
//!
//! Conventions: patches follow [`patchtrace_model::PatchData`] (Euclidean `[x, y, z, w]`,
//! control point `(i, j)` at `j * (n + 1) + i`) and are oriented so that
//! ∂P/∂u × ∂P/∂v points outward. Scenes are y-up (glTF) in metre-ish units,
//! with a floor at y = 0; Newell's z-up teapot is turned y-up by its object
//! transform.

use glam::{DMat4, DVec3};
use patchtrace_model::{
    CameraData, LightData, LightKind, MaterialData, MeshData, NurbsData, ObjectData, PatchData,
    SceneData, SurfaceData, Z_UP_TO_Y_UP,
};
use std::f64::consts::FRAC_1_SQRT_2;

// ---------------------------------------------------------------------------
// Exact quadric patches
// ---------------------------------------------------------------------------

/// A rational quadratic control point in a plane: `(point, weight)`.
type Planar = ([f64; 2], f64);

/// The unit circle as three 120° rational quadratic arcs, counter-clockwise
/// from (1, 0): an arc of angle 2θ has its middle control point on the
/// bisector at radius 1/cos θ with weight cos θ (θ = 60°: radius 2, weight ½).
/// The last point repeats the first so that neighbouring arcs share it exactly.
fn circle_120() -> [Planar; 7] {
    let s = 0.75f64.sqrt(); // sin 60° = √3/2
    [
        ([1.0, 0.0], 1.0),
        ([1.0, 2.0 * s], 0.5),
        ([-0.5, s], 1.0),
        ([-2.0, 0.0], 0.5),
        ([-0.5, -s], 1.0),
        ([1.0, -2.0 * s], 0.5),
        ([1.0, 0.0], 1.0),
    ]
}

/// The unit circle as four 90° rational quadratic arcs, counter-clockwise from
/// (1, 0): corners at radius √2 with weight cos 45° = √2/2.
fn circle_90() -> [Planar; 9] {
    let h = FRAC_1_SQRT_2;
    [
        ([1.0, 0.0], 1.0),
        ([1.0, 1.0], h),
        ([0.0, 1.0], 1.0),
        ([-1.0, 1.0], h),
        ([-1.0, 0.0], 1.0),
        ([-1.0, -1.0], h),
        ([0.0, -1.0], 1.0),
        ([1.0, -1.0], h),
        ([1.0, 0.0], 1.0),
    ]
}

/// Revolves a rational quadratic profile in the (ρ, z) half-plane about the z
/// axis along the rational quadratic unit circle `circle`.
///
/// The tensor product of the two rational curves is exact: with control points
/// `(ρ_j c_i, z_j)` and weights `w_i w_j`, the rational surface factorises into
/// `(ρ(v) c(u), z(v))`. u runs around the axis (counter-clockwise seen from
/// +z) and v along the profile; with the profile counter-clockwise around the
/// solid in the (ρ, z) plane, ∂P/∂u × ∂P/∂v points outward. Both lists hold
/// `2k + 1` points (k arcs, consecutive arcs sharing an end point). Patch
/// `b * arcs(circle) + a` is circle arc `a` × profile arc `b`.
fn revolve(circle: &[Planar], profile: &[Planar]) -> Vec<PatchData> {
    let mut patches = Vec::new();
    for b in 0..profile.len() / 2 {
        for a in 0..circle.len() / 2 {
            let mut points = Vec::with_capacity(9);
            for &([rho, z], wp) in &profile[2 * b..2 * b + 3] {
                for &([cx, cy], wc) in &circle[2 * a..2 * a + 3] {
                    // `+ 0.0` turns -0.0 (from ρ = 0 at poles) into +0.0.
                    points.push([rho * cx + 0.0, rho * cy + 0.0, z, wc * wp]);
                }
            }
            patches.push(PatchData {
                degree: (2, 2),
                points,
            });
        }
    }
    patches
}

/// An exact torus about the z axis, centred at the origin, as 12 rational
/// biquadratic patches.
///
/// `major` is the radius of the tube's centre circle, `minor` the tube radius
/// (a ring torus needs `major > minor > 0`; other values still give the
/// rational surface, self-intersecting or degenerate). u runs around the
/// main circle in three 120° arcs (middle weight ½), v around the tube in four
/// 90° arcs (middle weight √2/2), starting at the outer equator and going up
/// first; ∂P/∂u × ∂P/∂v points away from the tube's centre circle. Patch
/// `b * 3 + a` is main arc `a` (from a·120°) × tube arc `b` (from b·90°). Shared
/// edges have identical control points, so the surface is watertight by equal
/// coordinates.
pub fn torus_patches(major: f64, minor: f64) -> Vec<PatchData> {
    let (big, r) = (major, minor);
    let h = FRAC_1_SQRT_2;
    // The tube circle centred at (ρ, z) = (R, 0), counter-clockwise from the outer equator.
    let tube: [Planar; 9] = [
        ([big + r, 0.0], 1.0),
        ([big + r, r], h),
        ([big, r], 1.0),
        ([big - r, r], h),
        ([big - r, 0.0], 1.0),
        ([big - r, -r], h),
        ([big, -r], 1.0),
        ([big + r, -r], h),
        ([big + r, 0.0], 1.0),
    ];
    revolve(&circle_120(), &tube)
}

/// An exact sphere centred at the origin as 8 rational biquadratic patches.
///
/// u runs around the z axis in four 90° arcs, v from the south pole (0, 0, -r)
/// to the north pole in two 90° arcs (all middle weights √2/2). The pole rows
/// are collapsed edges: patches 0–3 have their first row at the south pole,
/// patches 4–7 their last row at the north pole. ∂P/∂u × ∂P/∂v points outward.
pub fn sphere_patches(radius: f64) -> Vec<PatchData> {
    let r = radius;
    let h = FRAC_1_SQRT_2;
    let meridian: [Planar; 5] = [
        ([0.0, -r], 1.0),
        ([r, -r], h),
        ([r, 0.0], 1.0),
        ([r, r], h),
        ([0.0, r], 1.0),
    ];
    revolve(&circle_90(), &meridian)
}

/// An exact flat parallelogram as a degree (1, 1) Bézier patch: corners
/// `origin`, `origin + edge_u`, `origin + edge_v`, `origin + edge_u + edge_v`.
/// Its front (∂P/∂u × ∂P/∂v) is `edge_u × edge_v`.
pub fn flat_patch(origin: [f64; 3], edge_u: [f64; 3], edge_v: [f64; 3]) -> PatchData {
    let at = |a: f64, b: f64| {
        [
            origin[0] + a * edge_u[0] + b * edge_v[0],
            origin[1] + a * edge_u[1] + b * edge_v[1],
            origin[2] + a * edge_u[2] + b * edge_v[2],
            1.0,
        ]
    };
    PatchData {
        degree: (1, 1),
        points: vec![at(0.0, 0.0), at(1.0, 0.0), at(0.0, 1.0), at(1.0, 1.0)],
    }
}

// ---------------------------------------------------------------------------
// Transforms (glam's column-major f64 matrices)
// ---------------------------------------------------------------------------

/// Turns Newell's z-up data y-up: (x, y, z) → (x, z, −y).
const Z_UP: DMat4 = DMat4::from_cols_array(&Z_UP_TO_Y_UP);

// ---------------------------------------------------------------------------
// Scene building blocks
// ---------------------------------------------------------------------------

/// The teapot's scale in the scenes: Newell's data is about 6.5 units wide,
/// so a quarter gives a (large) teapot of 1.6 m × 0.8 m.
const TEAPOT_SCALE: f64 = 0.25;

/// Tiny clearance between touching objects, so that nothing is exactly
/// tangent (or inside another) after rounding.
const GAP: f64 = 0.002;

/// A white point light giving an illuminance of about 2 lux at `aim`
/// (intensity = 2 × distance², in candela), times `strength`.
fn point_light(name: &str, position: [f64; 3], aim: [f64; 3], strength: f64) -> LightData {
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

/// A square floor at height `y`, centred at (`cx`, `cz`): two triangles facing +y.
fn floor(name: &str, half: f64, cx: f64, cz: f64, y: f64, material: usize) -> MeshData {
    MeshData {
        name: name.to_string(),
        positions: vec![
            [cx - half, y, cz - half],
            [cx - half, y, cz + half],
            [cx + half, y, cz + half],
            [cx + half, y, cz - half],
        ],
        normals: vec![[0.0, 1.0, 0.0]; 4],
        // Counter-clockwise seen from above (+y).
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        material,
    }
}

fn bezier_object(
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
    }
}

/// The teapot transform: z-up data scaled by [`TEAPOT_SCALE`], turned y-up,
/// turned by `yaw` about the vertical and its base (data z = 0) put at `base`.
fn teapot_transform(base: [f64; 3], yaw: f64) -> DMat4 {
    DMat4::from_translation(DVec3::from_array(base))
        * DMat4::from_rotation_y(yaw)
        * DMat4::from_scale(DVec3::splat(TEAPOT_SCALE))
        * Z_UP
}

/// Glazed ceramic for the teapots.
fn ceramic() -> MaterialData {
    MaterialData::diffuse("ceramic", [0.8, 0.22, 0.16], 0.3)
}

// Linear-RGB reflectances (F0) of polished metals, as usual in glTF.
fn gold() -> MaterialData {
    MaterialData::mirror("gold", [1.0, 0.766, 0.336])
}
fn silver() -> MaterialData {
    MaterialData::mirror("silver", [0.972, 0.960, 0.915])
}
fn copper() -> MaterialData {
    MaterialData::mirror("copper", [0.955, 0.638, 0.538])
}

/// A ring: an exact torus (axis = object z) placed by a rigid motion.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ring {
    major: f64,
    minor: f64,
    /// World position of the torus centre.
    centre: [f64; 3],
    /// Rotation taking the object's z axis to the ring's axis.
    rotation: DMat4,
    material: usize,
}

impl Ring {
    /// Lying flat (axis vertical), its lowest point `GAP` above height `y`.
    fn lying(major: f64, minor: f64, x: f64, y: f64, z: f64, material: usize) -> Ring {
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
    fn standing(major: f64, minor: f64, x: f64, z: f64, yaw: f64, material: usize) -> Ring {
        Ring {
            major,
            minor,
            centre: [x, major + minor + GAP, z],
            rotation: DMat4::from_rotation_y(yaw),
            material,
        }
    }

    fn transform(&self) -> DMat4 {
        DMat4::from_translation(DVec3::from_array(self.centre)) * self.rotation
    }

    fn object(&self, name: &str) -> ObjectData {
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
fn rings_layout() -> Vec<Ring> {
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

// ---------------------------------------------------------------------------
// Scenes
// ---------------------------------------------------------------------------

/// Axis-aligned bounds of the transformed control points (the convex hull
/// property makes them bounds of the surfaces); `None` if there are no finite
/// points.
fn world_bounds(patches: &[PatchData], transform: &DMat4) -> Option<([f64; 3], [f64; 3])> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for q in patches.iter().flat_map(|p| &p.points) {
        let p = transform
            .transform_point3(DVec3::new(q[0], q[1], q[2]))
            .to_array();
        if p.iter().all(|c| c.is_finite()) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    (lo[0] <= hi[0]).then_some((lo, hi))
}

/// Newell's teapot on a floor, in a 3/4 view from front-left-above.
///
/// `patches` are the z-up teapot patches (from [`crate::newell::parse_newell`]);
/// any z-up patch set works: the object is scaled by ¼, turned y-up
/// ((x, y, z) → (x, z, −y), so the spout points to +x), its lowest point is put
/// on the floor y = 0 at the origin, and the camera (aspect 1, yfov 0.6) is
/// placed just far enough for all control points to be in view with 10% to
/// spare.
/// One point light (≈ 2 lux on the object) and a weak directional fill.
pub fn teapot_scene(patches: Vec<PatchData>) -> SceneData {
    let unplaced = teapot_transform([0.0; 3], 0.0);
    let (lo, hi) = world_bounds(&patches, &unplaced).unwrap_or(([-1.0; 3], [1.0; 3]));
    // Centre the footprint on the origin and stand the lowest point on y = 0.
    let shift = [-0.5 * (lo[0] + hi[0]), -lo[1], -0.5 * (lo[2] + hi[2])];
    let transform = DMat4::from_translation(DVec3::from_array(shift)) * unplaced;
    let size = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let radius = 0.5 * (size[0].powi(2) + size[1].powi(2) + size[2].powi(2)).sqrt();
    let centre = [0.0, 0.5 * size[1], 0.0];

    let yfov: f64 = 0.6;
    let (azimuth, elevation) = (35f64.to_radians(), 25f64.to_radians());
    let towards_eye = DVec3::new(
        -azimuth.sin() * elevation.cos(),
        elevation.sin(),
        azimuth.cos() * elevation.cos(),
    );
    let placed: Vec<DVec3> = patches
        .iter()
        .flat_map(|p| &p.points)
        .map(|q| transform.transform_point3(DVec3::new(q[0], q[1], q[2])))
        .collect();
    let view = CameraData::fit(
        &placed,
        DVec3::from_array(centre),
        towards_eye,
        yfov,
        1.0,
        1.1,
    );
    let key = [
        centre[0] + 1.2 * radius,
        centre[1] + 2.5 * radius,
        centre[2] + 2.0 * radius,
    ];

    SceneData {
        objects: vec![bezier_object("teapot", patches, 0, transform)],
        meshes: vec![floor("floor", 10.0 * radius, 0.0, 0.0, 0.0, 1)],
        materials: vec![
            ceramic(),
            MaterialData::diffuse("floor", [0.5, 0.5, 0.5], 0.8),
        ],
        camera: Some(view),
        lights: vec![
            point_light("key", key, centre, 1.0),
            LightData {
                name: "fill".to_string(),
                kind: LightKind::Directional {
                    direction: [0.4, -0.8, -0.45],
                },
                color: [1.0, 1.0, 1.0],
                intensity: 0.4,
            },
        ],
    }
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

/// The paper's Fig. 10: a teapot and rings between two perpendicular flat
/// mirrors, on a dimly reflecting floor.
///
/// The mirrors are exact flat degree (1, 1) patches standing on the floor
/// along the planes x = −1.15 and z = −1.15, meeting at a right angle behind
/// the objects (a corner reflector, so the objects appear three more times);
/// the floor is a grey metal (base colour 0.5, roughness 0.05). `teapot` are
/// the z-up teapot patches. Camera aspect 4:3, looking into the corner.
pub fn mirrors_scene(teapot: Vec<PatchData>) -> SceneData {
    const FLOOR: usize = 0;
    const MIRROR: usize = 1;
    const CERAMIC: usize = 2;
    const GOLD: usize = 3;
    const SILVER: usize = 4;
    const COPPER: usize = 5;
    let (wall, length, height) = (-1.15, 2.9, 1.5);

    let mut objects = vec![
        // Plane x = wall, front +x: edge_u = -z, edge_v = +y, (-z) × y = +x.
        bezier_object(
            "mirror_x",
            vec![flat_patch(
                [wall, 0.0, wall + length],
                [0.0, 0.0, -length],
                [0.0, height, 0.0],
            )],
            MIRROR,
            DMat4::IDENTITY,
        ),
        // Plane z = wall, front +z: edge_u = +x, edge_v = +y, x × y = +z.
        bezier_object(
            "mirror_z",
            vec![flat_patch(
                [wall, 0.0, wall],
                [length, 0.0, 0.0],
                [0.0, height, 0.0],
            )],
            MIRROR,
            DMat4::IDENTITY,
        ),
        bezier_object(
            "teapot",
            teapot,
            CERAMIC,
            teapot_transform([-0.05, 0.0, -0.15], 0.35),
        ),
    ];
    let rings = [
        Ring::standing(0.2, 0.035, 0.75, 0.75, 0.25, GOLD),
        Ring::lying(0.17, 0.03, -0.55, 0.0, 0.8, SILVER),
        Ring::standing(0.15, 0.03, 0.7, -0.9, 0.8, COPPER),
        Ring::lying(0.12, 0.025, 1.1, 0.0, -0.6, GOLD),
    ];
    objects.extend(
        rings
            .iter()
            .enumerate()
            .map(|(k, ring)| ring.object(&format!("ring{k}"))),
    );
    let target = [-0.1, 0.4, -0.1];
    SceneData {
        objects,
        meshes: vec![floor("floor", 6.0, 0.0, 0.0, 0.0, FLOOR)],
        materials: vec![
            MaterialData::mirror("polished floor", [0.5, 0.5, 0.5]),
            MaterialData::mirror("mirror", [0.95, 0.95, 0.95]),
            ceramic(),
            gold(),
            silver(),
            copper(),
        ],
        camera: Some(CameraData::y_up(
            [2.9, 1.9, 3.1],
            [-0.25, 0.35, -0.3],
            0.6,
            4.0 / 3.0,
        )),
        lights: vec![
            point_light("key", [1.8, 2.8, 1.2], target, 1.0),
            point_light("fill", [-0.3, 2.2, 2.6], target, 0.5),
        ],
    }
}

/// One curved mirror of [`gallery_scene`], in its own frame: a bicubic NURBS
/// surface `width` wide (x from −width/2 to width/2, along u) and `height`
/// tall (y from 0, along v), bowing up to `bow` towards +z (its front).
///
/// 5 × 4 control points, knots u = [0,0,0,0,½,1,1,1,1] (one interior knot, so
/// two Bézier pieces across) and v = [0,0,0,0,1,1,1,1]. The control points
/// sit over the Greville abscissae, bowed parabolically (a gentle cylinder
/// across, a quarter of the bow upright); the middle column has weight 1.25 to
/// make the surface genuinely rational.
fn curved_mirror(width: f64, height: f64, bow: f64) -> NurbsData {
    let greville_u: [f64; 5] = [0.0, 1.0 / 6.0, 0.5, 5.0 / 6.0, 1.0];
    let greville_v: [f64; 4] = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
    let mut points = Vec::with_capacity(20);
    for &t in &greville_v {
        for (i, &s) in greville_u.iter().enumerate() {
            let across = 1.0 - (2.0 * s - 1.0).powi(2);
            let upright = 1.0 - (2.0 * t - 1.0).powi(2);
            let z = bow * (across + 0.25 * upright);
            let w = if i == 2 { 1.25 } else { 1.0 };
            points.push([width * (s - 0.5), height * t, z, w]);
        }
    }
    NurbsData {
        degree: (3, 3),
        count: (5, 4),
        knots_u: vec![0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0],
        knots_v: vec![0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
        points,
    }
}

/// The paper's Fig. 11: a teapot, rings and a glass sphere before a backdrop
/// of 14 curved bicubic NURBS mirrors.
///
/// The mirrors (see `curved_mirror`: 5 × 4 control points, one interior knot
/// in u, slightly rational, gently bowed towards the objects) stand in two
/// rows of 7 along an arc of radius 2.4 around the objects, each facing the
/// arc's centre. `teapot` are the z-up teapot patches. The sphere is an exact
/// 8-patch sphere of solid glass (ior 1.5). Camera aspect 4:3.
pub fn gallery_scene(teapot: Vec<PatchData>) -> SceneData {
    const FLOOR: usize = 0;
    const MIRROR: usize = 1;
    const CERAMIC: usize = 2;
    const GLASS: usize = 3;
    const GOLD: usize = 4;
    const SILVER: usize = 5;
    const COPPER: usize = 6;

    let (radius, width, height, gap) = (2.4, 0.72, 0.72, 0.03);
    let panel = curved_mirror(width, height, 0.06);
    let step = (width + gap) / radius;
    let centre = [0.0, 0.0, -0.3];
    let mut objects = Vec::new();
    for row in 0..2 {
        for col in 0..7 {
            // Column angle, 0 straight behind the objects (−z).
            let alpha = (col as f64 - 3.0) * step;
            let base = [
                centre[0] + radius * alpha.sin(),
                GAP + row as f64 * (height + gap),
                centre[2] - radius * alpha.cos(),
            ];
            // rotation_y(−α) takes the panel's front (+z) to (−sin α, 0, cos α),
            // towards the arc's centre.
            objects.push(ObjectData {
                name: format!("mirror{}", row * 7 + col),
                surfaces: vec![SurfaceData::Nurbs(panel.clone())],
                material: MIRROR,
                transform: (DMat4::from_translation(DVec3::from_array(base))
                    * DMat4::from_rotation_y(-alpha))
                .to_cols_array(),
            });
        }
    }
    objects.push(bezier_object(
        "teapot",
        teapot,
        CERAMIC,
        teapot_transform([0.05, 0.0, -0.35], -0.3),
    ));
    let sphere_radius = 0.24;
    objects.push(bezier_object(
        "glass sphere",
        sphere_patches(sphere_radius),
        GLASS,
        DMat4::from_translation(DVec3::new(-0.95, sphere_radius + GAP, 0.35)),
    ));
    let rings = [
        Ring::standing(0.2, 0.035, 0.95, 0.4, -0.5, GOLD),
        Ring::lying(0.16, 0.03, 0.2, 0.0, 0.55, SILVER),
        Ring::standing(0.13, 0.025, -0.3, 0.75, 0.9, COPPER),
    ];
    objects.extend(
        rings
            .iter()
            .enumerate()
            .map(|(k, ring)| ring.object(&format!("ring{k}"))),
    );
    let target = [0.0, 0.4, 0.0];
    SceneData {
        objects,
        meshes: vec![floor("floor", 6.0, 0.0, 0.0, 0.0, FLOOR)],
        materials: vec![
            MaterialData::diffuse("floor", [0.45, 0.42, 0.4], 0.7),
            MaterialData::mirror("mirror", [0.95, 0.95, 0.95]),
            ceramic(),
            MaterialData::glass("glass", 1.5),
            gold(),
            silver(),
            copper(),
        ],
        camera: Some(CameraData::y_up(
            [0.0, 1.6, 3.9],
            [0.0, 0.55, -0.6],
            0.6,
            4.0 / 3.0,
        )),
        lights: vec![
            point_light("key", [1.2, 2.7, 2.3], target, 1.0),
            point_light("fill", [-1.8, 2.0, 1.6], target, 0.5),
        ],
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // index loops mirror the formulas
mod tests {
    use super::*;
    use std::f64::consts::PI;

    // ----- independent evaluators -----

    /// Hand-written LCG (Knuth's MMIX constants): uniform in [0, 1).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn binomial(n: usize, k: usize) -> f64 {
        (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
    }

    fn bernstein(n: usize, i: usize, t: f64) -> f64 {
        binomial(n, i) * t.powi(i as i32) * (1.0 - t).powi((n - i) as i32)
    }

    /// Rational Bézier patch by the Bernstein sum.
    fn eval_patch(p: &PatchData, u: f64, v: f64) -> [f64; 3] {
        let (n, m) = p.degree;
        let (mut num, mut den) = ([0.0; 3], 0.0);
        for j in 0..=m {
            for i in 0..=n {
                let q = p.points[j * (n + 1) + i];
                let b = bernstein(n, i, u) * bernstein(m, j, v) * q[3];
                for c in 0..3 {
                    num[c] += b * q[c];
                }
                den += b;
            }
        }
        num.map(|x| x / den)
    }

    /// Cox–de Boor B-spline basis N_{i,p}(t), closed at the last knot.
    fn basis(knots: &[f64], i: usize, p: usize, t: f64) -> f64 {
        if p == 0 {
            let (a, b) = (knots[i], knots[i + 1]);
            let last = knots[knots.len() - 1];
            return if (a <= t && t < b) || (t == last && b == last && a < b) {
                1.0
            } else {
                0.0
            };
        }
        let mut out = 0.0;
        let d1 = knots[i + p] - knots[i];
        if d1 > 0.0 {
            out += (t - knots[i]) / d1 * basis(knots, i, p - 1, t);
        }
        let d2 = knots[i + p + 1] - knots[i + 1];
        if d2 > 0.0 {
            out += (knots[i + p + 1] - t) / d2 * basis(knots, i + 1, p - 1, t);
        }
        out
    }

    fn eval_nurbs(s: &NurbsData, u: f64, v: f64) -> [f64; 3] {
        let (nu, nv) = s.count;
        let (mut num, mut den) = ([0.0; 3], 0.0);
        for j in 0..nv {
            for i in 0..nu {
                let q = s.points[j * nu + i];
                let b = basis(&s.knots_u, i, s.degree.0, u)
                    * basis(&s.knots_v, j, s.degree.1, v)
                    * q[3];
                for c in 0..3 {
                    num[c] += b * q[c];
                }
                den += b;
            }
        }
        num.map(|x| x / den)
    }

    fn eval_surface(s: &SurfaceData, u: f64, v: f64) -> [f64; 3] {
        match s {
            SurfaceData::Bezier(p) => eval_patch(p, u, v),
            SurfaceData::Nurbs(n) => eval_nurbs(n, u, v),
        }
    }

    fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    }
    fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
    fn norm(a: [f64; 3]) -> f64 {
        dot(a, a).sqrt()
    }
    fn cosine(a: [f64; 3], b: [f64; 3]) -> f64 {
        dot(a, b) / (norm(a) * norm(b))
    }

    /// ∂S/∂u × ∂S/∂v by central differences.
    fn fd_normal(s: &SurfaceData, u: f64, v: f64) -> [f64; 3] {
        let h = 1e-6;
        let du = sub(eval_surface(s, u + h, v), eval_surface(s, u - h, v));
        let dv = sub(eval_surface(s, u, v + h), eval_surface(s, u, v - h));
        cross(du, dv)
    }

    /// Column-major 4×4 applied to a point (written out, not via the module).
    fn apply(m: &[f64; 16], p: [f64; 3]) -> [f64; 3] {
        [
            m[0] * p[0] + m[4] * p[1] + m[8] * p[2] + m[12],
            m[1] * p[0] + m[5] * p[1] + m[9] * p[2] + m[13],
            m[2] * p[0] + m[6] * p[1] + m[10] * p[2] + m[14],
        ]
    }

    /// Applies the linear part only (directions).
    fn apply_dir(m: &[f64; 16], d: [f64; 3]) -> [f64; 3] {
        sub(apply(m, d), apply(m, [0.0; 3]))
    }

    /// World-space sample points of an object, `k × k` per surface.
    fn samples(o: &ObjectData, k: usize) -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        for s in &o.surfaces {
            for a in 0..k {
                for b in 0..k {
                    let (u, v) = (a as f64 / (k - 1) as f64, b as f64 / (k - 1) as f64);
                    out.push(apply(&o.transform, eval_surface(s, u, v)));
                }
            }
        }
        out
    }

    fn bounds(points: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        (lo, hi)
    }

    fn boxes_overlap(a: &([f64; 3], [f64; 3]), b: &([f64; 3], [f64; 3]), margin: f64) -> bool {
        (0..3).all(|c| a.0[c] - margin < b.1[c] && b.0[c] - margin < a.1[c])
    }

    fn teapot() -> Vec<PatchData> {
        crate::newell::teapot()
    }

    // ----- exact quadrics -----

    #[test]
    fn torus_lies_on_the_analytic_torus_and_covers_it() {
        let mut rng = Lcg(12345);
        for (big, r) in [(1.0, 0.25), (3.0, 1.2), (0.16, 0.03), (250.0, 40.0)] {
            let patches = torus_patches(big, r);
            assert_eq!(patches.len(), 12);
            let scale = (big + r) * (big + r);
            for (k, p) in patches.iter().enumerate() {
                assert_eq!(p.degree, (2, 2));
                assert_eq!(p.points.len(), 9);
                let (a, b) = (k % 3, k / 3);
                for _ in 0..300 {
                    let (u, v) = (rng.next(), rng.next());
                    let [x, y, z] = eval_patch(p, u, v);
                    let rho = x.hypot(y);
                    let implicit = (rho - big).powi(2) + z * z - r * r;
                    assert!(
                        implicit.abs() <= 1e-12 * scale,
                        "{implicit} at {k} ({u},{v})"
                    );
                    // Patch (a, b) covers main angles [120a, 120(a+1)] and tube
                    // angles [90b, 90(b+1)] degrees: together the whole torus.
                    let main = y.atan2(x).rem_euclid(2.0 * PI).to_degrees();
                    let tube = z.atan2(rho - big).rem_euclid(2.0 * PI).to_degrees();
                    let inside = |angle: f64, lo: f64, width: f64| {
                        let d = (angle - lo).rem_euclid(360.0);
                        d <= width + 1e-9 || d >= 360.0 - 1e-9
                    };
                    assert!(inside(main, 120.0 * a as f64, 120.0), "main {main} in {k}");
                    assert!(inside(tube, 90.0 * b as f64, 90.0), "tube {tube} in {k}");
                }
            }
        }
    }

    #[test]
    fn torus_weights_are_the_exact_conic_weights() {
        let h = FRAC_1_SQRT_2;
        for p in torus_patches(2.0, 0.5) {
            let w: Vec<f64> = p.points.iter().map(|q| q[3]).collect();
            let expected = [1.0, 0.5, 1.0, h, 0.5 * h, h, 1.0, 0.5, 1.0];
            assert_eq!(w, expected);
        }
    }

    #[test]
    fn torus_normals_point_away_from_the_tube_centre() {
        let mut rng = Lcg(777);
        let (big, r) = (2.0, 0.7);
        for (k, p) in torus_patches(big, r).into_iter().enumerate() {
            let s = SurfaceData::Bezier(p);
            for _ in 0..100 {
                let (u, v) = (0.02 + 0.96 * rng.next(), 0.02 + 0.96 * rng.next());
                let q = eval_surface(&s, u, v);
                let rho = q[0].hypot(q[1]);
                let centre = [big * q[0] / rho, big * q[1] / rho, 0.0];
                let c = cosine(fd_normal(&s, u, v), sub(q, centre));
                assert!(c > 1.0 - 1e-6, "patch {k} ({u},{v}): cos {c}");
            }
        }
    }

    /// Adjacent patches of a closed `cols × rows` grid (u closed, v closed or
    /// ending in poles) share their edge control points exactly.
    fn assert_watertight(patches: &[PatchData], cols: usize, rows: usize, v_closed: bool) {
        for b in 0..rows {
            for a in 0..cols {
                let p = &patches[b * cols + a];
                let right = &patches[b * cols + (a + 1) % cols];
                for j in 0..3 {
                    assert_eq!(p.points[j * 3 + 2], right.points[j * 3], "u seam {a},{b}");
                }
                if v_closed || b + 1 < rows {
                    let up = &patches[((b + 1) % rows) * cols + a];
                    for i in 0..3 {
                        assert_eq!(p.points[6 + i], up.points[i], "v seam {a},{b}");
                    }
                }
            }
        }
    }

    #[test]
    fn torus_is_watertight_by_equal_coordinates() {
        assert_watertight(&torus_patches(1.0, 0.3), 3, 4, true);
        assert_watertight(&torus_patches(0.16, 0.03), 3, 4, true);
    }

    #[test]
    fn sphere_lies_on_the_analytic_sphere() {
        let mut rng = Lcg(99);
        for radius in [1.0, 0.24, 7.5] {
            let patches = sphere_patches(radius);
            assert_eq!(patches.len(), 8);
            for (k, p) in patches.iter().enumerate() {
                assert_eq!(p.degree, (2, 2));
                for _ in 0..300 {
                    let q = eval_patch(p, rng.next(), rng.next());
                    let implicit = dot(q, q) - radius * radius;
                    assert!(
                        implicit.abs() <= 1e-12 * radius * radius,
                        "{implicit} in {k}"
                    );
                    // Patches 0–3 are the southern, 4–7 the northern hemisphere.
                    assert!(if k < 4 { q[2] <= 1e-12 } else { q[2] >= -1e-12 });
                }
            }
        }
    }

    #[test]
    fn sphere_normals_point_outward_and_poles_collapse() {
        let mut rng = Lcg(4242);
        let radius = 1.5;
        let patches = sphere_patches(radius);
        for (k, p) in patches.iter().enumerate() {
            let pole_row = if k < 4 { 0 } else { 6 };
            let pole = [0.0, 0.0, if k < 4 { -radius } else { radius }, 1.0];
            for i in 0..3 {
                assert_eq!(p.points[pole_row + i][..3], pole[..3]);
            }
            let s = SurfaceData::Bezier(p.clone());
            for _ in 0..100 {
                let (u, v) = (0.02 + 0.96 * rng.next(), 0.05 + 0.9 * rng.next());
                let q = eval_surface(&s, u, v);
                let c = cosine(fd_normal(&s, u, v), q);
                assert!(c > 1.0 - 1e-6, "patch {k}: cos {c}");
            }
        }
        assert_watertight(&patches, 4, 2, false);
    }

    #[test]
    fn flat_patch_corners_and_front() {
        let p = flat_patch([1.0, 2.0, 3.0], [0.0, 0.0, -2.0], [0.0, 1.5, 0.0]);
        assert_eq!(p.degree, (1, 1));
        assert_eq!(p.points[3], [1.0, 3.5, 1.0, 1.0]);
        let s = SurfaceData::Bezier(p);
        assert!(cosine(fd_normal(&s, 0.5, 0.5), [1.0, 0.0, 0.0]) > 1.0 - 1e-9);
        let q = eval_surface(&s, 0.25, 0.5);
        assert!(norm(sub(q, [1.0, 2.75, 2.5])) < 1e-12);
    }

    #[test]
    fn z_up_to_y_up_is_the_stated_rotation() {
        assert_eq!(apply(&Z_UP_TO_Y_UP, [1.0, 2.0, 3.0]), [1.0, 3.0, -2.0]);
        let m = teapot_transform([1.0, 0.0, 0.0], 0.0).to_cols_array();
        let q = apply(&m, [4.0, 0.0, 8.0]);
        assert!(norm(sub(q, [2.0, 2.0, 0.0])) < 1e-12);
        // A quarter turn about y takes +x to -z.
        let q = apply(
            &DMat4::from_rotation_y(0.5 * PI).to_cols_array(),
            [1.0, 0.0, 0.0],
        );
        assert!(norm(sub(q, [0.0, 0.0, -1.0])) < 1e-12);
    }

    // ----- scene-wide checks -----

    fn check_surface_data(s: &SurfaceData) {
        match s {
            SurfaceData::Bezier(p) => {
                assert_eq!(p.points.len(), (p.degree.0 + 1) * (p.degree.1 + 1));
                for q in &p.points {
                    assert!(q.iter().all(|c| c.is_finite()) && q[3] > 0.0, "{q:?}");
                }
            }
            SurfaceData::Nurbs(n) => {
                let ((p, q), (nu, nv)) = (n.degree, n.count);
                assert_eq!(n.knots_u.len(), nu + p + 1);
                assert_eq!(n.knots_v.len(), nv + q + 1);
                assert_eq!(n.points.len(), nu * nv);
                for k in [&n.knots_u, &n.knots_v] {
                    assert!(k.windows(2).all(|w| w[0] <= w[1]), "knots {k:?}");
                }
                for q in &n.points {
                    assert!(q.iter().all(|c| c.is_finite()) && q[3] > 0.0, "{q:?}");
                }
            }
        }
    }

    /// Structural validity, floor contact and camera framing.
    fn check_scene(scene: &SceneData) {
        let materials = scene.materials.len();
        for o in &scene.objects {
            assert!(o.material < materials, "{}", o.name);
            assert!(!o.surfaces.is_empty(), "{}", o.name);
            assert!(o.transform.iter().all(|c| c.is_finite()));
            // Affine: the bottom row (elements 3, 7, 11, 15) is 0 0 0 1.
            let bottom = [
                o.transform[3],
                o.transform[7],
                o.transform[11],
                o.transform[15],
            ];
            assert_eq!(bottom, [0.0, 0.0, 0.0, 1.0], "{}", o.name);
            o.surfaces.iter().for_each(check_surface_data);
            // Nothing below the floor.
            for p in samples(o, 9) {
                assert!(p[1] >= -1e-9, "{} goes below the floor: {p:?}", o.name);
            }
        }
        for m in &scene.meshes {
            assert!(m.material < materials);
            assert_eq!(m.positions.len(), m.normals.len());
            for t in &m.triangles {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                let n = m.normals[t[0] as usize];
                assert!((norm(n) - 1.0).abs() < 1e-12);
                assert!(
                    dot(cross(sub(b, a), sub(c, a)), n) > 0.0,
                    "clockwise triangle"
                );
            }
        }
        for l in &scene.lights {
            assert!(l.intensity.is_finite() && l.intensity > 0.0);
            assert_eq!(l.color, [1.0, 1.0, 1.0]);
        }
        // Point lights give an illuminance of 1-4 lux at the centre of the
        // objects shown (mirrors excluded).
        let shown: Vec<[f64; 3]> = scene
            .objects
            .iter()
            .filter(|o| !o.name.starts_with("mirror"))
            .flat_map(|o| samples(o, 5))
            .collect();
        let (lo, hi) = bounds(&shown);
        let centre = [
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        ];
        let lux: f64 = scene
            .lights
            .iter()
            .filter_map(|l| match l.kind {
                LightKind::Point { position } => {
                    Some(l.intensity / dot(sub(position, centre), sub(position, centre)))
                }
                _ => None,
            })
            .sum();
        assert!((1.0..=4.0).contains(&lux), "illuminance {lux}");
        // The objects shown are all in view; mirrors (backdrops) may reach out
        // of the frame, but their centres are in view.
        let camera = scene.camera.as_ref().expect("camera");
        assert_framed(camera, &shown);
        for o in scene
            .objects
            .iter()
            .filter(|o| o.name.starts_with("mirror"))
        {
            assert_in_view(camera, &[front(o).0]);
        }
    }

    /// Every point is inside the view frustum, and together they fill at
    /// least half of the frame's width or height.
    fn assert_framed(c: &CameraData, points: &[[f64; 3]]) {
        let (lo, hi) = assert_in_view(c, points);
        let fill = ((hi[0] - lo[0]) / 2.0).max((hi[1] - lo[1]) / 2.0);
        assert!(fill >= 0.5, "content fills only {fill} of the frame");
    }

    /// Every point is inside the view frustum; returns the bounds of their
    /// image in frame coordinates ([-1, 1]²).
    fn assert_in_view(c: &CameraData, points: &[[f64; 3]]) -> ([f64; 2], [f64; 2]) {
        let f = sub(c.target, c.eye);
        let f = f.map(|x| x / norm(f));
        let right = cross(f, c.up);
        let right = right.map(|x| x / norm(right));
        let up = cross(right, f);
        let ty = (0.5 * c.yfov).tan();
        let tx = ty * c.aspect;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &p in points {
            let d = sub(p, c.eye);
            let z = dot(d, f);
            assert!(z > 0.0, "{p:?} behind the camera");
            let (x, y) = (dot(d, right) / z / tx, dot(d, up) / z / ty);
            assert!(
                x.abs() <= 1.0 && y.abs() <= 1.0,
                "{p:?} out of view: ({x}, {y})"
            );
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
        }
        (lo, hi)
    }

    /// The front of a surface at its centre, in world space.
    fn front(o: &ObjectData) -> ([f64; 3], [f64; 3]) {
        let s = &o.surfaces[0];
        let p = apply(&o.transform, eval_surface(s, 0.5, 0.5));
        (p, apply_dir(&o.transform, fd_normal(s, 0.5, 0.5)))
    }

    #[test]
    fn teapot_scene_places_and_frames_the_teapot() {
        let scene = teapot_scene(teapot());
        check_scene(&scene);
        assert_eq!(scene.objects.len(), 1);
        let o = &scene.objects[0];
        assert_eq!(o.surfaces.len(), 32);
        // z up -> y up: the data's vertical becomes +y (scaled), the spout
        // (+x in the data) stays at +x.
        let up = apply_dir(&o.transform, [0.0, 0.0, 1.0]);
        assert!(cosine(up, [0.0, 1.0, 0.0]) > 1.0 - 1e-12);
        let spout = apply(&o.transform, [3.525, 0.0, 2.49375]);
        let handle = apply(&o.transform, [-3.0, 0.0, 1.8]);
        assert!(spout[0] > 0.0 && handle[0] < 0.0);
        // Standing on the floor: lowest point (the bottom centre) at y = 0.
        let (lo, _) = bounds(&samples(o, 9));
        assert!(lo[1].abs() < 1e-12, "{lo:?}");
        let c = scene.camera.as_ref().unwrap();
        assert_eq!(c.aspect, 1.0);
        // Seen from the front (+z), left (-x) and above.
        let d = sub(c.eye, c.target);
        assert!(d[0] < 0.0 && d[1] > 0.0 && d[2] > 0.0);
    }

    #[test]
    fn teapot_scene_survives_empty_input() {
        let scene = teapot_scene(Vec::new());
        assert!(scene.camera.unwrap().eye.iter().all(|c| c.is_finite()));
    }

    /// World points of a ring's tube centre circle.
    fn centre_circle(ring: &Ring, n: usize) -> Vec<[f64; 3]> {
        let m = ring.transform().to_cols_array();
        (0..n)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / n as f64;
                apply(&m, [ring.major * t.cos(), ring.major * t.sin(), 0.0])
            })
            .collect()
    }

    #[test]
    fn rings_scene_has_24_tori() {
        let scene = rings_scene();
        check_scene(&scene);
        assert_eq!(scene.objects.len(), 24);
        let layout = rings_layout();
        assert_eq!(layout.len(), 24);
        for (o, ring) in scene.objects.iter().zip(&layout) {
            assert_eq!(o.surfaces.len(), 12);
            assert_eq!(o.transform, ring.transform().to_cols_array());
            // The object's surface is the ring's torus placed by the transform.
            let m = &o.transform;
            for p in samples(o, 5) {
                let local = sub(p, [m[12], m[13], m[14]]);
                let axis = [m[8], m[9], m[10]];
                let z = dot(local, axis);
                let rho = (dot(local, local) - z * z).max(0.0).sqrt();
                let implicit = (rho - ring.major).powi(2) + z * z - ring.minor.powi(2);
                assert!(implicit.abs() < 1e-12, "{}", o.name);
            }
        }
        let used: std::collections::BTreeSet<usize> =
            scene.objects.iter().map(|o| o.material).collect();
        assert!(used.len() >= 3, "a few materials");
    }

    #[test]
    fn rings_do_not_intersect_each_other_or_the_floor() {
        let layout = rings_layout();
        let n = 1024;
        let circles: Vec<Vec<[f64; 3]>> = layout.iter().map(|r| centre_circle(r, n)).collect();
        for (a, ra) in layout.iter().enumerate() {
            // The solid torus is the set of points within `minor` of the centre
            // circle; the lowest point is the circle's lowest minus `minor`.
            // Sampling overestimates minima by at most major·π/n.
            let slack = ra.major * PI / n as f64;
            let low = circles[a]
                .iter()
                .map(|p| p[1])
                .fold(f64::INFINITY, f64::min);
            assert!(low - ra.minor - slack >= 0.0, "ring {a} in the floor");
            for b in a + 1..layout.len() {
                let rb = &layout[b];
                let reach = ra.major + ra.minor + rb.major + rb.minor;
                if distance(ra.centre, rb.centre) > reach {
                    continue;
                }
                let slack = (ra.major + rb.major) * PI / n as f64;
                let mut closest = f64::INFINITY;
                for p in &circles[a] {
                    for q in &circles[b] {
                        closest = closest.min(distance(*p, *q));
                    }
                }
                assert!(
                    closest - slack > ra.minor + rb.minor,
                    "rings {a} and {b} intersect: circles {closest} apart"
                );
            }
        }
    }

    #[test]
    fn chain_links_are_interlocked() {
        // Each standing link's centre circle passes through the hole of its
        // flat neighbours and vice versa: the circles are linked, which for
        // disjoint tori means the links cannot come apart. Test: the segment
        // across the flat link's hole (its disc) is crossed by the standing
        // link's circle exactly once.
        let links = &rings_layout()[..9];
        for pair in links.windows(2) {
            for (disc, other) in [(&pair[0], &pair[1]), (&pair[1], &pair[0])] {
                let m = disc.transform().to_cols_array();
                let axis = apply_dir(&m, [0.0, 0.0, 1.0]);
                let circle = centre_circle(other, 4096);
                let mut crossings = 0;
                for k in 0..circle.len() {
                    let (p, q) = (circle[k], circle[(k + 1) % circle.len()]);
                    let (hp, hq) = (
                        dot(sub(p, disc.centre), axis),
                        dot(sub(q, disc.centre), axis),
                    );
                    if (hp < 0.0) != (hq < 0.0) {
                        let t = hp / (hp - hq);
                        let x = [0, 1, 2].map(|c| p[c] + t * (q[c] - p[c]));
                        if distance(x, disc.centre) < disc.major {
                            crossings += 1;
                        }
                    }
                }
                assert_eq!(crossings, 1);
            }
        }
    }

    #[test]
    fn mirrors_scene_has_two_perpendicular_flat_mirrors_facing_the_objects() {
        let scene = mirrors_scene(teapot());
        check_scene(&scene);
        let mirrors: Vec<&ObjectData> = scene
            .objects
            .iter()
            .filter(|o| o.name.starts_with("mirror"))
            .collect();
        assert_eq!(mirrors.len(), 2);
        let fronts: Vec<_> = mirrors.iter().map(|o| front(o)).collect();
        assert!(
            cosine(fronts[0].1, fronts[1].1).abs() < 1e-12,
            "perpendicular"
        );
        for (m, o) in mirrors.iter().zip(&fronts) {
            assert_eq!(m.surfaces.len(), 1);
            assert!(matches!(&m.surfaces[0], SurfaceData::Bezier(p) if p.degree == (1, 1)));
            let mat = &scene.materials[m.material];
            assert_eq!(mat.metallic, 1.0);
            assert!(mat.roughness <= 0.05);
            // Every other object lies in front of the mirror's plane.
            for other in scene
                .objects
                .iter()
                .filter(|x| !x.name.starts_with("mirror"))
            {
                for p in samples(other, 7) {
                    assert!(
                        dot(sub(p, o.0), o.1) > 0.0,
                        "{} behind {}",
                        other.name,
                        m.name
                    );
                }
            }
        }
        let floor = &scene.materials[scene.meshes[0].material];
        assert_eq!(floor.metallic, 1.0);
        assert!(floor.roughness <= 0.1 && (0.3..=0.7).contains(&floor.base_color[0]));
        assert!(scene
            .objects
            .iter()
            .any(|o| o.name == "teapot" && o.surfaces.len() == 32));
        assert_objects_apart(&scene);
    }

    /// Objects that are not mirrors have disjoint (sampled) bounding boxes.
    fn assert_objects_apart(scene: &SceneData) {
        let boxes: Vec<_> = scene
            .objects
            .iter()
            .filter(|o| !o.name.starts_with("mirror"))
            .map(|o| (o.name.clone(), bounds(&samples(o, 9))))
            .collect();
        for (a, (na, ba)) in boxes.iter().enumerate() {
            for (nb, bb) in &boxes[a + 1..] {
                assert!(!boxes_overlap(ba, bb, 0.01), "{na} and {nb} overlap");
            }
        }
    }

    #[test]
    fn gallery_has_14_curved_nurbs_mirrors_behind_the_objects() {
        let scene = gallery_scene(teapot());
        check_scene(&scene);
        let mirrors: Vec<&ObjectData> = scene
            .objects
            .iter()
            .filter(|o| matches!(o.surfaces.as_slice(), [SurfaceData::Nurbs(_)]))
            .collect();
        assert_eq!(mirrors.len(), 14);
        let others: Vec<&ObjectData> = scene
            .objects
            .iter()
            .filter(|o| {
                !o.surfaces
                    .iter()
                    .any(|s| matches!(s, SurfaceData::Nurbs(_)))
            })
            .collect();
        let inner: Vec<[f64; 3]> = others.iter().flat_map(|o| samples(o, 7)).collect();
        let (lo, hi) = bounds(&inner);
        let centre = [
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        ];
        for m in &mirrors {
            let SurfaceData::Nurbs(n) = &m.surfaces[0] else {
                unreachable!()
            };
            assert_eq!(n.degree, (3, 3));
            assert_eq!(n.count, (5, 4));
            assert_eq!(n.knots_u, [0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0]);
            assert!(n.points.iter().any(|q| q[3] != 1.0), "rational");
            assert!(scene.materials[m.material].metallic == 1.0);
            // Faces the objects, and is curved: the centre bulges out of the
            // plane of the corners.
            let (p, nrm) = front(m);
            assert!(cosine(nrm, sub(centre, p)) > 0.5, "{} faces away", m.name);
            let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                .map(|(u, v)| apply(&m.transform, eval_nurbs(n, u, v)));
            let mid = [0, 1, 2].map(|c| corners.iter().map(|q| q[c]).sum::<f64>() / 4.0);
            let bulge = dot(sub(p, mid), nrm) / norm(nrm);
            assert!(bulge > 0.02, "{} is flat ({bulge})", m.name);
        }
        // The whole backdrop is in view.
        let camera = scene.camera.as_ref().unwrap();
        for m in &mirrors {
            assert_in_view(camera, &samples(m, 9));
        }
        // Mirrors do not touch each other or the objects.
        let panel_points: Vec<Vec<[f64; 3]>> = mirrors.iter().map(|m| samples(m, 12)).collect();
        for a in 0..panel_points.len() {
            for b in a + 1..panel_points.len() {
                let closest = panel_points[a]
                    .iter()
                    .flat_map(|p| panel_points[b].iter().map(move |q| distance(*p, *q)))
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    closest > 0.01,
                    "{} and {} touch",
                    mirrors[a].name,
                    mirrors[b].name
                );
            }
            let closest = panel_points[a]
                .iter()
                .flat_map(|p| inner.iter().map(move |q| distance(*p, *q)))
                .fold(f64::INFINITY, f64::min);
            assert!(
                closest > 0.3,
                "{} too close to the objects",
                mirrors[a].name
            );
        }
        let glass = others
            .iter()
            .find(|o| scene.materials[o.material].transmission == 1.0)
            .expect("a glass object");
        assert_eq!(glass.surfaces.len(), 8);
        assert_objects_apart(&scene);
    }

    #[test]
    fn generators_are_deterministic() {
        assert_eq!(rings_scene(), rings_scene());
        assert_eq!(teapot_scene(teapot()), teapot_scene(teapot()));
        assert_eq!(mirrors_scene(teapot()), mirrors_scene(teapot()));
        assert_eq!(gallery_scene(teapot()), gallery_scene(teapot()));
        assert_eq!(torus_patches(1.0, 0.2), torus_patches(1.0, 0.2));
    }
}
