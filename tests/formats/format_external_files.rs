//! Files a glTF scene references: patch files as surfaces (expanded in
//! place, their own errors named inside the glTF's), and the policy that
//! nothing outside the scene's folder is read (`..`, absolute paths,
//! percent-encoded escapes, external buffers) unless `allow_external_files`
//! says so, and nothing is ever fetched from the network.

use crate::common;
use common::formats::*;
use glam::DVec3;
use patchtrace::scene::{bpt_to_string, load_scene, LoadErrorKind, LoadOptions, Location};
use serde_json::{json, Value};

#[test]
fn gltf_file_surfaces_expand_in_place() {
    let d = tmp_dir("file");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let two = bpt_to_string(&[bezier_square(0.0), bezier_square(1.0)]).unwrap();
    std::fs::write(d.join("sub/two.bpt"), two).unwrap();
    let doc = doc_with_surface_list(json!([
        bilinear_json(),
        {"type": "file", "uri": "sub/two.bpt"},
        {"type": "file", "uri": "sub/../sub/two.bpt"},
    ]));
    let s = load(&write_json(&d, "ok.gltf", &doc)).unwrap();
    assert_eq!(s.surfaces.len(), 5);
    assert_eq!(s.patches[2].patch.eval(0.0, 0.0), DVec3::new(0.0, 0.0, 1.0));
    assert_eq!(s.patches[4].patch.eval(0.0, 0.0), DVec3::new(0.0, 0.0, 1.0));
}

#[test]
fn gltf_errors_inside_a_referenced_patch_file_name_both_files() {
    let d = tmp_dir("nested");
    std::fs::write(d.join("broken.bpt"), "1\n1 1\n0 0 0\n1 x 0\n").unwrap();
    let doc =
        doc_with_surface_list(json!([bilinear_json(), {"type": "file", "uri": "broken.bpt"}]));
    let f = write_json(&d, "s.gltf", &doc);
    let e = load(&f).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: {P0}.surfaces[1].uri: ", f.display())),
        "{msg}"
    );
    assert!(
        msg.contains(&format!(
            "{}:4: expected a number, found `x`",
            d.join("broken.bpt").display()
        )),
        "{msg}"
    );
    assert_eq!(e.innermost().location, Location::Line(4));
    let doc = doc_with_surface(json!({"type": "file", "uri": "missing.bpt"}));
    let e = load(&write_json(&d, "m.gltf", &doc)).unwrap_err();
    assert!(e.to_string().contains("missing.bpt"), "{e}");
}

#[test]
fn gltf_file_uris_leaving_the_folder_are_refused_unless_allowed() {
    let d = tmp_dir("escape");
    let scene_dir = d.join("scene");
    std::fs::create_dir_all(scene_dir.join("sub")).unwrap();
    std::fs::write(
        d.join("outside.bpt"),
        bpt_to_string(&[bezier_square(3.0)]).unwrap(),
    )
    .unwrap();
    let uri_path = format!("{P0}.surfaces[0].uri");
    let abs = d.join("outside.bpt").display().to_string();
    for uri in [
        "../outside.bpt",
        "sub/../../outside.bpt",
        "%2E%2E/outside.bpt",
        abs.as_str(),
    ] {
        let doc = doc_with_surface(json!({"type": "file", "uri": uri}));
        let f = write_json(&scene_dir, "s.gltf", &doc);
        let e = load(&f).unwrap_err();
        assert_eq!(e.location, Location::JsonPath(uri_path.clone()), "{uri}");
        assert!(
            matches!(e.kind, LoadErrorKind::UnsafePath { .. }),
            "{uri}: {e}"
        );
        assert!(e.to_string().contains("--allow-external-files"), "{e}");
        let allowed = load_scene(
            &f,
            &LoadOptions {
                allow_external_files: true,
                ..LoadOptions::default()
            },
        )
        .unwrap();
        assert_eq!(allowed.patches[0].patch.eval(0.0, 0.0).z, 3.0, "{uri}");
    }
    for uri in [
        "/etc/passwd",
        "http://example.com/teapot.bpt",
        "file:///etc/passwd",
    ] {
        let doc = doc_with_surface(json!({"type": "file", "uri": uri}));
        let f = write_json(&scene_dir, "s.gltf", &doc);
        let e = load(&f).unwrap_err();
        assert_eq!(e.location, Location::JsonPath(uri_path.clone()), "{uri}");
        assert!(e.to_string().contains(uri), "{e}");
        if uri.starts_with("http") {
            // Never fetched, even when allowed.
            assert!(load_scene(
                &f,
                &LoadOptions {
                    allow_external_files: true,
                    ..LoadOptions::default()
                }
            )
            .is_err());
        }
    }
    // External buffers follow the same rule.
    let mut doc = doc_with_primitives(&[Value::Null]);
    std::fs::write(d.join("outside.bin"), [0u8; 78]).unwrap();
    doc["buffers"][0]["uri"] = json!("../outside.bin");
    let e = load(&write_json(&scene_dir, "b.gltf", &doc)).unwrap_err();
    assert_eq!(
        e.location,
        Location::JsonPath("buffers[0].uri".into()),
        "{e}"
    );
    assert!(matches!(e.kind, LoadErrorKind::UnsafePath { .. }));
}
