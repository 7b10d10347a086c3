//! The checked-in scenes: regenerating them reproduces their bytes, and what
//! they contain matches the facts of the data (`data/newell/README.md`).

use glam::{DMat4, DVec3};
use patchtrace::scene::{
    animated_gltf_to_bytes, bpt_to_string, gltf_to_bytes, load_scene, read_bpt, LoadOptions, Scene,
};
use patchtrace_converters::{generate, newell};
use patchtrace_model::{PatchData, SurfaceData};
use std::path::{Path, PathBuf};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Newell's teapot data, as shipped in `data/newell/`.
fn newell_teapot() -> Vec<PatchData> {
    let path = repo("data/newell/teapot");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    newell::parse_newell(&text, "teapot").unwrap()
}

/// The teapot from the checked-in patch file, as the CLI's `--teapot` reads it.
fn checked_in_teapot() -> Vec<PatchData> {
    read_bpt(&repo("scenes/teapot.bpt"))
        .unwrap()
        .into_iter()
        .map(|s| match s {
            SurfaceData::Bezier(p) => p,
            SurfaceData::Nurbs(_) => panic!("the teapot is Bézier patches"),
        })
        .collect()
}

fn same_bytes(name: &str, bytes: &[u8]) {
    let path = repo("scenes").join(name);
    let on_disk = std::fs::read(&path).unwrap();
    assert!(
        on_disk == bytes,
        "{} differs from its regeneration; rerun `patchtrace convert` (see docs/formats.md)",
        path.display()
    );
}

fn load(name: &str) -> Scene {
    load_scene(&repo("scenes").join(name), &LoadOptions::default()).unwrap()
}

#[test]
fn teapot_bpt_regenerates_exactly() {
    let surfaces: Vec<SurfaceData> = newell_teapot()
        .into_iter()
        .map(SurfaceData::Bezier)
        .collect();
    same_bytes("teapot.bpt", bpt_to_string(&surfaces).unwrap().as_bytes());
    // And it holds exactly the Newell data.
    assert_eq!(read_bpt(&repo("scenes/teapot.bpt")).unwrap(), surfaces);
}

#[test]
fn gltf_scenes_regenerate_exactly() {
    same_bytes(
        "teapot.gltf",
        &gltf_to_bytes(&generate::teapot_scene(newell_teapot()), false).unwrap(),
    );
    // The generators the CLI runs with its default `--teapot scenes/teapot.bpt`.
    same_bytes(
        "teapot.gltf",
        &gltf_to_bytes(&generate::teapot_scene(checked_in_teapot()), false).unwrap(),
    );
    same_bytes(
        "rings.gltf",
        &gltf_to_bytes(&generate::rings_scene(), false).unwrap(),
    );
    same_bytes(
        "mirrors.gltf",
        &gltf_to_bytes(&generate::mirrors_scene(checked_in_teapot()), false).unwrap(),
    );
    same_bytes(
        "gallery.gltf",
        &gltf_to_bytes(&generate::gallery_scene(checked_in_teapot()), false).unwrap(),
    );
    let (orbit, animations) = generate::teapot_orbit_scene(checked_in_teapot());
    same_bytes(
        "teapot-orbit.gltf",
        &animated_gltf_to_bytes(&orbit, &animations, false).unwrap(),
    );
    same_bytes(
        "textured.gltf",
        &gltf_to_bytes(&generate::textured_scene(), false).unwrap(),
    );
    same_bytes(
        "trimmed.gltf",
        &gltf_to_bytes(&generate::trimmed_scene(), false).unwrap(),
    );
}

/// Indices of patches with a collapsed edge.
fn collapsed(s: &Scene) -> Vec<usize> {
    (0..s.patches.len())
        .filter(|&k| s.patches[k].patch.collapsed_edges().iter().any(|&c| c))
        .collect()
}

const POLES: [usize; 8] = [20, 21, 22, 23, 28, 29, 30, 31];

#[test]
fn teapot_bpt_facts() {
    let s = load("teapot.bpt");
    assert_eq!(
        (s.surfaces.len(), s.patches.len(), s.materials.len()),
        (32, 32, 1)
    );
    assert!(s.camera.is_none() && s.lights.is_empty() && s.meshes.is_empty());
    let b = s.bounds();
    assert_eq!(
        (b.min, b.max),
        (DVec3::new(-3.0, -2.0, 0.0), DVec3::new(3.525, 2.0, 3.15))
    );
    assert_eq!(collapsed(&s), POLES);
    for k in POLES {
        // The collapsed edge is v = 0 and nothing else.
        assert_eq!(
            s.patches[k].patch.collapsed_edges(),
            [true, false, false, false],
            "patch {k}"
        );
    }
    // Normals at the poles: unit, +z at the knob top, −z at the bottom centre.
    for k in POLES {
        let p = &s.patches[k].patch;
        let (pole, outward) = if k < 28 {
            (DVec3::new(0.0, 0.0, 3.15), DVec3::Z)
        } else {
            (DVec3::ZERO, -DVec3::Z)
        };
        for u in [0.0, 0.2, 0.5, 0.9, 1.0] {
            assert!(
                (p.eval(u, 0.0) - pole).length() < 1e-12,
                "patch {k} at u = {u}"
            );
            let n = p.normal(u, 0.0);
            assert!(
                (n.length() - 1.0).abs() < 1e-12,
                "patch {k}: |n| = {}",
                n.length()
            );
            assert!(n.dot(outward) > 1.0 - 1e-9, "patch {k} u = {u}: normal {n}");
        }
    }
}

#[test]
fn teapot_gltf_is_the_bpt_teapot_placed_by_its_node() {
    let bpt = load("teapot.bpt");
    let s = load("teapot.gltf");
    assert_eq!(s.surfaces.len(), 32);
    assert!(s
        .surfaces
        .iter()
        .all(|i| i.name == "teapot" && i.material == 1));
    assert_eq!(s.materials[1].name, "ceramic");
    // Only the floor: the teapot's fallback triangles are not scene meshes.
    assert_eq!(s.meshes.len(), 1);
    assert!(s.camera.is_some() && !s.lights.is_empty());
    // The node matrix, read independently from the JSON.
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(repo("scenes/teapot.gltf")).unwrap()).unwrap();
    let node = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["name"] == "teapot")
        .unwrap();
    let cols: Vec<f64> = node["matrix"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let m = DMat4::from_cols_array(&cols.try_into().unwrap());
    for (a, b) in bpt.patches.iter().zip(&s.patches) {
        assert_eq!(b.patch, a.patch.transformed(&m).unwrap());
    }
    // Bounds in .bpt coordinates, back through the inverse.
    let inv = m.inverse();
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in &s.patches {
        for q in p.patch.euclidean_points() {
            let r = inv.transform_point3(DVec3::new(q[0], q[1], q[2]));
            lo = lo.min(r);
            hi = hi.max(r);
        }
    }
    assert!((lo - DVec3::new(-3.0, -2.0, 0.0)).length() < 1e-12, "{lo}");
    assert!((hi - DVec3::new(3.525, 2.0, 3.15)).length() < 1e-12, "{hi}");
    // The glTF is y-up: the knob's normal is +y (the z-up +z turned), the bottom's −y.
    assert_eq!(collapsed(&s), POLES);
    for k in POLES {
        let n = s.patches[k].patch.normal(0.3, 0.0);
        let outward = if k < 28 { DVec3::Y } else { -DVec3::Y };
        assert!((n.length() - 1.0).abs() < 1e-12);
        assert!(n.dot(outward) > 1.0 - 1e-9, "patch {k}: {n}");
    }
    // The teapot stands on the floor y = 0.
    assert!(s.patches.iter().all(|p| p.patch.bounds().min.y >= -1e-12));
}

#[test]
fn generated_scenes_load() {
    for (name, surfaces, nurbs) in [
        ("rings.gltf", 24 * 12, 0),
        ("mirrors.gltf", 2 + 32 + 4 * 12, 0),
        ("gallery.gltf", 14 + 32 + 8 + 3 * 12, 14),
        ("textured.gltf", 8 + 1, 0),
        ("trimmed.gltf", 4, 1),
    ] {
        let s = load(name);
        assert_eq!(s.surfaces.len(), surfaces, "{name}");
        let n = s
            .surfaces
            .iter()
            .filter(|i| i.kind == patchtrace::scene::SurfaceKind::Nurbs)
            .count();
        assert_eq!(n, nurbs, "{name}");
        assert!(s.camera.is_some(), "{name}");
        assert!(!s.lights.is_empty(), "{name}");
        assert!(
            s.materials.len() > 1 && s.materials[0].name == "default",
            "{name}"
        );
        // Every surface is listed once, its pieces contiguous.
        let mut next = 0;
        for i in &s.surfaces {
            assert_eq!(i.first_patch, next, "{name}");
            next += i.patch_count;
        }
        assert_eq!(next, s.patches.len(), "{name}");
    }
}

/// Every checked-in glTF passes the Khronos glTF-Validator with no errors
/// (when it is installed: `npm install -g gltf-validator`; set
/// `PATCHTRACE_REQUIRE_GLTF_VALIDATOR=1` to fail instead of skipping).
#[test]
fn gltf_scenes_pass_the_khronos_validator() {
    let files: Vec<String> = [
        "teapot",
        "rings",
        "mirrors",
        "gallery",
        "teapot-orbit",
        "textured",
        "trimmed",
    ]
    .iter()
    .map(|n| {
        repo("scenes")
            .join(format!("{n}.gltf"))
            .display()
            .to_string()
    })
    .collect();
    let out = std::process::Command::new("node")
        .arg(repo(".ci/validate-gltf.mjs"))
        .args(&files)
        .output();
    let required = std::env::var_os("PATCHTRACE_REQUIRE_GLTF_VALIDATOR").is_some();
    let out = match out {
        Ok(o) => o,
        Err(e) => {
            assert!(!required, "node is not available: {e}");
            eprintln!("skipped: node is not available ({e})");
            return;
        }
    };
    let report =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(3) {
        assert!(!required, "{report}");
        eprintln!("skipped: {report}");
        return;
    }
    assert!(out.status.success(), "{report}");
    // Clean: not even warnings.
    assert_eq!(
        report.matches(" 0 error(s), 0 warning(s)").count(),
        files.len(),
        "{report}"
    );
}

/// The CLI writes what the library writes (the wiring of `convert`).
#[test]
fn cli_convert_reproduces_the_checked_in_scenes() {
    let dir = std::env::temp_dir().join(format!("patchtrace-scenes-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // From outside the repository: nothing may depend on the working folder
    // (the generated scenes hold the built-in teapot).
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_patchtrace"))
            .current_dir(&dir)
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let newell = repo("data/newell/teapot").display().to_string();
    let checked_in_bpt = repo("scenes/teapot.bpt").display().to_string();
    let out = |n: &str| dir.join(n).display().to_string();
    run(&["convert", "newell", &newell, "-o", &out("teapot.bpt")]);
    run(&["convert", "newell", &newell, "-o", &out("teapot.gltf")]);
    run(&["convert", "generate", "mirrors", "-o", "mirrors.gltf"]);
    run(&["convert", "generate", "gallery", "-o", &out("gallery.gltf")]);
    run(&[
        "convert",
        "generate",
        "orbit",
        "-o",
        &out("teapot-orbit.gltf"),
    ]);
    run(&[
        "convert",
        "generate",
        "textured",
        "-o",
        &out("textured.gltf"),
    ]);
    run(&[
        "convert",
        "generate",
        "gallery",
        "--teapot",
        &checked_in_bpt,
        "-o",
        &out("gallery-from-file.gltf"),
    ]);
    assert!(
        std::fs::read(dir.join("gallery-from-file.gltf")).unwrap()
            == std::fs::read(repo("scenes/gallery.gltf")).unwrap(),
        "gallery from --teapot"
    );
    for n in [
        "teapot.bpt",
        "teapot.gltf",
        "mirrors.gltf",
        "gallery.gltf",
        "teapot-orbit.gltf",
        "textured.gltf",
    ] {
        assert!(
            std::fs::read(dir.join(n)).unwrap() == std::fs::read(repo("scenes").join(n)).unwrap(),
            "{n}"
        );
    }
    // A bare patch file becomes a framed, lit scene, y-up with --z-up.
    run(&[
        "convert",
        "bpt",
        &checked_in_bpt,
        "--z-up",
        "-o",
        &out("wrapped.glb"),
    ]);
    let s = load_scene(&dir.join("wrapped.glb"), &LoadOptions::default()).unwrap();
    assert_eq!(
        (s.surfaces.len(), s.lights.len(), s.materials.len()),
        (32, 1, 2)
    );
    let b = s.bounds();
    assert!(
        (b.max.y - 3.15).abs() < 1e-12 && b.min.y.abs() < 1e-12,
        "{b:?}"
    );
    let c = s.camera.unwrap();
    // The framing camera sees the whole teapot.
    for p in &s.patches {
        for q in p.patch.euclidean_points() {
            let d = (DVec3::new(q[0], q[1], q[2]) - c.position).normalize();
            assert!(d.dot(c.forward) > (0.5 * c.yfov().unwrap()).cos() * 0.9);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
