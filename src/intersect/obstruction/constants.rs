//! The tuning constants of the obstruction grids, with what each trades and
//! the measurements behind its value.

/// Safety factor of [`SlabBox::single_crossing`](super::SlabBox::single_crossing), Eq. 13 as published: a flat
/// Bézier piece whose net fits a slab of thickness h over width w usually has
/// slopes of a few h/w (a cubic bump peaks at about 2.6 h/w). Not used by the
/// grid, which relies on [`CrossingCone`](super::CrossingCone).
pub(super) const SLOPE_SAFETY: f64 = 4.0;

/// A sub-patch is flat when its slab is this thin relative to its width...
pub(super) const FLATNESS: f64 = 0.2;

/// ... and the sine of its crossing cone's half-angle (about 17.5°) is at
/// most this, so rays steeper than that to the surface pass the
/// single-crossing test. Together they trade memory against clipping work.
/// Measured by instructions per primary ray at 0.45 / 0.3 / 0.2: teapot 269M
/// / 229M / 214M for grids of 0.16 / 0.33 / 0.58 MB; rings 234M / 226M /
/// 226M for 0.63 / 1.31 / 3.55 MB.
pub(super) const MAX_CONE_SINE: f64 = 0.3;

/// Slab ends are measured on the nets of a `REFINE × REFINE` split (even:
/// a child's refined nets are halves of its parent's). Measured by
/// instructions per 192×192 frame of primary rays (callgrind, paper setup):
/// teapot 122.5M / 123.6M and rings 129.2M / 129.3M at 4 / 2, for a grid
/// build twice as fast at 2.
pub(super) const REFINE: usize = 2;
const _: () = assert!(REFINE % 2 == 0, "REFINE must be even");

/// Never split a patch into more than `2^MAX_SPLIT_DEPTH` sub-patches per
/// direction (parameter boxes are then multiples of 1/64, stored as bytes).
pub(super) const MAX_SPLIT_DEPTH: u32 = 6;

/// Parameter boxes are stored as multiples of `1 / DYADIC`.
pub(super) const DYADIC: f64 = (1u32 << MAX_SPLIT_DEPTH) as f64;

/// Voxel width relative to the paper's ∛(X·Y·Z / Pnum). Finer voxels list
/// fewer pieces a ray passes by; measured in instructions per 192×192 frame
/// of primary rays (callgrind, paper setup) at 1 / 0.8 / 0.63: rings 161M /
/// 156M / 153M for grids of 1.15 / 1.21 / 1.30 MB, teapot 144M / 140M / 139M
/// for 0.28 / 0.30 / 0.32 MB. 0.8 keeps the rings' exact memory well under
/// 1/50 of Embree's at the 1e-5 tessellation.
pub(super) const VOXEL_SCALE: f64 = 0.8;

/// Newton's iteration cap on a flat piece: from the centre of a piece the
/// ray enters, a root is a few steps away or Newton is lost.
pub(super) const NEWTON_ON_PIECE_ITERATIONS: u32 = 6;

/// Depth in the subdivision tree of the nodes whose slab boxes cut each
/// walk's segment first (up to 2^depth of them).
pub(super) const COARSE_DEPTH: u32 = 2;

/// Roots of a piece closer than this, relative to the patch's size along the
/// ray, count as one root: a piece whose surface lies in a slab this thin
/// (up to a factor for the ray's slope) is crossed once, whatever its
/// weights (see the build's planar rule). The clipper's own singular-case
/// tolerance is the same 1e-12 of a patch.
pub(super) const SAME_ROOT: f64 = 1e-12;
