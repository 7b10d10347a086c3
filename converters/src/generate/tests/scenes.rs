//! Tests of the generated scenes: scene-wide checks (valid data, nothing
//! below the floor, lights, framing), then the teapot, rings, mirrors and
//! gallery scenes one by one, and their determinism.

use super::*;
use crate::generate::rings::{rings_layout, Ring};
use crate::generate::{gallery_scene, mirrors_scene, rings_scene, teapot_scene, torus_patches};
use patchtrace_model::{CameraData, LightKind, SceneData};
use std::f64::consts::PI;

// ----- scene-wide checks -----

fn check_surface_data(s: &SurfaceData) {
    match s {
        SurfaceData::Bezier(p) => {
            assert_eq!(p.points.len(), (p.degree.0 + 1) * (p.degree.1 + 1));
            for q in &p.points {
                assert!(q.iter().all(|c| c.is_finite()) && q[3] > 0.0, "{q:?}");
            }
        }
        SurfaceData::Nurbs(n) => {
            let ((p, q), (nu, nv)) = (n.degree, n.count);
            assert_eq!(n.knots_u.len(), nu + p + 1);
            assert_eq!(n.knots_v.len(), nv + q + 1);
            assert_eq!(n.points.len(), nu * nv);
            for k in [&n.knots_u, &n.knots_v] {
                assert!(k.windows(2).all(|w| w[0] <= w[1]), "knots {k:?}");
            }
            for q in &n.points {
                assert!(q.iter().all(|c| c.is_finite()) && q[3] > 0.0, "{q:?}");
            }
        }
    }
}

/// Structural validity, floor contact and camera framing.
fn check_scene(scene: &SceneData) {
    let materials = scene.materials.len();
    for o in &scene.objects {
        assert!(o.material < materials, "{}", o.name);
        assert!(!o.surfaces.is_empty(), "{}", o.name);
        assert!(o.transform.iter().all(|c| c.is_finite()));
        // Affine: the bottom row (elements 3, 7, 11, 15) is 0 0 0 1.
        let bottom = [
            o.transform[3],
            o.transform[7],
            o.transform[11],
            o.transform[15],
        ];
        assert_eq!(bottom, [0.0, 0.0, 0.0, 1.0], "{}", o.name);
        o.surfaces.iter().for_each(check_surface_data);
        // Nothing below the floor.
        for p in samples(o, 9) {
            assert!(p[1] >= -1e-9, "{} goes below the floor: {p:?}", o.name);
        }
    }
    for m in &scene.meshes {
        assert!(m.material < materials);
        assert_eq!(m.positions.len(), m.normals.len());
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let n = m.normals[t[0] as usize];
            assert!((norm(n) - 1.0).abs() < 1e-12);
            assert!(
                dot(cross(sub(b, a), sub(c, a)), n) > 0.0,
                "clockwise triangle"
            );
        }
    }
    for l in &scene.lights {
        assert!(l.intensity.is_finite() && l.intensity > 0.0);
        assert_eq!(l.color, [1.0, 1.0, 1.0]);
    }
    // Point lights give an illuminance of 1-4 lux at the centre of the
    // objects shown (mirrors excluded).
    let shown: Vec<[f64; 3]> = scene
        .objects
        .iter()
        .filter(|o| !o.name.starts_with("mirror"))
        .flat_map(|o| samples(o, 5))
        .collect();
    let (lo, hi) = bounds(&shown);
    let centre = [
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    ];
    let lux: f64 = scene
        .lights
        .iter()
        .filter_map(|l| match l.kind {
            LightKind::Point { position } => {
                Some(l.intensity / dot(sub(position, centre), sub(position, centre)))
            }
            _ => None,
        })
        .sum();
    assert!((1.0..=4.0).contains(&lux), "illuminance {lux}");
    // The objects shown are all in view; mirrors (backdrops) may reach out
    // of the frame, but their centres are in view.
    let camera = scene.camera.as_ref().expect("camera");
    assert_framed(camera, &shown);
    for o in scene
        .objects
        .iter()
        .filter(|o| o.name.starts_with("mirror"))
    {
        assert_in_view(camera, &[front(o).0]);
    }
}

/// Every point is inside the view frustum, and together they fill at
/// least half of the frame's width or height.
fn assert_framed(c: &CameraData, points: &[[f64; 3]]) {
    let (lo, hi) = assert_in_view(c, points);
    let fill = ((hi[0] - lo[0]) / 2.0).max((hi[1] - lo[1]) / 2.0);
    assert!(fill >= 0.5, "content fills only {fill} of the frame");
}

/// Every point is inside the view frustum; returns the bounds of their
/// image in frame coordinates ([-1, 1]²).
fn assert_in_view(c: &CameraData, points: &[[f64; 3]]) -> ([f64; 2], [f64; 2]) {
    let f = sub(c.target, c.eye);
    let f = f.map(|x| x / norm(f));
    let right = cross(f, c.up);
    let right = right.map(|x| x / norm(right));
    let up = cross(right, f);
    let ty = (0.5 * c.yfov).tan();
    let tx = ty * c.aspect;
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &p in points {
        let d = sub(p, c.eye);
        let z = dot(d, f);
        assert!(z > 0.0, "{p:?} behind the camera");
        let (x, y) = (dot(d, right) / z / tx, dot(d, up) / z / ty);
        assert!(
            x.abs() <= 1.0 && y.abs() <= 1.0,
            "{p:?} out of view: ({x}, {y})"
        );
        lo = [lo[0].min(x), lo[1].min(y)];
        hi = [hi[0].max(x), hi[1].max(y)];
    }
    (lo, hi)
}

/// The front of a surface at its centre, in world space.
fn front(o: &ObjectData) -> ([f64; 3], [f64; 3]) {
    let s = &o.surfaces[0];
    let p = apply(&o.transform, eval_surface(s, 0.5, 0.5));
    (p, apply_dir(&o.transform, fd_normal(s, 0.5, 0.5)))
}

#[test]
fn teapot_scene_places_and_frames_the_teapot() {
    let scene = teapot_scene(teapot());
    check_scene(&scene);
    assert_eq!(scene.objects.len(), 1);
    let o = &scene.objects[0];
    assert_eq!(o.surfaces.len(), 32);
    // z up -> y up: the data's vertical becomes +y (scaled), the spout
    // (+x in the data) stays at +x.
    let up = apply_dir(&o.transform, [0.0, 0.0, 1.0]);
    assert!(cosine(up, [0.0, 1.0, 0.0]) > 1.0 - 1e-12);
    let spout = apply(&o.transform, [3.525, 0.0, 2.49375]);
    let handle = apply(&o.transform, [-3.0, 0.0, 1.8]);
    assert!(spout[0] > 0.0 && handle[0] < 0.0);
    // Standing on the floor: lowest point (the bottom centre) at y = 0.
    let (lo, _) = bounds(&samples(o, 9));
    assert!(lo[1].abs() < 1e-12, "{lo:?}");
    let c = scene.camera.as_ref().unwrap();
    assert_eq!(c.aspect, 1.0);
    // Seen from the front (+z), left (-x) and above.
    let d = sub(c.eye, c.target);
    assert!(d[0] < 0.0 && d[1] > 0.0 && d[2] > 0.0);
}

#[test]
fn teapot_scene_survives_empty_input() {
    let scene = teapot_scene(Vec::new());
    assert!(scene.camera.unwrap().eye.iter().all(|c| c.is_finite()));
}

/// World points of a ring's tube centre circle.
fn centre_circle(ring: &Ring, n: usize) -> Vec<[f64; 3]> {
    let m = ring.transform().to_cols_array();
    (0..n)
        .map(|k| {
            let t = 2.0 * PI * k as f64 / n as f64;
            apply(&m, [ring.major * t.cos(), ring.major * t.sin(), 0.0])
        })
        .collect()
}

#[test]
fn rings_scene_has_24_tori() {
    let scene = rings_scene();
    check_scene(&scene);
    assert_eq!(scene.objects.len(), 24);
    let layout = rings_layout();
    assert_eq!(layout.len(), 24);
    for (o, ring) in scene.objects.iter().zip(&layout) {
        assert_eq!(o.surfaces.len(), 12);
        assert_eq!(o.transform, ring.transform().to_cols_array());
        // The object's surface is the ring's torus placed by the transform.
        let m = &o.transform;
        for p in samples(o, 5) {
            let local = sub(p, [m[12], m[13], m[14]]);
            let axis = [m[8], m[9], m[10]];
            let z = dot(local, axis);
            let rho = (dot(local, local) - z * z).max(0.0).sqrt();
            let implicit = (rho - ring.major).powi(2) + z * z - ring.minor.powi(2);
            assert!(implicit.abs() < 1e-12, "{}", o.name);
        }
    }
    let used: std::collections::BTreeSet<usize> =
        scene.objects.iter().map(|o| o.material).collect();
    assert!(used.len() >= 3, "a few materials");
}

#[test]
fn rings_do_not_intersect_each_other_or_the_floor() {
    let layout = rings_layout();
    let n = 1024;
    let circles: Vec<Vec<[f64; 3]>> = layout.iter().map(|r| centre_circle(r, n)).collect();
    for (a, ra) in layout.iter().enumerate() {
        // The solid torus is the set of points within `minor` of the centre
        // circle; the lowest point is the circle's lowest minus `minor`.
        // Sampling overestimates minima by at most major·π/n.
        let slack = ra.major * PI / n as f64;
        let low = circles[a]
            .iter()
            .map(|p| p[1])
            .fold(f64::INFINITY, f64::min);
        assert!(low - ra.minor - slack >= 0.0, "ring {a} in the floor");
        for b in a + 1..layout.len() {
            let rb = &layout[b];
            let reach = ra.major + ra.minor + rb.major + rb.minor;
            if distance(ra.centre, rb.centre) > reach {
                continue;
            }
            let slack = (ra.major + rb.major) * PI / n as f64;
            let mut closest = f64::INFINITY;
            for p in &circles[a] {
                for q in &circles[b] {
                    closest = closest.min(distance(*p, *q));
                }
            }
            assert!(
                closest - slack > ra.minor + rb.minor,
                "rings {a} and {b} intersect: circles {closest} apart"
            );
        }
    }
}

#[test]
fn chain_links_are_interlocked() {
    // Each standing link's centre circle passes through the hole of its
    // flat neighbours and vice versa: the circles are linked, which for
    // disjoint tori means the links cannot come apart. Test: the segment
    // across the flat link's hole (its disc) is crossed by the standing
    // link's circle exactly once.
    let links = &rings_layout()[..9];
    for pair in links.windows(2) {
        for (disc, other) in [(&pair[0], &pair[1]), (&pair[1], &pair[0])] {
            let m = disc.transform().to_cols_array();
            let axis = apply_dir(&m, [0.0, 0.0, 1.0]);
            let circle = centre_circle(other, 4096);
            let mut crossings = 0;
            for k in 0..circle.len() {
                let (p, q) = (circle[k], circle[(k + 1) % circle.len()]);
                let (hp, hq) = (
                    dot(sub(p, disc.centre), axis),
                    dot(sub(q, disc.centre), axis),
                );
                if (hp < 0.0) != (hq < 0.0) {
                    let t = hp / (hp - hq);
                    let x = [0, 1, 2].map(|c| p[c] + t * (q[c] - p[c]));
                    if distance(x, disc.centre) < disc.major {
                        crossings += 1;
                    }
                }
            }
            assert_eq!(crossings, 1);
        }
    }
}

#[test]
fn mirrors_scene_has_two_perpendicular_flat_mirrors_facing_the_objects() {
    let scene = mirrors_scene(teapot());
    check_scene(&scene);
    let mirrors: Vec<&ObjectData> = scene
        .objects
        .iter()
        .filter(|o| o.name.starts_with("mirror"))
        .collect();
    assert_eq!(mirrors.len(), 2);
    let fronts: Vec<_> = mirrors.iter().map(|o| front(o)).collect();
    assert!(
        cosine(fronts[0].1, fronts[1].1).abs() < 1e-12,
        "perpendicular"
    );
    for (m, o) in mirrors.iter().zip(&fronts) {
        assert_eq!(m.surfaces.len(), 1);
        assert!(matches!(&m.surfaces[0], SurfaceData::Bezier(p) if p.degree == (1, 1)));
        let mat = &scene.materials[m.material];
        assert_eq!(mat.metallic, 1.0);
        assert!(mat.roughness <= 0.05);
        // Every other object lies in front of the mirror's plane.
        for other in scene
            .objects
            .iter()
            .filter(|x| !x.name.starts_with("mirror"))
        {
            for p in samples(other, 7) {
                assert!(
                    dot(sub(p, o.0), o.1) > 0.0,
                    "{} behind {}",
                    other.name,
                    m.name
                );
            }
        }
    }
    let floor = &scene.materials[scene.meshes[0].material];
    assert_eq!(floor.metallic, 1.0);
    assert!(floor.roughness <= 0.1 && (0.3..=0.7).contains(&floor.base_color[0]));
    assert!(scene
        .objects
        .iter()
        .any(|o| o.name == "teapot" && o.surfaces.len() == 32));
    assert_objects_apart(&scene);
}

/// Objects that are not mirrors have disjoint (sampled) bounding boxes.
fn assert_objects_apart(scene: &SceneData) {
    let boxes: Vec<_> = scene
        .objects
        .iter()
        .filter(|o| !o.name.starts_with("mirror"))
        .map(|o| (o.name.clone(), bounds(&samples(o, 9))))
        .collect();
    for (a, (na, ba)) in boxes.iter().enumerate() {
        for (nb, bb) in &boxes[a + 1..] {
            assert!(!boxes_overlap(ba, bb, 0.01), "{na} and {nb} overlap");
        }
    }
}

#[test]
fn gallery_has_14_curved_nurbs_mirrors_behind_the_objects() {
    let scene = gallery_scene(teapot());
    check_scene(&scene);
    let mirrors: Vec<&ObjectData> = scene
        .objects
        .iter()
        .filter(|o| matches!(o.surfaces.as_slice(), [SurfaceData::Nurbs(_)]))
        .collect();
    assert_eq!(mirrors.len(), 14);
    let others: Vec<&ObjectData> = scene
        .objects
        .iter()
        .filter(|o| {
            !o.surfaces
                .iter()
                .any(|s| matches!(s, SurfaceData::Nurbs(_)))
        })
        .collect();
    let inner: Vec<[f64; 3]> = others.iter().flat_map(|o| samples(o, 7)).collect();
    let (lo, hi) = bounds(&inner);
    let centre = [
        0.5 * (lo[0] + hi[0]),
        0.5 * (lo[1] + hi[1]),
        0.5 * (lo[2] + hi[2]),
    ];
    for m in &mirrors {
        let SurfaceData::Nurbs(n) = &m.surfaces[0] else {
            unreachable!()
        };
        assert_eq!(n.degree, (3, 3));
        assert_eq!(n.count, (5, 4));
        assert_eq!(n.knots_u, [0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0]);
        assert!(n.points.iter().any(|q| q[3] != 1.0), "rational");
        assert!(scene.materials[m.material].metallic == 1.0);
        // Faces the objects, and is curved: the centre bulges out of the
        // plane of the corners.
        let (p, nrm) = front(m);
        assert!(cosine(nrm, sub(centre, p)) > 0.5, "{} faces away", m.name);
        let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
            .map(|(u, v)| apply(&m.transform, eval_nurbs(n, u, v)));
        let mid = [0, 1, 2].map(|c| corners.iter().map(|q| q[c]).sum::<f64>() / 4.0);
        let bulge = dot(sub(p, mid), nrm) / norm(nrm);
        assert!(bulge > 0.02, "{} is flat ({bulge})", m.name);
    }
    // The whole backdrop is in view.
    let camera = scene.camera.as_ref().unwrap();
    for m in &mirrors {
        assert_in_view(camera, &samples(m, 9));
    }
    // Mirrors do not touch each other or the objects.
    let panel_points: Vec<Vec<[f64; 3]>> = mirrors.iter().map(|m| samples(m, 12)).collect();
    for a in 0..panel_points.len() {
        for b in a + 1..panel_points.len() {
            let closest = panel_points[a]
                .iter()
                .flat_map(|p| panel_points[b].iter().map(move |q| distance(*p, *q)))
                .fold(f64::INFINITY, f64::min);
            assert!(
                closest > 0.01,
                "{} and {} touch",
                mirrors[a].name,
                mirrors[b].name
            );
        }
        let closest = panel_points[a]
            .iter()
            .flat_map(|p| inner.iter().map(move |q| distance(*p, *q)))
            .fold(f64::INFINITY, f64::min);
        assert!(
            closest > 0.3,
            "{} too close to the objects",
            mirrors[a].name
        );
    }
    let glass = others
        .iter()
        .find(|o| scene.materials[o.material].transmission == 1.0)
        .expect("a glass object");
    assert_eq!(glass.surfaces.len(), 8);
    assert_objects_apart(&scene);
}

#[test]
fn generators_are_deterministic() {
    assert_eq!(rings_scene(), rings_scene());
    assert_eq!(teapot_scene(teapot()), teapot_scene(teapot()));
    assert_eq!(mirrors_scene(teapot()), mirrors_scene(teapot()));
    assert_eq!(gallery_scene(teapot()), gallery_scene(teapot()));
    assert_eq!(torus_patches(1.0, 0.2), torus_patches(1.0, 0.2));
}

/// The copies of a field as objects of their own, each placed in the world.
fn field_copies(scene: &SceneData, per_copy: usize) -> Vec<ObjectData> {
    assert_eq!(scene.objects.len(), 1);
    let o = &scene.objects[0];
    if o.instances.is_empty() {
        o.surfaces
            .chunks(per_copy)
            .enumerate()
            .map(|(k, s)| ObjectData {
                name: format!("copy {k}"),
                surfaces: s.to_vec(),
                ..o.clone()
            })
            .collect()
    } else {
        std::iter::once(o.transform)
            .chain(o.instances.iter().copied())
            .enumerate()
            .map(|(k, transform)| ObjectData {
                name: format!("copy {k}"),
                transform,
                instances: Vec::new(),
                ..o.clone()
            })
            .collect()
    }
}

/// World-space control points of an object.
fn placed_points(o: &ObjectData) -> Vec<[f64; 3]> {
    o.surfaces
        .iter()
        .flat_map(|s| match s {
            SurfaceData::Bezier(p) => p.points.clone(),
            SurfaceData::Nurbs(n) => n.points.clone(),
        })
        .map(|q| apply(&o.transform, [q[0], q[1], q[2]]))
        .collect()
}

/// The scale by which `placed` is a turned (not mirrored), scaled and moved
/// copy of `original`, checked on every point against point 0 and the
/// orientation of a non-degenerate triple.
fn similarity_scale(original: &[[f64; 3]], placed: &[[f64; 3]]) -> f64 {
    assert_eq!(original.len(), placed.len());
    let far = (1..original.len())
        .max_by(|&a, &b| {
            distance(original[0], original[a]).total_cmp(&distance(original[0], original[b]))
        })
        .unwrap();
    let scale = distance(placed[0], placed[far]) / distance(original[0], original[far]);
    for j in 1..original.len() {
        let want = scale * distance(original[0], original[j]);
        assert!(
            (distance(placed[0], placed[j]) - want).abs()
                <= 1e-9 * scale * distance(original[0], original[far]),
            "point {j} is not a similar copy"
        );
    }
    // Orientation: the triple product of the three points spanning most
    // volume keeps its sign.
    let triple = |p: &[[f64; 3]], a: usize, b: usize, c: usize| {
        dot(cross(sub(p[a], p[0]), sub(p[b], p[0])), sub(p[c], p[0]))
    };
    let n = original.len();
    let (mut best, mut at) = (0.0, (1, 2, 3));
    for a in (1..n).step_by(7) {
        for b in (2..n).step_by(11) {
            for c in (3..n).step_by(13) {
                let v = triple(original, a, b, c).abs();
                if v > best {
                    (best, at) = (v, (a, b, c));
                }
            }
        }
    }
    assert!(best > 0.0);
    let (a, b, c) = at;
    assert_eq!(
        triple(original, a, b, c).signum(),
        // Newell's data is z-up and the scene y-up: the turn (x, y, z) →
        // (x, z, −y) is itself a rotation, so orientation is kept.
        triple(placed, a, b, c).signum(),
        "a copy is mirrored"
    );
    scale
}

#[test]
fn field_copies_are_turned_scaled_and_apart() {
    use crate::generate::{field_scene, FieldLayout};
    let t = teapot();
    let original: Vec<[f64; 3]> = t
        .iter()
        .flat_map(|p| p.points.iter().map(|q| [q[0], q[1], q[2]]))
        .collect();
    let mut copies_by_layout = Vec::new();
    for layout in [FieldLayout::Distinct, FieldLayout::Instanced] {
        let scene = field_scene(&t, 27, layout);
        check_scene(&scene);
        let copies = field_copies(&scene, t.len());
        assert_eq!(copies.len(), 27);
        assert_objects_apart(&SceneData {
            objects: copies.clone(),
            ..scene.clone()
        });
        let scales: Vec<f64> = copies
            .iter()
            .map(|c| similarity_scale(&original, &placed_points(c)))
            .collect();
        assert!(scales.iter().all(|s| (0.5..=1.5).contains(s)), "{scales:?}");
        let (lo, hi) = scales
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &s| (l.min(s), h.max(s)));
        assert!(hi - lo > 0.3, "scales barely vary: {lo}..{hi}");
        copies_by_layout.push(copies);
    }
    // Both layouts hold the same copies.
    for (d, i) in copies_by_layout[0].iter().zip(&copies_by_layout[1]) {
        for (a, b) in placed_points(d).iter().zip(placed_points(i)) {
            assert!(distance(*a, b) < 1e-9, "{a:?} vs {b:?}");
        }
    }
}

#[test]
fn field_copies_keep_their_turn_and_scale_across_sizes() {
    use crate::generate::{field_scene, FieldLayout};
    let t = teapot();
    let small = field_scene(&t, 8, FieldLayout::Instanced);
    let large = field_scene(&t, 30, FieldLayout::Instanced);
    assert_eq!(small, field_scene(&t, 8, FieldLayout::Instanced));
    let (a, b) = (field_copies(&small, 32), field_copies(&large, 32));
    assert_eq!(b.len(), 30);
    for (x, y) in a.iter().zip(&b) {
        // Same linear part: columns 0-2 of the matrices agree.
        for c in 0..12 {
            if c % 4 != 3 {
                assert!((x.transform[c] - y.transform[c]).abs() < 1e-12);
            }
        }
    }
}
