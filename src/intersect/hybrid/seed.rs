//! Ray coherence (§4, Fig. 6–7): the roots of the previous ray of a scanline
//! seed Newton for the next, and beyond the paper a seed or a Newton iterate
//! that leaves its patch through a shared edge carries on in the neighbour.

use super::Hybrid;
use crate::geometry::Ray;
use crate::intersect::{newton, NewtonOutcome, PatchHit, RayFrame};
use crate::scene::topology::{carry_across, Edge};
use crate::scene::ScenePatch;

/// The roots of earlier rays on a patch, latest first, for extrapolating
/// the next seed.
pub(super) type History = (Option<(f64, f64)>, Option<(f64, f64)>);

/// A patch root of the previous ray, to start Newton from (§4, Fig. 7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Seed {
    pub u: f64,
    pub v: f64,
    /// The root before it, when this one came from Newton (for
    /// `P_i + (P_i − P_{i−1})`).
    pub prev: Option<(f64, f64)>,
    /// The root before that one, when the chain of Newton roots is that
    /// long (for the quadratic extrapolation).
    pub prev2: Option<(f64, f64)>,
}

impl Seed {
    /// Where Newton starts for the next ray (Fig. 7): `P_i` after clipping,
    /// `P_i + (P_i − P_{i−1})` after one Newton root. Beyond the paper, after
    /// two: the parabola through the last three roots, `3(P_i − P_{i−1}) +
    /// P_{i−2}`. Roots along a scanline move smoothly; the straight line
    /// misses the next by the second difference (about 1e-4 in parameters
    /// on the teapot at 512², Newton's own tolerance), the parabola by the
    /// third, so more runs converge in one step (1.55 → 1.22 iterations per
    /// point on the teapot's Table 1).
    pub fn start(&self) -> (f64, f64) {
        match (self.prev, self.prev2) {
            (Some((pu, pv)), Some((qu, qv))) => {
                (3.0 * (self.u - pu) + qu, 3.0 * (self.v - pv) + qv)
            }
            (Some((pu, pv)), None) => (2.0 * self.u - pu, 2.0 * self.v - pv),
            _ => (self.u, self.v),
        }
    }
}

/// A root Newton reached on a patch after crossing into it from a
/// neighbour: the patch, the root, and the previous ray's root in that
/// patch's parameters (for the next seed).
#[derive(Clone, Copy, Debug)]
pub(super) struct Handover {
    pub patch: u32,
    pub root: PatchHit,
    pub prev: Option<(f64, f64)>,
    pub prev2: Option<(f64, f64)>,
}

/// The coherence state of one thread: the previous ray's roots (seeds for
/// this ray), this ray's roots (seeds for the next), and the roots Newton
/// reached on a patch after crossing into it from a neighbour during this
/// ray. Seeds are kept by patch within a scope (one placement of an object:
/// two placements of one object share its patch numbers, not their roots).
#[derive(Debug, Default)]
pub struct Coherence {
    /// Seeds from the previous ray of the scanline, by scoped patch.
    pub(super) prev: Vec<(u64, Seed)>,
    /// Seeds gathered for the next ray.
    pub(super) cur: Vec<(u64, Seed)>,
    /// Roots reached across an edge in the current ray, by scoped patch.
    pub(super) handovers: Vec<(u64, Handover)>,
    /// The scope patches are numbered in now.
    scope: u32,
}

impl Coherence {
    /// Forget the seeds of earlier rays: what follows starts a new scanline.
    pub fn start_scanline(&mut self) {
        self.prev.clear();
        self.cur.clear();
    }

    /// What the current ray found becomes what the next ray starts from.
    pub fn next_ray(&mut self) {
        std::mem::swap(&mut self.prev, &mut self.cur);
        self.cur.clear();
    }

    /// A new ray: no roots handed over yet.
    pub fn start_ray(&mut self) {
        self.handovers.clear();
    }

    /// Number patches in `scope` from now on (0: the scene's own geometry;
    /// `k + 1`: the `k`-th placement of an instanced object).
    #[inline]
    pub fn set_scope(&mut self, scope: u32) {
        self.scope = scope;
    }

    /// Patch `p` of the current scope.
    #[inline]
    fn key(&self, p: u32) -> u64 {
        (self.scope as u64) << 32 | p as u64
    }

    /// The previous ray's root on patch `p`, if it had one.
    #[inline]
    pub(super) fn seed_of(&self, p: u32) -> Option<&Seed> {
        let key = self.key(p);
        self.prev.iter().find(|s| s.0 == key).map(|s| &s.1)
    }

    /// Record a root reached on another patch across an edge.
    pub(super) fn push_handover(&mut self, h: Handover) {
        let key = self.key(h.patch);
        self.handovers.push((key, h));
    }

    /// The root handed over to patch `p` in this ray, if any (taken).
    #[inline]
    pub(super) fn take_handover(&mut self, p: u32) -> Option<Handover> {
        let key = self.key(p);
        let i = self.handovers.iter().position(|x| x.0 == key)?;
        Some(self.handovers.swap_remove(i).1)
    }

    /// Record this ray's root on patch `p` as a seed for the next ray.
    pub(super) fn push_seed(&mut self, p: u32, h: &PatchHit, (prev, prev2): History) {
        self.cur.push((
            self.key(p),
            Seed {
                u: h.u,
                v: h.v,
                prev,
                prev2,
            },
        ));
    }
}

impl Hybrid {
    /// Where Newton starts on patch `p` for this ray (Fig. 7), if anywhere.
    ///
    /// A seed extrapolated out of its patch means the ray has left it: Newton
    /// would end by (d) at once, so that patch goes to clipping. Beyond the
    /// paper, a seed that left a neighbour across an edge it shares with `p`
    /// continues on `p`, mapped through the shared edge, so the chain of
    /// coherent rays survives the crossing instead of restarting by clipping.
    #[inline]
    pub(super) fn seed_for(&self, p: u32, coherence: &Coherence) -> Option<Seed> {
        let inside = |(x, y): (f64, f64)| (0.0..=1.0).contains(&x) && (0.0..=1.0).contains(&y);
        if let Some(s) = coherence.seed_of(p) {
            if inside(s.start()) {
                return Some(*s);
            }
        }
        let edges = self.neighbours.get(p as usize)?;
        for (e, m) in Edge::ALL.into_iter().zip(edges) {
            let Some(m) = m else { continue };
            let Some(q) = coherence.seed_of(m.patch) else {
                continue;
            };
            let map = |uv: (f64, f64)| carry_across(uv, m.edge, m.reversed, e);
            let start = map(q.start());
            if inside(start) {
                let (u, v) = map((q.u, q.v));
                return Some(Seed {
                    u,
                    v,
                    prev: q.prev.map(map),
                    prev2: q.prev2.map(map),
                });
            }
        }
        None
    }

    /// Newton carried on from patch `p`, whose iterate left it at `(u, v)`,
    /// into the patch across the edge it crossed: the root reached there and
    /// the iterations it took, when Newton converges.
    pub(super) fn continue_across(
        &self,
        patches: &[ScenePatch],
        p: u32,
        (u, v): (f64, f64),
        seed: Seed,
        frame: &RayFrame,
        ray: &Ray,
    ) -> Option<(Handover, u32)> {
        if !(u.is_finite() && v.is_finite()) {
            return None;
        }
        let edges = self.neighbours.get(p as usize)?;
        // The edge crossed: the one the iterate lies furthest beyond.
        let e = Edge::furthest_beyond(u, v);
        let m = edges[e.index()]?;
        if m.patch == p {
            // A patch closed onto itself: its own root would go unverified.
            return None;
        }
        let map = |uv: (f64, f64)| carry_across(uv, e, m.reversed, m.edge);
        let (su, sv) = map((u, v));
        let start = (su.clamp(0.0, 1.0), sv.clamp(0.0, 1.0));
        let q = &patches[m.patch as usize];
        // A root the neighbour's trim cuts away is no hit to hand over.
        let kept = |h: &PatchHit| q.trim_test().is_none_or(|t| t.contains(h.u, h.v));
        match newton(&q.patch, frame, start, &self.newton) {
            NewtonOutcome::Converged(h, iters) if h.t > ray.tmin && kept(&h) => Some((
                Handover {
                    patch: m.patch,
                    root: h,
                    prev: Some(map((seed.u, seed.v))),
                    prev2: seed.prev.map(map),
                },
                iters,
            )),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Seed;

    /// The extrapolations are exact for roots moving along a line (linear)
    /// and a parabola (quadratic), and fall back to the last root alone.
    #[test]
    fn seeds_extrapolate_lines_and_parabolas() {
        let curve = |i: f64| (0.1 + 0.05 * i + 0.01 * i * i, 0.7 - 0.02 * i * i);
        let near = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() + (a.1 - b.1).abs() < 1e-12;
        let (p0, p1, p2) = (curve(0.0), curve(1.0), curve(2.0));
        let quadratic = Seed {
            u: p2.0,
            v: p2.1,
            prev: Some(p1),
            prev2: Some(p0),
        };
        assert!(near(quadratic.start(), curve(3.0)));
        let line = |i: f64| (0.2 + 0.1 * i, 0.9 - 0.3 * i);
        let linear = Seed {
            u: line(1.0).0,
            v: line(1.0).1,
            prev: Some(line(0.0)),
            prev2: None,
        };
        assert!(near(linear.start(), line(2.0)));
        let alone = Seed {
            u: 0.3,
            v: 0.4,
            prev: None,
            prev2: None,
        };
        assert_eq!(alone.start(), (0.3, 0.4));
    }
}
