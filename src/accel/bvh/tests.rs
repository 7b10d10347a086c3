//! Unit tests of the BVH: build, traversal and the parallel build.

use super::*;

use crate::test_rng::Lcg;

fn vec3(rng: &mut Lcg, s: f64) -> DVec3 {
    DVec3::new(rng.next(), rng.next(), rng.next()) * s
}

fn boxes(rng: &mut Lcg, n: usize) -> Vec<Aabb> {
    (0..n)
        .map(|_| {
            let c = vec3(rng, 10.0);
            let h = vec3(rng, 0.8) + DVec3::splat(0.01);
            Aabb::from_points([c - h, c + h])
        })
        .collect()
}

#[test]
fn traversal_visits_exactly_the_boxes_the_ray_enters() {
    let mut rng = Lcg(7);
    for n in [1, 2, 3, 17, 200] {
        let bs = boxes(&mut rng, n);
        let bvh = Bvh::build(&bs, 2, 4.0);
        for _ in 0..300 {
            let o = vec3(&mut rng, 14.0) - DVec3::splat(2.0);
            let mut d = vec3(&mut rng, 2.0) - DVec3::ONE;
            // Axis-parallel rays too: infinities in 1/d.
            if rng.next() < 0.2 {
                d.x = 0.0;
            }
            let ray = Ray::new(o, d);
            let mut seen = vec![];
            bvh.traverse(&ray, f64::INFINITY, |i, _| {
                seen.push(i);
                None
            });
            seen.sort();
            let inv = DVec3::ONE / ray.d;
            let want: Vec<usize> = (0..n)
                .filter(|&i| bs[i].ray_interval(&ray, inv).is_some())
                .collect();
            assert_eq!(seen, want, "n = {n}, ray {ray:?}");
        }
    }
}

#[test]
fn nearest_first_with_shortening_finds_the_nearest_entry() {
    // Each primitive "hits" where the ray enters its box: the closest hit
    // through the BVH must be the brute-force minimum.
    let mut rng = Lcg(11);
    let bs = boxes(&mut rng, 300);
    let bvh = Bvh::build(&bs, 2, 4.0);
    for _ in 0..500 {
        let ray = Ray::new(
            vec3(&mut rng, 14.0) - DVec3::splat(2.0),
            vec3(&mut rng, 2.0) - DVec3::ONE,
        );
        let inv = DVec3::ONE / ray.d;
        let entry = |i: usize| bs[i].ray_interval(&ray, inv).map(|(a, _)| a);
        let got = bvh.traverse(&ray, f64::INFINITY, |i, tmax| {
            entry(i).filter(|&t| t < tmax)
        });
        let want = (0..bs.len())
            .filter_map(entry)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(got, want);
        assert_eq!(bvh.any(&ray, |i| entry(i).is_some()), want.is_finite());
    }
}

/// A fan's leaves hold every primitive any of its rays visits.
#[test]
fn fan_leaves_hold_what_each_ray_visits() {
    let mut rng = Lcg(23);
    for bs in [boxes(&mut rng, 300), boxes(&mut rng, 7)] {
        let bvh = Bvh::build(&bs, 2, 4.0);
        for _ in 0..100 {
            let o = vec3(&mut rng, 14.0) - DVec3::splat(2.0);
            let target = vec3(&mut rng, 10.0);
            let (across, up) = (vec3(&mut rng, 2.0) - DVec3::ONE, DVec3::Y * 0.1);
            let rays: Vec<Ray> = (0..32)
                .map(|k| Ray::new(o, target - o + (k as f64 / 31.0 - 0.5) * across + up))
                .collect();
            let Some(fan) = RayFan::new(&rays) else {
                continue;
            };
            let mut leaves = Vec::new();
            bvh.fan_leaves(&fan, &mut leaves);
            let mut held: Vec<usize> = leaves
                .iter()
                .flat_map(|l| bvh.leaf_prims(l).iter().map(|&i| i as usize))
                .collect();
            held.sort();
            for ray in &rays {
                bvh.traverse(ray, f64::INFINITY, |i, _| {
                    assert!(held.binary_search(&i).is_ok(), "prim {i} of {ray:?}");
                    None
                });
            }
        }
    }
}

/// A tree that keeps one more subtree waiting at every level, deeper
/// than the fan walk's stack: every leaf still comes out, once.
#[test]
fn fan_leaves_survive_a_tree_deeper_than_the_stack() {
    let near = Aabb::from_points([DVec3::ZERO, DVec3::ONE]);
    let far = Aabb::from_points([DVec3::new(5.0, 0.0, 0.0), DVec3::new(6.0, 1.0, 1.0)]);
    let levels = 100u32;
    let leaf = |p: u32| ChildRef { first: p, count: 1 };
    let inner = |n: u32| ChildRef { first: n, count: 0 };
    let mut nodes = Vec::new();
    for k in 0..levels {
        // Node 2k: the chain goes on through the nearer child (or ends
        // in a leaf); node 2k + 1, the farther, holds two leaves.
        let next = if k + 1 < levels {
            inner(2 * k + 2)
        } else {
            leaf(2 * levels)
        };
        nodes.push(PairNode {
            boxes: AabbPair::new(&near, &far),
            child: [next, inner(2 * k + 1)],
        });
        nodes.push(PairNode {
            boxes: AabbPair::new(&far, &far),
            child: [leaf(2 * k), leaf(2 * k + 1)],
        });
    }
    let bvh = Bvh {
        nodes,
        root: Some((inner(0), near.union(far))),
        order: (0..=2 * levels).collect(),
    };
    let o = DVec3::new(-10.0, 0.5, 0.5);
    let rays: Vec<Ray> = (0..8)
        .map(|k| Ray::new(o, DVec3::new(1.0, 0.0, 0.001 * k as f64)))
        .collect();
    let fan = RayFan::new(&rays).expect("a fan");
    let mut leaves = Vec::new();
    bvh.fan_leaves(&fan, &mut leaves);
    let mut prims: Vec<u32> = leaves
        .iter()
        .flat_map(|l| bvh.leaf_prims(l).to_vec())
        .collect();
    prims.sort();
    assert_eq!(prims, (0..=2 * levels).collect::<Vec<_>>());
}

#[test]
fn stack_spills_in_order() {
    let mut st = Stack::new();
    for i in 0..100u32 {
        st.push(ChildRef { first: i, count: 0 }, i as f64);
    }
    for i in (0..100u32).rev() {
        assert_eq!(st.pop().map(|(c, t)| (c.first, t)), Some((i, i as f64)));
    }
    assert!(st.pop().is_none());
}

/// The keyed sort orders as a stable `sort_by` with `total_cmp` does, ties
/// (many here), signed zeros and NaN included.
#[test]
fn sort_along_is_the_stable_total_order() {
    let mut rng = Lcg(7);
    let specials = [
        0.0,
        -0.0,
        f64::NAN,
        -f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1.0,
        -1.0,
    ];
    let centers: Vec<DVec3> = (0..2000)
        .map(|k| {
            let c = |rng: &mut Lcg| {
                if k % 3 == 0 {
                    specials[(rng.next() * specials.len() as f64) as usize % specials.len()]
                } else {
                    (rng.next() * 8.0).floor() - 4.0
                }
            };
            DVec3::new(c(&mut rng), c(&mut rng), c(&mut rng))
        })
        .collect();
    for axis in 0..3 {
        let mut ids: Vec<u32> = (0..centers.len() as u32).rev().collect();
        let mut want = ids.clone();
        want.sort_by(|&a, &b| centers[a as usize][axis].total_cmp(&centers[b as usize][axis]));
        sort_along(&mut ids, &centers, axis);
        assert_eq!(ids, want, "axis {axis}");
    }
}
