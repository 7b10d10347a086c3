//! `load_scene` across the formats: the reader is chosen by the file's
//! extension, the worked examples of `docs/formats.md` load as described,
//! and mutated valid files (.gltf, .glb, .bpt) give an error naming the file
//! or a scene, never a panic.

use crate::common;
use common::formats::*;
use common::rng::Rng;
use glam::DVec3;
use patchtrace::scene::{
    bpt_to_string, gltf_to_bytes, load_scene, LoadErrorKind, LoadOptions, SurfaceKind,
};
use serde_json::{json, Value};
use std::path::Path;

// ---------------------------------------------------------------------------
// Choosing the reader
// ---------------------------------------------------------------------------

#[test]
fn load_scene_rejects_unknown_extensions() {
    let e = load_scene(Path::new("scene.obj"), &LoadOptions::default()).unwrap_err();
    assert!(matches!(e.kind, LoadErrorKind::UnknownExtension(_)));
    assert!(e.to_string().starts_with("scene.obj: "), "{e}");
}

// ---------------------------------------------------------------------------
// The worked examples of docs/formats.md
// ---------------------------------------------------------------------------

#[test]
fn docs_examples_load_as_described() {
    let d = tmp_dir("docs");
    std::fs::write(d.join("example.bpt"), doc_block("bpt", "nurbs")).unwrap();
    std::fs::write(d.join("example.gltf"), doc_block("json", "\"asset\"")).unwrap();
    let bpt = load(&d.join("example.bpt")).unwrap();
    assert_eq!(bpt.surfaces.len(), 2);
    assert_eq!(bpt.surfaces[1].domain, ((0.0, 2.0), (0.0, 1.0)));
    assert_eq!(bpt.surfaces[1].patch_count, 2);
    // The NURBS is an exact half cylinder of radius 1 about z.
    for p in &bpt.patches[1..] {
        for k in 0..=10 {
            let q = p.patch.eval(k as f64 / 10.0, 0.5);
            assert!((q.truncate().length() - 1.0).abs() < 1e-15, "{q}");
            assert!(q.y >= 0.0 && (q.z - 1.0).abs() < 1e-15);
        }
    }
    let s = load(&d.join("example.gltf")).unwrap();
    assert_eq!(s.surfaces.len(), 3);
    assert_eq!(s.patches.len(), 4);
    assert_eq!(s.surfaces[2].patch_count, 2);
    assert!(s
        .surfaces
        .iter()
        .all(|i| i.material == 1 && i.name == "example"));
    assert!(s.meshes.is_empty());
    assert_eq!(
        s.patches[0].patch.eval(0.0, 0.0),
        DVec3::new(0.0, 0.0, -3.0)
    );
    assert_eq!(s.materials[1].name, "red plastic");
}

#[test]
fn docs_binary_points_example_loads_as_described() {
    let d = tmp_dir("docs-binary");
    let f = d.join("binary.gltf");
    std::fs::write(&f, doc_block("json", "binary example")).unwrap();
    let s = load(&f).unwrap();
    assert_eq!(s.surfaces.len(), 1);
    let i = &s.surfaces[0];
    assert_eq!(
        (i.kind, i.degree, i.material, i.name.as_str()),
        (SurfaceKind::Bezier, (1, 1), 0, "binary example")
    );
    assert_eq!(
        s.patches[0].patch.euclidean_points(),
        vec![
            [0.0, 0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
            [1.0, 1.0, 0.5, 2.0]
        ]
    );
    // The bytes as the text says: points at offset 40, decoded here.
    let doc: Value = serde_json::from_slice(&std::fs::read(&f).unwrap()).unwrap();
    use base64::Engine as _;
    let uri = doc["buffers"][0]["uri"].as_str().unwrap();
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(uri.split_once(',').unwrap().1)
        .unwrap();
    assert_eq!(bytes.len(), 168);
    assert_eq!(
        le_f64s(&bytes[40..]),
        [0., 0., 0., 1., 1., 0., 0., 1., 0., 1., 0., 1., 1., 1., 0.5, 2.]
    );
    // And the validator sees no error or warning in it.
    if let Some(report) = khronos_validator_report(&[&f]) {
        assert!(report.contains(" 0 error(s), 0 warning(s)"), "{report}");
    }
}

// ---------------------------------------------------------------------------
// Robustness: mutated valid files give errors or scenes, never panics
// ---------------------------------------------------------------------------

/// JSON pointers of every value in `v`.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                pointers(x, format!("{at}/{k}"), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                pointers(x, format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
    out.push(at);
}

#[test]
fn mutated_inputs_never_panic() {
    let d = tmp_dir("mutate");
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let junk = [
        json!(null),
        json!(-1),
        json!(0),
        json!(1e300),
        json!(18446744073709551615u64),
        json!(4294967295u64),
        json!("x"),
        json!("../../etc/passwd"),
        json!([]),
        json!({}),
        json!([1, 2, 3]),
        json!(0.5),
    ];
    // Structural mutations of a valid document (one to three values replaced).
    let base: Value =
        serde_json::from_slice(&gltf_to_bytes(&sample_scene(), false).unwrap()).unwrap();
    let mut ptrs = Vec::new();
    pointers(&base, String::new(), &mut ptrs);
    for k in 0..400 {
        let mut doc = base.clone();
        for _ in 0..1 + rng.below(3) {
            let p = &ptrs[rng.below(ptrs.len())];
            if let Some(slot) = doc.pointer_mut(p) {
                *slot = junk[rng.below(junk.len())].clone();
            }
        }
        let f = write_json(&d, &format!("m{}.gltf", k % 8), &doc);
        let _ = load(&f);
    }
    // Byte mutations and truncations of .glb and .bpt files.
    let glb = gltf_to_bytes(&sample_scene(), true).unwrap();
    let bpt = bpt_to_string(&awkward_surfaces()).unwrap().into_bytes();
    for (name, bytes) in [("m.glb", glb), ("m.bpt", bpt)] {
        for _ in 0..300 {
            let mut b = bytes.clone();
            match rng.below(3) {
                0 => b.truncate(rng.below(b.len())),
                1 => {
                    for _ in 0..1 + rng.below(4) {
                        let i = rng.below(b.len());
                        b[i] = rng.next_u64() as u8;
                    }
                }
                _ => {
                    let i = rng.below(b.len());
                    let digits = b"9999999999999999999 0 -1 1e999 nurbs 15 ";
                    let j = rng.below(digits.len());
                    b.splice(i..i, digits[j..].iter().copied());
                }
            }
            let f = d.join(name);
            std::fs::write(&f, &b).unwrap();
            if let Err(e) = load(&f) {
                assert!(e.to_string().starts_with(&f.display().to_string()), "{e}");
            }
        }
    }
}
