//! Where texture images come from (a data: URI, a file beside the scene, a
//! buffer view) and the errors of images that cannot be used: each names
//! the file and the JSON path, none falls back to white.

use crate::common;

use common::textures::{document, emissive_material, exact, load, png_uri, srgb, temp_dir, HeadOn};
use glam::DVec3;
use serde_json::{json, Value};

const RED: [u8; 3] = [200, 30, 10];

/// The scene with `image` as its one image (an emissive texture on both
/// pieces).
fn with_image(image: Value) -> Value {
    document(
        json!([
            emissive_material(0, Value::Null),
            emissive_material(0, Value::Null)
        ]),
        json!([{"source": 0}]),
        json!([image]),
        Value::Null,
        Value::Null,
        [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        None,
    )
}

fn red_png() -> Vec<u8> {
    patchtrace_converters::generate::png_rgb8(1, 1, &[RED])
}

/// The square and the quad both glow in the image's one colour.
fn assert_red(scene: &mut patchtrace::scene::Scene) {
    HeadOn::prepare(scene);
    let accel = exact(scene);
    let mut view = HeadOn::new(scene, &accel, 0.0);
    let want = DVec3::new(srgb(RED[0]), srgb(RED[1]), srgb(RED[2]));
    for x in [0.5, 2.5] {
        let got = view.at(x, 0.5).radiance;
        assert!((got - want).abs().max_element() < 1e-12, "{got} {want}");
    }
}

fn message(doc: &Value, dir: &std::path::Path) -> String {
    load(dir, doc).expect_err("loading must fail").to_string()
}

#[test]
fn images_from_a_data_uri_a_file_and_a_buffer_view() {
    let dir = temp_dir("texture-sources");
    // A data: URI.
    let mut s = load(&dir, &with_image(json!({"uri": png_uri(1, 1, &[RED])}))).unwrap();
    assert_red(&mut s);
    // A file beside the scene, by a relative URI (percent-encoded space).
    std::fs::create_dir_all(dir.join("tex dir")).unwrap();
    std::fs::write(dir.join("tex dir/red.png"), red_png()).unwrap();
    let mut s = load(&dir, &with_image(json!({"uri": "tex%20dir/red.png"}))).unwrap();
    assert_red(&mut s);
    // A buffer view (as in .glb): the PNG appended to the document's buffer.
    let mut doc = with_image(Value::Null);
    let uri = doc["buffers"][0]["uri"].as_str().unwrap().to_string();
    use base64::Engine as _;
    let b64 = &uri[uri.find(',').unwrap() + 1..];
    let mut bin = base64::engine::general_purpose::STANDARD
        .decode(b64)
        .unwrap();
    let offset = bin.len();
    bin.extend(red_png());
    doc["buffers"][0] = json!({"byteLength": bin.len(),
        "uri": format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bin))});
    let views = doc["bufferViews"].as_array_mut().unwrap();
    views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bin.len() - offset}));
    let view = views.len() - 1;
    doc["images"] = json!([{"bufferView": view, "mimeType": "image/png"}]);
    let mut s = load(&dir, &doc).unwrap();
    assert_red(&mut s);
}

#[test]
fn a_missing_image_file_is_an_error_naming_it() {
    let dir = temp_dir("texture-missing");
    let m = message(&with_image(json!({"uri": "textures/missing.png"})), &dir);
    assert!(
        m.contains("scene.gltf: images[0].uri: in the referenced file"),
        "{m}"
    );
    assert!(m.contains("missing.png: cannot read the file"), "{m}");
}

#[test]
fn an_image_outside_the_folder_is_refused() {
    let dir = temp_dir("texture-outside");
    let m = message(&with_image(json!({"uri": "../outside.png"})), &dir);
    assert!(
        m.contains("images[0].uri: refusing to read \"../outside.png\": the path leaves the scene's folder"),
        "{m}"
    );
    let m = message(
        &with_image(json!({"uri": "https://example.com/x.png"})),
        &dir,
    );
    assert!(
        m.contains("images[0].uri") && m.contains("URLs are not fetched"),
        "{m}"
    );
}

#[test]
fn undecodable_images_are_errors() {
    let dir = temp_dir("texture-undecodable");
    let m = message(
        &with_image(json!({"uri": "data:image/png;base64,aGVsbG8="})),
        &dir,
    );
    assert!(
        m.contains("scene.gltf: images[0]: not a PNG or JPEG image"),
        "{m}"
    );
    // A PNG cut short after its header.
    let png = red_png();
    std::fs::write(dir.join("cut.png"), &png[..40]).unwrap();
    let m = message(&with_image(json!({"uri": "cut.png"})), &dir);
    assert!(
        m.contains("images[0].uri: in the referenced file") && m.contains("cut.png: cannot"),
        "{m}"
    );
    // A texture whose image does not exist.
    let mut doc = with_image(json!({"uri": png_uri(1, 1, &[RED])}));
    doc["textures"] = json!([{"source": 3}]);
    assert!(load(&dir, &doc).is_err());
}

/// CRC-32 of PNG chunks (ISO 3309), for a forged header.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 == 1 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A PNG whose header claims 100000 × 100000 texels (40 GB of RGBA) and
/// holds none: refused from the header, before any allocation.
#[test]
fn a_huge_image_header_is_refused_before_decoding() {
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend(100_000u32.to_be_bytes());
    ihdr.extend(100_000u32.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]);
    png.extend(13u32.to_be_bytes());
    png.extend(&ihdr);
    png.extend(crc32(&ihdr).to_be_bytes());
    // The start of a zlib stream: the decoder reads this far for the size.
    let idat = b"IDAT\x78\x01";
    png.extend(2u32.to_be_bytes());
    png.extend(idat);
    png.extend(crc32(idat).to_be_bytes());
    png.extend(0u32.to_be_bytes());
    png.extend(b"IEND");
    png.extend(crc32(b"IEND").to_be_bytes());
    let dir = temp_dir("texture-huge");
    std::fs::write(dir.join("huge.png"), &png).unwrap();
    let m = message(&with_image(json!({"uri": "huge.png"})), &dir);
    assert!(m.contains("images[0].uri: in the referenced file"), "{m}");
    assert!(
        m.contains("huge.png: the image is 100000 × 100000 texels; at most 16384 a side"),
        "{m}"
    );
}

#[test]
fn texture_references_and_surface_maps_are_checked() {
    let dir = temp_dir("texture-references");
    let image = json!({"uri": png_uri(1, 1, &[RED])});
    // Only TEXCOORD_0 is read.
    let mut doc = with_image(image.clone());
    doc["materials"][0]["emissiveTexture"]["texCoord"] = json!(1);
    let m = message(&doc, &dir);
    assert!(
        m.contains(
            "materials[0].emissiveTexture.texCoord: texture coordinate set 1 is not supported"
        ),
        "{m}"
    );
    // A malformed transform.
    let mut doc = with_image(image.clone());
    doc["materials"][1]["emissiveTexture"]["extensions"] =
        json!({"KHR_texture_transform": {"scale": [1, "x"]}});
    let m = message(&doc, &dir);
    assert!(
        m.contains("materials[1].emissiveTexture.extensions.KHR_texture_transform.scale: expected 2 finite numbers"),
        "{m}"
    );
    // A surface's texcoord map: its shape, then its invertibility.
    let surface = "meshes[0].primitives[0].extras.patchtrace.surfaces[0].texcoord";
    for (map, what) in [
        (
            json!([[1, 0], [0, 1, 0]]),
            format!("{surface}[0]: expected 3 finite numbers"),
        ),
        (json!([1, 0, 0]), format!("{surface}: expected two rows")),
        (
            json!([[1, 2, 0], [2, 4, 0]]),
            format!("{surface}: the map is not invertible"),
        ),
    ] {
        let mut doc = with_image(image.clone());
        doc["meshes"][0]["primitives"][0]["extras"]["patchtrace"]["surfaces"][0]["texcoord"] = map;
        let m = message(&doc, &dir);
        assert!(m.contains(&what), "{m}");
    }
}
