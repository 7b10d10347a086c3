//! Hard cases: degree extremes. Planar and bilinear (1, 1) patches (an
//! oblique parallelogram and the saddle z = xy, which lines cross twice)
//! against their closed forms; the sphere elevated exactly to degree (15, 2)
//! and (15, 15); and a NURBS sphere with double interior knots, split into
//! its Bézier pieces. The sphere nets run the unit sphere's battery:
//! transversal, grazing, silhouette, seam and from-centre rays.
//!
//! Each case is three tests, one per method (`case::clip`,
//! `case::hybrid_full`, `case::hybrid_simple`; see `hard_case!`). The
//! harness, the independent references and the rules (what "correct" means)
//! are in `tests/common/hard/`; figures are printed with
//! `cargo test --test hard -- --nocapture`.

use crate::common;
use common::hard::*;
use glam::DVec3;
use patchtrace::geometry::Ray;
use patchtrace_converters::generate::sphere_patches;
use patchtrace_model::PatchData;
use std::f64::consts::{PI, TAU};
use std::time::Instant;

/// The plane `n̂·(x − p0) = 0` restricted to the parallelogram
/// `p0 + a·eu + b·ev`, `(a, b) ∈ [0, 1]²`: `t` is linear; `tangency` is the
/// in-plane distance of the crossing from the boundary times the incidence
/// (how far the line passes from the nearest edge, to first order).
fn plane_answer(p0: DVec3, eu: DVec3, ev: DVec3, r: &Ray) -> Answer {
    let n = eu.cross(ev).normalize();
    let dn = r.d.dot(n);
    let sin = dn.abs() / r.d.length();
    let mut a = Answer {
        t: None,
        sin,
        tangency: f64::INFINITY,
        contact: None,
        brute: false,
        undecided: false,
    };
    if sin < 1e-12 {
        a.tangency = 0.0;
        return a;
    }
    let t = (p0 - r.o).dot(n) / dn;
    // (a, b) of the crossing, by the dual basis of (eu, ev) in the plane.
    let x = r.at(t) - p0;
    let (g11, g12, g22) = (eu.dot(eu), eu.dot(ev), ev.dot(ev));
    let det = g11 * g22 - g12 * g12;
    let (xu, xv) = (x.dot(eu), x.dot(ev));
    let ca = (g22 * xu - g12 * xv) / det;
    let cb = (g11 * xv - g12 * xu) / det;
    // Distance from the boundary lines: |coordinate − edge| × height.
    let (hu, hv) = (det.sqrt() / ev.length(), det.sqrt() / eu.length());
    let edge = (ca.abs().min((1.0 - ca).abs()) * hu).min(cb.abs().min((1.0 - cb).abs()) * hv);
    a.tangency = edge * sin;
    a.contact = Some(t);
    if t > r.tmin && t < r.tmax && (0.0..=1.0).contains(&ca) && (0.0..=1.0).contains(&cb) {
        a.t = Some(t);
    }
    a
}

/// The hyperbolic paraboloid `z = x·y` over `[0, 1]²` (the bilinear patch
/// with corners (0,0,0), (1,0,0), (0,1,0), (1,1,1)): along the ray
/// `f(t) = (ox + t dx)(oy + t dy) − (oz + t dz)` is a quadratic, solved in
/// the stable form and polished by two Newton steps on `f` itself. A root's
/// conditioning is `|f'(t)| / (|d|·|∇g|)` (g = xy − z); `tangency` is the
/// smallest of: the distance of each root in the window from the square's
/// boundary (times its incidence), and the clearance `|g|/|∇g|` at the
/// vertex of the parabola when that lies over the square.
fn saddle_answer(r: &Ray) -> Answer {
    let (o, d) = (r.o, r.d);
    let dl = d.length();
    let qa = d.x * d.y;
    let qb = o.x * d.y + o.y * d.x - d.z;
    let qc = o.x * o.y - o.z;
    let f = |t: f64| (o.x + t * d.x) * (o.y + t * d.y) - (o.z + t * d.z);
    let fp = |t: f64| 2.0 * qa * t + qb;
    let grad = |p: DVec3| DVec3::new(p.y, p.x, -1.0);
    let polish = |mut t: f64| {
        for _ in 0..2 {
            let s = fp(t);
            if s != 0.0 {
                t -= f(t) / s;
            }
        }
        t
    };
    let mut roots = Vec::new();
    if qa == 0.0 {
        if qb != 0.0 {
            roots.push(polish(-qc / qb));
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let q = -0.5 * (qb + qb.signum() * disc.sqrt());
            if q != 0.0 {
                roots.push(polish(q / qa));
                roots.push(polish(qc / q));
            } else {
                roots.push(0.0);
            }
        }
    }
    roots.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let inside = |p: DVec3| (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y);
    let mut a = Answer {
        t: None,
        sin: 0.0,
        tangency: f64::INFINITY,
        contact: None,
        brute: false,
        undecided: false,
    };
    for &t in &roots {
        if !(t > r.tmin && t < r.tmax) {
            continue;
        }
        let p = r.at(t);
        let g = grad(p);
        let sin = (fp(t) / (dl * g.length())).abs();
        let edge =
            p.x.abs()
                .min((1.0 - p.x).abs())
                .min(p.y.abs().min((1.0 - p.y).abs()));
        if edge * sin.max(1e-300) < a.tangency {
            a.tangency = edge * sin;
            a.contact = Some(t);
        }
        if a.t.is_none() && inside(p) {
            a.t = Some(t);
            a.sin = sin;
        }
    }
    if qa != 0.0 {
        let tv = -qb / (2.0 * qa);
        let p = r.at(tv);
        let ex = 1e-6;
        if tv > r.tmin && tv < r.tmax && p.x > -ex && p.x < 1.0 + ex && p.y > -ex && p.y < 1.0 + ex
        {
            let clear = f(tv).abs() / grad(p).length();
            if clear < a.tangency {
                a.tangency = clear;
                a.contact = Some(tv);
            }
        }
    }
    a
}

hard_case!(planar_and_bilinear_patches);

fn planar_and_bilinear_patches(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0x3c6ef372fe94f82b);
    let mut all = Vec::new();
    // An oblique parallelogram (degree (1, 1), weights 1).
    let (p0, eu, ev) = (
        DVec3::new(0.3, -0.2, 0.1),
        DVec3::new(1.0, 0.2, -0.3),
        DVec3::new(-0.25, 0.8, 0.5),
    );
    let pd = patchtrace_converters::generate::flat_patch(p0.into(), eu.into(), ev.into());
    let scene = scene_of(&[pd], |p| p);
    let mut e = Engine::new(method, &scene, TOL, eu.length().max(ev.length()));
    let nrm = eu.cross(ev).normalize();
    e.dist = Some(Box::new(move |p: DVec3| (p - p0).dot(nrm).abs()));
    let mut t = Tally::default();
    for k in 0..3000 {
        let (a, b) = (rng.range(-0.2, 1.2), rng.range(-0.2, 1.2));
        let p = p0 + a * eu + b * ev;
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        let w = rng.hemisphere(side * nrm, 1e-3);
        let r = ray(p + rng.range(0.2, 3.0) * w, -rng.log_range(0.25, 4.0) * w);
        check_into(&mut e, &mut t, &r, &plane_answer(p0, eu, ev, &r), "plane");
    }
    // Scanlines across the parallelogram and over its edges (a = −0.01 …
    // 1.01 at fixed b), at decreasing incidence.
    for &c in &[0.9, 0.1, 1e-2, 1e-3] {
        let (ta, _) = nrm.any_orthonormal_pair();
        let w = (c * nrm + (1.0 - c * c).sqrt() * ta).normalize();
        let b = rng.range(0.0, 1.0);
        for k in 0..1000 {
            let a = -0.01 + 1.02 * k as f64 / 999.0;
            let p = p0 + a * eu + b * ev;
            let r = ray(p + 2.0 * w, -w);
            check_into(
                &mut e,
                &mut t,
                &r,
                &plane_answer(p0, eu, ev, &r),
                "plane scanline",
            );
        }
        flush(&mut e, &mut t);
    }
    flush(&mut e, &mut t);
    all.push(("plane (1,1)".to_string(), t));

    // The saddle z = xy.
    let pd = PatchData {
        degree: (1, 1),
        points: vec![
            [0.0, 0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0, 1.0],
        ],
        trim: Vec::new(),
    };
    let scene = scene_of(&[pd], |p| p);
    let mut e = Engine::new(method, &scene, TOL, 1.5);
    e.dist = Some(Box::new(|p: DVec3| {
        (p.x * p.y - p.z).abs() / DVec3::new(p.y, p.x, -1.0).length()
    }));
    let mut t = Tally::default();
    let mut doubles = 0;
    for k in 0..3000 {
        let (x, y) = (rng.range(-0.1, 1.1), rng.range(-0.1, 1.1));
        let p = DVec3::new(x, y, x * y);
        let n = DVec3::new(-y, -x, 1.0).normalize();
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        let w = if k % 3 == 2 {
            rng.unit() // anything: many of these cross the saddle twice
        } else {
            rng.hemisphere(side * n, 1e-3)
        };
        let r = ray(p + rng.range(0.2, 3.0) * w, -rng.log_range(0.25, 4.0) * w);
        let want = saddle_answer(&r);
        let out = check_into(&mut e, &mut t, &r, &want, "saddle");
        if let (Some(h), Some(tw)) = (out.accel, want.t) {
            let rr = Ray::with_range(r.o, r.d, tw * (1.0 + 1e-6), f64::INFINITY);
            if saddle_answer(&rr).t.is_some() && h.t < tw * (1.0 + 1e-6) {
                doubles += 1;
            }
        }
    }
    // Scanlines of parallel rays across the saddle (sweeps in x, several
    // directions, including near-asymptotic ones that cross it twice).
    for _ in 0..6 {
        let dn = rng.unit();
        let (e1, _) = dn.any_orthonormal_pair();
        let base = DVec3::new(0.5, 0.5, 0.25) - 3.0 * dn;
        for k in 0..800 {
            let s = -1.0 + 2.0 * k as f64 / 799.0;
            let r = ray(base + s * e1, dn);
            check_into(&mut e, &mut t, &r, &saddle_answer(&r), "saddle scanline");
        }
        flush(&mut e, &mut t);
    }
    flush(&mut e, &mut t);
    eprintln!("saddle: {doubles} rays with a second root behind the first");
    assert!(
        doubles > 50,
        "the saddle must be crossed twice often ({doubles})"
    );
    all.push(("saddle (1,1)".to_string(), t));
    eprintln!("planar/bilinear: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}

/// Raise the degree in u of a tensor net (homogeneous points, u fastest) by
/// one: `Q_i = i/(n+1)·P_{i−1} + (1 − i/(n+1))·P_i`, i = 0..=n+1.
fn elevate_u(n: usize, m: usize, h: &[[f64; 4]]) -> Vec<[f64; 4]> {
    let mut out = Vec::with_capacity((n + 2) * (m + 1));
    for j in 0..=m {
        let row = &h[j * (n + 1)..(j + 1) * (n + 1)];
        for i in 0..=n + 1 {
            let a = i as f64 / (n + 1) as f64;
            let mut q = [0.0; 4];
            for c in 0..4 {
                let lo = if i > 0 { row[i - 1][c] } else { 0.0 };
                let hi = if i <= n { row[i][c] } else { 0.0 };
                q[c] = a * lo + (1.0 - a) * hi;
            }
            out.push(q);
        }
    }
    out
}

/// Transpose a tensor net of (n+1)×(m+1) points (u fastest → v fastest).
fn transpose(n: usize, m: usize, h: &[[f64; 4]]) -> Vec<[f64; 4]> {
    let mut out = Vec::with_capacity(h.len());
    for i in 0..=n {
        for j in 0..=m {
            out.push(h[j * (n + 1) + i]);
        }
    }
    out
}

/// A patch elevated exactly to degree `(du, dv)` (homogeneous points).
fn elevate(pd: &PatchData, du: usize, dv: usize) -> PatchData {
    let (mut n, mut m) = pd.degree;
    let mut h: Vec<[f64; 4]> = pd
        .points
        .iter()
        .map(|p| [p[0] * p[3], p[1] * p[3], p[2] * p[3], p[3]])
        .collect();
    while n < du {
        h = elevate_u(n, m, &h);
        n += 1;
    }
    h = transpose(n, m, &h);
    while m < dv {
        h = elevate_u(m, n, &h);
        m += 1;
    }
    h = transpose(m, n, &h);
    PatchData {
        degree: (n, m),
        points: h
            .iter()
            .map(|q| [q[0] / q[3], q[1] / q[3], q[2] / q[3], q[3]])
            .collect(),
        trim: Vec::new(),
    }
}

/// The unit sphere's battery for a scene that represents it exactly
/// (whatever the degree or the patch layout, as long as its seams lie on the
/// meridians x = 0, y = 0 and the equator): transversal rays, grazing series
/// (α = 1e-1 … 1e-8 at one point, traced in order), silhouette scanlines
/// (0.99R … 1.01R), seam and corner rays nudged ±3 ulps, and rays from the
/// centre (none may escape).
fn unit_sphere_battery(
    method: &MethodUnderTest,
    scene: &patchtrace::scene::Scene,
    name: &str,
    rng: &mut Rng,
    n_rays: usize,
) -> Vec<(String, Tally)> {
    let sph = Sphere {
        c: DVec3::ZERO,
        r: 1.0,
    };
    let mut e = Engine::new(method, scene, TOL, 1.0);
    e.dist = Some(Box::new(|p: DVec3| (p.length() - 1.0).abs()));
    let mut all = Vec::new();
    let mut t = Tally::default();
    for _ in 0..n_rays {
        let n = rng.unit();
        let w = rng.hemisphere(n, 1e-3);
        let r = ray(n + rng.range(0.2, 3.0) * w, -rng.log_range(0.25, 4.0) * w);
        check_into(
            &mut e,
            &mut t,
            &r,
            &sph.answer(&r),
            &format!("{name} transversal"),
        );
    }
    flush(&mut e, &mut t);
    all.push((format!("{name} transversal"), t));
    let mut t = Tally::default();
    for _ in 0..n_rays / 16 {
        let n = rng.unit();
        let tg = rng.tangent(n);
        for k in 1..=8 {
            let r = grazing_ray(n, n, tg, 10f64.powi(-k), 2.0, 1.0);
            check_into(
                &mut e,
                &mut t,
                &r,
                &sph.answer(&r),
                &format!("{name} grazing 1e-{k}"),
            );
        }
        flush(&mut e, &mut t);
    }
    for _ in 0..2 {
        let dn = rng.unit();
        let ee = rng.tangent(dn);
        for k in 0..n_rays / 2 {
            let s = 0.99 + 0.02 * k as f64 / (n_rays / 2 - 1) as f64;
            let r = ray(s * ee - 3.0 * dn, dn);
            check_into(
                &mut e,
                &mut t,
                &r,
                &sph.answer(&r),
                &format!("{name} silhouette"),
            );
        }
        flush(&mut e, &mut t);
    }
    all.push((format!("{name} grazing/silhouette"), t));
    let mut t = Tally::default();
    // Seam grid: along each seam curve in order (meridians and the equator),
    // the same direction per line so consecutive rays are coherent.
    for line in 0..12 {
        let w0 = rng.unit();
        for k in 0..n_rays / 12 {
            let s = k as f64 / (n_rays / 12) as f64;
            let (p, across) = match line % 3 {
                0 => {
                    let th = (s - 0.5) * PI * 0.999;
                    let (c, z) = (th.cos(), th.sin());
                    match line % 4 {
                        0 => (DVec3::new(c, 0.0, z), DVec3::Y),
                        1 => (DVec3::new(0.0, c, z), DVec3::X),
                        2 => (DVec3::new(-c, 0.0, z), DVec3::Y),
                        _ => (DVec3::new(0.0, -c, z), DVec3::X),
                    }
                }
                1 => {
                    let ph = s * TAU;
                    (DVec3::new(ph.cos(), ph.sin(), 0.0), DVec3::Z)
                }
                _ => (
                    [DVec3::X, DVec3::Y, -DVec3::X, -DVec3::Y][k % 4],
                    rng.unit(),
                ),
            };
            let p = nudge(p, across, (k % 7) as i32 - 3);
            let n = p.normalize();
            let w = if w0.dot(n) > 1e-3 {
                w0
            } else {
                rng.hemisphere(n, 1e-3)
            };
            let r = ray(p + rng.range(0.2, 4.0) * w, -w);
            let want = sph.answer(&r);
            assert!(want.t.is_some());
            check_into(&mut e, &mut t, &r, &want, &format!("{name} seam"));
        }
        flush(&mut e, &mut t);
    }
    let mut escapes = 0;
    for _ in 0..n_rays / 4 {
        let r = ray(DVec3::ZERO, rng.unit() * rng.log_range(0.25, 4.0));
        let out = check_into(
            &mut e,
            &mut t,
            &r,
            &sph.answer(&r),
            &format!("{name} from centre"),
        );
        escapes += out.accel.is_none() as usize + out.clip.is_none() as usize;
    }
    flush(&mut e, &mut t);
    assert_eq!(escapes, 0, "{name}: rays escaped from the centre");
    all.push((format!("{name} seams/centre"), t));
    all
}

hard_case!(degree_15_sphere_by_exact_elevation);

fn degree_15_sphere_by_exact_elevation(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0xbb67ae8584caa73b);
    let mut all = Vec::new();
    for (du, dv, n_rays) in [(15, 2, 320), (15, 15, 160)] {
        let pds: Vec<PatchData> = sphere_patches(1.0)
            .iter()
            .map(|p| elevate(p, du, dv))
            .collect();
        // The elevation is exact: every net evaluates to the sphere.
        let scene = scene_of(&pds, |p| p);
        for sp in &scene.patches {
            assert_eq!(sp.patch.degree(), (du, dv));
            for k in 0..=10 {
                for l in 0..=10 {
                    let q = sp.patch.eval(k as f64 / 10.0, l as f64 / 10.0);
                    assert!(
                        (q.length() - 1.0).abs() < 1e-14,
                        "elevated net off the sphere: {q:?}"
                    );
                }
            }
        }
        let s = Instant::now();
        all.extend(unit_sphere_battery(
            method,
            &scene,
            &format!("sphere ({du},{dv})"),
            &mut rng,
            n_rays,
        ));
        eprintln!("sphere ({du},{dv}): {:.2?}", s.elapsed());
    }
    eprintln!("degree 15: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}

hard_case!(nurbs_sphere_with_double_interior_knots);

fn nurbs_sphere_with_double_interior_knots(method: &MethodUnderTest) {
    use patchtrace::surface::NurbsSurface;
    let start = Instant::now();
    let mut rng = Rng(0x510e527fade682d1);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // The unit circle: 9 points, weights 1, √2/2 alternating; knots
    // [0,0,0,1,1,2,2,3,3,4,4,4]/4 (double interior knots). The meridian: a
    // half circle, 5 points, knots [0,0,0,1,1,2,2,2]/2.
    let circle = [
        ([1.0, 0.0], 1.0),
        ([1.0, 1.0], h),
        ([0.0, 1.0], 1.0),
        ([-1.0, 1.0], h),
        ([-1.0, 0.0], 1.0),
        ([-1.0, -1.0], h),
        ([0.0, -1.0], 1.0),
        ([1.0, -1.0], h),
        ([1.0, 0.0], 1.0),
    ];
    let meridian = [
        ([0.0, -1.0], 1.0),
        ([1.0, -1.0], h),
        ([1.0, 0.0], 1.0),
        ([1.0, 1.0], h),
        ([0.0, 1.0], 1.0),
    ];
    let mut pts = Vec::new();
    for &([rho, z], wm) in &meridian {
        for &([cx, cy], wc) in &circle {
            pts.push([rho * cx + 0.0, rho * cy + 0.0, z, wc * wm]);
        }
    }
    let ku: Vec<f64> = [0., 0., 0., 1., 1., 2., 2., 3., 3., 4., 4., 4.]
        .iter()
        .map(|k| k / 4.0)
        .collect();
    let kv: Vec<f64> = [0., 0., 0., 1., 1., 2., 2., 2.]
        .iter()
        .map(|k| k / 2.0)
        .collect();
    let nurbs = NurbsSurface::from_euclidean((2, 2), (9, 5), ku, kv, &pts).unwrap();
    let pieces = nurbs.to_bezier();
    assert_eq!(pieces.len(), 8, "one Bézier piece per knot span pair");
    let scene =
        patchtrace::scene::Scene::from_patches(pieces.iter().map(|p| p.patch.clone()).collect());
    // Rays aimed exactly at the interior-knot seams are in the battery (the
    // u knots are the meridians x = 0 / y = 0, the v knot the equator).
    let all = unit_sphere_battery(method, &scene, "NURBS sphere", &mut rng, 2400);
    eprintln!("NURBS sphere: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}
