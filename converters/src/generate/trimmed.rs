//! The trimmed scene ([`trimmed_scene`]): CAD-style trimmed faces, exact.
//! A flat plate with two round holes and two curved ones (a cubic B-spline
//! blob and a lens of two circular arcs), and a closed solid: a cylinder
//! cut at a slant, its side a trimmed NURBS surface, capped by a trimmed
//! disc below and a trimmed ellipse on the slanted cut, each face trimmed
//! to its own exact copy of the shared edges ([`slanted_cylinder`]).

use super::pieces::{ceramic, floor, gold, point_light};
use super::quadrics::flat_patch;
use patchtrace_model::{
    CameraData, MaterialData, NurbsData, ObjectData, PatchData, SceneData, SurfaceData,
    TrimCurveData, TrimLoopData, IDENTITY,
};
use std::f64::consts::FRAC_1_SQRT_2;

/// The unit circle as a clamped rational quadratic B-spline, 9 points
/// `(cos, sin, w)`, starting at angle 0 counter-clockwise.
const CIRCLE: [[f64; 3]; 9] = [
    [1.0, 0.0, 1.0],
    [1.0, 1.0, FRAC_1_SQRT_2],
    [0.0, 1.0, 1.0],
    [-1.0, 1.0, FRAC_1_SQRT_2],
    [-1.0, 0.0, 1.0],
    [-1.0, -1.0, FRAC_1_SQRT_2],
    [0.0, -1.0, 1.0],
    [1.0, -1.0, FRAC_1_SQRT_2],
    [1.0, 0.0, 1.0],
];

/// The circle's knots: four quarter spans.
const CIRCLE_KNOTS: [f64; 12] = [0.0, 0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0, 4.0, 4.0, 4.0];

/// A full circle about `c` of radius `r` in a surface's `(u, v)` domain, as
/// one trim curve (a loop by itself).
pub fn circle_trim(c: [f64; 2], r: f64) -> TrimCurveData {
    TrimCurveData {
        degree: 2,
        points: CIRCLE
            .iter()
            .map(|p| [c[0] + r * p[0], c[1] + r * p[1], p[2]])
            .collect(),
        knots: Some(CIRCLE_KNOTS.to_vec()),
    }
}

/// A straight trim curve from `a` to `b`.
pub fn line_trim(a: [f64; 2], b: [f64; 2]) -> TrimCurveData {
    TrimCurveData {
        degree: 1,
        points: vec![[a[0], a[1], 1.0], [b[0], b[1], 1.0]],
        knots: None,
    }
}

/// The boundary of `[u0, u1] × [v0, v1]` as a loop of four lines.
pub fn rectangle_trim(u: (f64, f64), v: (f64, f64)) -> TrimLoopData {
    vec![
        line_trim([u.0, v.0], [u.1, v.0]),
        line_trim([u.1, v.0], [u.1, v.1]),
        line_trim([u.1, v.1], [u.0, v.1]),
        line_trim([u.0, v.1], [u.0, v.0]),
    ]
}

/// The plate's trim: its outline and four holes.
fn plate_trim() -> Vec<TrimLoopData> {
    // A blob: a clamped cubic B-spline through nothing in particular,
    // closed by ending where it starts.
    let blob = TrimCurveData {
        degree: 3,
        points: vec![
            [0.62, 0.2, 1.0],
            [0.8, 0.12, 1.0],
            [0.9, 0.3, 2.0],
            [0.78, 0.42, 1.0],
            [0.66, 0.34, 0.5],
            [0.55, 0.45, 1.0],
            [0.62, 0.2, 1.0],
        ],
        knots: Some(vec![0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 4.0, 4.0, 4.0]),
    };
    // A lens: two circular arcs (rational quadratics) between two points.
    let (a, b) = ([0.2, 0.78], [0.5, 0.62]);
    let arc = |from: [f64; 2], to: [f64; 2], side: f64| {
        // The arc bulges to `side` of from → to; its middle control point
        // lies on the bisector, weight cos(half-angle) of 45°.
        let m = [0.5 * (from[0] + to[0]), 0.5 * (from[1] + to[1])];
        let d = [to[0] - from[0], to[1] - from[1]];
        let n = [-d[1] * side * 0.5, d[0] * side * 0.5];
        TrimCurveData {
            degree: 2,
            points: vec![
                [from[0], from[1], 1.0],
                [m[0] + n[0], m[1] + n[1], FRAC_1_SQRT_2],
                [to[0], to[1], 1.0],
            ],
            knots: None,
        }
    };
    vec![
        rectangle_trim((0.0, 1.0), (0.0, 1.0)),
        vec![circle_trim([0.27, 0.3], 0.14)],
        vec![circle_trim([0.78, 0.76], 0.1)],
        vec![blob],
        vec![arc(a, b, 1.0), arc(b, a, 1.0)],
    ]
}

/// The Bernstein coefficients of degree 3 of those of degree 2.
fn elevate(c: [f64; 3]) -> [f64; 4] {
    [
        c[0],
        (c[0] + 2.0 * c[1]) / 3.0,
        (2.0 * c[1] + c[2]) / 3.0,
        c[2],
    ]
}

/// A cylinder about the vertical through `(cx, cz)`, radius `r`, standing
/// on `y = 0`, cut by the plane `y = h0 + k·(x − cx)`: three trimmed faces
/// that close a solid.
///
/// The side is a NURBS surface, `u ∈ [0, 4]` around (the circle's four
/// spans), `v ∈ [0, 1]` up to a height `H` above the cut; its trim follows
/// the cut exactly: on span `i`, with the circle's `x = X(s)/W(s)`
/// (quadratic over quadratic, `s = u − i`), the cut is
/// `v = (h0 + k·r·X/W) / H`, a rational cubic in `s` (`u·W` is cubic). The
/// caps are flat bilinear squares around the disc and the ellipse, trimmed
/// by the circle inscribed in their `[0, 1]²`. In exact arithmetic every
/// shared edge is the same curve on both faces.
pub fn slanted_cylinder(cx: f64, cz: f64, r: f64, h0: f64, k: f64) -> Vec<SurfaceData> {
    let height = h0 + k.abs() * r + 0.25 * r;
    // Side: (x, z) = (r cos, −r sin), so ∂u × ∂v points outward.
    let mut points = Vec::with_capacity(18);
    for y in [0.0, height] {
        for p in CIRCLE {
            points.push([cx + r * p[0], y, cz - r * p[1], p[2]]);
        }
    }
    let top = |h: f64| (h0 + k * r * h) / height;
    // The cut, span by span from u = 4 back to u = 0.
    let mut cut = Vec::new();
    for i in (0..4).rev() {
        let w = [CIRCLE[2 * i][2], CIRCLE[2 * i + 1][2], CIRCLE[2 * i + 2][2]];
        let xw = [
            CIRCLE[2 * i][0] * w[0],
            CIRCLE[2 * i + 1][0] * w[1],
            CIRCLE[2 * i + 2][0] * w[2],
        ];
        let w3 = elevate(w);
        let x3 = elevate(xw);
        // s·W in degree 3: s·B²_j = (j + 1)/3 · B³_{j+1}.
        let sw = [0.0, w[0] / 3.0, 2.0 * w[1] / 3.0, w[2]];
        let mut seg: Vec<[f64; 3]> = (0..4)
            .map(|j| {
                let uh = i as f64 * w3[j] + sw[j];
                let vh = (h0 * w3[j] + k * r * x3[j]) / height;
                [uh / w3[j], vh / w3[j], w3[j]]
            })
            .collect();
        // Pin the span's ends to the exact knot values.
        seg[0][0] = i as f64;
        seg[3][0] = (i + 1) as f64;
        seg.reverse();
        cut.push(TrimCurveData {
            degree: 3,
            points: seg,
            knots: None,
        });
    }
    let (v4, v0) = (top(CIRCLE[8][0]), top(CIRCLE[0][0]));
    let mut side_loop = vec![
        line_trim([0.0, 0.0], [4.0, 0.0]),
        line_trim([4.0, 0.0], [4.0, v4]),
    ];
    side_loop.extend(cut);
    side_loop.push(line_trim([0.0, v0], [0.0, 0.0]));
    let side = NurbsData {
        degree: (2, 1),
        count: (9, 2),
        knots_u: CIRCLE_KNOTS.to_vec(),
        knots_v: vec![0.0, 0.0, 1.0, 1.0],
        points,
        trim: vec![side_loop],
    };
    let disc = vec![vec![circle_trim([0.5, 0.5], 0.5)]];
    // Bottom: facing down (x along u, z along v).
    let mut bottom = flat_patch(
        [cx - r, 0.0, cz - r],
        [2.0 * r, 0.0, 0.0],
        [0.0, 0.0, 2.0 * r],
    );
    bottom.trim = disc.clone();
    // Top: on the cut plane, facing up (x along u, −z along v).
    let mut cap = flat_patch(
        [cx - r, h0 - k * r, cz + r],
        [2.0 * r, 2.0 * k * r, 0.0],
        [0.0, 0.0, -2.0 * r],
    );
    cap.trim = disc;
    vec![
        SurfaceData::Nurbs(side),
        SurfaceData::Bezier(bottom),
        SurfaceData::Bezier(cap),
    ]
}

/// The flat plate with holes: a square of side `size` at height `y`,
/// centred at (`cx`, `cz`), facing up.
pub fn holed_plate(cx: f64, cz: f64, y: f64, size: f64) -> PatchData {
    let h = 0.5 * size;
    let mut p = flat_patch([cx - h, y, cz + h], [size, 0.0, 0.0], [0.0, 0.0, -size]);
    p.trim = plate_trim();
    p
}

/// The trimmed scene: the holed plate raised above a floor (its holes show
/// the floor and cast shaped shadows) and the slanted cylinder in gold.
pub fn trimmed_scene() -> SceneData {
    const FLOOR: usize = 0;
    const PLATE: usize = 1;
    const GOLD: usize = 2;
    let object = |name: &str, surfaces: Vec<SurfaceData>, material: usize| ObjectData {
        name: name.to_string(),
        surfaces,
        material,
        transform: IDENTITY,
        instances: Vec::new(),
    };
    let target = [0.0, 0.3, 0.0];
    SceneData {
        objects: vec![
            object(
                "plate",
                vec![SurfaceData::Bezier(holed_plate(-0.55, 0.0, 0.32, 1.1))],
                PLATE,
            ),
            object(
                "cut cylinder",
                slanted_cylinder(0.65, -0.1, 0.32, 0.62, 0.6),
                GOLD,
            ),
        ],
        meshes: vec![floor("floor", 4.0, 0.0, 0.0, 0.0, FLOOR)],
        materials: vec![
            MaterialData::diffuse("floor", [0.6, 0.6, 0.62], 0.6),
            ceramic(),
            gold(),
        ],
        camera: Some(CameraData::y_up([0.35, 1.75, 2.3], target, 0.7, 4.0 / 3.0)),
        lights: vec![
            point_light("key", [1.2, 2.6, 1.6], target, 1.0),
            point_light("fill", [-2.0, 1.8, 1.2], target, 0.35),
        ],
    }
}
