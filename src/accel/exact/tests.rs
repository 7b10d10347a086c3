//! Unit tests of the exact backend.

use super::*;
use crate::scene::{load_scene, LoadOptions};

fn teapot() -> Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.bpt");
    load_scene(&p, &LoadOptions::default()).unwrap()
}

/// The hybrid for `scene` with no grid allowed (every patch clipped or
/// settled whole), and pure clipping without the §5 skip: the reference.
fn gridless_and_plain(scene: &Scene) -> (ExactAccel, ExactAccel) {
    let hybrid = ExactAccel::new(scene, ExactOptions::default());
    hybrid.world.plan_grids(|_| false);
    let plain = ExactAccel::new(
        scene,
        ExactOptions {
            method: Method::Clip,
            self_skip: false,
            ..ExactOptions::default()
        },
    );
    (hybrid, plain)
}

/// The memory count follows what is held: a mesh's normals only when it
/// has them, and the hybrid's grids, cones, gaps, slab boxes and neighbour
/// lists on top of pure clipping's geometry and BVH.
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
        texcoords: None,
        tangents: None,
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
    let slab = std::mem::size_of::<crate::intersect::obstruction::PatchSlab>();
    let per_patch =
        slot + cone + 8 + slab + std::mem::size_of::<crate::scene::topology::Neighbours>();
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

/// Rays leaving a patch that has no grid: where the whole patch's crossing
/// cone proves one crossing (a flat patch), the self-test is skipped; where
/// it cannot (a U-shaped patch, whose inside rays meet the other wall), the
/// patch is clipped. Either way the answer is clipping's.
#[test]
fn the_whole_patch_cone_skips_only_self_tests_clipping_agrees_with() {
    use crate::surface::RationalBezierPatch;
    let flat = RationalBezierPatch::from_points(
        1,
        1,
        &[
            DVec3::new(3.0, 0.0, 0.0),
            DVec3::new(5.0, 0.0, 0.0),
            DVec3::new(3.0, 1.0, 0.2),
            DVec3::new(5.0, 1.0, 0.0),
        ],
    )
    .unwrap();
    let u_row = [(-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0), (1.0, 1.0)];
    let u_pts: Vec<DVec3> = [0.0, 1.0]
        .iter()
        .flat_map(|&y| u_row.iter().map(move |&(x, z)| DVec3::new(x, y, z)))
        .collect();
    let trough = RationalBezierPatch::from_points(3, 1, &u_pts).unwrap();
    let scene = Scene::from_patches(vec![flat, trough]);
    // No grids at all: the cone is the only self-skip left.
    let (with_skip, plain) = gridless_and_plain(&scene);
    let mut rng = crate::test_rng::Lcg(11);
    let mut ctx = TraceContext::default();
    let (mut tests, mut skipped, mut differ, mut self_hits) = (0usize, 0u64, 0usize, 0usize);
    for (k, sp) in scene.patches.iter().enumerate() {
        for _ in 0..400 {
            let (u, v) = (0.05 + 0.9 * rng.next(), 0.05 + 0.9 * rng.next());
            let p = sp.patch.eval(u, v);
            let Some(n) = sp.patch.normal(u, v).try_normalize() else {
                continue;
            };
            // A direction off the surface, on either side.
            let side = if rng.next() < 0.5 { n } else { -n };
            let w = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
            let d = (side + w).normalize();
            if d.dot(side) < 0.2 {
                continue;
            }
            let origin = Hit {
                t: 0.0,
                prim: Prim::Patch(k as u32),
                u,
                v,
            };
            let ray = Ray::with_range(p + 1e-9 * side, d, 0.0, f64::INFINITY);
            let before = ctx.stats.self_avoided;
            let a = with_skip.occluded_from(&ray, &origin, &mut ctx);
            skipped += ctx.stats.self_avoided - before;
            let b = plain.occluded_from(&ray, &origin, &mut ctx);
            self_hits += (k == 1 && b) as usize;
            tests += 1;
            differ += (a != b) as usize;
        }
    }
    assert!(skipped > 100, "the cone proved only {skipped} crossings");
    assert!(
        self_hits > 20,
        "only {self_hits} rays meet the trough again"
    );
    assert_eq!(differ, 0, "{differ} of {tests} differ");
}

/// Shadow rays through patches without a grid: Newton from the patch's
/// centre settles many blocked ones, and every answer is pure clipping's.
#[test]
fn gridless_shadow_rays_match_clipping() {
    let scene = teapot();
    let (hybrid, plain) = gridless_and_plain(&scene);
    let mut rng = crate::test_rng::Lcg(5);
    let (mut a_ctx, mut b_ctx) = (TraceContext::default(), TraceContext::default());
    let (mut blocked, mut differ) = (0usize, 0usize);
    let n = scene.patches.len();
    for _ in 0..3000 {
        // From a point off the teapot towards a point of one of its
        // patches, stopping short of it or running past it.
        let sp = &scene.patches[(rng.next() * n as f64) as usize % n];
        let target = sp.patch.eval(rng.next(), rng.next());
        let from = DVec3::new(rng.next() - 0.5, rng.next(), rng.next() - 0.5) * 8.0;
        let reach = if rng.next() < 0.5 { 0.9 } else { 1.5 };
        let ray = Ray::with_range(from, target - from, 0.0, reach);
        let a = hybrid.occluded(&ray, &mut a_ctx);
        let b = plain.occluded(&ray, &mut b_ctx);
        blocked += b as usize;
        differ += (a != b) as usize;
    }
    assert_eq!(differ, 0, "{differ} answers differ from clipping's");
    assert!(blocked > 500, "only {blocked} rays blocked");
    let settled = a_ctx.stats.newton_blocked;
    assert!(settled > 200, "Newton settled only {settled} blocked rays");
    assert!(a_ctx.stats.clip.calls + settled <= b_ctx.stats.clip.calls);
}
