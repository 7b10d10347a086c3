//! Tiles and crop windows merged back: the merge of N tiles (`render --tile
//! I/N`, `--crop`) is the one-process render, byte for byte, as PNG and as
//! EXR, for strips, one-row tiles, pieces of rows and one-pixel tiles; and a
//! window's pixels are bit-identical to the whole image's in a scene of
//! mirrors (where every pixel's reflected rays are coherent with its
//! neighbours').

use crate::common;
use common::film::film_bits as bits;
use common::formats::tmp_dir;
use patchtrace::accel::{ExactAccel, ExactOptions};
use patchtrace::render::{
    merge_tiles, read_image_file, render, write_image_with_info, write_merged, Film, ImageInfo,
    PixelWindow, Pixels, RenderOptions,
};
use patchtrace::scene::{load_scene, LoadOptions};
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(rel)
        .display()
        .to_string()
}

fn patchtrace(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "patchtrace {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

const OPTS: [&str; 8] = [
    "--width", "20", "--height", "12", "--spp", "4", "--depth", "2",
];

fn render_cli(scene: &str, out: &Path, extra: &[&str]) {
    let out = out.display().to_string();
    let mut args = vec!["render", scene, "-o", &out];
    args.extend(OPTS);
    args.extend(extra);
    patchtrace(&args);
}

fn merge_cli(tiles: &[PathBuf], out: &Path) {
    let names: Vec<String> = tiles.iter().map(|t| t.display().to_string()).collect();
    let out = out.display().to_string();
    let mut args = vec!["merge"];
    args.extend(names.iter().map(String::as_str));
    args.extend(["-o", &out]);
    patchtrace(&args);
}

#[test]
fn merged_tiles_are_the_one_process_render_byte_for_byte() {
    let dir = tmp_dir("tiles-cli");
    let scene = repo("scenes/teapot.gltf");
    for ext in ["png", "exr"] {
        let whole = dir.join(format!("whole.{ext}"));
        render_cli(&scene, &whole, &[]);
        let whole_bytes = std::fs::read(&whole).unwrap();
        // Strips; one row a tile (12); pieces of rows (25 > 12 rows).
        let counts: &[u64] = if ext == "png" { &[1, 3, 12] } else { &[2, 25] };
        for &n in counts {
            let tiles: Vec<PathBuf> = (0..n)
                .map(|i| {
                    let t = dir.join(format!("t{n}-{i}.{ext}"));
                    render_cli(&scene, &t, &["--tile", &format!("{i}/{n}")]);
                    t
                })
                .collect();
            let merged = dir.join(format!("merged{n}.{ext}"));
            // In a shuffled order: the merge places tiles by their windows.
            let mut shuffled = tiles.clone();
            shuffled.reverse();
            shuffled.rotate_left(n as usize / 2);
            merge_cli(&shuffled, &merged);
            assert!(
                std::fs::read(&merged).unwrap() == whole_bytes,
                "{n} {ext} tiles merged differ from the whole render"
            );
        }
        // Four crop windows (pbrt's convention) meeting at the centre.
        let crops = ["0,0.5,0,0.5", "0.5,1,0,0.5", "0,0.5,0.5,1", "0.5,1,0.5,1"];
        let tiles: Vec<PathBuf> = crops
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let t = dir.join(format!("crop{k}.{ext}"));
                render_cli(&scene, &t, &["--crop", c]);
                t
            })
            .collect();
        let merged = dir.join(format!("crops.{ext}"));
        merge_cli(&tiles, &merged);
        assert!(
            std::fs::read(&merged).unwrap() == whole_bytes,
            "{ext} crops differ"
        );
    }
    // EXR tiles merge to PNG too: the PNG of the whole render.
    let tiles: Vec<PathBuf> = (0..2).map(|i| dir.join(format!("t2-{i}.exr"))).collect();
    let merged = dir.join("from-exr.png");
    merge_cli(&tiles, &merged);
    assert!(std::fs::read(&merged).unwrap() == std::fs::read(dir.join("whole.png")).unwrap());
}

#[test]
fn tile_files_carry_their_window_and_the_render() {
    let dir = tmp_dir("tiles-meta");
    let scene = repo("scenes/teapot.gltf");
    for ext in ["png", "exr"] {
        let t = dir.join(format!("t.{ext}"));
        render_cli(&scene, &t, &["--tile", "1/3"]);
        let f = read_image_file(&t, 1 << 20).unwrap();
        assert_eq!((f.info.width, f.info.height), (20, 12));
        assert_eq!(
            f.info.window,
            PixelWindow {
                x0: 0,
                y0: 4,
                width: 20,
                height: 4
            }
        );
        let r = &f.info.render;
        assert_eq!(r["scene"], "teapot.gltf");
        assert_eq!((r["spp"].as_u64(), r["depth"].as_u64()), (Some(4), Some(2)));
        assert_eq!(r["method"], "hybrid");
        assert!(r["time"].is_null());
        assert!(r["scene_fnv1a64"].as_str().is_some_and(|h| h.len() == 16));
    }
    // An EXR's own data window is the tile's, its display window the image.
    let bytes = std::fs::read(dir.join("t.exr")).unwrap();
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false).unwrap();
    let h = &meta.headers[0];
    assert_eq!(h.own_attributes.layer_position, exr::math::Vec2(0, 4));
    assert_eq!(h.layer_size, exr::math::Vec2(20, 4));
    assert_eq!(
        h.shared_attributes.display_window.size,
        exr::math::Vec2(20, 12)
    );
    // A PNG tile names its offset in a tEXt chunk.
    let png = png::Decoder::new(std::io::Cursor::new(
        std::fs::read(dir.join("t.png")).unwrap(),
    ))
    .read_info()
    .unwrap();
    let text = &png.info().uncompressed_latin1_text;
    assert!(text
        .iter()
        .any(|t| t.keyword == "patchtrace" && t.text.contains("\"window\":[0,4,20,4]")));
}

/// The film's pixels in window `w`.
fn crop(f: &Film, w: PixelWindow) -> Film {
    let px = (w.y0..w.y1()).flat_map(|y| (w.x0..w.x1()).map(move |x| (x, y)));
    let pick = |(x, y): (u32, u32)| f.index(x, y);
    let idx: Vec<usize> = px.map(pick).collect();
    Film {
        width: w.width,
        height: w.height,
        rgb: idx.iter().map(|&i| f.rgb[i]).collect(),
        depth: idx.iter().map(|&i| f.depth[i]).collect(),
        normal: idx.iter().map(|&i| f.normal[i]).collect(),
        surface_id: idx.iter().map(|&i| f.surface_id[i]).collect(),
    }
}

#[test]
fn windows_and_one_pixel_tiles_are_bit_identical_to_the_whole_image() {
    let scene = load_scene(
        Path::new(&repo("scenes/mirrors.gltf")),
        &LoadOptions::default(),
    )
    .unwrap();
    let accel = ExactAccel::new(&scene, ExactOptions::default());
    let camera = scene.camera_or_framing();
    let (w, h) = (19, 9);
    let opts = |window, threads| RenderOptions {
        width: w,
        height: h,
        spp: 4,
        max_depth: 3,
        threads: Some(threads),
        window,
        ..RenderOptions::default()
    };
    let whole = render(&scene, &accel, &camera, &opts(None, 2), None)
        .unwrap()
        .film;
    // Windows starting and ending anywhere, on one thread and on two.
    let windows = [
        PixelWindow {
            x0: 0,
            y0: 0,
            width: 19,
            height: 9,
        },
        PixelWindow {
            x0: 7,
            y0: 2,
            width: 5,
            height: 3,
        },
        PixelWindow {
            x0: 18,
            y0: 8,
            width: 1,
            height: 1,
        },
        PixelWindow {
            x0: 1,
            y0: 4,
            width: 17,
            height: 1,
        },
        PixelWindow {
            x0: 9,
            y0: 0,
            width: 10,
            height: 9,
        },
    ];
    for (k, win) in windows.into_iter().enumerate() {
        let out = render(&scene, &accel, &camera, &opts(Some(win), 1 + k % 2), None).unwrap();
        assert_eq!(out.window, win);
        assert!(
            bits(&out.film) == bits(&crop(&whole, win)),
            "window {win:?} differs"
        );
    }
    // Every pixel its own tile, written as EXR and PNG and merged.
    let dir = tmp_dir("tiles-pixels");
    let n = (w * h) as u64;
    let mut render_info = serde_json::Map::new();
    render_info.insert("scene".into(), "mirrors.gltf".into());
    let mut files = Vec::new();
    for i in 0..n {
        let win = PixelWindow::tile(i, n, w, h).unwrap();
        assert_eq!(win.pixel_count(), 1);
        let film = render(&scene, &accel, &camera, &opts(Some(win), 1), None)
            .unwrap()
            .film;
        let info = ImageInfo {
            width: w,
            height: h,
            window: win,
            render: render_info.clone(),
        };
        for ext in ["exr", "png"] {
            let p = dir.join(format!("p{i}.{ext}"));
            write_image_with_info(&film, Some(&info), &p).unwrap();
            files.push(p);
        }
    }
    let (exrs, pngs): (Vec<PathBuf>, Vec<PathBuf>) = files
        .into_iter()
        .partition(|p| p.extension().unwrap() == "exr");
    let merged = merge_tiles(&exrs, 1 << 20).unwrap();
    match &merged.pixels {
        Pixels::Float(f) => assert!(bits(f) == bits(&whole), "one-pixel EXR tiles differ"),
        p => panic!("{p:?}"),
    }
    let merged = merge_tiles(&pngs, 1 << 20).unwrap();
    match &merged.pixels {
        Pixels::Srgb8(rgb) => assert!(*rgb == whole.to_srgb8(), "one-pixel PNG tiles differ"),
        p => panic!("{p:?}"),
    }
    // And written: the whole image with the tiles' description.
    let out = dir.join("merged.png");
    write_merged(&merged, &out).unwrap();
    let back = read_image_file(&out, 1 << 20).unwrap();
    assert_eq!(back.info.window, PixelWindow::full(w, h));
    assert_eq!(back.info.render, render_info);
}

/// The Embree baseline's windows too: its packets of 16 rays start at the
/// same rays as in the whole row.
#[cfg(feature = "embree")]
#[test]
fn embree_windows_are_bit_identical_to_the_whole_image() {
    use patchtrace::accel::EmbreeAccel;
    let scene = load_scene(
        Path::new(&repo("scenes/mirrors.gltf")),
        &LoadOptions::default(),
    )
    .unwrap();
    let accel = EmbreeAccel::new(&scene, 1e-3).unwrap();
    let camera = scene.camera_or_framing();
    let opts = |window| RenderOptions {
        width: 23,
        height: 7,
        spp: 4,
        max_depth: 3,
        threads: Some(2),
        window,
        ..RenderOptions::default()
    };
    let whole = render(&scene, &accel, &camera, &opts(None), None)
        .unwrap()
        .film;
    for n in [3u64, 20, 161] {
        for i in [0, n / 2, n - 1] {
            let win = PixelWindow::tile(i, n, 23, 7).unwrap();
            let out = render(&scene, &accel, &camera, &opts(Some(win)), None).unwrap();
            assert!(
                bits(&out.film) == bits(&crop(&whole, win)),
                "tile {i}/{n} {win:?} differs"
            );
        }
    }
}
