//! Crossing cones: the rigorous form of the paper's Eq. 13. A cone bounds
//! the directions of `∂P/∂u × ∂P/∂v` over a piece; a ray its axis admits
//! crosses the piece at most once. Stored in 8 bytes of fixed point.

use super::build::Net;
use super::extreme::{keep_extreme_rays, ExtremeScratch};
use crate::geometry::min_num;
use crate::surface::RationalBezierPatch;
use glam::DVec3;

/// A cone holding every direction of `∂P/∂u × ∂P/∂v` over a piece of a
/// patch, bounded from its control net: the rigorous form of Eq. 13.
///
/// The paper's Eq. 13 (`tan α ≥ h/w`) assumes the slopes of a flat piece stay
/// near `h/w`; they need not (the teapot's bottom is flat by that measure, yet
/// its rim rises at 45°, and a camera ray crosses it twice). What Eq. 13 is
/// after is this: the ray's frame map `G = (n₁·P, n₂·P)` (the two planes
/// through the ray) is injective on the piece, so the ray meets it at most
/// once. For parameters `a ≠ b`, `G(b) − G(a) = Δu·Ā + Δv·B̄`, with `Ā` a
/// positive combination of values of `∂P/∂u` and `B̄` of `∂P/∂v` along the
/// segment, projected. The hodograph of a Bézier net lies in the cone of the
/// differences of consecutive control points; for a rational net,
/// `∂P/∂u = (w·∂H/∂u − ∂w/∂u·H) / w²` (`H` the homogeneous numerator), and
/// the polynomial in the brackets has Bernstein coefficients that span its
/// cone and, unlike all pairs of control points, close in on the true
/// derivative as a piece shrinks; when every generator pair has
/// `(A × B)·d` of one strict sign, `det(ΠĀ, ΠB̄) ≠ 0` and `G(a) = G(b)`
/// forces `a = b`. The cone bounds all those cross products, so one dot
/// product per ray decides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossingCone {
    /// Unit axis.
    pub axis: DVec3,
    /// Sine of the half-angle (above 1: no direction qualifies).
    pub sin_half: f64,
}

impl CrossingCone {
    /// The cone of a net's derivative cross products.
    pub fn of_patch(p: &RationalBezierPatch) -> Self {
        // One set of buffers per thread: a patch's cone is made the first
        // time a ray needs it, and in a scene of many small patches fresh
        // buffers for each took a third of the time.
        thread_local! {
            static SCRATCH: std::cell::RefCell<ConeScratch> = Default::default();
        }
        SCRATCH.with(|s| match s.try_borrow_mut() {
            Ok(mut s) => Self::of_net(&Net::of(p), &mut s),
            Err(_) => Self::of_net(&Net::of(p), &mut ConeScratch::default()),
        })
    }

    /// [`CrossingCone::of_patch`] for the control net `net`, with working
    /// buffers from the caller.
    pub(super) fn of_net(net: &Net, scratch: &mut ConeScratch) -> Self {
        let (n, m) = (net.n, net.m);
        // The Euclidean points, once (each costs a division).
        let ConeScratch {
            points,
            gu,
            gv,
            crosses,
            extreme,
        } = scratch;
        points.clear();
        points.extend(net.pts.iter().map(|h| h.truncate() / h.w));
        let points = &*points;
        let c = |i: usize, j: usize| points[j * (n + 1) + i];
        let w0 = net.at(0, 0).w;
        let polynomial = net.pts.iter().all(|h| (h.w - w0).abs() <= 1e-12 * w0.abs());
        // Rational nets: with separable weights (w_ij = a_i b_j: surfaces of
        // revolution, tori, spheres) the u-curve at any v has control points
        // that mix each column with the same coefficients, so the pairs
        // i < k of one row j span its derivative; otherwise the Bernstein
        // coefficients of the derivative's numerator do.
        let w = |i: usize, j: usize| net.at(i, j).w;
        let separable = !polynomial
            && (0..=n).all(|i| {
                (0..=m).all(|j| {
                    let x = w(i, 0) * w(0, j) / w0;
                    (w(i, j) - x).abs() <= 1e-12 * w(i, j).abs()
                })
            });
        if polynomial || separable {
            let kind = if polynomial {
                Generators::Consecutive
            } else {
                Generators::SameRow
            };
            derivative_generators(n, m, kind, c, gu);
            derivative_generators(m, n, kind, |j, i| c(i, j), gv);
        } else {
            // Homogeneous points about the first one, against cancellation.
            let origin = points[0];
            let h = |i: usize, j: usize| {
                let q = net.at(i, j);
                (q.w * (c(i, j) - origin), q.w)
            };
            numerator_generators(n, m, h, gu);
            numerator_generators(m, n, |j, i| h(i, j), gv);
        }
        // A zero generator adds nothing to a positive combination.
        gu.retain(|a| *a != DVec3::ZERO);
        gv.retain(|b| *b != DVec3::ZERO);
        if gu.is_empty() || gv.is_empty() {
            return CrossingCone::NONE;
        }
        // Only the extreme rays of each set span new products.
        keep_extreme_rays(gu, extreme);
        keep_extreme_rays(gv, extreme);
        // Every cross product, normalised, lane by lane (the u generators
        // side by side, so the loop runs on vector registers).
        let (ux, uy, uz) = soa(gu, &mut crosses.ux, &mut crosses.uy, &mut crosses.uz);
        let nu = ux.len();
        let total = nu * gv.len();
        let SoaCrosses { x, y, z, .. } = &mut crosses.out;
        x.resize(total, 0.0);
        y.resize(total, 0.0);
        z.resize(total, 0.0);
        let mut degenerate = false;
        for (k, b) in gv.iter().enumerate() {
            let (x, y, z) = (
                &mut x[k * nu..(k + 1) * nu],
                &mut y[k * nu..(k + 1) * nu],
                &mut z[k * nu..(k + 1) * nu],
            );
            for i in 0..nu {
                let cx = uy[i] * b.z - uz[i] * b.y;
                let cy = uz[i] * b.x - ux[i] * b.z;
                let cz = ux[i] * b.y - uy[i] * b.x;
                let len = (cx * cx + cy * cy + cz * cz).sqrt();
                // Parallel generators (len 0) have no strict sign for any
                // direction; NaN neither.
                degenerate |= !(len > 0.0);
                let inv = 1.0 / len;
                x[i] = cx * inv;
                y[i] = cy * inv;
                z[i] = cz * inv;
            }
        }
        if degenerate {
            return CrossingCone::NONE;
        }
        let sum = DVec3::new(x.iter().sum(), y.iter().sum(), z.iter().sum());
        // No axis when the unit products cancel.
        let Some(axis) = sum.try_normalize() else {
            return CrossingCone::NONE;
        };
        // Half-angle from the widest product; its sine, or beyond 1 when the
        // cone opens past a hemisphere.
        let mut cos_min = f64::INFINITY;
        for i in 0..total {
            cos_min = min_num(cos_min, x[i] * axis.x + y[i] * axis.y + z[i] * axis.z);
        }
        let sin_half = if cos_min <= 0.0 {
            2.0
        } else {
            (1.0 - cos_min * cos_min).max(0.0).sqrt()
        };
        // Rounding of the generators and products: a few ulps of slack.
        CrossingCone {
            axis,
            sin_half: sin_half + 1e-12,
        }
    }

    /// The cone that admits no direction.
    pub const NONE: CrossingCone = CrossingCone {
        axis: DVec3::Z,
        sin_half: 2.0,
    };

    /// Whether a ray along `d` meets the piece at most once: `(A × B)·d` of
    /// one strict sign over the whole cone.
    #[inline]
    pub fn single_crossing(&self, d: DVec3) -> bool {
        self.axis.dot(d).abs() > self.sin_half * d.length()
    }
}

/// Which control-point differences span a net's derivative along one
/// direction (see [`CrossingCone`]).
#[derive(Clone, Copy)]
enum Generators {
    /// Polynomial: consecutive points of each row (the hodograph).
    Consecutive,
    /// Rational with separable weights: every pair `i < k` within a row.
    SameRow,
}

/// Working buffers of [`CrossingCone::of_patch`], reused across the nodes
/// of a grid's build.
#[derive(Default)]
pub(super) struct ConeScratch {
    points: Vec<DVec3>,
    gu: Vec<DVec3>,
    gv: Vec<DVec3>,
    crosses: CrossBuffers,
    extreme: ExtremeScratch,
}

/// The u generators and the unit cross products, component by component.
#[derive(Default)]
struct CrossBuffers {
    ux: Vec<f64>,
    uy: Vec<f64>,
    uz: Vec<f64>,
    out: SoaCrosses,
}

/// Unit cross products, component by component.
#[derive(Default)]
struct SoaCrosses {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
}

/// `v`'s components into `x`, `y`, `z` (cleared first).
fn soa<'a>(
    v: &[DVec3],
    x: &'a mut Vec<f64>,
    y: &'a mut Vec<f64>,
    z: &'a mut Vec<f64>,
) -> (&'a [f64], &'a [f64], &'a [f64]) {
    x.clear();
    y.clear();
    z.clear();
    for a in v {
        x.push(a.x);
        y.push(a.y);
        z.push(a.z);
    }
    (x, y, z)
}

/// The generators of the derivative along a direction with `along + 1`
/// points, of nets with `across + 1` rows, into `g` (cleared first);
/// `at(i, j)` is point `i` along row `j`.
fn derivative_generators(
    along: usize,
    across: usize,
    kind: Generators,
    at: impl Fn(usize, usize) -> DVec3,
    g: &mut Vec<DVec3>,
) {
    g.clear();
    match kind {
        Generators::Consecutive => {
            for j in 0..=across {
                for i in 0..along {
                    g.push(at(i + 1, j) - at(i, j));
                }
            }
        }
        Generators::SameRow => {
            for i in 0..along {
                for k in i + 1..=along {
                    for j in 0..=across {
                        g.push(at(k, j) - at(i, j));
                    }
                }
            }
        }
    }
}

/// The Bernstein coefficients of `w·∂H/∂t − ∂w/∂t·H` (the numerator of a
/// rational net's derivative along a direction with `along + 1` points, of
/// degree `(2·along − 1, 2·across)`), into `g` (cleared first), each up to a
/// positive factor; `at(i, j)` is point `i` along row `j` as `(w·P, w)`.
fn numerator_generators(
    along: usize,
    across: usize,
    at: impl Fn(usize, usize) -> (DVec3, f64),
    g: &mut Vec<DVec3>,
) {
    let (ku, kv) = (2 * along, 2 * across + 1);
    g.clear();
    g.resize(ku * kv, DVec3::ZERO);
    // The product of w (degree (along, across)) with ∂H/∂t (degree
    // (along − 1, across)), less ∂w/∂t times H, term by term: the product
    // of Bernstein polynomials B_i^a·B_k^b is C(a,i)C(b,k)/C(a+b,i+k) times
    // B_{i+k}^{a+b}, and the common factor 1/C(a+b, i+k) of a coefficient is
    // dropped (a positive factor leaves its direction).
    for jl in 0..=across {
        for jr in 0..=across {
            let cj = binomial(across, jl) * binomial(across, jr);
            for il in 0..=along {
                let (hl, wl) = at(il, jl);
                let ci = binomial(along, il) * cj;
                for ir in 0..along {
                    let (h0, w0) = at(ir, jr);
                    let (h1, w1) = at(ir + 1, jr);
                    let term = wl * (h1 - h0) - (w1 - w0) * hl;
                    g[(jl + jr) * ku + il + ir] += ci * binomial(along - 1, ir) * term;
                }
            }
        }
    }
}

/// `C(n, k)` as a float (degrees are small).
fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |c, i| c * (n - i) as f64 / (i + 1) as f64)
}

/// A crossing cone as stored, in 8 bytes: the axis in fixed point
/// (`q = round(S·axis)`, `S = 32767`, each component off by at most ½) and
/// the sine in the same scale, rounded up with room for the axis's rounding:
/// `|q·d| > σ|d|` then implies `|axis·d| > sin_half·|d|` for the true cone,
/// since `|q − S·axis| ≤ ½√3 < 1`.
#[derive(Clone, Copy, Debug)]
pub(super) struct StoredCone {
    axis: [i16; 3],
    sin_scaled: u16,
}

/// The fixed-point scale of [`StoredCone`].
const CONE_SCALE: f64 = 32767.0;

impl StoredCone {
    pub(super) fn new(c: &CrossingCone) -> Self {
        let a = c.axis.normalize_or(DVec3::Z);
        // A cone opening past a hemisphere (sine above 1) admits nothing;
        // u16::MAX exceeds any |q·d| / |d| (at most about S).
        let sigma = (CONE_SCALE * (c.sin_half + 1e-6) + 1.0).ceil();
        StoredCone {
            axis: [a.x, a.y, a.z].map(|x| (x * CONE_SCALE).round() as i16),
            sin_scaled: if c.sin_half >= 1.0 || sigma >= u16::MAX as f64 {
                u16::MAX
            } else {
                sigma as u16
            },
        }
    }

    #[inline]
    pub(super) fn single_crossing(&self, d: DVec3) -> bool {
        let q = DVec3::new(
            self.axis[0] as f64,
            self.axis[1] as f64,
            self.axis[2] as f64,
        );
        q.dot(d).abs() > self.sin_scaled as f64 * d.length()
    }
}
