//! Building a grid (§3.2): adaptive subdivision of the patch into flat
//! pieces (in the spirit of Barth and Stürzlinger: split the less flat
//! direction until the slab is thin against its width and the crossing cone
//! narrow), the subdivision tree that records it, and the refined nets whose
//! points bound each piece's surface.

use super::cells::Voxels;
use super::coarse::CoarseSlabs;
use super::cone::{ConeScratch, CrossingCone, StoredCone};
use super::constants::{COARSE_DEPTH, DYADIC, FLATNESS, MAX_CONE_SINE, MAX_SPLIT_DEPTH, REFINE};
use super::slab::StoredSlab;
use super::tree::{TreeNode, LEAF, SPLIT_U, SPLIT_V};
use super::{ObstructionGrid, SlabBox, StoredSub};
use crate::geometry::Aabb;
use crate::surface::{restrict_strided, RationalBezierPatch};
use glam::{DVec3, DVec4};

impl ObstructionGrid {
    /// Subdivide `patch` into flat pieces and grid them.
    pub fn build(patch: &RationalBezierPatch) -> Self {
        let mut pieces = Vec::new();
        let mut tree = Vec::new();
        let mut coarse = Vec::new();
        let full = DYADIC as u8;
        let mut out = TreeOut {
            pieces: &mut pieces,
            tree: &mut tree,
            coarse: &mut coarse,
            refined: Vec::new(),
            strip: Vec::new(),
            piece: Vec::new(),
            cone: ConeScratch::default(),
        };
        build_tree(patch, (0, full, 0, full), 0, 0, &mut out);
        let bounds = pieces.iter().fold(Aabb::EMPTY, |a, p| a.union(p.aabb));
        let coarse = CoarseSlabs::new(&coarse, bounds.min);
        let subs: Vec<StoredSub> = pieces
            .iter()
            .map(|p| StoredSub {
                slab: StoredSlab::new(&p.slab, bounds.min),
                region: p.region,
            })
            .collect();
        let boxes: Vec<Aabb> = pieces.iter().map(|p| p.aabb).collect();
        ObstructionGrid {
            root_slab: StoredSlab::new(&SlabBox::of_patch(patch), bounds.min),
            coarse,
            subs,
            tree,
            voxels: Voxels::new(&bounds, &boxes),
            bounds,
        }
    }
}

/// A flat piece while the grid is built.
struct Piece {
    slab: SlabBox,
    /// Box of its surface (of the refined nets' points), for the voxels.
    aabb: Aabb,
    region: [u8; 4],
}

/// Build the subtree over parameter box `bx` (multiples of `1 / DYADIC`),
/// `du` and `dv` splits deep; returns its node index.
fn build_tree(
    p: &RationalBezierPatch,
    bx: (u8, u8, u8, u8),
    du: u32,
    dv: u32,
    out: &mut TreeOut,
) -> u16 {
    let me = out.tree.len();
    let f = |x: u8| x as f64 / DYADIC;
    let sub = p.sub_patch(f(bx.0), f(bx.1), f(bx.2), f(bx.3));
    // Scratch buffers shared by the whole build (no allocation per node).
    let mut refined = std::mem::take(&mut out.refined);
    refined.clear();
    refined_points_into(&sub, &mut refined, &mut out.strip, &mut out.piece);
    let slab = SlabBox::of_patch_with(&sub, &refined);
    let aabb = refined_aabb(&refined, sub.degree());
    out.refined = refined;
    let cone = CrossingCone::of_patch_with(&sub, &mut out.cone);
    let first = out.pieces.len() as u16;
    out.tree.push(TreeNode {
        cone: StoredCone::new(&cone),
        right: 0,
        first,
        end: 0,
        split: LEAF,
    });
    let flat = slab.thickness() <= FLATNESS * slab.width() && cone.sin_half <= MAX_CONE_SINE;
    let (n, m) = sub.degree();
    let c = |i, j| sub.euclidean_point(i, j);
    let len_u = (c(n, 0) - c(0, 0)).length() + (c(n, m) - c(0, m)).length();
    let len_v = (c(0, m) - c(0, 0)).length() + (c(n, m) - c(n, 0)).length();
    let can_u = du < MAX_SPLIT_DEPTH;
    let can_v = dv < MAX_SPLIT_DEPTH;
    let leaf = flat || !(can_u || can_v);
    let depth = du + dv;
    if depth == COARSE_DEPTH || (leaf && depth < COARSE_DEPTH) {
        // Its pieces are the next ones; their range is closed below.
        out.coarse.push((slab, first, first));
    }
    let coarse_slot = out.coarse.len().wrapping_sub(1);
    if leaf {
        out.pieces.push(Piece {
            slab,
            aabb,
            region: [bx.0, bx.1, bx.2, bx.3],
        });
        let end = out.pieces.len() as u16;
        out.tree[me].end = end;
        if depth <= COARSE_DEPTH {
            out.coarse[coarse_slot].2 = end;
        }
        return me as u16;
    }
    // Split the less flat direction: the one whose rows of control points
    // bend further from their chords. Splitting the longer one instead would
    // keep halving a straight direction while a curved one stays thick (a
    // torus tube). Twist alone (a saddle) bends no row: split the longer.
    let (dev_u, dev_v) = row_deviations(&sub);
    let bent = dev_u.max(dev_v) > 0.25 * slab.thickness();
    let prefer_u = if bent { dev_u >= dev_v } else { len_u >= len_v };
    let split_u = can_u && (prefer_u || !can_v);
    let right = if split_u {
        let mid = (bx.0 + bx.1) / 2;
        build_tree(p, (bx.0, mid, bx.2, bx.3), du + 1, dv, out);
        build_tree(p, (mid, bx.1, bx.2, bx.3), du + 1, dv, out)
    } else {
        let mid = (bx.2 + bx.3) / 2;
        build_tree(p, (bx.0, bx.1, bx.2, mid), du, dv + 1, out);
        build_tree(p, (bx.0, bx.1, mid, bx.3), du, dv + 1, out)
    };
    let end = out.pieces.len() as u16;
    let node = &mut out.tree[me];
    node.right = right;
    node.split = if split_u { SPLIT_U } else { SPLIT_V };
    node.end = end;
    if depth == COARSE_DEPTH {
        out.coarse[coarse_slot].2 = end;
    }
    me as u16
}

/// What [`build_tree`] appends to: pieces, tree nodes and coarse slabs;
/// and the buffers it reuses from node to node.
struct TreeOut<'a> {
    pieces: &'a mut Vec<Piece>,
    tree: &'a mut Vec<TreeNode>,
    coarse: &'a mut Vec<(SlabBox, u16, u16)>,
    refined: Vec<DVec3>,
    strip: Vec<DVec4>,
    piece: Vec<DVec4>,
    cone: ConeScratch,
}

/// Euclidean control points of the `REFINE × REFINE` sub-nets of `p`, the
/// same numbers `p.sub_patch` gives (restricted in u, then in v), appended
/// to `out`; the surface lies in the union of their hulls.
pub(super) fn refined_points(p: &RationalBezierPatch, out: &mut Vec<DVec3>) {
    refined_points_into(p, out, &mut Vec::new(), &mut Vec::new());
}

/// [`refined_points`] with working buffers from the caller.
fn refined_points_into(
    p: &RationalBezierPatch,
    out: &mut Vec<DVec3>,
    strip: &mut Vec<DVec4>,
    piece: &mut Vec<DVec4>,
) {
    let (n, m) = p.degree();
    let w = n + 1;
    let k = REFINE as f64;
    let src = p.homogeneous_points();
    out.reserve(REFINE * REFINE * src.len());
    for a in 0..REFINE {
        let (u0, u1) = (a as f64 / k, (a + 1) as f64 / k);
        strip.clear();
        strip.extend_from_slice(src);
        for j in 0..=m {
            restrict_strided(strip, j * w, 1, n, u0, u1);
        }
        for b in 0..REFINE {
            let (v0, v1) = (b as f64 / k, (b + 1) as f64 / k);
            piece.clear();
            piece.extend_from_slice(strip);
            for i in 0..=n {
                restrict_strided(piece, i, w, m, v0, v1);
            }
            out.extend(piece.iter().map(|h| h.truncate() / h.w));
        }
    }
}

/// The box of the surface of `p` from its `REFINE × REFINE` refined nets:
/// about 16 times tighter than the net's own box (the BVH uses it too).
pub(crate) fn refined_bounds(p: &RationalBezierPatch) -> Aabb {
    let mut refined = Vec::new();
    refined_points(p, &mut refined);
    refined_aabb(&refined, p.degree())
}

/// The box of a piece's surface from its refined nets' points, widened by
/// the rounding of the splits and the division (a few ulps per de Casteljau
/// level).
fn refined_aabb(refined: &[DVec3], (n, m): (usize, usize)) -> Aabb {
    let b = Aabb::from_points(refined.iter().copied());
    let pad = DVec3::splat(4.0 * (n + m + 2) as f64 * f64::EPSILON * b.max_abs());
    Aabb {
        min: b.min - pad,
        max: b.max + pad,
    }
}

/// How far the rows of a net bend from their chords: the largest distance of
/// a control point from the line through its row's end points, for rows along
/// `u` and along `v`.
fn row_deviations(p: &RationalBezierPatch) -> (f64, f64) {
    let (n, m) = p.degree();
    let c = |i, j| p.euclidean_point(i, j);
    let off_chord = |a: DVec3, b: DVec3, x: DVec3| {
        let ab = b - a;
        let l2 = ab.length_squared();
        let ax = x - a;
        if l2 > 0.0 {
            (ax - ab * (ax.dot(ab) / l2)).length()
        } else {
            ax.length()
        }
    };
    let mut du: f64 = 0.0;
    for j in 0..=m {
        for i in 1..n {
            du = du.max(off_chord(c(0, j), c(n, j), c(i, j)));
        }
    }
    let mut dv: f64 = 0.0;
    for i in 0..=n {
        for j in 1..m {
            dv = dv.max(off_chord(c(i, 0), c(i, m), c(i, j)));
        }
    }
    (du, dv)
}
