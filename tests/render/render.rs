//! The renderer end to end: golden images, thread-count independence, an
//! exact sphere's silhouette against the analytic one, shadows without acne
//! (analytic on a sphere and its floor, brute force on the teapot), finite
//! pixels on every checked-in scene, and the `render` command itself.
//!
//! `PATCHTRACE_BLESS=1 cargo test --test render` rewrites the golden images in
//! `tests/golden/` from the current renderer.

use crate::common;
use common::brute::{self, Brute};
use glam::{DMat4, DVec3};
use patchtrace::accel::{ExactAccel, ExactOptions, Method};
use patchtrace::render::{render, Background, RenderCamera, RenderOptions, RenderOutput};
use patchtrace::scene::{
    load_scene, Camera, Light, LightKind, LoadOptions, Material, Scene, ScenePatch, SurfaceInfo,
    SurfaceKind, TriangleMesh,
};
use patchtrace::surface::RationalBezierPatch;
use patchtrace_converters::generate::sphere_patches;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load(name: &str) -> Scene {
    load_scene(&root().join("scenes").join(name), &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn accel(scene: &Scene) -> ExactAccel {
    ExactAccel::new(
        scene,
        ExactOptions {
            method: Method::Hybrid,
            tolerance: 1e-4,
            self_skip: true,
            ..ExactOptions::default()
        },
    )
}

fn opts(width: u32, height: u32, spp: u32, depth: u32) -> RenderOptions {
    RenderOptions {
        width,
        height,
        spp,
        max_depth: depth,
        threads: Some(2),
        ..RenderOptions::default()
    }
}

fn run(scene: &Scene, camera: &Camera, o: &RenderOptions) -> RenderOutput {
    render(scene, &accel(scene), camera, o, None).expect("render")
}

// ---------------------------------------------------------------------------
// Test scenes built directly
// ---------------------------------------------------------------------------

const SPHERE_RADIUS: f64 = 0.5;

/// Append an exact sphere (8 rational biquadratic patches, one surface each).
fn add_sphere(s: &mut Scene, centre: DVec3, radius: f64, material: usize) {
    let m = DMat4::from_translation(centre);
    for pd in sphere_patches(radius) {
        let patch = RationalBezierPatch::from_euclidean(pd.degree.0, pd.degree.1, &pd.points)
            .unwrap()
            .transformed(&m)
            .unwrap();
        let index = s.surfaces.len();
        s.surfaces.push(SurfaceInfo {
            kind: SurfaceKind::Bezier,
            degree: pd.degree,
            domain: ((0.0, 1.0), (0.0, 1.0)),
            material,
            name: "sphere".into(),
            first_patch: s.patches.len(),
            patch_count: 1,
            texcoord: glam::DAffine2::IDENTITY,
        });
        s.patches.push(ScenePatch {
            patch,
            surface: index,
            u_range: (0.0, 1.0),
            v_range: (0.0, 1.0),
            trim: None,
        });
    }
}

fn floor(material: usize) -> TriangleMesh {
    let h = 4.0;
    TriangleMesh {
        name: "floor".into(),
        positions: vec![
            DVec3::new(-h, 0.0, -h),
            DVec3::new(-h, 0.0, h),
            DVec3::new(h, 0.0, h),
            DVec3::new(h, 0.0, -h),
        ],
        normals: Some(vec![DVec3::Y; 4]),
        texcoords: None,
        tangents: None,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        material,
    }
}

fn diffuse(name: &str, c: [f64; 3]) -> Material {
    Material {
        name: name.into(),
        base_color: DVec3::from_array(c),
        metallic: 0.0,
        roughness: 0.5,
        ..Material::default()
    }
}

fn point_light(p: DVec3, intensity: f64) -> Light {
    Light {
        name: "key".into(),
        kind: LightKind::Point {
            position: p.to_array(),
        },
        color: DVec3::ONE,
        intensity,
    }
}

/// A diffuse sphere standing on a floor, lit by one point light.
fn sphere_on_floor() -> (Scene, DVec3, DVec3) {
    let centre = DVec3::new(0.0, SPHERE_RADIUS, 0.0);
    let light = DVec3::new(1.5, 2.5, 1.0);
    let mut s = Scene {
        materials: vec![
            diffuse("white", [0.8, 0.8, 0.8]),
            diffuse("floor", [0.5, 0.5, 0.5]),
        ],
        meshes: vec![floor(1)],
        lights: vec![point_light(light, 2.0 * 9.0)],
        camera: Some(Camera::look_at(
            DVec3::new(-0.6, 1.6, 3.0),
            DVec3::new(0.3, 0.3, 0.0),
            DVec3::Y,
            0.7,
        )),
        ..Scene::default()
    };
    add_sphere(&mut s, centre, SPHERE_RADIUS, 0);
    (s, centre, light)
}

/// A red diffuse sphere and a solid glass sphere on a floor: the golden
/// scene for refraction, reflection and shadows on exact quadrics.
fn two_spheres() -> Scene {
    let glass = Material {
        name: "glass".into(),
        base_color: DVec3::ONE,
        metallic: 0.0,
        roughness: 0.0,
        transmission: 1.0,
        ior: 1.5,
        thickness: 1.0,
        ..Material::default()
    };
    let mut s = Scene {
        materials: vec![
            diffuse("red", [0.7, 0.1, 0.08]),
            diffuse("floor", [0.5, 0.5, 0.5]),
            glass,
        ],
        meshes: vec![floor(1)],
        lights: vec![point_light(DVec3::new(1.0, 3.0, 2.0), 2.0 * 14.0)],
        camera: Some(Camera::look_at(
            DVec3::new(0.0, 1.2, 3.2),
            DVec3::new(0.0, 0.45, 0.0),
            DVec3::Y,
            0.7,
        )),
        ..Scene::default()
    };
    add_sphere(&mut s, DVec3::new(-0.55, 0.5, -0.4), 0.5, 0);
    add_sphere(&mut s, DVec3::new(0.5, 0.45, 0.3), 0.45, 2);
    s
}

// ---------------------------------------------------------------------------
// Golden images
// ---------------------------------------------------------------------------

/// Compare an 8-bit render with its golden PNG (or rewrite the golden under
/// `PATCHTRACE_BLESS=1`): mean absolute difference below 1/255 and fewer than
/// 5% of pixels off by more than 8/255 in any channel.
fn check_golden(name: &str, out: &RenderOutput) {
    let path = root().join("tests/golden").join(format!("{name}.png"));
    let (w, h) = (out.film.width, out.film.height);
    if std::env::var_os("PATCHTRACE_BLESS").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        patchtrace::render::write_image(&out.film, &path).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let golden = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (PATCHTRACE_BLESS=1 makes it)", path.display()))
        .to_rgb8();
    assert_eq!(golden.dimensions(), (w, h), "{name}: size");
    let (mean, frac) = image_difference(&out.film.to_srgb8(), &golden.into_raw());
    if mean >= 1.0 || frac >= 0.05 {
        let dump = std::env::temp_dir().join(format!("patchtrace-{name}-got.png"));
        let _ = patchtrace::render::write_image(&out.film, &dump);
        panic!(
            "{name}: mean abs diff {mean:.3}/255, {:.2}% pixels off by > 8/255 (render in {})",
            100.0 * frac,
            dump.display()
        );
    }
}

/// Mean absolute difference of two 8-bit RGB images (in 1/255 units) and the
/// fraction of pixels off by more than 8/255 in some channel.
fn image_difference(got: &[u8], want: &[u8]) -> (f64, f64) {
    assert_eq!(got.len(), want.len());
    let mean = got
        .iter()
        .zip(want)
        .map(|(a, b)| (*a as f64 - *b as f64).abs())
        .sum::<f64>()
        / got.len() as f64;
    let off = got
        .chunks(3)
        .zip(want.chunks(3))
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 8))
        .count();
    (mean, off as f64 / (got.len() / 3) as f64)
}

#[test]
fn teapot_matches_its_golden_image() {
    let s = load("teapot.gltf");
    let out = run(&s, &s.camera_or_framing(), &opts(64, 64, 4, 3));
    assert_eq!(out.stats.nonfinite_samples, 0);
    check_golden("teapot_64", &out);
}

#[test]
fn two_spheres_match_their_golden_image() {
    let s = two_spheres();
    let out = run(&s, &s.camera_or_framing(), &opts(64, 64, 4, 3));
    assert_eq!(out.stats.nonfinite_samples, 0);
    assert!(
        out.stats.rays.refraction.iter().sum::<u64>() > 0,
        "the glass refracts"
    );
    check_golden("spheres_64", &out);
}

// ---------------------------------------------------------------------------
// Determinism
// ---------------------------------------------------------------------------

#[test]
fn images_are_bit_identical_for_one_and_two_threads() {
    // The gallery has everything: NURBS mirrors, glass, metals, a mesh floor.
    let s = load("gallery.gltf");
    let a = accel(&s);
    let cam = s.camera_or_framing();
    let mut o = opts(40, 30, 4, 3);
    o.threads = Some(1);
    let one = render(&s, &a, &cam, &o, None).unwrap();
    o.threads = Some(2);
    let two = render(&s, &a, &cam, &o, None).unwrap();
    assert_eq!(one.stats.threads, 1);
    assert_eq!(two.stats.threads, 2);
    assert!(one.film == two.film, "films differ between 1 and 2 threads");
    assert_eq!(one.stats.rays, two.stats.rays);
    assert_eq!(one.stats.trace, two.stats.trace);
    assert!(one.stats.rays.reflection.iter().sum::<u64>() > 0);
}

#[test]
fn backend_options_do_not_change_the_image() {
    // Hybrid vs clip and self-skip on vs off answer the same queries; the
    // images may differ only in the last bits of a root.
    let s = load("mirrors.gltf");
    let cam = s.camera_or_framing();
    let o = opts(48, 36, 1, 3);
    let with = |method, self_skip| {
        let a = ExactAccel::new(
            &s,
            ExactOptions {
                method,
                tolerance: 1e-4,
                self_skip,
                ..ExactOptions::default()
            },
        );
        render(&s, &a, &cam, &o, None).unwrap().film.to_srgb8()
    };
    let base = with(Method::Hybrid, true);
    for (m, skip) in [(Method::Clip, true), (Method::Hybrid, false)] {
        let (mean, frac) = image_difference(&with(m, skip), &base);
        assert!(
            mean < 0.5 && frac < 0.01,
            "{m:?} self_skip {skip}: {mean} {frac}"
        );
    }
}

// ---------------------------------------------------------------------------
// Exact silhouette
// ---------------------------------------------------------------------------

#[test]
fn sphere_silhouette_matches_the_analytic_one() {
    let centre = DVec3::new(0.1, -0.05, 0.2);
    let r = 0.8;
    let mut s = Scene {
        materials: vec![diffuse("white", [0.8, 0.8, 0.8])],
        lights: vec![point_light(DVec3::new(2.0, 3.0, 4.0), 20.0)],
        ..Scene::default()
    };
    add_sphere(&mut s, centre, r, 0);
    // Off-axis, so the silhouette crosses pixel rows and columns at all slopes
    // and the patch seams and poles are in view.
    let cam = Camera::look_at(
        DVec3::new(1.3, 1.7, 2.4),
        DVec3::new(0.2, 0.05, 0.1),
        DVec3::Y,
        0.9,
    );
    let (w, h) = (256, 256);
    let out = run(&s, &cam, &opts(w, h, 1, 1));
    let rc = RenderCamera::new(&cam, w, h);
    let (mut hits, mut checked, mut skipped) = (0, 0, 0);
    let mut wrong = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let ray = rc.ray(x as f64 + 0.5, y as f64 + 0.5);
            // |o + t d − c|² = r²: with unit d, t² + 2 b t + c = 0.
            let oc = ray.o - centre;
            let b = oc.dot(ray.d);
            let c = oc.length_squared() - r * r;
            let disc = b * b - c;
            // Squared distance of the centre from the line is r² − disc.
            if disc.abs() <= 1e-9 * r * r {
                skipped += 1;
                continue;
            }
            let analytic = disc > 0.0 && -b + disc.sqrt() > 0.0;
            let i = out.film.index(x, y);
            let rendered = out.film.surface_id[i] >= 0.0;
            checked += 1;
            hits += analytic as u32;
            if analytic != rendered {
                wrong.push((x, y, analytic, disc));
            } else if analytic {
                // The hit is the near root, at the analytic distance.
                let t = -b - disc.sqrt();
                let got = out.film.depth[i] as f64;
                assert!(
                    (got - t).abs() <= 1e-5 * t,
                    "({x}, {y}): depth {got} vs {t}"
                );
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{} pixels differ: {:?}",
        wrong.len(),
        &wrong[..wrong.len().min(10)]
    );
    assert!(
        hits > 10_000 && hits < checked - 10_000,
        "{hits} hits of {checked}"
    );
    assert!(skipped < 5, "{skipped} tangent pixels skipped");
}

// ---------------------------------------------------------------------------
// Shadows and acne
// ---------------------------------------------------------------------------

/// Unlit = exactly black: no ambient, black background, camera rays only.
fn shadow_opts(w: u32, h: u32) -> RenderOptions {
    RenderOptions {
        ambient: 0.0,
        background: Background::constant(DVec3::ZERO),
        ..opts(w, h, 1, 1)
    }
}

fn lit(out: &RenderOutput, i: usize) -> bool {
    out.film.rgb[i].iter().any(|&c| c > 0.0)
}

#[test]
fn sphere_and_floor_shadows_are_exact_and_free_of_acne() {
    let (s, centre, light) = sphere_on_floor();
    let cam = s.camera_or_framing();
    let (w, h) = (160, 120);
    let out = run(&s, &cam, &shadow_opts(w, h));
    let rc = RenderCamera::new(&cam, w, h);
    let (mut sphere_lit, mut sphere_dark, mut floor_lit, mut floor_dark) = (0, 0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let i = out.film.index(x, y);
            let depth = out.film.depth[i] as f64;
            if !depth.is_finite() {
                continue;
            }
            let ray = rc.ray(x as f64 + 0.5, y as f64 + 0.5);
            let p = ray.o + depth * ray.d;
            let to_light = (light - p).normalize();
            if out.film.surface_id[i] >= 0.0 {
                // A convex sphere shadows itself exactly where it faces away.
                let cos = ((p - centre) / SPHERE_RADIUS).dot(to_light);
                if cos > 1e-3 {
                    assert!(lit(&out, i), "acne on the sphere at ({x}, {y}), cos {cos}");
                    sphere_lit += 1;
                } else if cos < -1e-3 {
                    assert!(!lit(&out, i), "light on the dark side at ({x}, {y})");
                    sphere_dark += 1;
                }
            } else {
                // The floor is shadowed where the segment to the light meets
                // the sphere: distance of the centre from the segment vs r.
                let seg = light - p;
                let t = ((centre - p).dot(seg) / seg.length_squared()).clamp(0.0, 1.0);
                let dist = (p + t * seg - centre).length();
                if dist > SPHERE_RADIUS * (1.0 + 1e-3) {
                    assert!(lit(&out, i), "acne on the floor at ({x}, {y})");
                    floor_lit += 1;
                } else if dist < SPHERE_RADIUS * (1.0 - 1e-3) {
                    assert!(!lit(&out, i), "no shadow on the floor at ({x}, {y})");
                    floor_dark += 1;
                }
            }
        }
    }
    eprintln!(
        "sphere: {sphere_lit} lit, {sphere_dark} dark; floor: {floor_lit} lit, {floor_dark} shadowed"
    );
    for (what, n) in [
        ("lit sphere", sphere_lit),
        ("dark sphere", sphere_dark),
        ("lit floor", floor_lit),
        ("floor shadow", floor_dark),
    ] {
        assert!(n > 200, "only {n} {what} pixels: the view does not test it");
    }
}

/// A patch for the brute-force finder: degrees, Euclidean control points and
/// the control-point box (min, max).
type BrutePatch = (usize, usize, Vec<[f64; 4]>, [DVec3; 2]);

/// Patch Euclidean control points, for the brute-force finder.
fn euclidean(p: &ScenePatch) -> (usize, usize, Vec<[f64; 4]>) {
    let (n, m) = p.patch.degree();
    (n, m, p.patch.euclidean_points())
}

/// Whether the ray from `o` along `d` meets any patch beyond `tmin`, by the
/// independent brute-force finder; `None` when it cannot tell (tangent).
fn brute_occluded(patches: &[BrutePatch], o: DVec3, d: DVec3, tmin: f64) -> Option<bool> {
    let mut undecided = false;
    for (n, m, pts, b) in patches {
        // Slab test against the control-point box first.
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for k in 0..3 {
            let inv = 1.0 / d[k];
            let (a, c) = ((b[0][k] - o[k]) * inv, (b[1][k] - o[k]) * inv);
            t0 = t0.max(a.min(c));
            t1 = t1.min(a.max(c));
        }
        if t0 > t1 {
            continue;
        }
        match brute::closest(*n, *m, pts, o.to_array(), d.to_array(), tmin, f64::INFINITY) {
            Brute::Hit(..) => return Some(true),
            Brute::Miss => {}
            Brute::Undecided => undecided = true,
        }
    }
    if undecided {
        None
    } else {
        Some(false)
    }
}

#[test]
fn teapot_handle_shadows_the_body_without_acne() {
    let mut s = load("teapot.gltf");
    // Low light from the handle's side (−x), a little from behind (−z): the
    // handle's shadow falls on the body's +z flank, which the camera sees.
    let wl = DVec3::new(-1.0, 0.35, -0.45).normalize();
    s.lights = vec![Light {
        name: "sun".into(),
        kind: LightKind::Directional {
            direction: (-wl).to_array(),
        },
        color: DVec3::ONE,
        intensity: 3.0,
    }];
    let cam = Camera::look_at(
        DVec3::new(-1.2, 0.8, 1.9),
        DVec3::new(-0.15, 0.35, 0.0),
        DVec3::Y,
        0.55,
    );
    let (w, h) = (64, 64);
    let out = run(&s, &cam, &shadow_opts(w, h));
    if std::env::var_os("PATCHTRACE_DUMP").is_some() {
        let _ = patchtrace::render::write_image(
            &out.film,
            &std::env::temp_dir().join("patchtrace-teapot-shadow.png"),
        );
    }
    let patches: Vec<_> = s
        .patches
        .iter()
        .map(|p| {
            let (n, m, pts) = euclidean(p);
            let b = p.patch.bounds();
            (n, m, pts, [b.min, b.max])
        })
        .collect();
    let rc = RenderCamera::new(&cam, w, h);
    let scale = s.bounds().diagonal();
    // Light directions a little off the true one: a pixel counts only where
    // all agree, so tessellation-free but finite-precision reconstruction of
    // the hit point cannot flip a verdict at the shadow's edge.
    let tilt = |a: DVec3| (wl + 0.02 * a).normalize();
    let dirs = [
        wl,
        tilt(DVec3::X),
        tilt(-DVec3::X),
        tilt(DVec3::Y),
        tilt(-DVec3::Y),
    ];
    let (mut lit_checked, mut shadowed_body) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let i = out.film.index(x, y);
            let id = out.film.surface_id[i];
            if id < 0.0 {
                continue;
            }
            let n = DVec3::from_array(out.film.normal[i].map(f64::from));
            if dirs.iter().any(|d| n.dot(*d) < 0.1) {
                continue; // near the terminator or facing away
            }
            let ray = rc.ray(x as f64 + 0.5, y as f64 + 0.5);
            let p = ray.o + out.film.depth[i] as f64 * ray.d;
            let verdicts: Vec<_> = dirs
                .iter()
                .map(|d| brute_occluded(&patches, p, *d, 1e-6 * scale))
                .collect();
            if verdicts.iter().all(|v| *v == Some(false)) {
                assert!(lit(&out, i), "acne at ({x}, {y}) on surface {id}");
                lit_checked += 1;
            } else if verdicts.iter().all(|v| *v == Some(true)) {
                assert!(
                    !lit(&out, i),
                    "missing shadow at ({x}, {y}) on surface {id}"
                );
                // Body patches are surfaces 4–11, the handle 12–15 (Newell's
                // order): count body pixels in the handle's own shadow.
                if (4.0..=11.0).contains(&id)
                    && brute_occluded(&patches[12..16], p, wl, 1e-6 * scale) == Some(true)
                {
                    shadowed_body += 1;
                }
            }
        }
    }
    eprintln!("teapot: {lit_checked} lit pixels checked, {shadowed_body} in the handle's shadow");
    assert!(lit_checked > 300, "{lit_checked} lit pixels checked");
    assert!(
        shadowed_body > 20,
        "{shadowed_body} body pixels in the handle's shadow"
    );
}

// ---------------------------------------------------------------------------
// Robustness and the command line
// ---------------------------------------------------------------------------

#[test]
fn every_scene_renders_finite_pixels() {
    let dir = root().join("scenes");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".gltf") || n.ends_with(".bpt"))
        .collect();
    names.sort();
    assert!(names.len() >= 5, "{names:?}");
    for name in names {
        let s = load(&name);
        let out = run(&s, &s.camera_or_framing(), &opts(32, 24, 1, 3));
        assert_eq!(out.stats.nonfinite_samples, 0, "{name}");
        assert!(
            out.film
                .rgb
                .iter()
                .flatten()
                .all(|c| c.is_finite() && *c >= 0.0),
            "{name}"
        );
        assert!(
            out.film.surface_id.iter().any(|&i| i >= 0.0),
            "{name}: nothing hit"
        );
        // Patch files have no lights: the headlight must light them.
        assert!(out.stats.rays.shadow_total() > 0, "{name}: no light");
    }
}

#[test]
fn render_command_writes_png_exr_and_stats() {
    let dir = std::env::temp_dir().join(format!("patchtrace-render-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = root().join("scenes/teapot.gltf");
    let cli = |out: &Path, extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_patchtrace"))
            .arg("render")
            .arg(&scene)
            .arg("-o")
            .arg(out)
            .args(["--width", "24", "--spp", "1", "--threads", "2"])
            .args(extra)
            .output()
            .unwrap()
    };
    let png = dir.join("t.png");
    let stats = dir.join("t.json");
    let o = cli(
        &png,
        &["--stats", stats.to_str().unwrap(), "--method", "clip"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("primary") && stderr.contains("shadow"),
        "{stderr}"
    );
    // The teapot camera's aspect is 1, so the height follows the width.
    assert_eq!(image::open(&png).unwrap().to_rgb8().dimensions(), (24, 24));
    let j: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    assert_eq!(j["image"]["width"], 24);
    assert_eq!(j["rays"]["camera"], 24 * 24);
    assert!(j["trace"]["patch_tests"].as_u64().unwrap() > 0);
    assert!(j["timings"]["render_seconds"].as_f64().is_some());

    let exr = dir.join("t.exr");
    let o = cli(&exr, &["--no-self-skip"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::metadata(&exr).unwrap().len() > 0);

    // A bad extension fails before rendering and leaves nothing behind.
    let o = cli(&dir.join("t.jpg"), &[]);
    assert!(!o.status.success());
    let mut left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(left, ["t.exr", "t.json", "t.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}
