//! Crossing cones: the rigorous form of the paper's Eq. 13. A cone bounds
//! the directions of `∂P/∂u × ∂P/∂v` over a piece; a ray its axis admits
//! crosses the piece at most once. Stored in 8 bytes of fixed point.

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
/// differences of consecutive control points (all pairs `P_kl − P_ij`,
/// `i < k`, for a rational net: Floater's form of the rational derivative
/// has non-negative coefficients); when every generator pair has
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
        Self::of_patch_with(p, &mut ConeScratch::default())
    }

    /// [`CrossingCone::of_patch`] with working buffers from the caller.
    pub(super) fn of_patch_with(p: &RationalBezierPatch, scratch: &mut ConeScratch) -> Self {
        let (n, m) = p.degree();
        // The Euclidean points, once (each costs a division).
        let ConeScratch {
            points,
            gu,
            gv,
            crosses,
        } = scratch;
        points.clear();
        points.extend(p.homogeneous_points().iter().map(|h| h.truncate() / h.w));
        let points = &*points;
        let c = |i: usize, j: usize| points[j * (n + 1) + i];
        let w0 = p.control_point(0, 0).w;
        let polynomial = p
            .homogeneous_points()
            .iter()
            .all(|h| (h.w - w0).abs() <= 1e-12 * w0.abs());
        // Rational nets: every pair i < k along a direction. With separable
        // weights (w_ij = a_i b_j: surfaces of revolution, tori, spheres) the
        // u-curve at any v has control points that mix each column with the
        // same coefficients, so pairs stay in one row j; otherwise any two
        // rows mix (and likewise along v).
        let w = |i: usize, j: usize| p.control_point(i, j).w;
        let separable = !polynomial
            && (0..=n).all(|i| {
                (0..=m).all(|j| {
                    let x = w(i, 0) * w(0, j) / w0;
                    (w(i, j) - x).abs() <= 1e-12 * w(i, j).abs()
                })
            });
        let kind = match (polynomial, separable) {
            (true, _) => Generators::Consecutive,
            (false, true) => Generators::SameRow,
            (false, false) => Generators::AnyRows,
        };
        derivative_generators(n, m, kind, c, gu);
        derivative_generators(m, n, kind, |j, i| c(i, j), gv);
        // A zero generator adds nothing to a positive combination.
        gu.retain(|a| *a != DVec3::ZERO);
        gv.retain(|b| *b != DVec3::ZERO);
        crosses.clear();
        let mut sum = DVec3::ZERO;
        for a in gu.iter() {
            for b in gv.iter() {
                let x = a.cross(*b);
                let len = x.length();
                if !(len > 0.0) {
                    // Parallel generators: no strict sign for any direction.
                    return CrossingCone::NONE;
                }
                let u = x / len;
                sum += u;
                crosses.push(u);
            }
        }
        // No generator pair (an empty sum) or cancelling ones: no axis.
        let Some(axis) = sum.try_normalize() else {
            return CrossingCone::NONE;
        };
        // Half-angle from the widest generator; its sine, or beyond 1 when
        // the cone opens past a hemisphere.
        let cos_min = crosses
            .iter()
            .map(|u| u.dot(axis))
            .fold(f64::INFINITY, min_num);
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
    /// Rational: every pair `i < k`, from any two rows.
    AnyRows,
}

/// Working buffers of [`CrossingCone::of_patch`], reused across the nodes
/// of a grid's build.
#[derive(Default)]
pub(super) struct ConeScratch {
    points: Vec<DVec3>,
    gu: Vec<DVec3>,
    gv: Vec<DVec3>,
    crosses: Vec<DVec3>,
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
        Generators::SameRow | Generators::AnyRows => {
            for i in 0..along {
                for k in i + 1..=along {
                    for j in 0..=across {
                        if let Generators::SameRow = kind {
                            g.push(at(k, j) - at(i, j));
                        } else {
                            for l in 0..=across {
                                g.push(at(k, l) - at(i, j));
                            }
                        }
                    }
                }
            }
        }
    }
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
