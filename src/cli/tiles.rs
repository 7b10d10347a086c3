//! `render --crop` and `--tile`, `--time` and `--frame --fps`: which part
//! of which frame a process renders, and the description of the render its
//! image carries so that `patchtrace merge` can tell tiles of one render
//! from tiles of another.

use anyhow::{bail, Context, Result};
use patchtrace::render::{ImageInfo, PixelWindow};
use serde_json::{Map, Value};
use std::path::Path;

/// `--crop x0,x1,y0,y1`: fractions of the image from its top-left corner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crop(pub [f64; 4]);

/// `--tile I/N`: tile `I` (from 0) of `N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// Which tile, from 0.
    pub index: u64,
    /// Of how many.
    pub count: u64,
}

/// Parse `x0,x1,y0,y1` (four numbers).
///
/// # Errors
/// Not four comma-separated numbers.
pub fn parse_crop(s: &str) -> Result<Crop, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected x0,x1,y0,y1 (four numbers in [0, 1]), found `{s}`"))?;
    let a: [f64; 4] = v
        .try_into()
        .map_err(|_| format!("expected x0,x1,y0,y1 (four numbers in [0, 1]), found `{s}`"))?;
    Ok(Crop(a))
}

/// Parse `I/N`.
///
/// # Errors
/// Not two non-negative integers separated by `/`.
pub fn parse_tile(s: &str) -> Result<Tile, String> {
    let bad = || format!("expected I/N (tile I of N, I from 0), found `{s}`");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    Ok(Tile {
        index: i.trim().parse().map_err(|_| bad())?,
        count: n.trim().parse().map_err(|_| bad())?,
    })
}

/// The scene time from `--time`, or `--frame` and `--fps`; `None` for
/// neither (the scene's nodes as they stand, unanimated).
///
/// # Errors
/// A time or rate that is not a finite number, or a rate ≤ 0.
pub fn scene_time(time: Option<f64>, frame: Option<u64>, fps: Option<f64>) -> Result<Option<f64>> {
    if let Some(t) = time {
        if !t.is_finite() {
            bail!("--time must be a finite number of seconds, not {t}");
        }
        return Ok(Some(t));
    }
    match (frame, fps) {
        (Some(f), Some(r)) => {
            if !(r.is_finite() && r > 0.0) {
                bail!("--fps must be a positive number, not {r}");
            }
            Ok(Some(f as f64 / r))
        }
        (None, None) => Ok(None),
        _ => bail!("--frame and --fps go together"),
    }
}

/// The window of a `width × height` image that `--crop` or `--tile` asks
/// for (`None`: the whole image).
///
/// # Errors
/// A crop window or tile that is not a part of this image.
pub fn window(
    crop: Option<Crop>,
    tile: Option<Tile>,
    width: u32,
    height: u32,
) -> Result<Option<PixelWindow>> {
    Ok(match (crop, tile) {
        (Some(_), Some(_)) => bail!("--crop and --tile are alternatives: give one"),
        (Some(Crop(c)), None) => Some(PixelWindow::from_crop(c, width, height).context("--crop")?),
        (None, Some(t)) => {
            Some(PixelWindow::tile(t.index, t.count, width, height).context("--tile")?)
        }
        (None, None) => None,
    })
}

/// The description an image of `scene` carries: the scene (its file name
/// and `scene_hash`, from [`scene_hash`]), the options that change pixels
/// (`options`, an object), the scene time and the patchtrace version; the
/// whole image's size and `window`.
///
/// # Errors
/// `options` is not a JSON object.
pub fn image_info(
    scene: &Path,
    scene_hash: u64,
    options: Value,
    time: Option<f64>,
    width: u32,
    height: u32,
    window: PixelWindow,
) -> Result<ImageInfo> {
    let Value::Object(mut render) = options else {
        bail!("the render options are not a JSON object");
    };
    let name = scene
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    render.insert("scene".into(), name.into());
    render.insert("scene_fnv1a64".into(), format!("{scene_hash:016x}").into());
    render.insert("time".into(), time.map_or(Value::Null, Value::from));
    render.insert("patchtrace".into(), env!("CARGO_PKG_VERSION").into());
    Ok(ImageInfo {
        width,
        height,
        window,
        render: sorted(render),
    })
}

/// FNV-1a of the scene file's bytes, read a megabyte at a time (the render
/// hashes it beside the load, in a thread of its own, without a second copy
/// of the file in memory).
///
/// # Errors
/// The scene file cannot be read.
pub fn scene_hash(scene: &Path) -> Result<u64> {
    use std::io::Read;
    let context = || format!("{}: reading the scene", scene.display());
    let mut file = std::fs::File::open(scene).with_context(context)?;
    let mut buf = vec![0u8; 1 << 20];
    let mut h = FNV_OFFSET;
    loop {
        let n = file.read(&mut buf).with_context(context)?;
        if n == 0 {
            return Ok(h);
        }
        h = fnv1a64_from(h, &buf[..n]);
    }
}

/// The map with its keys in order (serde_json's map already is; kept
/// explicit so the text is the same whatever its features).
fn sorted(m: Map<String, Value>) -> Map<String, Value> {
    let mut v: Vec<(String, Value)> = m.into_iter().collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v.into_iter().collect()
}

/// FNV-1a's starting value (64 bits).
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a, 64 bits: tells scene files apart (not a defence against forgery).
#[cfg(test)]
fn fnv1a64(bytes: &[u8]) -> u64 {
    fnv1a64_from(FNV_OFFSET, bytes)
}

/// FNV-1a, 64 bits, carried on from the hash `h` of the bytes before.
fn fnv1a64_from(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a64_matches_the_published_vectors() {
        // From the FNV reference (Fowler, Noll, Vo): "" and "a".
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn the_scene_file_hashed_a_megabyte_at_a_time_is_the_whole_files_hash() {
        // 2.5 MB: two whole reads and a part.
        let bytes: Vec<u8> = (0..2_500_000u32)
            .map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8)
            .collect();
        let path = std::env::temp_dir().join(format!("patchtrace-hash-{}.bin", std::process::id()));
        std::fs::write(&path, &bytes).unwrap();
        let streamed = scene_hash(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(streamed, fnv1a64(&bytes));
        let missing = scene_hash(&path).unwrap_err().to_string();
        assert!(missing.contains("reading the scene"), "{missing}");
    }

    #[test]
    fn crop_and_tile_arguments_parse_or_say_why() {
        assert_eq!(
            parse_crop("0,0.5, 0.25,1").unwrap(),
            Crop([0.0, 0.5, 0.25, 1.0])
        );
        assert!(parse_crop("0,0.5,1").unwrap_err().contains("x0,x1,y0,y1"));
        assert!(parse_crop("0,a,0,1").is_err());
        assert_eq!(parse_tile("3/8").unwrap(), Tile { index: 3, count: 8 });
        assert!(parse_tile("3").unwrap_err().contains("I/N"));
        assert!(parse_tile("-1/4").is_err());
    }

    #[test]
    fn frames_are_frame_over_rate() {
        assert_eq!(scene_time(None, Some(12), Some(24.0)).unwrap(), Some(0.5));
        assert_eq!(scene_time(Some(1.25), None, None).unwrap(), Some(1.25));
        assert_eq!(scene_time(None, None, None).unwrap(), None);
        assert!(scene_time(None, Some(1), Some(0.0)).is_err());
        assert!(scene_time(Some(f64::NAN), None, None).is_err());
    }
}
