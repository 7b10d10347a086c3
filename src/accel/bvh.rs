//! A bounding volume hierarchy over primitive boxes (binned SAH build).

use crate::geometry::{Aabb, Ray};
use glam::DVec3;

/// A BVH node: interior nodes have `count == 0` and children at `first` and
/// `first + 1`; leaves hold `count` primitives from `first` in
/// [`Bvh::prim_order`].
#[derive(Clone, Copy, Debug)]
pub struct BvhNode {
    /// Bounds of everything below.
    pub bounds: Aabb,
    /// First child (interior) or first primitive slot (leaf).
    pub first: u32,
    /// Primitive count; 0 for an interior node.
    pub count: u32,
}

/// A bounding volume hierarchy over a set of primitive bounds.
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<BvhNode>,
    order: Vec<u32>,
}

const BINS: usize = 16;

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
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * bounds.len().max(1)),
            order: (0..bounds.len() as u32).collect(),
        };
        let centers: Vec<DVec3> = bounds.iter().map(|b| b.center()).collect();
        bvh.nodes.push(BvhNode {
            bounds: Aabb::EMPTY,
            first: 0,
            count: 0,
        });
        if bounds.is_empty() {
            return bvh;
        }
        let mut todo = vec![(0usize, 0usize, bounds.len())];
        while let Some((node, start, end)) = todo.pop() {
            let slice = &mut bvh.order[start..end];
            let nb = slice
                .iter()
                .fold(Aabb::EMPTY, |b, &i| b.union(bounds[i as usize]));
            let cb = slice
                .iter()
                .fold(Aabb::EMPTY, |b, &i| b.including(centers[i as usize]));
            let count = end - start;
            let leaf = BvhNode {
                bounds: nb,
                first: start as u32,
                count: count as u32,
            };
            if count <= 1 {
                bvh.nodes[node] = leaf;
                continue;
            }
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
            let mut split_at = None;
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
                let parent = nb.surface_area().max(f64::MIN_POSITIVE);
                let mut best = (f64::INFINITY, 0usize);
                for b in 1..BINS {
                    lacc = lacc.union(bin_box[b - 1]);
                    lcnt += bin_cnt[b - 1];
                    if lcnt == 0 || right_cnt[b] == 0 {
                        continue;
                    }
                    let cost = 1.0
                        + prim_cost
                            * (lacc.surface_area() * lcnt as f64
                                + right_area[b] * right_cnt[b] as f64)
                            / parent;
                    if cost < best.0 {
                        best = (cost, b);
                    }
                }
                let leaf_cost = prim_cost * count as f64;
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
            let mid = match split_at {
                Some(m) if m > start && m < end => m,
                // All centroids coincide: split the list in the middle.
                _ if count > max_leaf => start + count / 2,
                _ => {
                    bvh.nodes[node] = leaf;
                    continue;
                }
            };
            let first = bvh.nodes.len();
            bvh.nodes.push(leaf);
            bvh.nodes.push(leaf);
            bvh.nodes[node] = BvhNode {
                bounds: nb,
                first: first as u32,
                count: 0,
            };
            todo.push((first, start, mid));
            todo.push((first + 1, mid, end));
        }
        bvh
    }

    /// Nodes, root first.
    pub fn nodes(&self) -> &[BvhNode] {
        &self.nodes
    }

    /// Primitive indices in leaf order.
    pub fn prim_order(&self) -> &[u32] {
        &self.order
    }

    /// Bytes of memory held.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<BvhNode>() + self.order.capacity() * 4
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

    fn walk(
        &self,
        ray: &Ray,
        tmax: &mut f64,
        mut visit: impl FnMut(usize, &mut f64) -> bool,
    ) -> bool {
        if self.order.is_empty() {
            return false;
        }
        let inv_d = DVec3::ONE / ray.d;
        let mut r = *ray;
        let mut stack = [0u32; 64];
        let mut sp = 0usize;
        let mut node = 0usize;
        r.tmax = *tmax;
        if self.nodes[0].bounds.ray_interval(&r, inv_d).is_none() {
            return false;
        }
        loop {
            let nd = self.nodes[node];
            if nd.count > 0 {
                for k in nd.first..nd.first + nd.count {
                    if visit(self.order[k as usize] as usize, tmax) {
                        return true;
                    }
                }
                r.tmax = *tmax;
            } else {
                let (a, b) = (nd.first as usize, nd.first as usize + 1);
                let ia = self.nodes[a].bounds.ray_interval(&r, inv_d);
                let ib = self.nodes[b].bounds.ray_interval(&r, inv_d);
                match (ia, ib) {
                    (Some(x), Some(y)) => {
                        let (near, far) = if x.0 <= y.0 { (a, b) } else { (b, a) };
                        if sp < stack.len() {
                            stack[sp] = far as u32;
                            sp += 1;
                            node = near;
                            continue;
                        }
                        // Stack full (degenerate tree): recurse instead.
                        if self.walk_from(far, &mut r, inv_d, tmax, &mut visit) {
                            return true;
                        }
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next node still in front of the current tmax.
            loop {
                if sp == 0 {
                    return false;
                }
                sp -= 1;
                let c = stack[sp] as usize;
                if self.nodes[c].bounds.ray_interval(&r, inv_d).is_some() {
                    node = c;
                    break;
                }
            }
        }
    }

    fn walk_from(
        &self,
        start: usize,
        r: &mut Ray,
        inv_d: DVec3,
        tmax: &mut f64,
        visit: &mut impl FnMut(usize, &mut f64) -> bool,
    ) -> bool {
        let mut todo = vec![start];
        while let Some(n) = todo.pop() {
            let nd = self.nodes[n];
            r.tmax = *tmax;
            if nd.bounds.ray_interval(r, inv_d).is_none() {
                continue;
            }
            if nd.count > 0 {
                for k in nd.first..nd.first + nd.count {
                    if visit(self.order[k as usize] as usize, tmax) {
                        return true;
                    }
                }
            } else {
                todo.push(nd.first as usize);
                todo.push(nd.first as usize + 1);
            }
        }
        r.tmax = *tmax;
        false
    }
}
