//! What the exact backend holds, part by part.

/// The bytes an [`ExactAccel`](super::ExactAccel) holds, part by part, and what its grids hold.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemoryReport {
    /// The Bézier pieces (control points and bookkeeping).
    pub patches: usize,
    /// Plain triangle meshes (with each triangle's edges, as the tests read
    /// them).
    pub meshes: usize,
    /// The BVHs (of the scene's own geometry, of each instanced object, and
    /// over the placements) and their primitive lists.
    pub bvh: usize,
    /// The placements of instanced objects (their affine maps both ways).
    pub instances: usize,
    /// The hybrid's obstruction grids built so far, their slots, and the
    /// per-patch gaps, edge matches and slab boxes.
    pub grids: usize,
    /// Bézier pieces stored (an instanced object's once).
    pub patch_count: usize,
    /// Bézier pieces placed in the world (an instanced object's once per
    /// placement).
    pub placed_patch_count: usize,
    /// Grids built so far.
    pub grids_built: usize,
    /// Flat sub-patches in those grids.
    pub pieces: usize,
    /// Voxels in those grids.
    pub voxels: usize,
}

impl MemoryReport {
    /// All of it.
    pub fn total(&self) -> usize {
        self.patches + self.meshes + self.bvh + self.grids + self.instances
    }

    /// Bytes per stored Bézier piece of everything but the plain meshes (0
    /// for a scene without patches).
    pub fn per_patch(&self) -> f64 {
        self.exact_bytes() as f64 / self.patch_count.max(1) as f64
    }

    /// Bytes per placed Bézier piece (per patch of the world, instanced
    /// objects counted once per placement) of everything but the plain
    /// meshes.
    pub fn per_placed_patch(&self) -> f64 {
        self.exact_bytes() as f64 / self.placed_patch_count.max(1) as f64
    }

    fn exact_bytes(&self) -> usize {
        self.patches + self.bvh + self.grids + self.instances
    }
}
