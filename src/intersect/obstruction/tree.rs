//! The subdivision tree of a grid's flat pieces: its nodes (a crossing cone
//! each) and the queries that descend it to a parameter point.

use super::cone::StoredCone;
use super::convex::{BENDS_FROM_AXIS, BENDS_TO_AXIS};
use super::ObstructionGrid;
use crate::surface::RationalBezierPatch;
use glam::DVec3;

/// What a tree node does with its parameter box.
pub(super) const LEAF: u8 = 0;
pub(super) const SPLIT_U: u8 = 1;
pub(super) const SPLIT_V: u8 = 2;

/// Node of the subdivision tree (preorder: the left child follows its
/// parent). Its leaves are the sub-patches `first..end`; its cone bounds the
/// cross products of its whole region, so a ray the cone admits crosses the
/// region at most once.
#[derive(Clone, Copy, Debug)]
pub(super) struct TreeNode {
    pub(super) cone: StoredCone,
    pub(super) right: u16,
    pub(super) first: u16,
    pub(super) end: u16,
    pub(super) split: u8,
    /// Which way the node's region provably bends
    /// ([`convex::BENDS_FROM_AXIS`](super::convex::BENDS_FROM_AXIS) or
    /// [`BENDS_TO_AXIS`](super::convex::BENDS_TO_AXIS) of its cone's axis,
    /// neither when not proven), and [`PLANAR_CONE`] when its cone is the
    /// build's stand-in for a piece too thin to be crossed twice.
    pub(super) flags: u8,
}

/// A node's cone is the stand-in the build gives a piece whose surface lies
/// in a slab too thin to be crossed twice (roots that close count as one),
/// not a bound on its normals: it proves one root, not an injective
/// projection along the ray.
pub(super) const PLANAR_CONE: u8 = 4;

impl ObstructionGrid {
    /// The sub-patch holding patch parameters `(u, v)`.
    pub fn locate(&self, u: f64, v: f64) -> usize {
        self.leaf(u, v).first as usize
    }

    /// The leaf holding patch parameters `(u, v)`.
    #[inline]
    pub(super) fn leaf(&self, u: f64, v: f64) -> &TreeNode {
        let leaf = |nd: &TreeNode| (nd.split == LEAF).then_some(());
        let (n, ()) = self
            .first_on_path(u, v, leaf)
            .expect("a path ends at a leaf");
        &self.tree[n]
    }

    /// The first node, from the root down to the leaf holding `(u, v)`, for
    /// which `found` gives an answer: its index and that answer.
    #[inline]
    fn first_on_path<R>(
        &self,
        u: f64,
        v: f64,
        mut found: impl FnMut(&TreeNode) -> Option<R>,
    ) -> Option<(usize, R)> {
        let (mut n, mut bx) = (0usize, (0.0, 1.0, 0.0, 1.0));
        loop {
            let nd = &self.tree[n];
            if let Some(r) = found(nd) {
                return Some((n, r));
            }
            if nd.split == LEAF {
                return None;
            }
            n = self.child(n, &mut bx, u, v);
        }
    }

    /// The child of node `n` (box `bx`, updated) holding `(u, v)`.
    #[inline]
    pub(super) fn child(&self, n: usize, bx: &mut (f64, f64, f64, f64), u: f64, v: f64) -> usize {
        let nd = self.tree[n];
        if nd.split == SPLIT_U {
            let mid = 0.5 * (bx.0 + bx.1);
            if u < mid {
                bx.1 = mid;
                n + 1
            } else {
                bx.0 = mid;
                nd.right as usize
            }
        } else {
            let mid = 0.5 * (bx.2 + bx.3);
            if v < mid {
                bx.3 = mid;
                n + 1
            } else {
                bx.2 = mid;
                nd.right as usize
            }
        }
    }

    /// The sub-patches `first..end` of the largest tree node around `(u, v)`
    /// that a ray along `d` provably crosses at most once, if any: a ray
    /// through the patch point at `(u, v)` meets none of them anywhere else.
    pub fn single_crossing_range(&self, u: f64, v: f64, d: DVec3) -> Option<(usize, usize)> {
        let admits = |nd: &TreeNode| nd.cone.single_crossing(d).then_some(());
        let (n, ()) = self.first_on_path(u, v, admits)?;
        Some((self.tree[n].first as usize, self.tree[n].end as usize))
    }

    /// The sub-patches `first..end` of the largest tree node around `(u, v)`
    /// that a ray along `d` through the patch point at `(u, v)` provably
    /// meets nowhere else: its cone admits `d` (a single crossing), or the
    /// node bends away from the side of the surface the ray runs on there
    /// ([`convex`](super::convex)), leaving the point or, with `arriving`,
    /// arriving at it. The range, and whether the node's bending proved it
    /// (its cone did not).
    pub(super) fn skip_range(
        &self,
        patch: &RationalBezierPatch,
        u: f64,
        v: f64,
        d: DVec3,
        arriving: bool,
    ) -> Option<(usize, usize, bool)> {
        // The sign of n·d at the point (normals P_u × P_v), when first
        // needed: +1 when the ray runs on the normal's side, −1 on the
        // other, 0 when it runs too close to the tangent plane to tell.
        let mut side: Option<i8> = None;
        let mut side_of = || {
            *side.get_or_insert_with(|| {
                let (_, pu, pv) = patch.first_derivatives(u, v);
                let nd = pu.cross(pv).dot(d);
                let s = if arriving { -nd } else { nd };
                let scale = pu.length() * pv.length() * d.length();
                if !(nd.abs() > 1e-9 * scale) {
                    0
                } else if s > 0.0 {
                    1
                } else {
                    -1
                }
            })
        };
        let proven = |nd: &TreeNode| {
            if nd.cone.single_crossing(d) {
                return Some(false);
            }
            let bends_away = match nd.flags & (BENDS_FROM_AXIS | BENDS_TO_AXIS) {
                BENDS_FROM_AXIS => side_of() == 1,
                BENDS_TO_AXIS => side_of() == -1,
                _ => false,
            };
            bends_away.then_some(true)
        };
        let (n, by_bending) = self.first_on_path(u, v, proven)?;
        let nd = &self.tree[n];
        Some((nd.first as usize, nd.end as usize, by_bending))
    }
}
