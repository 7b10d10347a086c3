//! Obstruction detection (the paper's §3): per patch, a regular grid over
//! flat sub-patches bounded by oriented-slab boxes.
//!
//! Built once per patch: adaptive subdivision into flat sub-patches (in the
//! spirit of Barth and Stürzlinger: split the less flat direction until the
//! slab thickness is a small fraction of the width and the piece's normals
//! stay within a cone), an oriented-slab box per sub-patch (Fig. 3, Eq. 10),
//! and a regular grid over the patch with voxel width ∛(Xlen·Ylen·Zlen / Pnum)
//! (§3.2).
//!
//! At render time a ray segment walks the grid nearest voxel first. Every
//! sub-patch whose slab box the segment enters is clipped, except those the
//! segment is known to cross only at its start (the origin of a secondary
//! ray) or its end (a Newton hit). The paper decides that by Eq. 13, which is
//! a heuristic and fails on real data (see [`CrossingCone`]); here a cone of
//! the net's derivative cross products proves it, for the sub-patch holding
//! the point or, better, for the largest node of the subdivision tree around
//! it, so neighbours of the point are skipped too (and a whole patch when it
//! qualifies); beyond the cones, a node of a polynomial patch proven to bend
//! away from the side the ray runs on is skipped whatever the ray's angle.
//! So a Newton hit is either proven the closest on its patch, or
//! clipping returns the true closest (§3.2); and a secondary ray either
//! provably leaves its own patch or the genuine self-hit is found (§5).
//!
//! Storage is compact (the §3 structure is the exact tracer's main memory):
//! slab normals and ends in `f32` rounded outwards, ends relative to the
//! grid's corner so they keep the patch's own precision, dyadic parameter
//! boxes as bytes, tree nodes of 16 bytes (crossing cones in fixed point),
//! voxel lists of `u16`.
//!
//! One concept per file: `slab` (oriented-slab boxes, Eq. 10–13), `cone`
//! (crossing cones, the rigorous Eq. 13), `convex` (regions that bend away
//! from one side of all their tangent planes), `extreme` (the few
//! generators a cone needs), `coarse` (the coarse slab
//! boxes a walk tests first), `tree` (the subdivision tree), `build` (the
//! adaptive subdivision), `cells` (the voxels), `walk` (the grid walk),
//! `mailbox` and `constants` (every tuning constant, with its measurements).

mod build;
mod cells;
mod coarse;
mod cone;
mod constants;
mod convex;
mod extreme;
mod mailbox;
mod slab;
#[cfg(test)]
mod tests;
mod tree;
mod walk;
mod winding;

pub(crate) use build::{refined_bounds, refined_bounds_and_slab};
pub use cone::CrossingCone;
pub use slab::{PatchSlab, SlabBox};
pub use walk::{GridCounters, Segment, WalkScratch};

use crate::geometry::Aabb;
use cells::Voxels;
use coarse::CoarseSlabs;
use constants::DYADIC;
use slab::StoredSlab;
use tree::TreeNode;

/// A flat piece of a patch: its slab box and parameter box
/// `[u0, u1] × [v0, v1]` in multiples of `1 / DYADIC`.
#[derive(Clone, Copy, Debug)]
struct StoredSub {
    slab: StoredSlab,
    region: [u8; 4],
}

impl StoredSub {
    fn region(&self) -> (f64, f64, f64, f64) {
        let r = self.region.map(|x| x as f64 / DYADIC);
        (r[0], r[1], r[2], r[3])
    }
}

/// The per-patch structure of §3: flat sub-patches with slab boxes in a
/// regular grid, and the tree they came from.
#[derive(Clone, Debug)]
pub struct ObstructionGrid {
    subs: Vec<StoredSub>,
    tree: Vec<TreeNode>,
    bounds: Aabb,
    /// The slab box of the whole patch: with `bounds`, the first test of
    /// every walk.
    root_slab: StoredSlab,
    /// The slab boxes of the subdivision tree's nodes at depth
    /// [`COARSE_DEPTH`](constants::COARSE_DEPTH) (or of shallower leaves), with the sub-patches each
    /// holds: together they hold the surface far more tightly than the root
    /// slab, and cut the segment a walk must step through.
    coarse: CoarseSlabs,
    /// The regular grid over `bounds` listing the pieces.
    voxels: Voxels,
}

impl ObstructionGrid {
    /// Number of flat sub-patches.
    pub fn sub_patch_count(&self) -> usize {
        self.subs.len()
    }

    /// Box of the patch's surface (of its refined nets).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Voxels of the grid.
    pub fn voxel_count(&self) -> usize {
        self.voxels.count()
    }

    /// Bytes held.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.subs.len() * std::mem::size_of::<StoredSub>()
            + self.tree.len() * std::mem::size_of::<TreeNode>()
            + self.voxels.memory_bytes()
    }
}
