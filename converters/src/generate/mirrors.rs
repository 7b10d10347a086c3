//! The mirrors scene (the paper's Fig. 10, [`mirrors_scene`]): a teapot and
//! rings between two perpendicular flat mirrors, on a dimly reflecting floor.

use super::pieces::{
    bezier_object, ceramic, copper, floor, gold, point_light, silver, teapot_transform,
};
use super::quadrics::flat_patch;
use super::rings::Ring;
use glam::DMat4;
use patchtrace_model::{CameraData, MaterialData, PatchData, SceneData};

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
