//! The STEP converter against OpenCASCADE's reading of the same files (the
//! reference data `tests/fixtures/step/NAME.json`, written by
//! `scripts/step-fixtures/make.py` at development time): points OCC samples
//! inside each face lie on a converted surface, inside its trim, to 1e-9 of
//! the model's size, and every converted face holds some of them; points of
//! the converted elementary surfaces lie on OCC's plane, cylinder, cone,
//! sphere or torus; rays hit where OCC's intersector says, entering with
//! d·n < 0 and leaving with d·n > 0; and rays from inside each closed solid,
//! aimed anywhere and at the trim curves where faces meet, never leak.

use crate::common;
use common::rng::Rng;
use glam::{DMat4, DVec2, DVec3};
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, Method, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::scene::{gltf_to_bytes, load_gltf_bytes, LoadOptions, Scene};
use patchtrace::trim::Trim;
use patchtrace_converters::step::read_step;
use patchtrace_model::{NurbsData, SceneData, SurfaceData};
use serde_json::Value;
use std::path::Path;

const MODELS: [&str; 5] = ["filleted_box", "holed_part", "loft", "revolved", "assembly"];

/// Millimetres (OCC's reading) to the converter's metres.
const MM: f64 = 1e-3;

fn fixture(name: &str) -> (SceneData, Value) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/step");
    let bytes = std::fs::read(dir.join(format!("{name}.step"))).unwrap();
    let import = read_step(&bytes, name).unwrap();
    assert!(import.warnings.is_empty(), "{name}: {:?}", import.warnings);
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap())
            .unwrap();
    (import.scene, json)
}

/// OCC's coordinates (STEP's, z up) in the converter's world (y up).
fn up(p: DVec3) -> DVec3 {
    DVec3::new(p.x, p.z, -p.y)
}

fn v3(v: &Value) -> DVec3 {
    DVec3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

/// Size of the model in metres: its box's diagonal.
fn size(json: &Value) -> f64 {
    (v3(&json["max"]) - v3(&json["min"])).length() * MM
}

/// A NURBS surface evaluated here, independently of the converter: de
/// Boor on homogeneous points, rows in u then the column in v.
fn eval(n: &NurbsData, u: f64, v: f64) -> DVec3 {
    fn de_boor(p: usize, knots: &[f64], pts: &[[f64; 4]], t: f64) -> [f64; 4] {
        let n = pts.len();
        let t = t.clamp(knots[p], knots[n]);
        let mut k = p;
        while k + 1 < n && knots[k + 1] <= t {
            k += 1;
        }
        let mut d: Vec<[f64; 4]> = (0..=p).map(|j| pts[k - p + j]).collect();
        for r in 1..=p {
            for j in (r..=p).rev() {
                let i = k - p + j;
                let (lo, hi) = (knots[i], knots[i + p + 1 - r]);
                let a = if hi > lo { (t - lo) / (hi - lo) } else { 0.0 };
                for c in 0..4 {
                    d[j][c] = (1.0 - a) * d[j - 1][c] + a * d[j][c];
                }
            }
        }
        d[p]
    }
    let (nu, nv) = n.count;
    let column: Vec<[f64; 4]> = (0..nv)
        .map(|j| {
            let row: Vec<[f64; 4]> = n.points[j * nu..(j + 1) * nu]
                .iter()
                .map(|p| [p[0] * p[3], p[1] * p[3], p[2] * p[3], p[3]])
                .collect();
            de_boor(n.degree.0, &n.knots_u, &row, u)
        })
        .collect();
    let h = de_boor(n.degree.1, &n.knots_v, &column, v);
    DVec3::new(h[0] / h[3], h[1] / h[3], h[2] / h[3])
}

fn domain(n: &NurbsData) -> ((f64, f64), (f64, f64)) {
    (
        (n.knots_u[n.degree.0], n.knots_u[n.count.0]),
        (n.knots_v[n.degree.1], n.knots_v[n.count.1]),
    )
}

/// Every converted surface placed in the world (metres), with its trim.
struct Placed {
    nurbs: NurbsData,
    m: DMat4,
    trim: Trim,
}

fn placed(scene: &SceneData) -> Vec<Placed> {
    let mut out = Vec::new();
    for o in &scene.objects {
        for t in std::iter::once(&o.transform).chain(&o.instances) {
            for s in &o.surfaces {
                let SurfaceData::Nurbs(n) = s else {
                    panic!("the converter writes NURBS")
                };
                out.push(Placed {
                    nurbs: n.clone(),
                    m: DMat4::from_cols_array(t),
                    trim: Trim::new(&n.trim, domain(n)),
                });
            }
        }
    }
    out
}

/// The parameters of the surface point nearest `p` (grid seeds, then
/// Gauss-Newton with difference derivatives from the best few), and its
/// distance.
///
/// Several seeds, because one can sit on the wrong copy of a seam: on a
/// closed cylinder the grid's first and last columns are the same line,
/// and a Newton step from the copy at one end of the range towards a point
/// just past the seam is clamped at that end for ever.
fn project(s: &Placed, p: DVec3) -> (DVec2, f64) {
    let ((u0, u1), (v0, v1)) = domain(&s.nurbs);
    let at = |q: DVec2| s.m.transform_point3(eval(&s.nurbs, q.x, q.y));
    let mut grid: Vec<(f64, DVec2)> = Vec::with_capacity(169);
    for i in 0..=12 {
        for j in 0..=12 {
            let q = DVec2::new(
                u0 + (u1 - u0) * i as f64 / 12.0,
                v0 + (v1 - v0) * j as f64 / 12.0,
            );
            grid.push(((at(q) - p).length(), q));
        }
    }
    grid.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (hu, hv) = (1e-7 * (u1 - u0), 1e-7 * (v1 - v0));
    let newton = |mut q: DVec2| {
        for _ in 0..60 {
            let f = at(q) - p;
            let su = (at(q + DVec2::new(hu, 0.0)) - at(q - DVec2::new(hu, 0.0))) / (2.0 * hu);
            let sv = (at(q + DVec2::new(0.0, hv)) - at(q - DVec2::new(0.0, hv))) / (2.0 * hv);
            // Damped (Levenberg-Marquardt): a pole's ∂P/∂u vanishes.
            let (a, b, c) = (su.dot(su), su.dot(sv), sv.dot(sv));
            let damp = 1e-9 * (a + c);
            let (a, c) = (a + damp, c + damp);
            let det = a * c - b * b;
            if !(det.abs() > 0.0) {
                break;
            }
            let (g0, g1) = (su.dot(f), sv.dot(f));
            q = DVec2::new(
                (q.x - (c * g0 - b * g1) / det).clamp(u0, u1),
                (q.y - (a * g1 - b * g0) / det).clamp(v0, v1),
            );
        }
        (q, (at(q) - p).length())
    };
    grid.iter()
        .take(4)
        .map(|&(_, q)| newton(q))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap()
}

/// The projection the reference tests rely on, checked against the closed
/// form on a whole cylinder (made here, not by the converter): points all
/// round it, and just either side of its seam, are found at distance 0
/// and at their height.
#[test]
fn the_projection_finds_points_either_side_of_a_seam() {
    // A unit cylinder 0 ≤ z ≤ 2 as four rational quadratic arcs in u.
    let w = std::f64::consts::FRAC_1_SQRT_2;
    let ring = [
        [1.0, 0.0, 1.0],
        [1.0, 1.0, w],
        [0.0, 1.0, 1.0],
        [-1.0, 1.0, w],
        [-1.0, 0.0, 1.0],
        [-1.0, -1.0, w],
        [0.0, -1.0, 1.0],
        [1.0, -1.0, w],
        [1.0, 0.0, 1.0],
    ];
    let points = [0.0, 2.0]
        .iter()
        .flat_map(|&z| ring.iter().map(move |c| [c[0], c[1], z, c[2]]))
        .collect();
    let h = std::f64::consts::FRAC_PI_2;
    let nurbs = NurbsData {
        degree: (2, 1),
        count: (9, 2),
        knots_u: vec![
            0.0,
            0.0,
            0.0,
            h,
            h,
            2.0 * h,
            2.0 * h,
            3.0 * h,
            3.0 * h,
            4.0 * h,
            4.0 * h,
            4.0 * h,
        ],
        knots_v: vec![0.0, 0.0, 2.0, 2.0],
        points,
        trim: Vec::new(),
    };
    let s = Placed {
        trim: Trim::new(&nurbs.trim, domain(&nurbs)),
        nurbs,
        m: DMat4::IDENTITY,
    };
    for k in 0..=40 {
        // Angles across the seam at 0 (and at 2π): −0.22 is the failing
        // holed-part sample's.
        let theta = [-0.22, 0.05, -0.01][k % 3] + std::f64::consts::TAU * (k / 3) as f64 / 14.0;
        let z = 0.1 + 1.8 * k as f64 / 40.0;
        let p = DVec3::new(theta.cos(), theta.sin(), z);
        let (q, d) = project(&s, p);
        assert!(d <= 1e-12, "{p}: {d:e} away at {q}");
        assert!((q.y - z).abs() <= 1e-12, "{p}: found at height {}", q.y);
    }
}

#[test]
fn occ_face_points_lie_on_converted_faces_inside_their_trims() {
    for name in MODELS {
        let (scene, json) = fixture(name);
        let tol = 1e-9 * size(&json);
        let surfaces = placed(&scene);
        // Which converted faces (placed) hold some OCC point.
        let mut used = vec![false; surfaces.len()];
        for (f, face) in json["faces"].as_array().unwrap().iter().enumerate() {
            for sample in face["samples"].as_array().unwrap() {
                let p = up(v3(&sample["p"]) * MM);
                let mut nearest = f64::INFINITY;
                let mut found = false;
                for (k, s) in surfaces.iter().enumerate() {
                    let (q, d) = project(s, p);
                    nearest = nearest.min(d);
                    if d <= tol && s.trim.contains(q.x, q.y) {
                        used[k] = true;
                        found = true;
                    }
                }
                assert!(found, "{name}: face {f} ({}): OCC's point {p} is on no converted face inside its trim (nearest surface {nearest:e} away, tolerance {tol:e})", face["type"]);
            }
        }
        // And the other way: no converted face is off the model.
        let stray: Vec<usize> = (0..used.len()).filter(|&k| !used[k]).collect();
        assert!(
            stray.is_empty(),
            "{name}: converted faces {stray:?} hold none of OCC's points"
        );
    }
}

/// Distance of `p` (mm) from OCC's elementary surface, `None` for others.
fn analytic_distance(face: &Value, p: DVec3) -> Option<f64> {
    let num = |k: &str| face[k].as_f64().unwrap();
    Some(match face["type"].as_str().unwrap() {
        "plane" => (p - v3(&face["origin"])).dot(v3(&face["normal"])).abs(),
        "cylinder" => {
            let (o, z) = (v3(&face["origin"]), v3(&face["axis"]));
            let d = p - o;
            ((d - z * d.dot(z)).length() - num("radius")).abs()
        }
        "cone" => {
            // Distance to the cone through the apex with its half-angle.
            let (apex, z, a) = (v3(&face["apex"]), v3(&face["axis"]), num("semi_angle"));
            let d = p - apex;
            let (h, r) = (d.dot(z), (d - z * d.dot(z)).length());
            (r * a.cos() - h.abs() * a.sin()).abs()
        }
        "sphere" => ((p - v3(&face["center"])).length() - num("radius")).abs(),
        "torus" => {
            let (o, z) = (v3(&face["center"]), v3(&face["axis"]));
            let d = p - o;
            let h = d.dot(z);
            let r = (d - z * h).length();
            ((r - num("major")).hypot(h) - num("minor")).abs()
        }
        _ => return None,
    })
}

#[test]
fn converted_elementary_faces_lie_on_occ_surfaces() {
    for name in ["filleted_box", "holed_part", "assembly"] {
        let (scene, json) = fixture(name);
        let tol = 1e-9 * size(&json) / MM;
        let faces = json["faces"].as_array().unwrap();
        for (k, s) in placed(&scene).iter().enumerate() {
            let ((u0, u1), (v0, v1)) = domain(&s.nurbs);
            let mut checked = 0;
            for i in 0..=10 {
                for j in 0..=10 {
                    let (u, v) = (
                        u0 + (u1 - u0) * i as f64 / 10.0,
                        v0 + (v1 - v0) * j as f64 / 10.0,
                    );
                    if !s.trim.contains(u, v) {
                        continue;
                    }
                    let w = s.m.transform_point3(eval(&s.nurbs, u, v)) / MM;
                    let p = DVec3::new(w.x, -w.z, w.y);
                    let d = faces
                        .iter()
                        .filter_map(|f| analytic_distance(f, p))
                        .fold(f64::INFINITY, f64::min);
                    assert!(
                        d <= tol,
                        "{name}: surface {k} at ({u}, {v}): {p} is {d:e} mm from every OCC surface"
                    );
                    checked += 1;
                }
            }
            assert!(
                checked > 0,
                "{name}: surface {k}: no grid point inside its trim"
            );
        }
    }
}

fn load(scene: &SceneData) -> Scene {
    let bytes = gltf_to_bytes(scene, false).unwrap();
    load_gltf_bytes(&bytes, Path::new("step.gltf"), &LoadOptions::default()).unwrap()
}

/// Every hit along a ray, nearest first, with its `d·n` (geometric normal).
fn all_hits(
    accel: &ExactAccel,
    o: DVec3,
    d: DVec3,
    gap: f64,
    ctx: &mut TraceContext,
) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut tmin = 0.0;
    while out.len() < 64 {
        let ray = Ray::with_range(o, d, tmin, f64::INFINITY);
        let Some(h) = accel.closest_hit(&ray, ctx) else {
            break;
        };
        let n = accel.interaction(&ray, &h).ng;
        out.push((h.t, d.dot(n)));
        tmin = h.t + gap;
    }
    out
}

#[test]
fn rays_hit_where_occ_says_entering_and_leaving() {
    for name in MODELS {
        let (scene, json) = fixture(name);
        let size = size(&json);
        let scene = load(&scene);
        for method in [Method::Clip, Method::Hybrid] {
            let accel = ExactAccel::new(
                &scene,
                ExactOptions {
                    method,
                    ..ExactOptions::default()
                },
            );
            let mut ctx = TraceContext::default();
            for (r, ray) in json["rays"].as_array().unwrap().iter().enumerate() {
                let (o, d) = (up(v3(&ray["o"]) * MM), up(v3(&ray["d"])));
                // Hits closer than this are one (an edge, touching parts).
                let same = 1e-7 * size;
                let mut occ: Vec<f64> = ray["t"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|t| t.as_f64().unwrap() * MM)
                    .collect();
                occ.dedup_by(|b, a| (*b - *a).abs() <= same);
                let ours = all_hits(&accel, o, d, same, &mut ctx);
                let ts: Vec<f64> = ours.iter().map(|h| h.0).collect();
                assert_eq!(
                    ts.len(),
                    occ.len(),
                    "{name} {method:?} ray {r}: hits at {ts:?}, OCC's at {occ:?}"
                );
                for (a, b) in ts.iter().zip(&occ) {
                    assert!(
                        (a - b).abs() <= 1e-7 * size,
                        "{name} {method:?} ray {r}: hit at {a}, OCC's at {b}"
                    );
                }
                if name != "assembly" {
                    // Separate solids: in, out, in, out.
                    assert_eq!(
                        ours.len() % 2,
                        0,
                        "{name} ray {r}: an odd number of hits {ours:?}"
                    );
                    for (k, (_, dn)) in ours.iter().enumerate() {
                        let entering = k % 2 == 0;
                        assert!(
                            if entering { *dn < 0.0 } else { *dn > 0.0 },
                            "{name} {method:?} ray {r}: hit {k} has d·n {dn} ({})",
                            if entering { "entering" } else { "leaving" }
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn no_ray_from_inside_leaks_at_the_edges() {
    for name in ["filleted_box", "holed_part", "loft", "revolved"] {
        let (data, json) = fixture(name);
        let size = size(&json);
        let surfaces = placed(&data);
        let scene = load(&data);
        let accel = ExactAccel::new(
            &scene,
            ExactOptions {
                method: Method::Hybrid,
                ..ExactOptions::default()
            },
        );
        let mut ctx = TraceContext::default();
        let mut rng = Rng(18);
        // Inside points: midway between OCC's entry and exit of a ray.
        let inside: Vec<DVec3> = json["rays"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|r| {
                let t = r["t"].as_array().unwrap();
                (t.len() >= 2).then(|| {
                    up((v3(&r["o"])
                        + v3(&r["d"]) * 0.5 * (t[0].as_f64().unwrap() + t[1].as_f64().unwrap()))
                        * MM)
                })
            })
            .take(12)
            .collect();
        assert!(inside.len() >= 6, "{name}");
        // Aims on the trim curves: where faces meet.
        let mut aims = Vec::new();
        for s in &surfaces {
            for l in &s.nurbs.trim {
                for c in l {
                    for q in &c.points[..1] {
                        aims.push(s.m.transform_point3(eval(&s.nurbs, q[0], q[1])));
                    }
                }
            }
        }
        let mut rays = 0;
        for &o in &inside {
            for k in 0..200 {
                let (d, aim) = if k % 2 == 0 {
                    let a = aims[rng.below(aims.len())];
                    (a - o, Some(a))
                } else {
                    (rng.unit(), None)
                };
                let h = accel.closest_hit(&Ray::new(o, d), &mut ctx);
                rays += 1;
                let Some(h) = h else {
                    panic!("{name}: a ray from {o} towards {d} (aimed at {aim:?}) leaks")
                };
                if aim.is_some() {
                    assert!(
                        h.t <= 1.0 + 1e-7 * size / d.length(),
                        "{name}: a ray from {o} aimed at the edge point {aim:?} passes it (t {})",
                        h.t
                    );
                }
            }
        }
        assert!(rays > 1000);
    }
}
