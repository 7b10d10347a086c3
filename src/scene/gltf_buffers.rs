//! glTF buffers and the accessors the reader needs, read with bounds checks.
//!
//! The `gltf` crate's `import` feature is not used: buffers come from `data:`
//! URIs (base64), the GLB binary chunk, or relative `.bin` files under the
//! same path-safety rule as `file` surfaces (see [`super::paths`]). Accessors
//! are decoded here rather than by the crate's iterators so that a
//! malformed file yields an error with a JSON path, never a panic, and no
//! allocation is larger than the data actually present.

use super::error::{LoadError, LoadErrorKind};
use super::paths;
use base64::Engine as _;
use gltf::accessor::{DataType, Dimensions};
use std::borrow::Cow;
use std::path::Path;

/// A buffer's bytes: borrowed from the GLB file's binary chunk, or owned
/// (decoded from a `data:` URI, read from a `.bin` file).
pub(crate) type Buffer<'a> = Cow<'a, [u8]>;

/// Where the reader is: the glTF file, its folder, and the options.
pub(crate) struct Context<'a> {
    pub file: &'a Path,
    pub base_dir: &'a Path,
    pub allow_external: bool,
}

impl Context<'_> {
    pub fn err(&self, path: impl Into<String>, kind: LoadErrorKind) -> LoadError {
        LoadError::at_path(self.file, path, kind)
    }

    pub fn invalid(&self, path: impl Into<String>, what: impl Into<String>) -> LoadError {
        self.err(path, LoadErrorKind::Invalid(what.into()))
    }

    /// Resolve a reference under the path-safety rule, or the error for it.
    pub fn resolve(&self, path: &str, uri: &str) -> Result<std::path::PathBuf, LoadError> {
        paths::resolve(self.base_dir, uri, self.allow_external).map_err(|r| {
            if r.allowable {
                self.err(
                    path,
                    LoadErrorKind::UnsafePath {
                        uri: uri.to_string(),
                        why: r.why,
                    },
                )
            } else {
                self.invalid(path, format!("cannot use URI {uri:?}: {}", r.why))
            }
        })
    }
}

/// The bytes of every buffer of `doc`, in order (the binary chunk
/// borrowed, not copied: it is most of a large scene's file).
pub(crate) fn load<'b>(
    doc: &gltf::Document,
    blob: Option<&'b [u8]>,
    cx: &Context<'_>,
) -> Result<Vec<Buffer<'b>>, LoadError> {
    let mut out = Vec::new();
    for b in doc.buffers() {
        let path = format!("buffers[{}]", b.index());
        let data: Buffer<'b> = match b.source() {
            gltf::buffer::Source::Bin => Cow::Borrowed(blob.ok_or_else(|| {
                cx.invalid(
                    &path,
                    "refers to the GLB binary chunk, but the file has none",
                )
            })?),
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => Cow::Owned(
                decode_data_uri(uri).map_err(|what| cx.invalid(format!("{path}.uri"), what))?,
            ),
            gltf::buffer::Source::Uri(uri) => {
                let upath = format!("{path}.uri");
                let file = cx.resolve(&upath, uri)?;
                Cow::Owned(std::fs::read(&file).map_err(|e| {
                    cx.err(
                        &upath,
                        LoadErrorKind::Referenced(Box::new(LoadError::new(
                            &file,
                            super::Location::File,
                            LoadErrorKind::Io(e.to_string()),
                        ))),
                    )
                })?)
            }
        };
        if data.len() < b.length() {
            return Err(cx.invalid(
                format!("{path}.byteLength"),
                format!(
                    "is {} but the buffer holds only {} bytes",
                    b.length(),
                    data.len()
                ),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

/// The bytes of a base64 `data:` URI.
pub(crate) fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let Some((head, payload)) = uri.split_once(',') else {
        return Err("a data: URI without a comma".into());
    };
    if !head.ends_with(";base64") {
        return Err("only base64 data: URIs are supported".into());
    }
    base64::engine::general_purpose::STANDARD
        .decode(payload)
        .map_err(|e| format!("bad base64 in data: URI: {e}"))
}

/// The bytes of each element of `acc`, after checking its type and that every
/// element lies inside its buffer view and buffer.
fn elements<'b>(
    acc: &gltf::Accessor<'_>,
    buffers: &'b [Buffer<'b>],
    cx: &Context<'_>,
    elem_size: usize,
) -> Result<Vec<&'b [u8]>, LoadError> {
    let path = format!("accessors[{}]", acc.index());
    if acc.sparse().is_some() {
        return Err(cx.invalid(
            format!("{path}.sparse"),
            "sparse accessors are not supported",
        ));
    }
    let Some(view) = acc.view() else {
        return Err(cx.invalid(
            format!("{path}.bufferView"),
            "an accessor without a bufferView (all zeros) is not supported",
        ));
    };
    let vpath = format!("bufferViews[{}]", view.index());
    let buffer = buffers
        .get(view.buffer().index())
        .ok_or_else(|| cx.invalid(format!("{vpath}.buffer"), "no such buffer"))?;
    let view_bytes = view
        .offset()
        .checked_add(view.length())
        .and_then(|end| buffer.get(view.offset()..end))
        .ok_or_else(|| cx.invalid(&vpath, "the buffer view extends past the end of its buffer"))?;
    let stride = view.stride().unwrap_or(elem_size);
    if stride < elem_size {
        return Err(cx.invalid(
            format!("{vpath}.byteStride"),
            format!("{stride} is smaller than an element ({elem_size} bytes)"),
        ));
    }
    let count = acc.count();
    if count == 0 {
        return Ok(Vec::new());
    }
    let end = (count - 1)
        .checked_mul(stride)
        .and_then(|x| x.checked_add(acc.offset()))
        .and_then(|x| x.checked_add(elem_size));
    if end.is_none_or(|e| e > view_bytes.len()) {
        return Err(cx.invalid(
            &path,
            format!(
                "{count} elements of {elem_size} bytes (stride {stride}, offset {}) do not fit in \
                 its buffer view of {} bytes",
                acc.offset(),
                view_bytes.len()
            ),
        ));
    }
    // Bounded by the data present: count·stride ≤ view length.
    Ok((0..count)
        .map(|i| {
            let at = acc.offset() + i * stride;
            &view_bytes[at..at + elem_size]
        })
        .collect())
}

/// A `VEC3` / `FLOAT` accessor (positions, normals) as f64 vectors.
///
/// # Errors
/// When the accessor has another type, is sparse, or does not fit its buffer.
pub(crate) fn read_vec3(
    acc: &gltf::Accessor<'_>,
    buffers: &[Buffer<'_>],
    cx: &Context<'_>,
) -> Result<Vec<glam::DVec3>, LoadError> {
    if acc.dimensions() != Dimensions::Vec3 || acc.data_type() != DataType::F32 {
        return Err(cx.invalid(
            format!("accessors[{}]", acc.index()),
            format!(
                "expected a VEC3 of FLOAT, found {:?} of {:?}",
                acc.dimensions(),
                acc.data_type()
            ),
        ));
    }
    let f = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64;
    let v: Vec<glam::DVec3> = elements(acc, buffers, cx, 12)?
        .into_iter()
        .map(|e| glam::DVec3::new(f(&e[0..4]), f(&e[4..8]), f(&e[8..12])))
        .collect();
    if let Some(i) = v.iter().position(|p| !p.is_finite()) {
        return Err(cx.invalid(
            format!("accessors[{}]", acc.index()),
            format!("element {i} is not finite"),
        ));
    }
    Ok(v)
}

/// A `SCALAR` / `FLOAT` accessor (animation key times) as f64 numbers.
///
/// # Errors
/// When the accessor has another type, is sparse, does not fit its buffer,
/// or holds a non-finite number.
pub(crate) fn read_f32_scalars(
    acc: &gltf::Accessor<'_>,
    buffers: &[Buffer<'_>],
    cx: &Context<'_>,
) -> Result<Vec<f64>, LoadError> {
    let path = format!("accessors[{}]", acc.index());
    if acc.dimensions() != Dimensions::Scalar || acc.data_type() != DataType::F32 {
        return Err(cx.invalid(
            path,
            format!(
                "expected a SCALAR of FLOAT, found {:?} of {:?}",
                acc.dimensions(),
                acc.data_type()
            ),
        ));
    }
    let v: Vec<f64> = elements(acc, buffers, cx, 4)?
        .into_iter()
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64)
        .collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(cx.invalid(path, format!("element {i} is not finite")));
    }
    Ok(v)
}

/// A `SCALAR` accessor of unsigned integers (vertex indices).
///
/// # Errors
/// When the accessor has another type, is sparse, or does not fit its buffer.
pub(crate) fn read_indices(
    acc: &gltf::Accessor<'_>,
    buffers: &[Buffer<'_>],
    cx: &Context<'_>,
) -> Result<Vec<u32>, LoadError> {
    let size = match (acc.dimensions(), acc.data_type()) {
        (Dimensions::Scalar, DataType::U8) => 1,
        (Dimensions::Scalar, DataType::U16) => 2,
        (Dimensions::Scalar, DataType::U32) => 4,
        (d, t) => {
            return Err(cx.invalid(
                format!("accessors[{}]", acc.index()),
                format!("expected a SCALAR of unsigned integers for indices, found {d:?} of {t:?}"),
            ))
        }
    };
    Ok(elements(acc, buffers, cx, size)?
        .into_iter()
        .map(|e| match e.len() {
            1 => e[0] as u32,
            2 => u16::from_le_bytes([e[0], e[1]]) as u32,
            _ => u32::from_le_bytes([e[0], e[1], e[2], e[3]]),
        })
        .collect())
}

/// A `VEC3` (`width` 3) or `VEC4` (`width` 4) accessor as f64 vectors (the
/// fourth component 0 for a `VEC3`): `FLOAT`, or normalised signed bytes or
/// shorts (as `EXT_mesh_gpu_instancing` allows for rotations).
///
/// # Errors
/// When the accessor has another type, is sparse, does not fit its buffer,
/// or holds a non-finite number.
pub(crate) fn read_vec_n(
    acc: &gltf::Accessor<'_>,
    width: usize,
    buffers: &[Buffer<'_>],
    cx: &Context<'_>,
) -> Result<Vec<glam::DVec4>, LoadError> {
    let want = if width == 4 {
        Dimensions::Vec4
    } else {
        Dimensions::Vec3
    };
    let path = format!("accessors[{}]", acc.index());
    let size = match acc.data_type() {
        DataType::F32 => 4,
        DataType::I16 if acc.normalized() => 2,
        DataType::I8 if acc.normalized() => 1,
        t => {
            return Err(cx.invalid(
                path,
                format!("expected FLOAT (or normalised BYTE or SHORT), found {t:?}"),
            ))
        }
    };
    if acc.dimensions() != want {
        return Err(cx.invalid(
            path,
            format!("expected a {want:?}, found {:?}", acc.dimensions()),
        ));
    }
    let comp = |b: &[u8]| -> f64 {
        match size {
            4 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            2 => (i16::from_le_bytes([b[0], b[1]]) as f64 / 32767.0).max(-1.0),
            _ => (b[0] as i8 as f64 / 127.0).max(-1.0),
        }
    };
    let elems = elements(acc, buffers, cx, width * size)?;
    let mut out = Vec::with_capacity(elems.len());
    for (i, e) in elems.into_iter().enumerate() {
        let mut v = [0.0; 4];
        for (c, x) in v.iter_mut().take(width).enumerate() {
            *x = comp(&e[c * size..]);
        }
        let v = glam::DVec4::from_array(v);
        if !v.is_finite() {
            return Err(cx.invalid(&path, format!("element {i} is not finite")));
        }
        out.push(v);
    }
    Ok(out)
}

/// Size of one binary control point: `[x, y, z, w]` as four f64.
pub(crate) const POINT_BYTES: usize = 32;

/// Size of one binary knot: an f64.
pub(crate) const KNOT_BYTES: usize = 8;

/// The document's buffer views over its loaded buffers, for the exact data
/// that `extras.patchtrace` keeps in binary (`"points": {"bufferView": k}`).
///
/// The views are read from the raw JSON (which the `gltf` crate has checked
/// against the schema) and every range is checked against the bytes actually
/// loaded, so nothing is allocated from a declared size.
pub(crate) struct Views<'a> {
    /// `bufferViews` of the document (`Null` when absent).
    views: &'a serde_json::Value,
    buffers: &'a [Buffer<'a>],
}

impl<'a> Views<'a> {
    /// The views `views` (the document's `bufferViews`) over `buffers`.
    pub fn new(views: &'a serde_json::Value, buffers: &'a [Buffer<'a>]) -> Self {
        Views { views, buffers }
    }

    /// The bytes of buffer view `index` holding f64 data in units of `unit`
    /// bytes: the view must exist, have no `byteStride` (the data is tightly
    /// packed), start at a multiple of 8 in its buffer, lie inside the
    /// buffer's bytes, and hold a whole number of units.
    ///
    /// # Errors
    /// `(at_index, what)`: `at_index` is true when the index itself is wrong
    /// (no such view), false for a view unfit for the data.
    pub fn f64_data(&self, index: u64, unit: usize) -> Result<&'a [u8], (bool, String)> {
        let all = self.views.as_array().map_or(&[][..], Vec::as_slice);
        let Some(view) = usize::try_from(index).ok().and_then(|i| all.get(i)) else {
            return Err((
                true,
                format!(
                    "buffer view {index} does not exist (the file has {} buffer view(s))",
                    all.len()
                ),
            ));
        };
        let num = |key: &str, default: u64| view.get(key).map_or(Some(default), |v| v.as_u64());
        let (Some(buffer), Some(offset), Some(length)) = (
            num("buffer", u64::MAX),
            num("byteOffset", 0),
            num("byteLength", u64::MAX),
        ) else {
            return Err((false, format!("buffer view {index} is malformed")));
        };
        if view.get("byteStride").is_some() {
            return Err((
                false,
                format!("buffer view {index} has a byteStride, but exact data must be tightly packed (no byteStride)"),
            ));
        }
        let Some(data) = usize::try_from(buffer)
            .ok()
            .and_then(|b| self.buffers.get(b))
        else {
            return Err((
                false,
                format!("buffer view {index} refers to buffer {buffer}, which does not exist"),
            ));
        };
        if offset % 8 != 0 {
            return Err((
                false,
                format!(
                    "buffer view {index} starts at byte {offset} of buffer {buffer}, not at a multiple of 8 (f64 data must be 8-byte aligned)"
                ),
            ));
        }
        let bytes = offset
            .checked_add(length)
            .and_then(|end| data.get(usize::try_from(offset).ok()?..usize::try_from(end).ok()?))
            .ok_or_else(|| {
                (
                    false,
                    format!(
                        "buffer view {index} (bytes {offset}..{}) runs past the end of buffer {buffer} ({} bytes)",
                        offset.saturating_add(length),
                        data.len()
                    ),
                )
            })?;
        if bytes.len() % unit != 0 {
            return Err((
                false,
                format!(
                    "buffer view {index} holds {} bytes, not a multiple of {unit} ({})",
                    bytes.len(),
                    if unit == POINT_BYTES {
                        "a control point is x, y, z, w as four f64"
                    } else {
                        "a knot is one f64"
                    }
                ),
            ));
        }
        Ok(bytes)
    }
}

/// Little-endian f64s of `bytes` (a multiple of 8 long).
pub(crate) fn f64s_le(bytes: &[u8]) -> impl Iterator<Item = f64> + '_ {
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
}

/// A `VEC2` accessor of texture coordinates as f64 pairs: `FLOAT`, or
/// normalised unsigned bytes or shorts (what glTF allows for `TEXCOORD_n`).
///
/// # Errors
/// When the accessor has another type, is sparse, does not fit its buffer,
/// or holds a non-finite number.
pub(crate) fn read_texcoords(
    acc: &gltf::Accessor<'_>,
    buffers: &[Buffer<'_>],
    cx: &Context<'_>,
) -> Result<Vec<glam::DVec2>, LoadError> {
    let path = format!("accessors[{}]", acc.index());
    let size = match acc.data_type() {
        DataType::F32 => 4,
        DataType::U16 if acc.normalized() => 2,
        DataType::U8 if acc.normalized() => 1,
        t => {
            return Err(cx.invalid(
                path,
                format!("expected FLOAT (or normalised UNSIGNED_BYTE or UNSIGNED_SHORT) texture coordinates, found {t:?}"),
            ))
        }
    };
    if acc.dimensions() != Dimensions::Vec2 {
        return Err(cx.invalid(
            path,
            format!("expected a Vec2, found {:?}", acc.dimensions()),
        ));
    }
    let comp = |b: &[u8]| -> f64 {
        match size {
            4 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            2 => u16::from_le_bytes([b[0], b[1]]) as f64 / 65535.0,
            _ => b[0] as f64 / 255.0,
        }
    };
    let elems = elements(acc, buffers, cx, 2 * size)?;
    let mut out = Vec::with_capacity(elems.len());
    for (i, e) in elems.into_iter().enumerate() {
        let v = glam::DVec2::new(comp(e), comp(&e[size..]));
        if !v.is_finite() {
            return Err(cx.invalid(&path, format!("element {i} is not finite")));
        }
        out.push(v);
    }
    Ok(out)
}
