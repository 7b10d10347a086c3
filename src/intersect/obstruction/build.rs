//! Building a grid (§3.2): adaptive subdivision of the patch into flat
//! pieces (in the spirit of Barth and Stürzlinger: split the less flat
//! direction until the slab is thin against its width and the crossing cone
//! narrow), the subdivision tree that records it, and the refined nets whose
//! points bound each piece's surface.
//!
//! The build descends the tree by halving: a child's control net is half of
//! its parent's (one de Casteljau split at ½ per row), and so are its
//! `REFINE × REFINE` refined nets, each half of a parent's refined net. No
//! node is restricted from the whole patch again.

use super::cells::Voxels;
use super::coarse::CoarseSlabs;
use super::cone::{ConeScratch, CrossingCone, StoredCone};
use super::constants::{
    COARSE_DEPTH, DYADIC, FLATNESS, MAX_CONE_SINE, MAX_SPLIT_DEPTH, REFINE, SAME_ROOT,
};
use super::convex::bending;
use super::slab::{PatchSlab, StoredSlab};
use super::tree::{TreeNode, LEAF, PLANAR_CONE, SPLIT_U, SPLIT_V};
use super::{ObstructionGrid, SlabBox, StoredSub};
use crate::geometry::Aabb;
use crate::surface::{restrict_strided, RationalBezierPatch};
use crate::trim::{RectClass, TrimTest};
use glam::{DVec3, DVec4};
use std::cell::RefCell;

impl ObstructionGrid {
    /// Subdivide `patch` into flat pieces and grid them.
    pub fn build(patch: &RationalBezierPatch) -> Self {
        Self::build_trimmed(patch, None)
    }

    /// [`ObstructionGrid::build`] for a patch of a trimmed surface (`trim`,
    /// the patch's view of the trim): pieces wholly trimmed away are left
    /// out of the voxels, so no walk tests or clips them.
    pub fn build_trimmed(patch: &RationalBezierPatch, trim: Option<TrimTest>) -> Self {
        SCRATCH.with(|s| build_with(patch, trim, &mut s.borrow_mut()))
    }
}

thread_local! {
    /// The build's working buffers, kept from one grid to the next.
    static SCRATCH: RefCell<BuildScratch> = RefCell::new(BuildScratch::default());
}

/// Working buffers of a build.
#[derive(Default)]
struct BuildScratch {
    /// Per tree level, the node's control net (`k` points).
    nets: Vec<DVec4>,
    /// Per tree level, the node's `REFINE²` refined nets (`REFINE² · k`
    /// points, net `(a, b)` at `(b · REFINE + a) · k`).
    refined: Vec<DVec4>,
    /// The current node's refined points, Euclidean.
    points: Vec<DVec3>,
    cone: ConeScratch,
    pieces: Vec<Piece>,
    tree: Vec<TreeNode>,
    coarse: Vec<(SlabBox, u16, u16)>,
    /// The root node's slab box.
    root_slab: Option<SlabBox>,
}

fn build_with(
    patch: &RationalBezierPatch,
    trim: Option<TrimTest>,
    s: &mut BuildScratch,
) -> ObstructionGrid {
    let (n, m) = patch.degree();
    let k = (n + 1) * (m + 1);
    let levels = 2 * MAX_SPLIT_DEPTH as usize + 1;
    s.nets.resize(levels * k, DVec4::ZERO);
    s.refined.resize(levels * REFINE * REFINE * k, DVec4::ZERO);
    s.pieces.clear();
    s.tree.clear();
    s.coarse.clear();
    s.root_slab = None;
    // The root: the patch's own net and its refined nets.
    s.nets[..k].copy_from_slice(patch.homogeneous_points());
    refine_net(
        patch.homogeneous_points(),
        n,
        m,
        &mut s.refined[..REFINE * REFINE * k],
    );
    let mut b = Builder {
        n,
        m,
        k,
        same_root: SAME_ROOT * patch.bounds().diagonal(),
        polynomial: patch.is_polynomial(),
        s,
    };
    let full = DYADIC as u8;
    b.node(0, (0, full, 0, full), 0, 0);
    let s = b.s;
    let bounds = s.pieces.iter().fold(Aabb::EMPTY, |a, p| a.union(p.aabb));
    let coarse = CoarseSlabs::new(&s.coarse, bounds.min);
    let subs: Vec<StoredSub> = s
        .pieces
        .iter()
        .map(|p| StoredSub {
            slab: StoredSlab::new(&p.slab, bounds.min),
            region: p.region,
        })
        .collect();
    let boxes: Vec<Aabb> = s.pieces.iter().map(|p| p.aabb).collect();
    // Pieces the trim cuts away whole go in no voxel.
    let kept: Vec<bool> = match trim {
        None => Vec::new(),
        Some(t) => s
            .pieces
            .iter()
            .map(|p| {
                let r = p.region.map(|x| x as f64 / DYADIC);
                t.classify(r[0], r[1], r[2], r[3]) != RectClass::Out
            })
            .collect(),
    };
    let root_slab = s.root_slab.unwrap_or_else(|| SlabBox::of_patch(patch));
    ObstructionGrid {
        root_slab: StoredSlab::new(&root_slab, bounds.min),
        coarse,
        subs,
        tree: s.tree.clone(),
        voxels: Voxels::new(&bounds, &boxes, &kept),
        bounds,
    }
}

/// A flat piece while the grid is built.
struct Piece {
    slab: SlabBox,
    /// Box of its surface (of the refined nets' points), for the voxels.
    aabb: Aabb,
    region: [u8; 4],
}

/// A control net: homogeneous points, `u` fastest, of degrees `(n, m)`.
#[derive(Clone, Copy)]
pub(super) struct Net<'a> {
    pub pts: &'a [DVec4],
    pub n: usize,
    pub m: usize,
}

impl Net<'_> {
    /// The net of a patch.
    pub(super) fn of(p: &RationalBezierPatch) -> Net<'_> {
        let (n, m) = p.degree();
        Net {
            pts: p.homogeneous_points(),
            n,
            m,
        }
    }

    /// Homogeneous control point `(i, j)`.
    #[inline]
    pub(super) fn at(&self, i: usize, j: usize) -> DVec4 {
        self.pts[j * (self.n + 1) + i]
    }

    /// Euclidean control point `(i, j)`.
    #[inline]
    pub(super) fn euclid(&self, i: usize, j: usize) -> DVec3 {
        let h = self.at(i, j);
        h.truncate() / h.w
    }

    /// The largest absolute Euclidean coordinate of the net.
    pub(super) fn max_abs(&self) -> f64 {
        self.pts
            .iter()
            .map(|h| (h.truncate() / h.w).abs().max_element())
            .fold(0.0, f64::max)
    }
}

/// The subdivision in progress: the patch's shape and the buffers.
struct Builder<'a> {
    n: usize,
    m: usize,
    /// Points per net.
    k: usize,
    /// Roots closer than this (world units along the ray) are one root
    /// (see [`SAME_ROOT`]).
    same_root: f64,
    /// Whether the patch is polynomial (its convexity proof needs no
    /// weights).
    polynomial: bool,
    s: &'a mut BuildScratch,
}

impl Builder<'_> {
    /// Build the subtree of the node at tree level `level` (its nets are in
    /// that level's slots) over parameter box `bx` (multiples of
    /// `1 / DYADIC`), `du` and `dv` splits deep; returns its node index.
    fn node(&mut self, level: usize, bx: (u8, u8, u8, u8), du: u32, dv: u32) -> u16 {
        let (n, m, k) = (self.n, self.m, self.k);
        let me = self.s.tree.len();
        let rk = REFINE * REFINE * k;
        let net = Net {
            pts: &self.s.nets[level * k..(level + 1) * k],
            n,
            m,
        };
        // The refined points, Euclidean: the surface lies in their hulls.
        let refined = &self.s.refined[level * rk..(level + 1) * rk];
        self.s.points.clear();
        self.s
            .points
            .extend(refined.iter().map(|h| h.truncate() / h.w));
        let slab = SlabBox::of_net(&net, &self.s.points);
        let aabb = refined_aabb(&self.s.points, (n, m));
        let mut cone = CrossingCone::of_net(&net, &mut self.s.cone);
        // Convexity needs the cone of the true normals (below, a planar
        // piece's cone may stand in for it).
        let mut flags = bending(&net, &cone, self.polynomial);
        // Beyond the generator bound: a piece whose surface lies in a slab
        // so thin that a ray at sine s to it spends less than `same_root`
        // inside meets it at one root, up to roots that count as the same.
        // This measures the surface, not the weights' effect on a bound: a
        // flat rational patch is flat whatever its weights.
        let planar = 2.0 * slab.thickness() / self.same_root;
        if planar < cone.sin_half {
            cone = CrossingCone {
                axis: slab.n[0],
                sin_half: planar,
            };
            flags |= PLANAR_CONE;
        }
        let first = self.s.pieces.len() as u16;
        self.s.tree.push(TreeNode {
            cone: StoredCone::new(&cone),
            right: 0,
            first,
            end: 0,
            split: LEAF,
            flags,
        });
        let flat = slab.thickness() <= FLATNESS * slab.width() && cone.sin_half <= MAX_CONE_SINE;
        let c = |i, j| net.euclid(i, j);
        let len_u = (c(n, 0) - c(0, 0)).length() + (c(n, m) - c(0, m)).length();
        let len_v = (c(0, m) - c(0, 0)).length() + (c(n, m) - c(n, 0)).length();
        let can_u = du < MAX_SPLIT_DEPTH;
        let can_v = dv < MAX_SPLIT_DEPTH;
        let leaf = flat || !(can_u || can_v);
        let depth = du + dv;
        if level == 0 {
            self.s.root_slab = Some(slab);
        }
        if depth == COARSE_DEPTH || (leaf && depth < COARSE_DEPTH) {
            // Its pieces are the next ones; their range is closed below.
            self.s.coarse.push((slab, first, first));
        }
        let coarse_slot = self.s.coarse.len().wrapping_sub(1);
        if leaf {
            self.s.pieces.push(Piece {
                slab,
                aabb,
                region: [bx.0, bx.1, bx.2, bx.3],
            });
            let end = self.s.pieces.len() as u16;
            self.s.tree[me].end = end;
            if depth <= COARSE_DEPTH {
                self.s.coarse[coarse_slot].2 = end;
            }
            return me as u16;
        }
        // Split the less flat direction: the one whose rows of control points
        // bend further from their chords. Splitting the longer one instead would
        // keep halving a straight direction while a curved one stays thick (a
        // torus tube). Twist alone (a saddle) bends no row: split the longer.
        let (dev_u, dev_v) = row_deviations(&net);
        let bent = dev_u.max(dev_v) > 0.25 * slab.thickness();
        let prefer_u = if bent { dev_u >= dev_v } else { len_u >= len_v };
        let split_u = can_u && (prefer_u || !can_v);
        let mut right = 0;
        for half in [Half::Low, Half::High] {
            self.halve(level, split_u, half);
            right = if split_u {
                let mid = (bx.0 + bx.1) / 2;
                let (a, b) = if half == Half::Low {
                    (bx.0, mid)
                } else {
                    (mid, bx.1)
                };
                self.node(level + 1, (a, b, bx.2, bx.3), du + 1, dv)
            } else {
                let mid = (bx.2 + bx.3) / 2;
                let (a, b) = if half == Half::Low {
                    (bx.2, mid)
                } else {
                    (mid, bx.3)
                };
                self.node(level + 1, (bx.0, bx.1, a, b), du, dv + 1)
            };
        }
        let end = self.s.pieces.len() as u16;
        let node = &mut self.s.tree[me];
        node.right = right;
        node.split = if split_u { SPLIT_U } else { SPLIT_V };
        node.end = end;
        if depth == COARSE_DEPTH {
            self.s.coarse[coarse_slot].2 = end;
        }
        me as u16
    }

    /// Fill level `level + 1` with one half of the node at `level` (in `u`
    /// or `v`): its net and its refined nets.
    fn halve(&mut self, level: usize, in_u: bool, half: Half) {
        let (n, m, k) = (self.n, self.m, self.k);
        let rk = REFINE * REFINE * k;
        let (nets_lo, nets_hi) = self.s.nets.split_at_mut((level + 1) * k);
        halve_net(&nets_lo[level * k..], n, m, in_u, half, &mut nets_hi[..k]);
        // Refined net (a, b) of the half comes from the parent's refined net
        // half as far along the split direction, halved.
        let (ref_lo, ref_hi) = self.s.refined.split_at_mut((level + 1) * rk);
        let parent = &ref_lo[level * rk..];
        let child = &mut ref_hi[..rk];
        let base = if half == Half::Low { 0 } else { REFINE / 2 };
        for b in 0..REFINE {
            for a in 0..REFINE {
                let (pa, pb, h) = if in_u {
                    (base + a / 2, b, a % 2)
                } else {
                    (a, base + b / 2, b % 2)
                };
                let src = &parent[(pb * REFINE + pa) * k..][..k];
                let dst = &mut child[(b * REFINE + a) * k..][..k];
                let h = if h == 0 { Half::Low } else { Half::High };
                halve_net(src, n, m, in_u, h, dst);
            }
        }
    }
}

/// One half of a parameter interval.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Half {
    Low,
    High,
}

/// `dst` := the half `half` (in `u` or `v`) of the net `src` of degrees
/// `(n, m)`, by de Casteljau at ½.
fn halve_net(src: &[DVec4], n: usize, m: usize, in_u: bool, half: Half, dst: &mut [DVec4]) {
    let k = (n + 1) * (m + 1);
    dst[..k].copy_from_slice(&src[..k]);
    let (a, b) = match half {
        Half::Low => (0.0, 0.5),
        Half::High => (0.5, 1.0),
    };
    let w = n + 1;
    if in_u {
        for j in 0..=m {
            restrict_strided(dst, j * w, 1, n, a, b);
        }
    } else {
        for i in 0..=n {
            restrict_strided(dst, i, w, m, a, b);
        }
    }
}

/// The `REFINE × REFINE` sub-nets of the net `src` (degrees `(n, m)`) into
/// `out`, net `(a, b)` at `(b · REFINE + a) · k` (restricted in u, then in
/// v, the numbers `RationalBezierPatch::sub_patch` gives).
fn refine_net(src: &[DVec4], n: usize, m: usize, out: &mut [DVec4]) {
    let k = (n + 1) * (m + 1);
    let w = n + 1;
    let r = REFINE as f64;
    // A bicubic net's strip on the stack, a larger one on the heap: not a
    // zeroed array for the largest net (16 × 16 points, 8 KiB) per call,
    // whose memset was 2.5% of a 32K-patch field's first image.
    let mut small = [DVec4::ZERO; 16];
    let mut large = Vec::new();
    let strip: &mut [DVec4] = if k <= small.len() {
        &mut small[..k]
    } else {
        large.resize(k, DVec4::ZERO);
        &mut large
    };
    for a in 0..REFINE {
        let (u0, u1) = (a as f64 / r, (a + 1) as f64 / r);
        strip.copy_from_slice(&src[..k]);
        for j in 0..=m {
            restrict_strided(strip, j * w, 1, n, u0, u1);
        }
        for b in 0..REFINE {
            let (v0, v1) = (b as f64 / r, (b + 1) as f64 / r);
            let piece = &mut out[(b * REFINE + a) * k..][..k];
            piece.copy_from_slice(strip);
            for i in 0..=n {
                restrict_strided(piece, i, w, m, v0, v1);
            }
        }
    }
}

/// Euclidean control points of the `REFINE × REFINE` sub-nets of `p`,
/// appended to `out`; the surface lies in the union of their hulls.
pub(super) fn refined_points(p: &RationalBezierPatch, out: &mut Vec<DVec3>) {
    let (n, m) = p.degree();
    let k = (n + 1) * (m + 1);
    let mut nets = vec![DVec4::ZERO; REFINE * REFINE * k];
    refine_net(p.homogeneous_points(), n, m, &mut nets);
    out.extend(nets.iter().map(|h| h.truncate() / h.w));
}

/// The box of the surface of `p` from its `REFINE × REFINE` refined nets:
/// about 16 times tighter than the net's own box (the BVH uses it too).
pub(crate) fn refined_bounds(p: &RationalBezierPatch) -> Aabb {
    let mut refined = Vec::new();
    refined_points(p, &mut refined);
    refined_aabb(&refined, p.degree())
}

/// [`refined_bounds`] and the patch's slab box ([`SlabBox::of_patch`]),
/// from one refinement.
pub(crate) fn refined_bounds_and_slab(p: &RationalBezierPatch) -> (Aabb, PatchSlab) {
    let mut refined = Vec::new();
    refined_points(p, &mut refined);
    let slab = SlabBox::of_net(&Net::of(p), &refined);
    (refined_aabb(&refined, p.degree()), PatchSlab::new(p, &slab))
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
fn row_deviations(net: &Net) -> (f64, f64) {
    let (n, m) = (net.n, net.m);
    let c = |i, j| net.euclid(i, j);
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
