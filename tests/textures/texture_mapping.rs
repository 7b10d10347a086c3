//! Texture lookups seen head-on on an exact square and a mesh quad: each
//! ray's radiance against the texel computed here from the image, the
//! texture coordinates of the point hit (u, v of the square, the quad's
//! interpolated TEXCOORD_0) and glTF's rules (wrap modes, texel centres,
//! sRGB, KHR_texture_transform as its specification's example reads).

use crate::common;

use common::textures::{
    document, emissive_material, exact, load, png_uri, probe_points, srgb, temp_dir, HeadOn, MESH_X,
};
use glam::{DVec2, DVec3};
use serde_json::{json, Value};

/// Distinct colours, one per texel, row by row.
fn palette(n: usize) -> Vec<[u8; 3]> {
    (0..n)
        .map(|k| {
            [
                (37 * k + 11) as u8,
                (91 * k + 200) as u8,
                (53 * k + 7) as u8,
            ]
        })
        .collect()
}

fn decoded(c: [u8; 3]) -> DVec3 {
    DVec3::new(srgb(c[0]), srgb(c[1]), srgb(c[2]))
}

fn assert_close(got: DVec3, want: DVec3, what: &str) {
    assert!(
        (got - want).abs().max_element() < 1e-12,
        "{what}: got {got}, want {want}"
    );
}

/// Nearest texel index of coordinate `s` under a wrap mode, written from
/// the OpenGL definitions in float space (not the renderer's integer fold).
fn wrapped_texel(s: f64, n: u32, mode: &str) -> u32 {
    let n_f = n as f64;
    let s = match mode {
        "repeat" => s - s.floor(),
        "clamp" => s.clamp(0.0, 1.0 - 0.5 / n_f),
        _ => {
            let f = s - 2.0 * (s / 2.0).floor();
            if f <= 1.0 {
                f
            } else {
                2.0 - f
            }
        }
    };
    ((s * n_f).floor() as u32).min(n - 1)
}

/// The base colour texture (nearest, 4 × 2 texels) on the square by its
/// (u, v) and on the quad by its TEXCOORD_0, seen as ambient light × albedo:
/// every probe equals its texel, sRGB-decoded, times the factor.
#[test]
fn base_colour_texture_on_an_exact_square_and_a_mesh() {
    let (w, h) = (4u32, 2u32);
    let texels = palette((w * h) as usize);
    let factor = DVec3::new(0.9, 0.8, 0.7);
    let material = json!({"pbrMetallicRoughness": {
        "baseColorFactor": [factor.x, factor.y, factor.z, 1], "metallicFactor": 0,
        "baseColorTexture": {"index": 0}}});
    let doc = document(
        json!([material, material]),
        json!([{"source": 0, "sampler": 0}]),
        json!([{"uri": png_uri(w, h, &texels)}]),
        json!([{"magFilter": 9728, "minFilter": 9728}]),
        Value::Null,
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        None,
    );
    let dir = temp_dir("texture-base-colour");
    let mut scene = load(&dir, &doc).unwrap();
    HeadOn::prepare(&mut scene);
    let accel = exact(&scene);
    let mut view = HeadOn::new(&scene, &accel, 1.0);
    for p in probe_points(w) {
        let texel = |s: f64, t: f64| {
            let (i, j) = ((s * w as f64) as usize, (t * h as f64) as usize);
            decoded(texels[j * w as usize + i]) * factor
        };
        // The square: s = u = x, t = v = y.
        assert_close(
            view.at(p.x, p.y).radiance,
            texel(p.x, p.y),
            &format!("square at {p}"),
        );
        // The quad: s = x − 2, t = y.
        let got = view.at(MESH_X + p.x, p.y).radiance;
        assert_close(got, texel(p.x, p.y), &format!("mesh at {p}"));
    }
}

/// Each wrap mode along s, on the quad whose TEXCOORD_0 runs over
/// [−1.5, 2.5] (nearest, 4 × 1 texels), against the OpenGL definitions.
#[test]
fn wrap_modes_repeat_clamp_and_mirror() {
    let texels = palette(4);
    for (mode, code) in [("repeat", 10497), ("clamp", 33071), ("mirror", 33648)] {
        let doc = document(
            json!([
                emissive_material(0, Value::Null),
                emissive_material(0, Value::Null)
            ]),
            json!([{"source": 0, "sampler": 0}]),
            json!([{"uri": png_uri(4, 1, &texels)}]),
            json!([{"magFilter": 9728, "wrapS": code, "wrapT": 33071}]),
            Value::Null,
            [[-1.5, 0.0], [2.5, 0.0], [2.5, 1.0], [-1.5, 1.0]],
            None,
        );
        let dir = temp_dir(&format!("texture-wrap-{mode}"));
        let mut scene = load(&dir, &doc).unwrap();
        HeadOn::prepare(&mut scene);
        let accel = exact(&scene);
        let mut view = HeadOn::new(&scene, &accel, 0.0);
        for p in probe_points(16) {
            let s = -1.5 + 4.0 * p.x;
            let want = decoded(texels[wrapped_texel(s, 4, mode) as usize]);
            let got = view.at(MESH_X + p.x, p.y).radiance;
            assert_close(got, want, &format!("{mode} at s = {s}"));
        }
    }
}

/// Every 8-bit code through an emissive texture (nearest): the radiance is
/// the sRGB decoding of the code, the standard's formula.
#[test]
fn emissive_texture_is_srgb_decoded() {
    let texels: Vec<[u8; 3]> = (0..=255u8).map(|c| [c, 255 - c, c / 2]).collect();
    let doc = document(
        json!([
            emissive_material(0, Value::Null),
            emissive_material(0, Value::Null)
        ]),
        json!([{"source": 0, "sampler": 0}]),
        json!([{"uri": png_uri(16, 16, &texels)}]),
        json!([{"magFilter": 9728}]),
        Value::Null,
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        None,
    );
    let dir = temp_dir("texture-srgb");
    let mut scene = load(&dir, &doc).unwrap();
    HeadOn::prepare(&mut scene);
    let accel = exact(&scene);
    let mut view = HeadOn::new(&scene, &accel, 0.0);
    for k in 0..256usize {
        let (i, j) = (k % 16, k / 16);
        let (x, y) = ((i as f64 + 0.5) / 16.0, (j as f64 + 0.5) / 16.0);
        assert_close(
            view.at(x, y).radiance,
            decoded(texels[k]),
            &format!("code {k}"),
        );
    }
}

/// Bilinear filtering interpolates between texel centres, in linear space:
/// black and white texels (clamped) give a ramp from s = ¼ to s = ¾.
#[test]
fn linear_filtering_interpolates_decoded_texels() {
    let doc = document(
        json!([
            emissive_material(0, Value::Null),
            emissive_material(0, Value::Null)
        ]),
        json!([{"source": 0, "sampler": 0}]),
        json!([{"uri": png_uri(2, 1, &[[0, 0, 0], [255, 255, 255]])}]),
        json!([{"magFilter": 9729, "wrapS": 33071, "wrapT": 33071}]),
        Value::Null,
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        None,
    );
    let dir = temp_dir("texture-bilinear");
    let mut scene = load(&dir, &doc).unwrap();
    HeadOn::prepare(&mut scene);
    let accel = exact(&scene);
    let mut view = HeadOn::new(&scene, &accel, 0.0);
    for k in 0..40 {
        let s = (k as f64 + 0.5) / 40.0;
        let want = ((s - 0.25) / 0.5).clamp(0.0, 1.0);
        assert_close(
            view.at(s, 0.3).radiance,
            DVec3::splat(want),
            &format!("s = {s}"),
        );
    }
}

/// KHR_texture_transform, as the extension's example describes it: offset
/// (0, 1), rotation π/2 and scale ½ show the image's lower-left quadrant
/// turned a quarter clockwise, i.e. (s, t) samples (t/2, 1 − s/2). The
/// square's texture coordinates are also mapped by its own `texcoord`
/// (here s = v, t = u: a transposition), applied first.
#[test]
fn texture_transform_and_surface_texcoord_map() {
    let texels = palette(16);
    let transform = json!({"extensions": {"KHR_texture_transform": {
        "offset": [0, 1], "rotation": std::f64::consts::FRAC_PI_2, "scale": [0.5, 0.5]}}});
    let doc = document(
        json!([
            emissive_material(0, transform.clone()),
            emissive_material(0, transform)
        ]),
        json!([{"source": 0, "sampler": 0}]),
        json!([{"uri": png_uri(4, 4, &texels)}]),
        json!([{"magFilter": 9728}]),
        json!({"texcoord": [[0, 1, 0], [1, 0, 0]]}),
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        None,
    );
    let dir = temp_dir("texture-transform");
    let mut scene = load(&dir, &doc).unwrap();
    HeadOn::prepare(&mut scene);
    let accel = exact(&scene);
    let mut view = HeadOn::new(&scene, &accel, 0.0);
    let texel = |st: DVec2| {
        let q = DVec2::new(0.5 * st.y, 1.0 - 0.5 * st.x);
        let (i, j) = ((q.x * 4.0).floor() as usize, (q.y * 4.0).floor() as usize);
        decoded(texels[j.min(3) * 4 + i.min(3)])
    };
    for p in probe_points(8) {
        // The quad: (s, t) = (x − 2, y); the square: (s, t) = (v, u) = (y, x).
        let got = view.at(MESH_X + p.x, p.y).radiance;
        assert_close(got, texel(p), &format!("mesh at {p}"));
        let got = view.at(p.x, p.y).radiance;
        assert_close(got, texel(DVec2::new(p.y, p.x)), &format!("square at {p}"));
    }
}

/// The metallic channel (blue) of a metallic-roughness texture: where it is
/// 1 the surface is a mirror whose untraced reflection (depth 1) sees the
/// ambient light times its reflectance (the largest channel of the base
/// colour, head-on); where 0, ambient × albedo.
#[test]
fn metallic_roughness_texture_sets_metal() {
    let base = DVec3::new(0.5, 0.2, 0.1);
    let material = json!({"pbrMetallicRoughness": {
        "baseColorFactor": [base.x, base.y, base.z, 1], "metallicFactor": 1, "roughnessFactor": 1,
        "metallicRoughnessTexture": {"index": 0}}});
    let doc = document(
        json!([material, material]),
        json!([{"source": 0, "sampler": 0}]),
        json!([{"uri": png_uri(2, 1, &[[0, 128, 0], [0, 128, 255]])}]),
        json!([{"magFilter": 9728}]),
        Value::Null,
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        None,
    );
    let dir = temp_dir("texture-metallic");
    let mut scene = load(&dir, &doc).unwrap();
    HeadOn::prepare(&mut scene);
    let accel = exact(&scene);
    let mut view = HeadOn::new(&scene, &accel, 1.0);
    for x in [0.1, 0.4, MESH_X + 0.2] {
        assert_close(
            view.at(x, 0.5).radiance,
            base,
            &format!("dielectric at x = {x}"),
        );
    }
    for x in [0.6, 0.9, MESH_X + 0.8] {
        assert_close(
            view.at(x, 0.5).radiance,
            DVec3::splat(0.5),
            &format!("metal at x = {x}"),
        );
    }
}
