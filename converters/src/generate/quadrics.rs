//! Exact quadric patches: the unit circle as rational quadratic arcs, the
//! exact surface of revolution of a rational profile along it, and from those
//! the torus and the sphere; also the flat parallelogram patch.

use patchtrace_model::PatchData;
use std::f64::consts::FRAC_1_SQRT_2;

/// A rational quadratic control point in a plane: `(point, weight)`.
type Planar = ([f64; 2], f64);

/// The unit circle as three 120° rational quadratic arcs, counter-clockwise
/// from (1, 0): an arc of angle 2θ has its middle control point on the
/// bisector at radius 1/cos θ with weight cos θ (θ = 60°: radius 2, weight ½).
/// The last point repeats the first so that neighbouring arcs share it exactly.
fn circle_120() -> [Planar; 7] {
    let s = 0.75f64.sqrt(); // sin 60° = √3/2
    [
        ([1.0, 0.0], 1.0),
        ([1.0, 2.0 * s], 0.5),
        ([-0.5, s], 1.0),
        ([-2.0, 0.0], 0.5),
        ([-0.5, -s], 1.0),
        ([1.0, -2.0 * s], 0.5),
        ([1.0, 0.0], 1.0),
    ]
}

/// The unit circle as four 90° rational quadratic arcs, counter-clockwise from
/// (1, 0): corners at radius √2 with weight cos 45° = √2/2.
fn circle_90() -> [Planar; 9] {
    let h = FRAC_1_SQRT_2;
    [
        ([1.0, 0.0], 1.0),
        ([1.0, 1.0], h),
        ([0.0, 1.0], 1.0),
        ([-1.0, 1.0], h),
        ([-1.0, 0.0], 1.0),
        ([-1.0, -1.0], h),
        ([0.0, -1.0], 1.0),
        ([1.0, -1.0], h),
        ([1.0, 0.0], 1.0),
    ]
}

/// Revolves a rational quadratic profile in the (ρ, z) half-plane about the z
/// axis along the rational quadratic unit circle `circle`.
///
/// The tensor product of the two rational curves is exact: with control points
/// `(ρ_j c_i, z_j)` and weights `w_i w_j`, the rational surface factorises into
/// `(ρ(v) c(u), z(v))`. u runs around the axis (counter-clockwise seen from
/// +z) and v along the profile; with the profile counter-clockwise around the
/// solid in the (ρ, z) plane, ∂P/∂u × ∂P/∂v points outward. Both lists hold
/// `2k + 1` points (k arcs, consecutive arcs sharing an end point). Patch
/// `b * arcs(circle) + a` is circle arc `a` × profile arc `b`.
fn revolve(circle: &[Planar], profile: &[Planar]) -> Vec<PatchData> {
    let mut patches = Vec::new();
    for b in 0..profile.len() / 2 {
        for a in 0..circle.len() / 2 {
            let mut points = Vec::with_capacity(9);
            for &([rho, z], wp) in &profile[2 * b..2 * b + 3] {
                for &([cx, cy], wc) in &circle[2 * a..2 * a + 3] {
                    // `+ 0.0` turns -0.0 (from ρ = 0 at poles) into +0.0.
                    points.push([rho * cx + 0.0, rho * cy + 0.0, z, wc * wp]);
                }
            }
            patches.push(PatchData {
                degree: (2, 2),
                points,
                trim: Vec::new(),
            });
        }
    }
    patches
}

/// An exact torus about the z axis, centred at the origin, as 12 rational
/// biquadratic patches.
///
/// `major` is the radius of the tube's centre circle, `minor` the tube radius
/// (a ring torus needs `major > minor > 0`; other values still give the
/// rational surface, self-intersecting or degenerate). u runs around the
/// main circle in three 120° arcs (middle weight ½), v around the tube in four
/// 90° arcs (middle weight √2/2), starting at the outer equator and going up
/// first; ∂P/∂u × ∂P/∂v points away from the tube's centre circle. Patch
/// `b * 3 + a` is main arc `a` (from a·120°) × tube arc `b` (from b·90°). Shared
/// edges have identical control points, so the surface is watertight by equal
/// coordinates.
pub fn torus_patches(major: f64, minor: f64) -> Vec<PatchData> {
    let (big, r) = (major, minor);
    let h = FRAC_1_SQRT_2;
    // The tube circle centred at (ρ, z) = (R, 0), counter-clockwise from the outer equator.
    let tube: [Planar; 9] = [
        ([big + r, 0.0], 1.0),
        ([big + r, r], h),
        ([big, r], 1.0),
        ([big - r, r], h),
        ([big - r, 0.0], 1.0),
        ([big - r, -r], h),
        ([big, -r], 1.0),
        ([big + r, -r], h),
        ([big + r, 0.0], 1.0),
    ];
    revolve(&circle_120(), &tube)
}

/// An exact sphere centred at the origin as 8 rational biquadratic patches.
///
/// u runs around the z axis in four 90° arcs, v from the south pole (0, 0, -r)
/// to the north pole in two 90° arcs (all middle weights √2/2). The pole rows
/// are collapsed edges: patches 0–3 have their first row at the south pole,
/// patches 4–7 their last row at the north pole. ∂P/∂u × ∂P/∂v points outward.
pub fn sphere_patches(radius: f64) -> Vec<PatchData> {
    let r = radius;
    let h = FRAC_1_SQRT_2;
    let meridian: [Planar; 5] = [
        ([0.0, -r], 1.0),
        ([r, -r], h),
        ([r, 0.0], 1.0),
        ([r, r], h),
        ([0.0, r], 1.0),
    ];
    revolve(&circle_90(), &meridian)
}

/// An exact flat parallelogram as a degree (1, 1) Bézier patch: corners
/// `origin`, `origin + edge_u`, `origin + edge_v`, `origin + edge_u + edge_v`.
/// Its front (∂P/∂u × ∂P/∂v) is `edge_u × edge_v`.
pub fn flat_patch(origin: [f64; 3], edge_u: [f64; 3], edge_v: [f64; 3]) -> PatchData {
    let at = |a: f64, b: f64| {
        [
            origin[0] + a * edge_u[0] + b * edge_v[0],
            origin[1] + a * edge_u[1] + b * edge_v[1],
            origin[2] + a * edge_u[2] + b * edge_v[2],
            1.0,
        ]
    };
    PatchData {
        degree: (1, 1),
        points: vec![at(0.0, 0.0), at(1.0, 0.0), at(0.0, 1.0), at(1.0, 1.0)],
        trim: Vec::new(),
    }
}
