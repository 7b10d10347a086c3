//! Patch adjacency: which patches share an edge, and how parameters carry
//! across a shared edge.
//!
//! The exact backend uses it to continue Newton's method and coherent seeds
//! from a patch into its neighbour (the hybrid, §4); the tessellator uses it
//! to give both sides of a shared edge the same vertices (no cracks).
//!
//! ```
//! use patchtrace::scene::topology::{carry_across, Edge};
//! // A point just past edge u = 1 of one patch lands just inside edge u = 0
//! // of the patch beyond it (same orientation).
//! let (u, v) = carry_across((1.25, 0.5), Edge::U1, false, Edge::U0);
//! assert_eq!((u, v), (0.25, 0.5));
//! ```

use super::ScenePatch;
use crate::surface::RationalBezierPatch;
use glam::{DVec3, DVec4};
use rayon::prelude::*;

/// An edge of a patch's parameter square `[0, 1]²`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Edge {
    /// The edge `v = 0` (parameter `u` along it).
    V0,
    /// The edge `u = 1` (parameter `v` along it).
    U1,
    /// The edge `v = 1` (parameter `u` along it).
    V1,
    /// The edge `u = 0` (parameter `v` along it).
    U0,
}

impl Edge {
    /// The four edges, in the order of their [`Edge::index`].
    pub const ALL: [Edge; 4] = [Edge::V0, Edge::U1, Edge::V1, Edge::U0];

    /// Position in [`Edge::ALL`] (`0: v=0, 1: u=1, 2: v=1, 3: u=0`), the
    /// order of [`RationalBezierPatch::collapsed_edges`] and of per-edge
    /// arrays.
    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether `u` varies along the edge (`v = 0` and `v = 1`).
    #[inline]
    pub fn along_u(self) -> bool {
        matches!(self, Edge::V0 | Edge::V1)
    }

    /// The edge a parameter point `(u, v)` lies furthest beyond (for a
    /// point that left the square, the edge it left through; of two equally
    /// far, the later in [`Edge::ALL`]).
    pub fn furthest_beyond(u: f64, v: f64) -> Edge {
        let beyond = [-v, u - 1.0, v - 1.0, -u];
        let mut e = 0;
        for k in 1..4 {
            if beyond[k] >= beyond[e] {
                e = k;
            }
        }
        Edge::ALL[e]
    }

    /// Homogeneous control points of this edge of `p`, in the edge's own
    /// parameter order.
    pub fn control_points(self, p: &RationalBezierPatch) -> Vec<DVec4> {
        self.control_point_iter(p).collect()
    }

    /// [`Edge::control_points`] without collecting them.
    fn control_point_iter(self, p: &RationalBezierPatch) -> impl Iterator<Item = DVec4> + '_ {
        let (n, m) = p.degree();
        let (count, at): (usize, (usize, usize, bool)) = match self {
            Edge::V0 => (n, (0, 0, true)),
            Edge::V1 => (n, (0, m, true)),
            Edge::U1 => (m, (n, 0, false)),
            Edge::U0 => (m, (0, 0, false)),
        };
        (0..=count).map(move |k| match at {
            (_, j, true) => p.control_point(k, j),
            (i, _, false) => p.control_point(i, k),
        })
    }
}

/// Where a patch edge is shared: the other patch, its edge, and whether the
/// edge's parameter runs the other way there.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EdgeMatch {
    /// Index of the other patch in `Scene::patches`.
    pub patch: u32,
    /// The other patch's edge.
    pub edge: Edge,
    /// Whether the other edge's parameter runs opposite to this one's.
    pub reversed: bool,
}

/// Per patch, the edge match of each of its four edges (indexed by
/// [`Edge::index`]).
pub type Neighbours = [Option<EdgeMatch>; 4];

/// Parameters `(u, v)` of a patch, carried through its edge `from` onto the
/// patch that shares it as edge `to` (`reversed` when the edge runs the
/// other way there): the affine map that keeps the position along the edge
/// and turns the distance inside the first patch into the distance beyond
/// the second's edge. Points past `from` land inside the second patch.
pub fn carry_across(uv: (f64, f64), from: Edge, reversed: bool, to: Edge) -> (f64, f64) {
    let (u, v) = uv;
    // Distance inside the first patch from its edge, and position along it.
    let (inward, along) = match from {
        Edge::V0 => (v, u),
        Edge::V1 => (1.0 - v, u),
        Edge::U1 => (1.0 - u, v),
        Edge::U0 => (u, v),
    };
    let s = if reversed { 1.0 - along } else { along };
    let b = -inward;
    match to {
        Edge::V0 => (s, b),
        Edge::V1 => (s, 1.0 - b),
        Edge::U1 => (1.0 - b, s),
        Edge::U0 => (b, s),
    }
}

/// Whether two edges (homogeneous points) are the same curve, forwards or
/// reversed: `Some(reversed)`.
fn same_edge(a: &[DVec4], b: &[DVec4], tol: f64) -> Option<bool> {
    if a.len() != b.len() {
        return None;
    }
    let close = |x: &DVec4, y: &DVec4, wx: f64, wy: f64| {
        (x.truncate() / x.w - y.truncate() / y.w).length() <= tol
            && ((x.w / wx) - (y.w / wy)).abs() <= 1e-12 * (x.w / wx).abs().max(1.0)
    };
    let n = a.len();
    let fwd = (0..n).all(|k| close(&a[k], &b[k], a[0].w, b[0].w));
    if fwd {
        return Some(false);
    }
    let rev = (0..n).all(|k| close(&a[k], &b[n - 1 - k], a[0].w, b[n - 1].w));
    rev.then_some(true)
}

/// Shared edges of `patches`: per patch and edge, the lowest-numbered
/// other edge with the same control points (up to `tol_abs`, weights up to a
/// common factor), if any. Collapsed edges (poles) are never matched.
pub fn shared_edges(patches: &[ScenePatch], tol_abs: f64) -> Vec<Neighbours> {
    let np = patches.len();
    // Every edge but the poles, keyed by the x of its (reversal-invariant)
    // control-point centroid; patches in parallel, in order.
    let mut edges: Vec<(f64, u32, Edge)> = patches
        .par_iter()
        .enumerate()
        .flat_map_iter(|(pi, sp)| {
            let collapsed = sp.patch.collapsed_edges();
            Edge::ALL
                .into_iter()
                .filter(move |e| !collapsed[e.index()])
                .map(move |e| {
                    let (sum, count) = e
                        .control_point_iter(&sp.patch)
                        .fold((DVec3::ZERO, 0usize), |(s, c), h| {
                            (s + h.truncate() / h.w, c + 1)
                        });
                    ((sum / count as f64).x, pi as u32, e)
                })
        })
        .collect();
    // Sweep in x (a stable sort: ties stay in patch order).
    edges.par_sort_by(|a, b| a.0.total_cmp(&b.0));
    // The pairs of the same curve, found in parallel, in sweep order.
    const CHUNK: usize = 4096;
    let pairs: Vec<(usize, usize, bool)> = (0..edges.len().div_ceil(CHUNK))
        .into_par_iter()
        .flat_map_iter(|c| {
            let mut found = Vec::new();
            for i in c * CHUNK..((c + 1) * CHUNK).min(edges.len()) {
                let (xa, pa, ea) = edges[i];
                let mut a = None;
                for &(xb, pb, eb) in &edges[i + 1..] {
                    if xb - xa > tol_abs {
                        break;
                    }
                    if pa == pb && ea == eb {
                        continue;
                    }
                    let a = a.get_or_insert_with(|| ea.control_points(&patches[pa as usize].patch));
                    let b = eb.control_points(&patches[pb as usize].patch);
                    if let Some(reversed) = same_edge(a, &b, tol_abs) {
                        found.push((i, pb as usize * 4 + eb.index(), reversed));
                    }
                }
            }
            found
        })
        .collect();
    // Keep, for each edge, its lowest-numbered match.
    let mut out = vec![[None; 4]; np];
    let better = |cur: Option<EdgeMatch>, p: usize, e: Edge| match cur {
        Some(m) => (p, e) < (m.patch as usize, m.edge),
        None => true,
    };
    for (i, b, reversed) in pairs {
        let (_, pa, ea) = edges[i];
        let (pa, pb, eb) = (pa as usize, b / 4, Edge::ALL[b % 4]);
        if better(out[pa][ea.index()], pb, eb) {
            out[pa][ea.index()] = Some(EdgeMatch {
                patch: pb as u32,
                edge: eb,
                reversed,
            });
        }
        if better(out[pb][eb.index()], pa, ea) {
            out[pb][eb.index()] = Some(EdgeMatch {
                patch: pa as u32,
                edge: ea,
                reversed,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Carrying a point across an edge and back is the identity, for every
    /// pair of edges and both orientations; points past `from` land inside.
    #[test]
    fn carrying_across_and_back_is_the_identity() {
        for from in Edge::ALL {
            for to in Edge::ALL {
                for reversed in [false, true] {
                    for &(u, v) in &[(0.3, 0.7), (1.2, 0.4), (-0.1, 0.9), (0.5, -0.25)] {
                        let there = carry_across((u, v), from, reversed, to);
                        let back = carry_across(there, to, reversed, from);
                        assert!(
                            (back.0 - u).abs() < 1e-15 && (back.1 - v).abs() < 1e-15,
                            "{from:?} {to:?} {reversed}: ({u}, {v}) -> {there:?} -> {back:?}"
                        );
                    }
                    // Just past `from`, at mid-edge.
                    let past = match from {
                        Edge::V0 => (0.5, -0.1),
                        Edge::V1 => (0.5, 1.1),
                        Edge::U1 => (1.1, 0.5),
                        Edge::U0 => (-0.1, 0.5),
                    };
                    let (a, b) = carry_across(past, from, reversed, to);
                    assert!(
                        (0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b),
                        "{from:?} {to:?}: {past:?} -> ({a}, {b})"
                    );
                }
            }
        }
    }

    #[test]
    fn furthest_beyond_names_the_edge_left_through() {
        assert_eq!(Edge::furthest_beyond(0.5, -0.2), Edge::V0);
        assert_eq!(Edge::furthest_beyond(1.3, 0.5), Edge::U1);
        assert_eq!(Edge::furthest_beyond(0.5, 1.01), Edge::V1);
        assert_eq!(Edge::furthest_beyond(-0.4, 1.1), Edge::U0);
        for (k, e) in Edge::ALL.iter().enumerate() {
            assert_eq!(e.index(), k);
        }
    }
}
