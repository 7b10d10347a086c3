//! A bounding volume hierarchy over primitive boxes (SAH build: an exact
//! sweep for nodes of up to 4096 primitives, binned above).
//!
//! Stored as pairs: each interior node holds the boxes of both its children
//! side by side ([`AabbPair`]), so a ray tests the two with one set of
//! two-lane operations and a node is one memory fetch. Walked ray by ray,
//! nearer child first, or once for a whole fan of rays (`super::fan`),
//! which hands each ray the leaves it may enter.

use super::fan::RayFan;
use crate::geometry::{Aabb, AabbPair, BoxRay, Ray};
use glam::DVec3;
use rayon::prelude::*;
use std::mem::MaybeUninit;

/// A child of an interior node: a leaf (`count > 0` primitives from `first`
/// in [`Bvh::prim_order`]) or another interior node (`count == 0`, `first`
/// its index).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct ChildRef {
    first: u32,
    count: u32,
}

/// An interior node: its two children and their boxes.
#[derive(Clone, Copy, Debug)]
struct PairNode {
    boxes: AabbPair,
    child: [ChildRef; 2],
}

/// A leaf some ray of a fan may enter: its box and primitives.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FanLeaf {
    /// The leaf's box.
    pub bounds: Aabb,
    /// The coordinates of the fan's pencil of planes the box spans (see
    /// [`Pencil`](super::fan::Pencil)): a ray of the fan outside it passes
    /// beside the box.
    pub pencil: (f64, f64),
    first: u32,
    count: u32,
}

impl FanLeaf {
    /// The leaf child `c` with box `bounds` (its pencil range the whole
    /// line, until the fan's caller narrows it).
    #[inline]
    fn new(c: ChildRef, bounds: Aabb) -> Self {
        debug_assert!(c.count > 0, "not a leaf: {c:?}");
        FanLeaf {
            bounds,
            pencil: (f64::NEG_INFINITY, f64::INFINITY),
            first: c.first,
            count: c.count,
        }
    }
}

/// A node of the binary tree while it is built.
#[derive(Clone, Copy, Debug)]
struct BuildNode {
    bounds: Aabb,
    first: u32,
    count: u32,
}

/// What a build reads: the primitives' boxes and centres, and the leaf
/// size and cost model.
struct BuildInput<'a> {
    bounds: &'a [Aabb],
    centers: &'a [DVec3],
    max_leaf: usize,
    prim_cost: f64,
}

/// Nodes with more primitives than this build their two subtrees in
/// parallel (each subtree depends on its own primitives alone, so the tree
/// is the same for any number of threads).
const PARALLEL_MIN: usize = 2048;

impl BuildInput<'_> {
    /// The subtree over `slice` (the primitives `start..start + slice.len()`
    /// of the final order, reordered in place): its nodes, root first, with
    /// the children of interior node `i` at `nodes[i].first` and the slot
    /// after it (indices relative to the subtree).
    fn subtree(&self, slice: &mut [u32], start: usize) -> Vec<BuildNode> {
        if slice.len() < PARALLEL_MIN {
            return self.serial(slice, start);
        }
        let (leaf, mid) = self.split(slice, start);
        let Some(mid) = mid else {
            return vec![leaf];
        };
        let (l, r) = slice.split_at_mut(mid - start);
        let (a, b) = rayon::join(|| self.subtree(l, start), || self.subtree(r, mid));
        // [root, a's root, b's root, the rest of a, the rest of b].
        let map_a = |k: u32| if k == 0 { 1 } else { k + 2 };
        let map_b = |k: u32| if k == 0 { 2 } else { k + a.len() as u32 + 1 };
        let shift = |nd: &BuildNode, map: &dyn Fn(u32) -> u32| BuildNode {
            first: if nd.count == 0 {
                map(nd.first)
            } else {
                nd.first
            },
            ..*nd
        };
        let mut out = Vec::with_capacity(1 + a.len() + b.len());
        out.push(BuildNode {
            first: 1,
            count: 0,
            ..leaf
        });
        out.push(shift(&a[0], &map_a));
        out.push(shift(&b[0], &map_b));
        out.extend(a[1..].iter().map(|nd| shift(nd, &map_a)));
        out.extend(b[1..].iter().map(|nd| shift(nd, &map_b)));
        out
    }

    /// [`BuildInput::subtree`] on one thread.
    fn serial(&self, order: &mut [u32], base: usize) -> Vec<BuildNode> {
        let mut nodes: Vec<BuildNode> = Vec::with_capacity(2 * order.len());
        nodes.push(BuildNode {
            bounds: Aabb::EMPTY,
            first: 0,
            count: 0,
        });
        let mut todo = vec![(0usize, base, base + order.len())];
        while let Some((node, start, end)) = todo.pop() {
            let (leaf, mid) = self.split(&mut order[start - base..end - base], start);
            let Some(mid) = mid else {
                nodes[node] = leaf;
                continue;
            };
            let first = nodes.len();
            nodes.push(leaf);
            nodes.push(leaf);
            nodes[node] = BuildNode {
                bounds: leaf.bounds,
                first: first as u32,
                count: 0,
            };
            todo.push((first, start, mid));
            todo.push((first + 1, mid, end));
        }
        nodes
    }

    /// The node over `slice` (primitives `start..start + slice.len()`) as a
    /// leaf, and where to split it, if it should be split (the primitives
    /// reordered so that both halves are contiguous).
    fn split(&self, slice: &mut [u32], start: usize) -> (BuildNode, Option<usize>) {
        let (bounds, centers) = (self.bounds, self.centers);
        let (max_leaf, prim_cost) = (self.max_leaf, self.prim_cost);
        let end = start + slice.len();
        let nb = slice
            .iter()
            .fold(Aabb::EMPTY, |b, &i| b.union(bounds[i as usize]));
        let cb = slice
            .iter()
            .fold(Aabb::EMPTY, |b, &i| b.including(centers[i as usize]));
        let count = end - start;
        let leaf = BuildNode {
            bounds: nb,
            first: start as u32,
            count: count as u32,
        };
        if count <= 1 {
            return (leaf, None);
        }
        let parent = nb.surface_area().max(f64::MIN_POSITIVE);
        let leaf_cost = prim_cost * count as f64;
        let sah = |la: f64, ln: usize, ra: f64, rn: usize| {
            1.0 + prim_cost * (la * ln as f64 + ra * rn as f64) / parent
        };
        let mut split_at = None;
        if count <= SWEEP_MAX {
            // Small nodes (every patch scene): the exact SAH, sweeping
            // the primitives sorted by centroid along each axis.
            let mut best = (f64::INFINITY, 0usize, 0usize);
            let mut sorted = slice.to_vec();
            let mut right_area = vec![0.0; count];
            for axis in [0usize, 1, 2] {
                sort_along(&mut sorted, centers, axis);
                let mut acc = Aabb::EMPTY;
                for r in (1..count).rev() {
                    acc = acc.union(bounds[sorted[r] as usize]);
                    right_area[r] = acc.surface_area();
                }
                let mut lacc = Aabb::EMPTY;
                for l in 1..count {
                    lacc = lacc.union(bounds[sorted[l - 1] as usize]);
                    let cost = sah(lacc.surface_area(), l, right_area[l], count - l);
                    if cost < best.0 {
                        best = (cost, axis, l);
                    }
                }
            }
            if best.0.is_finite() && (best.0 < leaf_cost || count > max_leaf) {
                let axis = best.1;
                sort_along(slice, centers, axis);
                split_at = Some(start + best.2);
            }
        } else {
            // Binned SAH over the centroid box's longest axis.
            let ext = cb.extent();
            let axis = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let (lo, span) = (cb.min[axis], ext[axis]);
            if span > 0.0 {
                let bin_of =
                    |c: DVec3| (((c[axis] - lo) / span * BINS as f64) as usize).min(BINS - 1);
                let mut bin_box = [Aabb::EMPTY; BINS];
                let mut bin_cnt = [0usize; BINS];
                for &i in slice.iter() {
                    let b = bin_of(centers[i as usize]);
                    bin_box[b] = bin_box[b].union(bounds[i as usize]);
                    bin_cnt[b] += 1;
                }
                // Sweep from the right for the areas and counts of every suffix.
                let mut right_area = [0.0; BINS];
                let mut right_cnt = [0usize; BINS];
                let (mut acc, mut accn) = (Aabb::EMPTY, 0usize);
                for b in (1..BINS).rev() {
                    acc = acc.union(bin_box[b]);
                    accn += bin_cnt[b];
                    right_area[b] = acc.surface_area();
                    right_cnt[b] = accn;
                }
                let (mut lacc, mut lcnt) = (Aabb::EMPTY, 0usize);
                let mut best = (f64::INFINITY, 0usize);
                for b in 1..BINS {
                    lacc = lacc.union(bin_box[b - 1]);
                    lcnt += bin_cnt[b - 1];
                    if lcnt == 0 || right_cnt[b] == 0 {
                        continue;
                    }
                    let cost = sah(lacc.surface_area(), lcnt, right_area[b], right_cnt[b]);
                    if cost < best.0 {
                        best = (cost, b);
                    }
                }
                if best.0.is_finite() && (best.0 < leaf_cost || count > max_leaf) {
                    let mut l = 0;
                    for r in 0..slice.len() {
                        if bin_of(centers[slice[r] as usize]) < best.1 {
                            slice.swap(l, r);
                            l += 1;
                        }
                    }
                    split_at = Some(start + l);
                }
            }
        }
        let mid = match split_at {
            Some(m) if m > start && m < end => m,
            // All centroids coincide: split the list in the middle.
            _ if count > max_leaf => start + count / 2,
            _ => return (leaf, None),
        };
        (leaf, Some(mid))
    }
}

/// Sort primitive indices by their centres' coordinate `axis`, ties kept
/// in their current order: the order a stable `sort_by` with `total_cmp`
/// gives, from an unstable sort of contiguous (key, position) pairs, which
/// does not chase every comparison through `centers` (the sweep sorts
/// dominated million-instance builds).
fn sort_along(ids: &mut [u32], centers: &[DVec3], axis: usize) {
    // `f64::total_cmp`'s order as integers.
    let key = |x: f64| {
        let b = x.to_bits() as i64;
        b ^ (((b >> 63) as u64) >> 1) as i64
    };
    let mut keyed: Vec<(i64, u32, u32)> = ids
        .iter()
        .enumerate()
        .map(|(pos, &i)| (key(centers[i as usize][axis]), pos as u32, i))
        .collect();
    keyed.sort_unstable();
    for (slot, k) in ids.iter_mut().zip(&keyed) {
        *slot = k.2;
    }
}

/// A bounding volume hierarchy over a set of primitive bounds.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<PairNode>,
    /// What the root is, and its box.
    root: Option<(ChildRef, Aabb)>,
    order: Vec<u32>,
}

const BINS: usize = 16;

/// Nodes of at most this many primitives get the exact SAH sweep (sorting
/// costs n log n per axis); larger ones are binned. 512 (2026-12-18, first
/// image at 1024², farm-bench, 3 pairs): a million instanced teapots 0.965×
/// the time (the top-level build 1.79 → 1.56 s, peak +17 MiB), a million
/// distinct patches 1.02×; the paper's scenes never reach either.
const SWEEP_MAX: usize = 4096;

impl Bvh {
    /// Build over `bounds[i]` (one per primitive) with the surface-area
    /// heuristic; `max_leaf` primitives at most per leaf, `prim_cost` the cost
    /// of one primitive test in units of one box test.
    ///
    /// ```
    /// use glam::DVec3;
    /// use patchtrace::accel::Bvh;
    /// use patchtrace::geometry::{Aabb, Ray};
    /// let boxes: Vec<Aabb> = (0..10).map(|i| Aabb::from_points([DVec3::splat(i as f64), DVec3::splat(i as f64 + 0.5)])).collect();
    /// let bvh = Bvh::build(&boxes, 2, 4.0);
    /// let ray = Ray::new(DVec3::new(3.25, 3.25, -1.0), DVec3::Z);
    /// let mut seen = vec![];
    /// bvh.traverse(&ray, f64::INFINITY, |i, _| { seen.push(i); None });
    /// assert_eq!(seen, vec![3]);
    /// ```
    pub fn build(bounds: &[Aabb], max_leaf: usize, prim_cost: f64) -> Self {
        if bounds.is_empty() {
            return Bvh::default();
        }
        let mut order: Vec<u32> = (0..bounds.len() as u32).collect();
        let centers: Vec<DVec3> = bounds.par_iter().map(|b| b.center()).collect();
        let input = BuildInput {
            bounds,
            centers: &centers,
            max_leaf,
            prim_cost,
        };
        let nodes = input.subtree(&mut order, 0);
        Self::paired(&nodes, order)
    }
    /// The pair layout of a built binary tree (root first, children of
    /// interior node `n` at `nodes[n].first` and the slot after).
    fn paired(nodes: &[BuildNode], order: Vec<u32>) -> Self {
        // Interior build nodes, numbered in order, become pair nodes.
        let mut index = vec![u32::MAX; nodes.len()];
        let mut n_pairs = 0u32;
        for (i, nd) in nodes.iter().enumerate() {
            if nd.count == 0 {
                index[i] = n_pairs;
                n_pairs += 1;
            }
        }
        let child_ref = |c: usize| {
            if nodes[c].count > 0 {
                ChildRef {
                    first: nodes[c].first,
                    count: nodes[c].count,
                }
            } else {
                ChildRef {
                    first: index[c],
                    count: 0,
                }
            }
        };
        let pairs = nodes
            .iter()
            .filter(|nd| nd.count == 0)
            .map(|nd| {
                let (a, b) = (nd.first as usize, nd.first as usize + 1);
                PairNode {
                    boxes: AabbPair::new(&nodes[a].bounds, &nodes[b].bounds),
                    child: [child_ref(a), child_ref(b)],
                }
            })
            .collect();
        Bvh {
            nodes: pairs,
            root: Some((child_ref(0), nodes[0].bounds)),
            order,
        }
    }

    /// Primitive indices in leaf order.
    pub fn prim_order(&self) -> &[u32] {
        &self.order
    }

    /// Bytes of memory held.
    pub fn memory_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.nodes.capacity() * std::mem::size_of::<PairNode>()
            + self.order.capacity() * 4
    }

    /// Visit, nearest box first, every primitive whose box the ray enters
    /// before `tmax`. `test(prim, tmax)` returns `Some(t)` to shorten the ray
    /// (a closer hit) and `None` otherwise; returns the final `tmax`.
    #[inline]
    pub fn traverse(
        &self,
        ray: &Ray,
        mut tmax: f64,
        mut test: impl FnMut(usize, f64) -> Option<f64>,
    ) -> f64 {
        self.walk(ray, &mut tmax, |p, t| {
            if let Some(nt) = test(p, *t) {
                *t = nt;
            }
            false
        });
        tmax
    }

    /// Visit primitives like [`Bvh::traverse`] until `test` returns true.
    /// Returns whether it did.
    #[inline]
    pub fn any(&self, ray: &Ray, test: impl FnMut(usize) -> bool) -> bool {
        let mut test = test;
        let mut tmax = ray.tmax;
        self.walk(ray, &mut tmax, |p, _| test(p))
    }

    /// The leaves some ray of `fan` may enter, appended to `out` roughly near
    /// first: a superset of what [`Bvh::traverse`] visits for each ray of
    /// the fan, found in one walk for all of them.
    pub(crate) fn fan_leaves(&self, fan: &RayFan, out: &mut Vec<FanLeaf>) {
        let Some((root, root_box)) = self.root else {
            return;
        };
        if !fan.may_enter(&root_box) {
            return;
        }
        if root.count > 0 {
            out.push(FanLeaf::new(root, root_box));
            return;
        }
        // Interior nodes still to visit (a fan is walked once per few rays:
        // a small fixed stack, no allocation); leaves go out as found.
        let mut todo = [0u32; 64];
        todo[0] = root.first;
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let nd = &self.nodes[todo[len] as usize];
            let keep = fan.may_enter_pair(&nd.boxes);
            let depth = fan.depth_pair(&nd.boxes);
            let near = (depth[1] < depth[0]) as usize;
            for j in [near, 1 - near] {
                let c = nd.child[j];
                if keep[j] && c.count > 0 {
                    out.push(FanLeaf::new(c, nd.boxes.get(j)));
                }
            }
            // The farther child goes on the stack first, so the nearer one
            // is taken next.
            for j in [1 - near, near] {
                let c = nd.child[j];
                if keep[j] && c.count == 0 {
                    if len == todo.len() {
                        // Deeper than any sane tree: every leaf below (still
                        // a superset).
                        self.all_leaves((c, nd.boxes.get(j)), out);
                        continue;
                    }
                    todo[len] = c.first;
                    len += 1;
                }
            }
        }
    }

    /// Every leaf under `(c, b)`, appended to `out` (a heap stack: this is
    /// for trees too deep for the fan walk's own).
    fn all_leaves(&self, top: (ChildRef, Aabb), out: &mut Vec<FanLeaf>) {
        let mut todo = vec![top];
        while let Some((c, b)) = todo.pop() {
            if c.count > 0 {
                out.push(FanLeaf::new(c, b));
                continue;
            }
            let nd = &self.nodes[c.first as usize];
            todo.extend((0..2).map(|j| (nd.child[j], nd.boxes.get(j))));
        }
    }

    /// The primitives of a leaf from [`Bvh::fan_leaves`].
    #[inline]
    pub(crate) fn leaf_prims(&self, leaf: &FanLeaf) -> &[u32] {
        &self.order[leaf.first as usize..(leaf.first + leaf.count) as usize]
    }

    fn walk(
        &self,
        ray: &Ray,
        tmax: &mut f64,
        mut visit: impl FnMut(usize, &mut f64) -> bool,
    ) -> bool {
        let Some((root, root_box)) = self.root else {
            return false;
        };
        let br = BoxRay::new(ray);
        let tmin = ray.tmin;
        if br.interval(&root_box, tmin, *tmax).is_none() {
            return false;
        }
        // Children still to visit, with the parameter where the ray enters
        // their box: popped ones that a closer hit has moved past are dropped.
        let mut stack = Stack::new();
        let mut cur = root;
        loop {
            if cur.count > 0 {
                for k in cur.first..cur.first + cur.count {
                    if visit(self.order[k as usize] as usize, tmax) {
                        return true;
                    }
                }
            } else {
                let nd = &self.nodes[cur.first as usize];
                let (a, z) = br.interval_pair(&nd.boxes, tmin, *tmax);
                match (a[0] <= z[0], a[1] <= z[1]) {
                    (true, true) => {
                        // Nearer child first; the other waits.
                        let (near, far) = if a[0] <= a[1] { (0, 1) } else { (1, 0) };
                        stack.push(nd.child[far], a[far]);
                        cur = nd.child[near];
                        continue;
                    }
                    (true, false) => {
                        cur = nd.child[0];
                        continue;
                    }
                    (false, true) => {
                        cur = nd.child[1];
                        continue;
                    }
                    (false, false) => {}
                }
            }
            // Pop the next child the ray still enters before tmax (with the
            // same few-ulp allowance as the box test).
            loop {
                let Some((c, entry)) = stack.pop() else {
                    return false;
                };
                if entry <= *tmax + 4.0 * f64::EPSILON * tmax.abs() {
                    cur = c;
                    break;
                }
            }
        }
    }
}

/// The traversal stack: 32 entries in place (deep enough for any balanced
/// tree of fewer than 2^32 leaves), spilling to the heap for degenerate
/// trees. The entries in place start uninitialised: zeroing 512 bytes per
/// ray was 1% of a render's instructions.
struct Stack {
    inline: [MaybeUninit<(ChildRef, f64)>; 32],
    len: usize,
    spill: Vec<(ChildRef, f64)>,
}

impl Stack {
    #[inline]
    fn new() -> Self {
        Stack {
            inline: [const { MaybeUninit::uninit() }; 32],
            len: 0,
            spill: Vec::new(),
        }
    }

    #[inline]
    fn push(&mut self, c: ChildRef, entry: f64) {
        if self.len < self.inline.len() {
            self.inline[self.len] = MaybeUninit::new((c, entry));
            self.len += 1;
        } else {
            self.spill.push((c, entry));
        }
    }

    #[inline]
    fn pop(&mut self) -> Option<(ChildRef, f64)> {
        if let Some(x) = self.spill.pop() {
            return Some(x);
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: every entry below `len` was written by `push` (entries
        // are only ever read below `len`, and `len` grows only by a write).
        Some(unsafe { self.inline[self.len].assume_init() })
    }
}

#[cfg(test)]
mod tests;
