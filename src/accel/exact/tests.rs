//! Unit tests of the exact backend.

use super::*;
use crate::scene::{load_scene, LoadOptions};

fn teapot() -> Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.bpt");
    load_scene(&p, &LoadOptions::default()).unwrap()
}

/// The memory count follows what is held: a mesh's normals only when it
/// has them, and the hybrid's grids, cones, gaps and neighbour lists on top of
/// pure clipping's geometry and BVH.
#[test]
fn memory_counts_what_is_held() {
    let mut scene = teapot();
    let n = 1000;
    scene.meshes.push(TriangleMesh {
        name: "strip".into(),
        positions: (0..n)
            .map(|i| DVec3::new(i as f64, 0.0, (i % 2) as f64))
            .collect(),
        normals: None,
        triangles: (0..n as u32 - 2).map(|i| [i, i + 1, i + 2]).collect(),
        material: 0,
    });
    let clip = ExactOptions {
        method: Method::Clip,
        self_skip: false,
        ..ExactOptions::default()
    };
    let bare = ExactAccel::new(&scene, clip).memory_bytes();
    scene.meshes[0].normals = Some(vec![DVec3::Z; n]);
    let with_normals = ExactAccel::new(&scene, clip).memory_bytes();
    assert_eq!(with_normals - bare, n * 24);
    let hybrid = ExactAccel::new(&scene, ExactOptions::default());
    // Before any ray: the slots, one f64 gap and four optional edge
    // matches per patch.
    let patches = scene.patches.len();
    let slot = std::mem::size_of::<
        std::sync::OnceLock<Box<crate::intersect::obstruction::ObstructionGrid>>,
    >();
    let cone =
        std::mem::size_of::<std::sync::OnceLock<crate::intersect::obstruction::CrossingCone>>();
    let per_patch = slot + cone + 8 + std::mem::size_of::<crate::scene::topology::Neighbours>();
    // And one bit per patch for the plan of which grids rays may use.
    let plan = patches.div_ceil(64) * 8;
    assert_eq!(
        hybrid.memory_bytes() - with_normals,
        patches * per_patch + plan
    );
    assert_eq!(hybrid.memory().grids_built, 0);
    // Then every grid, as built on its own.
    hybrid.build_all_grids();
    let grids: usize = scene
        .patches
        .iter()
        .map(|p| crate::intersect::obstruction::ObstructionGrid::build(&p.patch).memory_bytes())
        .sum();
    assert_eq!(hybrid.memory().grids_built, patches);
    assert_eq!(
        hybrid.memory_bytes() - with_normals,
        grids + patches * per_patch + plan
    );
}
