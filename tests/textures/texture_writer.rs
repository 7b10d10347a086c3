//! Textures through the writer and back: the generated textured scene as
//! `.gltf` (images as data: URIs) and `.glb` (images in buffer views) reads
//! back with the images, samplers, transforms and texture coordinates the
//! scene data holds.

use glam::DVec2;
use patchtrace::scene::texture::{Filter, Texels, Wrap};
use patchtrace::scene::{gltf_to_bytes, load_gltf_bytes, LoadOptions, Scene};
use patchtrace_converters::generate::textured_scene;

fn read_back(binary: bool) -> Scene {
    let bytes = gltf_to_bytes(&textured_scene(), binary).unwrap();
    let name = if binary { "t.glb" } else { "t.gltf" };
    load_gltf_bytes(&bytes, std::path::Path::new(name), &LoadOptions::default()).unwrap()
}

#[test]
fn textured_scene_reads_back_from_gltf_and_glb() {
    for binary in [false, true] {
        let s = read_back(binary);
        // Materials 1..=3 are the file's checker, tiles and floor.
        let tex = |k: usize| s.materials[k].textures.base_color.clone().unwrap();
        let (checker, tiles, floor) = (tex(1), tex(2), tex(3));
        for (t, n) in [(&checker, 8), (&tiles, 4), (&floor, 2)] {
            assert_eq!((t.image.width, t.image.height), (n, n));
            assert!(matches!(t.image.texels, Texels::Bits8(_)));
        }
        // The checker's top-left texel is its first colour, in sRGB bytes.
        assert_eq!(
            checker.image.texel(0, 0),
            [235.0 / 255.0, 225.0 / 255.0, 200.0 / 255.0, 1.0]
        );
        assert_eq!(checker.sampler.filter, Filter::Nearest);
        assert_eq!(tiles.sampler.filter, Filter::Linear);
        assert_eq!(tiles.sampler.wrap, [Wrap::MirroredRepeat, Wrap::Repeat]);
        // Tiles: s' = 3s + 1/4, t' = 2t.
        for st in [DVec2::ZERO, DVec2::new(0.5, 0.25), DVec2::new(1.0, 1.0)] {
            let got = tiles.transform.transform_point2(st);
            let want = DVec2::new(3.0 * st.x + 0.25, 2.0 * st.y);
            assert!((got - want).length() < 1e-15, "{got} {want}");
        }
        // The floor mesh's texture coordinates, in its corners' order.
        let st = s.meshes[0].texcoords.clone().unwrap();
        assert_eq!(
            st,
            [
                DVec2::ZERO,
                DVec2::new(0.0, 8.0),
                DVec2::splat(8.0),
                DVec2::new(8.0, 0.0)
            ]
        );
        // Exact surfaces keep the default mapping.
        assert!(s
            .surfaces
            .iter()
            .all(|i| i.texcoord == glam::DAffine2::IDENTITY));
    }
}
