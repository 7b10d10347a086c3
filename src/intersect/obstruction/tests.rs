//! Unit tests of the stored forms: slab boxes, coarse slabs and cones.

use super::coarse::COARSE_LANES;
use super::cone::StoredCone;
use super::slab::{slab_interval, StoredSlab};
use super::*;
use crate::geometry::{BoxRay, Ray};
use crate::intersect::{ClipScratch, Query};
use crate::scene::{load_scene, LoadOptions};
use crate::surface::RationalBezierPatch;
use crate::test_rng::Lcg;
use glam::DVec3;
use std::path::Path;

fn patches(scene: &str) -> Vec<RationalBezierPatch> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(scene);
    let s = load_scene(&path, &LoadOptions::default()).unwrap();
    s.patches.into_iter().map(|p| p.patch).collect()
}

/// Every surface point of a sub-patch lies in its stored (f32) slab box
/// and in the patch's:
/// a ray through the point, in any direction, spends the point's `t`
/// inside the box; and the walk from the grid finds the sub-patch's root
/// for such a ray.
#[test]
fn stored_slab_boxes_hold_their_surface() {
    let mut rng = Lcg(3);
    for name in ["teapot.gltf", "rings.gltf"] {
        let ps = patches(name);
        for p in ps.iter().step_by(if name == "rings.gltf" { 9 } else { 1 }) {
            let grid = ObstructionGrid::build(p);
            let o_ref = grid.bounds.min;
            // The coarse slabs' pieces run in order and cover them all.
            let mut next = 0;
            for (_, first, end) in (0..grid.coarse.count).map(|l| grid.coarse.lane(l)) {
                assert!(
                    first as usize == next && end > first,
                    "{name}: coarse ranges"
                );
                next = end as usize;
            }
            assert_eq!(next, grid.subs.len(), "{name}: coarse ranges end early");
            assert!(grid.coarse.count <= COARSE_LANES);
            for (i, sub) in grid.subs.iter().enumerate() {
                let (u0, u1, v0, v1) = sub.region();
                for _ in 0..6 {
                    let u = u0 + (u1 - u0) * rng.next();
                    let v = v0 + (v1 - v0) * rng.next();
                    let x = p.eval(u, v);
                    let d = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
                    let o = x - 3.0 * grid.bounds.diagonal() * d;
                    // The point is at t = 3 · diagonal.
                    let t = 3.0 * grid.bounds.diagonal();
                    let hit = sub.slab.ray_interval(o - o_ref, d, 0.0, f64::INFINITY);
                    let (a, b) = hit.unwrap_or_else(|| {
                        panic!("{name}: ray through sub-patch {i} at ({u}, {v}) misses its box")
                    });
                    let slack = 1e-9 * t;
                    assert!(
                        a <= t + slack && t - slack <= b,
                        "{name}: sub {i}: t {t} not in [{a}, {b}]"
                    );
                    // And in the whole patch's slab box.
                    let (a, b) = grid
                        .root_slab
                        .ray_interval(o - o_ref, d, 0.0, f64::INFINITY)
                        .expect("a surface point outside the patch's slab box");
                    assert!(
                        a <= t + slack && t - slack <= b,
                        "{name}: root box: t {t} not in [{a}, {b}]"
                    );
                    // And in the coarse slab box over it.
                    let (slab, ..) = (0..grid.coarse.count)
                        .map(|l| grid.coarse.lane(l))
                        .find(|c| (c.1 as usize..c.2 as usize).contains(&i))
                        .expect("a sub-patch under no coarse slab");
                    let (a, b) = slab
                        .ray_interval(o - o_ref, d, 0.0, f64::INFINITY)
                        .expect("a surface point outside its coarse slab box");
                    assert!(
                        a <= t + slack && t - slack <= b,
                        "{name}: coarse box: t {t} not in [{a}, {b}]"
                    );
                    // The lanes' span holds every lane's interval.
                    let (sa, sb) = grid
                        .coarse
                        .span(o - o_ref, d, 0.0, f64::INFINITY, 0, 0)
                        .expect("the coarse span misses a lane's interval");
                    assert!(sa <= a && b <= sb, "{name}: span [{sa}, {sb}] ⊉ [{a}, {b}]");
                    // Same arithmetic as the reference slab routine.
                    let n = sub
                        .slab
                        .n
                        .map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64));
                    let (lo, hi) = (sub.slab.lo.map(f64::from), sub.slab.hi.map(f64::from));
                    assert_eq!(
                        hit,
                        slab_interval(&n, &lo, &hi, o - o_ref, d, 0.0, f64::INFINITY)
                    );
                    // The walk finds a root no farther than the point.
                    let ray = Ray::new(o, d);
                    let end = t * (1.0 + 1e-7);
                    let seg = Segment {
                        patch: p,
                        ray: &ray,
                        br: &BoxRay::new(&ray),
                        t0: 0.0,
                        t1: end,
                        own: None,
                        own_ends: false,
                        tolerance: 1e-10,
                        trim: None,
                        query: Query::Closest,
                    };
                    let found = grid.closest_on_segment(
                        &seg,
                        &mut WalkScratch {
                            clip: &mut ClipScratch::default(),
                            clip_stats: &mut Default::default(),
                            counters: &mut GridCounters::default(),
                        },
                    );
                    assert!(
                        found.is_some_and(|h| h.t <= end),
                        "{name}: the walk missed sub-patch {i}'s point at ({u}, {v})"
                    );
                }
            }
        }
    }
}

/// The stored slab test agrees with the reference [`slab_interval`] on
/// rays parallel to faces (zero direction components against axis
/// normals) as well as on general ones: it accepts whatever the reference
/// accepts, with an interval holding the reference's, and it rejects a
/// ray that passes outside a pair of faces it runs parallel to.
#[test]
fn stored_slab_test_matches_the_reference_on_parallel_rays() {
    let mut rng = Lcg(11);
    let axes = [[1.0f32, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let (mut parallel_rejects, mut accepts) = (0, 0);
    for _ in 0..20_000 {
        let lo = [0; 3].map(|_| (rng.next() * 4.0).floor() as f32);
        let hi = lo.map(|l| l + 1.0 + (rng.next() * 2.0).floor() as f32);
        let slab = StoredSlab { n: axes, lo, hi };
        // Origins on a coarse lattice, so some lie exactly in a face's
        // plane; directions with components zeroed at random.
        let o = DVec3::from([0; 3].map(|_| (rng.next() * 12.0).floor() * 0.5 - 1.0));
        let d = DVec3::from([0; 3].map(|_| {
            if rng.next() < 0.4 {
                0.0
            } else {
                rng.next() - 0.5
            }
        }));
        if d == DVec3::ZERO {
            continue;
        }
        let n = axes.map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64));
        let (lo64, hi64) = (lo.map(f64::from), hi.map(f64::from));
        let reference = slab_interval(&n, &lo64, &hi64, o, d, 0.0, 1e3);
        let stored = slab.ray_interval(o, d, 0.0, 1e3);
        match (reference, stored) {
            (Some((a, b)), Some((sa, sb))) => {
                accepts += 1;
                assert!(
                    sa <= a && b <= sb,
                    "{o} {d}: [{sa}, {sb}] misses [{a}, {b}]"
                );
            }
            (Some(r), None) => panic!("{o} {d}: reference {r:?}, stored rejects"),
            (None, _) => {
                // Outside a pair of faces the ray runs parallel to:
                // rejected by the stored test too.
                let outside = (0..3).any(|k| d[k] == 0.0 && (o[k] < lo64[k] || o[k] > hi64[k]));
                if outside {
                    parallel_rejects += 1;
                    assert_eq!(stored, None, "{o} {d}: parallel and outside, accepted");
                }
            }
        }
    }
    assert!(
        accepts > 500 && parallel_rejects > 500,
        "{accepts} {parallel_rejects}"
    );
}

/// The 8-byte cone never admits a direction the true cone rejects, and
/// admits nearly all it accepts with some room.
#[test]
fn stored_cones_are_conservative() {
    let mut rng = Lcg(5);
    let unit = |rng: &mut Lcg| {
        DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalize()
    };
    let (mut admitted, mut clear) = (0, 0);
    for _ in 0..20_000 {
        let cone = CrossingCone {
            axis: unit(&mut rng),
            sin_half: [0.0, 1e-3, 0.1, 0.3, 0.9, 0.99999, 1.5, 2.0][(rng.next() * 8.0) as usize],
        };
        let stored = StoredCone::new(&cone);
        let d = unit(&mut rng) * (0.01 + 100.0 * rng.next());
        let truth = cone.axis.dot(d).abs() - cone.sin_half * d.length();
        if stored.single_crossing(d) {
            admitted += 1;
            assert!(truth > 0.0, "{cone:?} admits {d} (margin {truth})");
        } else if truth > 1e-3 * d.length() {
            clear += 1;
        }
    }
    assert!(admitted > 1000, "admitted only {admitted}");
    // Rejected despite a clear margin: quantisation must cost < 1e-3 rad.
    assert_eq!(clear, 0, "{clear} directions rejected with a clear margin");
}

/// A flat rational patch is flat whatever its weights: the weights change
/// the parametrisation, not the surface, so a bilinear square with one
/// weight of 2 (or 1.01) needs no more flat pieces than the unweighted one,
/// and a ray through it, in any direction off its plane, crosses it once.
#[test]
fn weighted_flat_patches_are_as_flat_as_unweighted_ones() {
    let square = |w: f64| {
        RationalBezierPatch::from_euclidean(
            1,
            1,
            &[
                [0.0, 0.0, 0.0, w],
                [1.0, 0.0, 0.0, 1.0],
                [0.0, 1.0, 0.0, 1.0],
                [1.0, 1.0, 0.0, 1.0],
            ],
        )
        .unwrap()
    };
    let plain = ObstructionGrid::build(&square(1.0));
    assert_eq!(plain.sub_patch_count(), 1);
    for w in [1.01, 2.0, 50.0, 0.02] {
        let g = ObstructionGrid::build(&square(w));
        assert_eq!(g.sub_patch_count(), plain.sub_patch_count(), "weight {w}");
        // The whole patch is proven single-crossing for steep and shallow
        // rays alike (not for rays in its plane).
        for d in [
            DVec3::Z,
            DVec3::new(1.0, 2.0, 0.05),
            DVec3::new(-3.0, 0.1, -0.2),
        ] {
            assert_eq!(
                g.single_crossing_range(0.3, 0.6, d),
                Some((0, 1)),
                "weight {w}, direction {d}"
            );
        }
        assert_eq!(g.single_crossing_range(0.3, 0.6, DVec3::X), None);
    }
    // A bent patch is not flat, weights or not: the rule measures the
    // surface.
    let bent = RationalBezierPatch::from_euclidean(
        1,
        1,
        &[
            [0.0, 0.0, 0.0, 2.0],
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
            [1.0, 1.0, 0.5, 1.0],
        ],
    )
    .unwrap();
    assert!(ObstructionGrid::build(&bent).sub_patch_count() > 1);
}

/// A crossing cone holds the true cross product `∂P/∂u × ∂P/∂v` at sampled
/// points of random rational patches of every degree up to (4, 4), with
/// weights spanning 1e-2..1e2 (the nets whose generator sets are reduced to
/// their extreme rays), and of their sub-patches.
#[test]
fn crossing_cones_hold_sampled_surface_normals() {
    let mut rng = Lcg(11);
    let mut admitted = 0;
    for case in 0..300 {
        let (n, m) = (
            1 + (rng.next() * 4.0) as usize,
            1 + (rng.next() * 4.0) as usize,
        );
        let pts: Vec<[f64; 4]> = (0..(n + 1) * (m + 1))
            .map(|q| {
                let (i, j) = (q % (n + 1), q / (n + 1));
                [
                    i as f64 / n as f64 + 0.2 * (rng.next() - 0.5),
                    j as f64 / m as f64 + 0.2 * (rng.next() - 0.5),
                    0.3 * (rng.next() - 0.5),
                    10f64.powf(4.0 * rng.next() - 2.0),
                ]
            })
            .collect();
        let whole = RationalBezierPatch::from_euclidean(n, m, &pts).unwrap();
        let (u0, v0) = (0.8 * rng.next(), 0.8 * rng.next());
        let w = 0.2 * rng.next() + 1e-3;
        for p in [whole.clone(), whole.sub_patch(u0, u0 + w, v0, v0 + w)] {
            let cone = CrossingCone::of_patch(&p);
            if cone.sin_half >= 1.0 {
                continue;
            }
            admitted += 1;
            let cos_half = (1.0 - cone.sin_half * cone.sin_half).sqrt();
            for k in 0..64 {
                let (u, v) = ((k % 8) as f64 / 7.0, (k / 8) as f64 / 7.0);
                let (_, pu, pv) = p.first_derivatives(u, v);
                let Some(c) = pu.cross(pv).try_normalize() else {
                    continue;
                };
                assert!(
                    c.dot(cone.axis) >= cos_half - 1e-9,
                    "case {case}: normal {c} at ({u}, {v}) outside {cone:?} ({})",
                    c.dot(cone.axis)
                );
            }
        }
    }
    assert!(admitted > 100, "only {admitted} cones admit any direction");
}

/// A biquadratic net of the graph `z = f(x, y)` over `[−½, ½]²` for `f =
/// a·x² + b·y²` (exact: x², over `[−½, ½]`, has Bernstein coefficients ¼,
/// −¼, ¼), normals `P_u × P_v` pointing to `+z`.
fn quadric_patch(a: f64, b: f64) -> RationalBezierPatch {
    let c = [0.25, -0.25, 0.25];
    let pts: Vec<[f64; 4]> = (0..3)
        .flat_map(|j| {
            (0..3).map(move |i| {
                [
                    i as f64 / 2.0 - 0.5,
                    j as f64 / 2.0 - 0.5,
                    a * c[i] + b * c[j],
                    1.0,
                ]
            })
        })
        .collect();
    RationalBezierPatch::from_euclidean(2, 2, &pts).unwrap()
}

/// The bending proof on shapes whose answer is known: a cap (`z = −x² −
/// y²`) bends away from its normals' side, a bowl towards it, a saddle and
/// a cylinder neither; a rational net gets no proof.
#[test]
fn caps_and_bowls_bend_saddles_and_cylinders_do_not() {
    use super::build::Net;
    use super::cone::{ConeScratch, CrossingCone};
    use super::convex::{bending, BENDS_FROM_AXIS, BENDS_TO_AXIS};
    let bends = |p: &RationalBezierPatch| {
        let net = Net::of(p);
        bending(
            &net,
            &CrossingCone::of_net(&net, &mut ConeScratch::default()),
            p.is_polynomial(),
        )
    };
    assert_eq!(bends(&quadric_patch(-1.0, -1.0)), BENDS_FROM_AXIS);
    assert_eq!(bends(&quadric_patch(1.0, 0.5)), BENDS_TO_AXIS);
    assert_eq!(bends(&quadric_patch(1.0, -1.0)), 0);
    assert_eq!(bends(&quadric_patch(-1.0, 0.0)), 0);
    // The teapot's body is convex in places: its grids prove some nodes.
    let bent = |n: &super::tree::TreeNode| n.flags & (BENDS_FROM_AXIS | BENDS_TO_AXIS) != 0;
    let teapot = patches("teapot.bpt");
    let proven = teapot
        .iter()
        .filter(|p| ObstructionGrid::build(p).tree.iter().any(bent))
        .count();
    assert!(proven >= 8, "{proven} teapot patches with a convex node");
    // A rational net shaped like a cylinder bends one way only: no proof.
    let mut pts: Vec<[f64; 4]> = (0..9)
        .map(|k| {
            [
                (k % 3) as f64 / 2.0,
                (k / 3) as f64 / 2.0,
                -0.1 * ((k % 3) as f64 - 1.0).powi(2),
                1.0,
            ]
        })
        .collect();
    pts[4][3] = 2.0;
    let rational = RationalBezierPatch::from_euclidean(2, 2, &pts).unwrap();
    assert!(!rational.is_polynomial());
    assert_eq!(bends(&rational), 0);
    assert!(ObstructionGrid::build(&rational)
        .tree
        .iter()
        .all(|n| !bent(n)));
}

/// The bending proof on rational nets, against the surface itself: on
/// pieces of the rings' tori (outer halves convex, inner halves saddles),
/// every piece proven to bend away from a side lies, at sampled pairs of
/// points `x`, `y`, on that side of the tangent plane at `x` (`n·(P(y) −
/// P(x))` evaluated directly, `n = P_u × P_v` at `x`); and the proof is not
/// vacuous: it holds for many pieces and fails for the saddles.
#[test]
fn rational_bending_holds_at_sampled_points() {
    use super::build::Net;
    use super::cone::{ConeScratch, CrossingCone};
    use super::convex::{bending, BENDS_FROM_AXIS, BENDS_TO_AXIS};
    let mut rng = Lcg(23);
    let (mut proven, mut tried, mut checked) = (0, 0, 0);
    for p in patches("rings.gltf").iter().step_by(5) {
        assert!(!p.is_polynomial());
        let size = p.bounds().diagonal();
        for k in 0..64 {
            let (i, j) = ((k % 8) as f64 / 8.0, (k / 8) as f64 / 8.0);
            let piece = p.sub_patch(i, i + 0.125, j, j + 0.125);
            let net = Net::of(&piece);
            let cone = CrossingCone::of_net(&net, &mut ConeScratch::default());
            let flags = bending(&net, &cone, false);
            tried += 1;
            let sign = match flags {
                BENDS_FROM_AXIS => -1.0,
                BENDS_TO_AXIS => 1.0,
                0 => continue,
                f => panic!("both ways at once: {f}"),
            };
            proven += 1;
            for _ in 0..40 {
                let (xu, xv) = (rng.next(), rng.next());
                let (x, pu, pv) = piece.first_derivatives(xu, xv);
                let n = pu.cross(pv).normalize();
                // P_u × P_v is in the cone: it points to the axis' side.
                assert!(n.dot(cone.axis) > 0.0);
                let y = piece.eval(rng.next(), rng.next());
                let h = n.dot(y - x);
                assert!(
                    sign * h >= -1e-12 * size,
                    "piece {i} {j}: height {h} on the wrong side (flags {flags})"
                );
                checked += 1;
            }
        }
    }
    assert!(
        proven * 4 >= tried && proven * 10 <= tried * 9,
        "{proven} of {tried} pieces proven"
    );
    assert!(checked > 0);
}

/// The bending proof on rational nets with a twist and weights that do not
/// separate: random biquadratic caps and saddles `z = −0.3(x² + y²) + t·xy`
/// over a sheared grid (so `n·P_uv` is not zero; saddles for `|t| > 0.6`)
/// with random positive weights. The oracle is the surface: every
/// net proven to bend lies, at sampled pairs, on the proven side of the
/// tangent plane at the first point; a tenth or more are proven (36 of
/// 200 when written; dropping the twist bound from the proof fails it).
#[test]
fn twisted_rational_caps_bend_where_proven() {
    use super::build::Net;
    use super::cone::{ConeScratch, CrossingCone};
    use super::convex::{bending, BENDS_FROM_AXIS, BENDS_TO_AXIS};
    let mut rng = Lcg(41);
    let (mut proven, mut tried) = (0, 0);
    for _ in 0..200 {
        let (shear, twist) = (rng.next() - 0.5, 1.6 * rng.next() - 0.8);
        let pts: Vec<[f64; 4]> = (0..9)
            .map(|k| {
                let (i, j) = ((k % 3) as f64 / 2.0 - 0.5, (k / 3) as f64 / 2.0 - 0.5);
                let x = i + shear * j;
                let z = -0.3 * (x * x + j * j) + twist * x * j + 0.01 * (rng.next() - 0.5);
                [x, j, z, 0.99 + 0.02 * rng.next()]
            })
            .collect();
        let patch = RationalBezierPatch::from_euclidean(2, 2, &pts).unwrap();
        let net = Net::of(&patch);
        let cone = CrossingCone::of_net(&net, &mut ConeScratch::default());
        tried += 1;
        let sign = match bending(&net, &cone, false) {
            BENDS_FROM_AXIS => -1.0,
            BENDS_TO_AXIS => 1.0,
            _ => continue,
        };
        proven += 1;
        for _ in 0..100 {
            let (x, pu, pv) = patch.first_derivatives(rng.next(), rng.next());
            let n = pu.cross(pv).normalize();
            let h = n.dot(patch.eval(rng.next(), rng.next()) - x);
            assert!(
                sign * h >= -1e-12,
                "height {h} on the wrong side (twist {twist})"
            );
        }
    }
    assert!(proven * 10 >= tried, "{proven} of {tried} caps proven");
}

/// The boundary winding proves misses only. On the pieces of the teapot's
/// patches and of the rings' tori (rational), with directions each piece's
/// cone admits: a ray through a point of the piece never gets winding 0, and
/// every ray through a point elsewhere on the patch that gets it is a miss by
/// Bézier clipping of the piece along the whole line. Most of the latter get
/// it (the test is not vacuous).
#[test]
fn boundary_winding_proves_only_true_misses() {
    use super::tree::PLANAR_CONE;
    use super::winding::FramedNet;
    use crate::intersect::{clip_patch_region, ClipStats, RayFrame};
    let mut rng = Lcg(11);
    let (mut through, mut beside, mut missed) = (0, 0, 0);
    let mut scratch = ClipScratch::default();
    for name in ["teapot.gltf", "rings.gltf"] {
        let ps = patches(name);
        for p in ps.iter().step_by(if name == "rings.gltf" { 9 } else { 1 }) {
            let grid = ObstructionGrid::build(p);
            let far = 10.0 * grid.bounds.diagonal();
            for sub in &grid.subs {
                let region = sub.region();
                let (u0, u1, v0, v1) = region;
                let leaf = grid.leaf(0.5 * (u0 + u1), 0.5 * (v0 + v1));
                let d = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
                if leaf.flags & PLANAR_CONE != 0 || !leaf.cone.single_crossing(d) {
                    continue;
                }
                let winding = |x: DVec3| {
                    let ray = Ray::new(x - far * d, d);
                    (FramedNet::new(p, &RayFrame::new(&ray)), ray)
                };
                // Through the piece.
                let (u, v) = (u0 + (u1 - u0) * rng.next(), v0 + (v1 - v0) * rng.next());
                let (framed, _) = winding(p.eval(u, v));
                let w = framed
                    .expect("bicubic and biquadratic nets")
                    .boundary_winding(region);
                assert_ne!(
                    w,
                    Some(0),
                    "{name}: a ray through ({u}, {v}) proven to miss {region:?}"
                );
                through += 1;
                // Through another point of the patch.
                let (u, v) = (rng.next(), rng.next());
                if (u0..=u1).contains(&u) && (v0..=v1).contains(&v) {
                    continue;
                }
                let (framed, ray) = winding(p.eval(u, v));
                beside += 1;
                if framed.unwrap().boundary_winding(region) == Some(0) {
                    missed += 1;
                    let hit = clip_patch_region(
                        p,
                        region,
                        &ray,
                        1e-9,
                        Query::Any,
                        &mut scratch,
                        &mut ClipStats::default(),
                    );
                    assert!(
                        hit.is_none(),
                        "{name}: {region:?} proven missed, clipping hits it at {hit:?}"
                    );
                }
            }
        }
    }
    assert!(through > 500, "{through} rays through pieces");
    assert!(
        missed * 10 > beside * 8,
        "{missed} of {beside} rays beside pieces proven to miss"
    );
}

/// A patch's stored slab box never culls a ray that meets the patch: rays
/// through sampled surface points (from either side, in any direction) are
/// kept, also for copies of the patch far from the origin; rays through
/// the patch's box that the slab culls are misses by clipping, and they are
/// many.
#[test]
fn patch_slabs_cull_only_misses() {
    use crate::intersect::{clip_patch, ClipStats};
    let mut rng = Lcg(41);
    let (mut culled, mut through_box) = (0, 0);
    let mut scratch = ClipScratch::default();
    let mut stats = ClipStats::default();
    for name in ["teapot.gltf", "rings.gltf"] {
        for p in patches(name).iter().step_by(3) {
            for shift in [DVec3::ZERO, DVec3::new(3.0e6, -1.0e6, 2.0e5)] {
                let q = p
                    .transformed(&glam::DMat4::from_translation(shift))
                    .expect("a translated patch");
                let slab = SlabBox::of_patch(&q);
                let stored = PatchSlab::new(&q, &slab);
                let b = q.bounds();
                let size = b.diagonal();
                for _ in 0..30 {
                    let d = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
                    let x = q.eval(rng.next(), rng.next());
                    let ray = Ray::new(x - 3.0 * size * d / d.length(), d);
                    assert!(
                        !stored.misses(&q, &ray, ray.tmin, ray.tmax),
                        "{name}: culled a ray through the surface point {x}"
                    );
                    // A ray through a point of the patch's box.
                    let y =
                        b.min + (b.max - b.min) * DVec3::new(rng.next(), rng.next(), rng.next());
                    let ray = Ray::new(y - 3.0 * size * d / d.length(), d);
                    through_box += 1;
                    if stored.misses(&q, &ray, ray.tmin, ray.tmax) {
                        culled += 1;
                        let hit = clip_patch(&q, &ray, 1e-9, Query::Any, &mut scratch, &mut stats);
                        assert!(
                            hit.is_none(),
                            "{name}: culled, but clipping hits at {hit:?}"
                        );
                    }
                }
            }
        }
    }
    assert!(culled * 4 > through_box, "culled {culled} of {through_box}");
}
