//! The extreme rays of a pointed set of vectors: the few of them whose
//! positive combinations reach all the others.
//!
//! A crossing cone bounds every cross product `A × B` of a u generator `A`
//! and a v generator `B`; since `×` is bilinear, products of positive
//! combinations are positive combinations of products, so only the extreme
//! rays of each generator set matter. A rational net of degree (4, 4) has
//! 250 generators per direction (62,500 products) but about ten extreme rays.

use glam::{DVec2, DVec3};

/// Least cosine between a generator and the set's mean direction for which
/// the set is reduced: beyond it the central projection below loses
/// precision (or the set is not pointed), and every generator is kept.
const MIN_COS: f64 = 0.05;

/// Sets this small are kept whole: a bicubic net's 12 generators, a
/// biquadratic torus piece's 9; reducing them saves little, and the mean of
/// all their products centres a cone better than the mean of the extreme
/// ones (measured: teapot shadow rays avoided their own patch 83.6% of the
/// time with whole sets, 79.7% with reduced ones).
const KEEP_BELOW: usize = 17;

/// Working buffers of [`keep_extreme_rays`].
#[derive(Default)]
pub(super) struct ExtremeScratch {
    projected: Vec<(DVec2, DVec3)>,
    chain: Vec<usize>,
}

/// Reduces `g` (non-zero vectors) to the extreme rays of its positive hull,
/// in place, when the set lies within a cone of half-angle below
/// `acos(MIN_COS)` about its mean direction; otherwise leaves it whole.
///
/// Centrally projected onto the plane one unit along the mean direction `a`,
/// a vector `g` becomes the point `g / (g·a)`; a positive combination of
/// vectors projects into the convex hull of their points. So the vectors at
/// the hull's vertices generate the same cone, and the others (inside the
/// hull, or on its edges) are dropped.
pub(super) fn keep_extreme_rays(g: &mut Vec<DVec3>, scratch: &mut ExtremeScratch) {
    if g.len() < KEEP_BELOW {
        return;
    }
    // Mean direction of the unit vectors.
    let Some(a) = g
        .iter()
        .map(|v| *v / v.length())
        .sum::<DVec3>()
        .try_normalize()
    else {
        return;
    };
    let (e1, e2) = a.any_orthonormal_pair();
    // Central projection; give up when a vector leans too far from `a`.
    let pts = &mut scratch.projected;
    pts.clear();
    for v in g.iter() {
        let c = v.dot(a);
        if !(c > MIN_COS * v.length()) {
            return;
        }
        pts.push((DVec2::new(v.dot(e1) / c, v.dot(e2) / c), *v));
    }
    pts.sort_unstable_by(|p, q| p.0.x.total_cmp(&q.0.x).then(p.0.y.total_cmp(&q.0.y)));
    // Andrew's monotone chain: the lower hull left to right, then the upper
    // hull right to left; a point making no left turn is not a vertex.
    let turn = |o: DVec2, p: DVec2, q: DVec2| (p - o).perp_dot(q - o);
    let chain = &mut scratch.chain;
    chain.clear();
    for pass in 0..2 {
        let start = chain.len();
        for k in 0..pts.len() {
            let k = if pass == 0 { k } else { pts.len() - 1 - k };
            while chain.len() >= start + 2
                && turn(
                    pts[chain[chain.len() - 2]].0,
                    pts[chain[chain.len() - 1]].0,
                    pts[k].0,
                ) <= 0.0
            {
                chain.pop();
            }
            chain.push(k);
        }
        // The last point of each half starts the other.
        chain.pop();
    }
    g.clear();
    g.extend(chain.iter().map(|&k| pts[k].1));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Lcg;

    /// Every dropped vector is a positive combination of the kept ones: it
    /// lies in the cone of some three of them (found by brute force over
    /// triples, solving the 3×3 system), or of two when the kept set is
    /// flat.
    #[test]
    fn dropped_vectors_are_positive_combinations_of_kept_ones() {
        let mut rng = Lcg(7);
        let mut range = move |lo: f64, hi: f64| lo + (hi - lo) * rng.next();
        let mut scratch = ExtremeScratch::default();
        let mut reduced = 0;
        for case in 0..200 {
            let axis = DVec3::new(range(-1.0, 1.0), range(-1.0, 1.0), range(-1.0, 1.0))
                .normalize_or(DVec3::Z);
            let spread = range(0.01, 1.2);
            let all: Vec<DVec3> = (0..KEEP_BELOW + range(0.0, 60.0) as usize)
                .map(|_| {
                    let off = DVec3::new(range(-1.0, 1.0), range(-1.0, 1.0), range(-1.0, 1.0));
                    (axis + off * spread) * range(0.1, 10.0)
                })
                .collect();
            let mut kept = all.clone();
            keep_extreme_rays(&mut kept, &mut scratch);
            assert!(kept.len() <= all.len());
            reduced += usize::from(kept.len() < all.len());
            for v in &all {
                assert!(
                    in_positive_hull(*v, &kept),
                    "case {case}: {v} outside the cone of the {} kept of {}",
                    kept.len(),
                    all.len()
                );
            }
        }
        assert!(reduced > 100, "only {reduced} of 200 sets were reduced");
    }

    /// A set that is not pointed is kept whole.
    #[test]
    fn a_set_spanning_opposite_directions_is_kept_whole() {
        let mut g = vec![
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            DVec3::Z,
            -DVec3::Y,
            DVec3::new(1.0, 1.0, 1.0),
        ];
        let before = g.clone();
        keep_extreme_rays(&mut g, &mut ExtremeScratch::default());
        assert_eq!(g, before);
    }

    /// Whether `v` is a non-negative combination of some three (or two) of
    /// `gens`, to a relative rounding slack.
    fn in_positive_hull(v: DVec3, gens: &[DVec3]) -> bool {
        if gens
            .iter()
            .any(|g| g.cross(v).length() <= 1e-12 * g.length() * v.length() && g.dot(v) > 0.0)
        {
            return true;
        }
        let slack = -1e-9;
        for i in 0..gens.len() {
            for j in i + 1..gens.len() {
                // Two generators: v in their plane, both coefficients >= 0.
                let n = gens[i].cross(gens[j]);
                if n.dot(v).abs() <= 1e-12 * n.length() * v.length() {
                    let a = v.cross(gens[j]).dot(n) / n.length_squared();
                    let b = gens[i].cross(v).dot(n) / n.length_squared();
                    if a >= slack && b >= slack {
                        return true;
                    }
                }
                for k in j + 1..gens.len() {
                    let m = glam::DMat3::from_cols(gens[i], gens[j], gens[k]);
                    let det = m.determinant();
                    if det.abs() <= 1e-14 * gens[i].length() * gens[j].length() * gens[k].length() {
                        continue;
                    }
                    let c = m.inverse() * v;
                    let scale =
                        v.length() / (gens[i].length().min(gens[j].length()).min(gens[k].length()));
                    if c.min_element() >= slack * scale {
                        return true;
                    }
                }
            }
        }
        false
    }
}
