//! The Embree baseline shades textures as the exact tracer does: texture
//! coordinates carried by its tessellation from the patches' (u, v) and the
//! meshes' TEXCOORD_0, and the same normal-map frame.

use crate::common;

use common::textures::{document, load, png_uri, probe_points, srgb, temp_dir, HeadOn, MESH_X};
use glam::DVec3;
use patchtrace::accel::{Accelerator, EmbreeAccel, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::scene::{load_scene, LoadOptions};
use serde_json::{json, Value};

/// A 4 × 4 checker as base colour (nearest) and a tilted normal texture,
/// head-on: Embree's colours equal the texels and its normals the exact
/// backend's.
#[test]
fn embree_sees_the_texels_and_normals_the_exact_tracer_sees() {
    let texels: Vec<[u8; 3]> = (0..16)
        .map(|k| {
            if (k % 4 + k / 4) & 1 == 0 {
                [230, 220, 200]
            } else {
                [150, 30, 20]
            }
        })
        .collect();
    let material = json!({"pbrMetallicRoughness": {"metallicFactor": 0, "baseColorTexture": {"index": 0}},
        "normalTexture": {"index": 1}});
    let doc = document(
        json!([material, material]),
        json!([{"source": 0, "sampler": 0}, {"source": 1}]),
        json!([{"uri": png_uri(4, 4, &texels)}, {"uri": png_uri(1, 1, &[[190, 100, 220]])}]),
        json!([{"magFilter": 9728}]),
        Value::Null,
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        None,
    );
    let dir = temp_dir("texture-embree");
    let mut scene = load(&dir, &doc).unwrap();
    HeadOn::prepare(&mut scene);
    let exact = common::textures::exact(&scene);
    let embree = EmbreeAccel::new(&scene, 1e-4).unwrap();
    let mut a = HeadOn::new(&scene, &exact, 1.0);
    let mut b = HeadOn::new(&scene, &embree, 1.0);
    for p in probe_points(4) {
        let (i, j) = ((p.x * 4.0) as usize, (p.y * 4.0) as usize);
        let c = texels[j * 4 + i];
        let want = DVec3::new(srgb(c[0]), srgb(c[1]), srgb(c[2]));
        for x in [p.x, MESH_X + p.x] {
            let (e, m) = (a.at(x, p.y), b.at(x, p.y));
            assert!(
                (m.radiance - want).abs().max_element() < 1e-12,
                "{x}: {} vs {want}",
                m.radiance
            );
            assert!((e.radiance - want).abs().max_element() < 1e-12, "{x}");
            assert!(
                (m.normal - e.normal).length() < 1e-6,
                "{x}: {} vs {}",
                m.normal,
                e.normal
            );
            assert!(
                e.normal.dot(DVec3::Z) < 0.99,
                "the normal map tilts the normal"
            );
        }
    }
}

/// On the checked-in textured scene, every camera ray that both backends
/// see hit the same surface gets texture coordinates that agree to the
/// tessellation's accuracy: the difference, mapped to the surface through
/// `∂P/∂s`, `∂P/∂t`, is a displacement no larger than the distance between
/// the two hit points (large at grazing hits, where a triangle and the
/// surface meet the ray far apart) plus a few tessellation tolerances; (s,
/// t) themselves may differ more near the sphere's poles, where a small
/// step changes s a lot.
#[test]
fn texture_coordinates_agree_on_the_textured_scene() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/textured.gltf");
    let scene = load_scene(&path, &LoadOptions::default()).unwrap();
    let tolerance = 1e-4;
    let exact = common::textures::exact(&scene);
    let embree = EmbreeAccel::new(&scene, tolerance).unwrap();
    let diagonal = scene.bounds().diagonal();
    let cam = scene.camera_or_framing();
    let aspect = cam.aspect.unwrap_or(1.0);
    let (mut ca, mut cb) = (TraceContext::default(), TraceContext::default());
    let (mut compared, mut worst) = (0, 0.0f64);
    let n = 80;
    for j in 0..n {
        for i in 0..n {
            let x = 2.0 * (i as f64 + 0.5) / n as f64 - 1.0;
            let y = 1.0 - 2.0 * (j as f64 + 0.5) / n as f64;
            let ray = Ray::new(cam.position, cam.direction(x, y, aspect));
            let (Some(ha), Some(hb)) = (
                exact.closest_hit(&ray, &mut ca),
                embree.closest_hit(&ray, &mut cb),
            ) else {
                continue;
            };
            let (sa, sb) = (exact.interaction(&ray, &ha), embree.interaction(&ray, &hb));
            if sa.surface != sb.surface || sa.material != sb.material {
                continue;
            }
            compared += 1;
            let d = sb.st - sa.st;
            let moved = (d.x * sa.dpds + d.y * sa.dpdt).length();
            let apart = sa.p.distance(sb.p);
            worst = worst.max((moved - apart) / diagonal);
        }
    }
    assert!(compared > n * n / 2, "{compared}");
    assert!(
        worst < 10.0 * tolerance,
        "texture coordinates differ by a displacement of up to {worst} of the diagonal \
         beyond the hit points' distance"
    );
}
