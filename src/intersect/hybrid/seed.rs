//! Ray coherence (§4, Fig. 6–7): the roots of the previous ray of a scanline
//! seed Newton for the next, and beyond the paper a seed or a Newton iterate
//! that leaves its patch through a shared edge carries on in the neighbour.

use super::Hybrid;
use crate::geometry::Ray;
use crate::intersect::{newton, NewtonOutcome, PatchHit, RayFrame};
use crate::scene::topology::{carry_across, Edge};
use crate::scene::ScenePatch;

/// A patch root of the previous ray, to start Newton from (§4, Fig. 7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Seed {
    pub u: f64,
    pub v: f64,
    /// The root before it, when this one came from Newton (for
    /// `P_i + (P_i − P_{i−1})`).
    pub prev: Option<(f64, f64)>,
}

impl Seed {
    /// Where Newton starts for the next ray (Fig. 7): `P_i` after clipping,
    /// `P_i + (P_i − P_{i−1})` after Newton.
    pub fn start(&self) -> (f64, f64) {
        match self.prev {
            Some((pu, pv)) => (2.0 * self.u - pu, 2.0 * self.v - pv),
            None => (self.u, self.v),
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
}

/// The coherence state of one thread: the previous ray's roots (seeds for
/// this ray), this ray's roots (seeds for the next), and the roots Newton
/// reached on a patch after crossing into it from a neighbour during this
/// ray.
#[derive(Debug, Default)]
pub struct Coherence {
    /// Seeds from the previous ray of the scanline, by patch.
    pub(super) prev: Vec<(u32, Seed)>,
    /// Seeds gathered for the next ray.
    pub(super) cur: Vec<(u32, Seed)>,
    /// Roots reached across an edge in the current ray.
    pub(super) handovers: Vec<Handover>,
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

    /// Record this ray's root on patch `p` as a seed for the next ray.
    pub(super) fn push_seed(&mut self, p: u32, h: &PatchHit, prev: Option<(f64, f64)>) {
        self.cur.push((
            p,
            Seed {
                u: h.u,
                v: h.v,
                prev,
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
        if let Some(s) = coherence.prev.iter().find(|s| s.0 == p) {
            if inside(s.1.start()) {
                return Some(s.1);
            }
        }
        let edges = self.neighbours.get(p as usize)?;
        for (e, m) in Edge::ALL.into_iter().zip(edges) {
            let Some(m) = m else { continue };
            let Some(q) = coherence.prev.iter().find(|s| s.0 == m.patch) else {
                continue;
            };
            let map = |uv: (f64, f64)| carry_across(uv, m.edge, m.reversed, e);
            let start = map(q.1.start());
            if inside(start) {
                let (u, v) = map((q.1.u, q.1.v));
                return Some(Seed {
                    u,
                    v,
                    prev: q.1.prev.map(map),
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
        let q = &patches[m.patch as usize].patch;
        match newton(q, frame, start, &self.newton) {
            NewtonOutcome::Converged(h, iters) if h.t > ray.tmin => Some((
                Handover {
                    patch: m.patch,
                    root: h,
                    prev: Some(map((seed.u, seed.v))),
                },
                iters,
            )),
            _ => None,
        }
    }
}
