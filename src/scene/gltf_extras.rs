//! The `extras.patchtrace` object of a glTF mesh primitive: exact surfaces.
//!
//! ```json
//! "extras": { "patchtrace": { "version": 1, "surfaces": [
//!   { "type": "bezier", "degree": [3, 3], "points": [[x, y, z, w], ...] },
//!   { "type": "nurbs", "degree": [2, 2], "count": [9, 5],
//!     "knots_u": [...], "knots_v": [...], "points": [[x, y, z, w], ...] },
//!   { "type": "file", "uri": "teapot.bpt" } ] } }
//! ```
//!
//! Points are Euclidean `[x, y, z]` or `[x, y, z, w]`, u fastest. In place of
//! the array, `points` may be `{"bufferView": k}`: buffer view `k` then holds
//! the points as little-endian f64 `[x, y, z, w]`, 32 bytes each, in the same
//! order; likewise `knots_u` / `knots_v`, 8 bytes per knot (see
//! `docs/formats.md`). A Bézier entry with `"patches": N` holds N patches
//! of its degree, their points one patch after the other. Unknown keys are ignored (room for later versions);
//! everything else is checked (every inline surface with the model's
//! `SurfaceData::validate`, nothing split), and every error carries the JSON
//! path of the offending value.

use super::error::LoadErrorKind;
use super::gltf_buffers::{f64s_le, Views, KNOT_BYTES, POINT_BYTES};
use super::gltf_textures::surface_texcoord;
use crate::surface::{SurfaceError, MAX_DEGREE};
use glam::DAffine2;
use patchtrace_model::{NurbsData, PatchData, SurfaceData, TrimCurveData, TrimLoopData, TrimPlace};
use serde_json::Value;

/// The extras version this reader understands.
pub(crate) const VERSION: u64 = 1;

/// One entry of `surfaces`.
pub(crate) enum ExtraSurface {
    /// A surface given inline.
    Inline(SurfaceData),
    /// A patch file to expand, by URI relative to the glTF file.
    File(String),
}

/// A parsed entry: the surface, its JSON path and its texture mapping.
pub(crate) type Entry = (ExtraSurface, String, DAffine2);

/// An error at a JSON path.
pub(crate) type PathError = (String, LoadErrorKind);

/// The exact surfaces of a primitive whose extras are `extras` (at JSON path
/// `path`), each with its own JSON path and its entry's texture mapping
/// (`"texcoord"`, see [`super::gltf_textures::surface_texcoord`]); `None`
/// when there is no
/// `patchtrace` key (an ordinary triangle mesh). Binary points and knots are
/// read from `views`.
pub(crate) fn parse(
    extras: &Value,
    path: &str,
    views: &Views<'_>,
) -> Result<Option<Vec<Entry>>, PathError> {
    let Some(pt) = extras.as_object().and_then(|o| o.get("patchtrace")) else {
        return Ok(None);
    };
    let path = format!("{path}.patchtrace");
    let pt = object(pt, &path)?;
    let vpath = format!("{path}.version");
    match pt.get("version") {
        None => return Err(invalid(vpath, format!("missing (must be {VERSION})"))),
        Some(v) if v.as_u64() == Some(VERSION) => {}
        Some(v) => {
            return Err(invalid(
                vpath,
                format!("unsupported version {v} (this reader knows version {VERSION})"),
            ))
        }
    }
    let spath = format!("{path}.surfaces");
    let surfaces = pt
        .get("surfaces")
        .ok_or_else(|| invalid(spath.clone(), "missing (an array of surfaces)".into()))?;
    let surfaces = array(surfaces, &spath)?;
    let mut out = Vec::with_capacity(surfaces.len());
    for (k, s) in surfaces.iter().enumerate() {
        let p = format!("{spath}[{k}]");
        let map = surface_texcoord(s, &p).map_err(|(at, what)| invalid(at, what))?;
        match batch(s, &p, views)? {
            Some(patches) => out.extend(patches.into_iter().enumerate().map(|(j, d)| {
                (
                    ExtraSurface::Inline(SurfaceData::Bezier(d)),
                    format!("{p} (patch {j})"),
                    map,
                )
            })),
            None => out.push((surface(s, &p, views)?, p, map)),
        }
    }
    Ok(Some(out))
}

/// The patches of a Bézier entry with `"patches": N` (N patches of one
/// degree, their points one after the other), or `None` for an entry
/// without the key.
fn batch(s: &Value, path: &str, views: &Views<'_>) -> Result<Option<Vec<PatchData>>, PathError> {
    let Some(count) = s.get("patches") else {
        return Ok(None);
    };
    let cpath = format!("{path}.patches");
    let count = count
        .as_u64()
        .filter(|&c| c >= 1)
        .ok_or_else(|| wrong(cpath.clone(), "a patch count of at least 1", count))?;
    let o = object(s, path)?;
    if field(o, path, "type")?.as_str() != Some("bezier") {
        return Err(invalid(
            cpath,
            "only \"bezier\" entries hold several patches".into(),
        ));
    }
    let (n, m) = degrees(field(o, path, "degree")?, &format!("{path}.degree"))?;
    let per = ((n + 1) * (m + 1)) as u64;
    let want = count
        .checked_mul(per)
        .ok_or_else(|| invalid(cpath.clone(), format!("{count} patches is too many")))?;
    let pv = field(o, path, "points")?;
    // The size is checked against the data before anything is allocated
    // (inline points are there already; binary ones by the view's size).
    let ppath = format!("{path}.points");
    let nets: Vec<Vec<[f64; 4]>> = if pv.is_object() {
        let bytes = binary(pv, &ppath, want, POINT_BYTES, "control points", views)?;
        bytes
            .chunks_exact(per as usize * POINT_BYTES)
            .map(|net| {
                let f: Vec<f64> = f64s_le(net).collect();
                f.chunks_exact(4)
                    .map(|q| [q[0], q[1], q[2], q[3]])
                    .collect()
            })
            .collect()
    } else {
        let all = points(pv, &ppath, want, views)?;
        all.chunks_exact(per as usize).map(<[_]>::to_vec).collect()
    };
    // One trim for every patch of the entry, checked once.
    let loops = trim(o, path)?;
    patchtrace_model::trim::validate_trim(&loops, ((0.0, 1.0), (0.0, 1.0)))
        .map_err(|e| surface_error(path, SurfaceError::Trim(e), false))?;
    let mut out = Vec::with_capacity(count as usize);
    for (j, points) in nets.into_iter().enumerate() {
        let data = PatchData {
            degree: (n, m),
            points,
            trim: loops.clone(),
        };
        data.validate()
            .map_err(|e| surface_error(&format!("{path} (patch {j})"), e, pv.is_object()))?;
        out.push(data);
    }
    Ok(Some(out))
}

fn surface(s: &Value, path: &str, views: &Views<'_>) -> Result<ExtraSurface, PathError> {
    let o = object(s, path)?;
    let ty = field(o, path, "type")?;
    let ty = ty
        .as_str()
        .ok_or_else(|| wrong(format!("{path}.type"), "a string", ty))?;
    match ty {
        "bezier" => {
            let (n, m) = degrees(field(o, path, "degree")?, &format!("{path}.degree"))?;
            let want = (n + 1) * (m + 1);
            let pv = field(o, path, "points")?;
            let points = points(pv, &format!("{path}.points"), want as u64, views)?;
            let data = PatchData {
                degree: (n, m),
                points,
                trim: trim(o, path)?,
            };
            // The checks above leave only a point whose premultiplied form
            // overflows (and, for binary points, every number's check).
            data.validate()
                .map_err(|e| surface_error(path, e, pv.is_object()))?;
            Ok(ExtraSurface::Inline(SurfaceData::Bezier(data)))
        }
        "nurbs" => nurbs(o, path, views),
        "file" => {
            let uri = field(o, path, "uri")?;
            let uri = uri
                .as_str()
                .ok_or_else(|| wrong(format!("{path}.uri"), "a string", uri))?;
            Ok(ExtraSurface::File(uri.to_string()))
        }
        other => Err(invalid(
            format!("{path}.type"),
            format!("unknown surface type {other:?} (expected \"bezier\", \"nurbs\" or \"file\")"),
        )),
    }
}

fn nurbs(
    o: &serde_json::Map<String, Value>,
    path: &str,
    views: &Views<'_>,
) -> Result<ExtraSurface, PathError> {
    let (p, q) = degrees(field(o, path, "degree")?, &format!("{path}.degree"))?;
    let cpath = format!("{path}.count");
    let count = array(field(o, path, "count")?, &cpath)?;
    if count.len() != 2 {
        return Err(invalid(
            cpath,
            format!("expected 2 counts [nu, nv], found {}", count.len()),
        ));
    }
    let mut nc = [0u64; 2];
    for (i, (c, v)) in nc.iter_mut().zip(count).enumerate() {
        *c = v
            .as_u64()
            .ok_or_else(|| wrong(format!("{cpath}[{i}]"), "a non-negative integer", v))?;
    }
    let (nu, nv) = (nc[0], nc[1]);
    for (i, (n, d)) in [(nu, p), (nv, q)].into_iter().enumerate() {
        if n < d as u64 + 1 {
            return Err(invalid(
                format!("{cpath}[{i}]"),
                format!(
                    "{n} control points is too few for degree {d} (need at least {})",
                    d + 1
                ),
            ));
        }
    }
    let want = nu.checked_mul(nv).ok_or_else(|| {
        invalid(
            cpath.clone(),
            format!("a net of {nu} × {nv} points is too large"),
        )
    })?;
    let knots_u = knots(o, path, "knots_u", nu + p as u64 + 1, views)?;
    let knots_v = knots(o, path, "knots_v", nv + q as u64 + 1, views)?;
    let pv = field(o, path, "points")?;
    let points = points(pv, &format!("{path}.points"), want, views)?;
    // Counts match the JSON arrays now, so they fit in usize.
    let data = NurbsData {
        degree: (p, q),
        count: (nu as usize, nv as usize),
        knots_u,
        knots_v,
        points,
        trim: trim(o, path)?,
    };
    data.validate()
        .map_err(|e| surface_error(path, e, pv.is_object()))?;
    Ok(ExtraSurface::Inline(SurfaceData::Nurbs(data)))
}

/// A validation error of the surface at `path`, at the JSON path of what is
/// wrong: for a point, `points[k]` in a JSON array, `points` itself for
/// binary points (`binary_points`; the message names the point).
fn surface_error(path: &str, e: SurfaceError, binary_points: bool) -> PathError {
    let at = match &e {
        SurfaceError::Knots { dir, .. } => format!("{path}.knots_{dir}"),
        SurfaceError::NonFinite { .. } | SurfaceError::Weight { .. } if binary_points => {
            format!("{path}.points")
        }
        SurfaceError::NonFinite { index } | SurfaceError::Weight { index, .. } => {
            format!("{path}.points[{index}]")
        }
        SurfaceError::Degree { .. } => format!("{path}.degree"),
        SurfaceError::PointCount { .. } => format!("{path}.points"),
        SurfaceError::Trim(t) => trim_path(path, t.place),
    };
    (at, LoadErrorKind::Surface(e))
}

/// The JSON path of `place` in the `trim` of the surface at `path`.
fn trim_path(path: &str, place: TrimPlace) -> String {
    match place {
        TrimPlace::Loop(l) => format!("{path}.trim[{l}]"),
        TrimPlace::Curve(l, c) => format!("{path}.trim[{l}][{c}]"),
        TrimPlace::Degree(l, c) => format!("{path}.trim[{l}][{c}].degree"),
        TrimPlace::Points(l, c) => format!("{path}.trim[{l}][{c}].points"),
        TrimPlace::Point(l, c, k) => format!("{path}.trim[{l}][{c}].points[{k}]"),
        TrimPlace::Knots(l, c) => format!("{path}.trim[{l}][{c}].knots"),
    }
}

/// The optional `trim` of the surface object `o` at `path`: loops of
/// curves `{"degree": p, "points": [[u, v] or [u, v, w], ...], "knots":
/// [...]}`. Only the JSON shape is checked here; the rules (counts,
/// weights, closed loops, the domain) are the model's validation's.
fn trim(o: &serde_json::Map<String, Value>, path: &str) -> Result<Vec<TrimLoopData>, PathError> {
    let Some(v) = o.get("trim") else {
        return Ok(Vec::new());
    };
    let tpath = format!("{path}.trim");
    let loops = array(v, &tpath)?;
    let mut out = Vec::with_capacity(loops.len());
    for (l, lv) in loops.iter().enumerate() {
        let lpath = format!("{tpath}[{l}]");
        let curves = array(lv, &lpath)?;
        let mut lp = Vec::with_capacity(curves.len());
        for (c, cv) in curves.iter().enumerate() {
            let cpath = format!("{lpath}[{c}]");
            let co = object(cv, &cpath)?;
            let dv = field(co, &cpath, "degree")?;
            let dpath = format!("{cpath}.degree");
            let degree = dv
                .as_u64()
                .ok_or_else(|| wrong(dpath.clone(), "an integer", dv))?;
            if !(1..=MAX_DEGREE as u64).contains(&degree) {
                return Err((dpath, LoadErrorKind::Degree(degree)));
            }
            let ppath = format!("{cpath}.points");
            let pts = array(field(co, &cpath, "points")?, &ppath)?;
            let mut points = Vec::with_capacity(pts.len());
            for (k, pv) in pts.iter().enumerate() {
                let kpath = format!("{ppath}[{k}]");
                let q = array(pv, &kpath)?;
                if !(2..=3).contains(&q.len()) {
                    return Err(invalid(
                        kpath,
                        format!("expected [u, v] or [u, v, w], found {} number(s)", q.len()),
                    ));
                }
                let mut p = [0.0, 0.0, 1.0];
                for (i, (slot, x)) in p.iter_mut().zip(q).enumerate() {
                    *slot = number(x, &format!("{kpath}[{i}]"))?;
                }
                points.push(p);
            }
            let knots = match co.get("knots") {
                None => None,
                Some(kv) => {
                    let kpath = format!("{cpath}.knots");
                    let k = array(kv, &kpath)?;
                    Some(
                        k.iter()
                            .enumerate()
                            .map(|(i, x)| number(x, &format!("{kpath}[{i}]")))
                            .collect::<Result<Vec<f64>, _>>()?,
                    )
                }
            };
            lp.push(TrimCurveData {
                degree: degree as usize,
                points,
                knots,
            });
        }
        out.push(lp);
    }
    Ok(out)
}

fn knots(
    o: &serde_json::Map<String, Value>,
    path: &str,
    key: &str,
    want: u64,
    views: &Views<'_>,
) -> Result<Vec<f64>, PathError> {
    let kpath = format!("{path}.{key}");
    let v = field(o, path, key)?;
    if v.is_object() {
        // Non-finite knots are left to the model's validation.
        let bytes = binary(v, &kpath, want, KNOT_BYTES, "knots", views)?;
        return Ok(f64s_le(bytes).collect());
    }
    let k = array(v, &kpath)?;
    if k.len() as u64 != want {
        return Err(invalid(
            kpath,
            format!("expected {want} knots, found {}", k.len()),
        ));
    }
    k.iter()
        .enumerate()
        .map(|(i, v)| number(v, &format!("{kpath}[{i}]")))
        .collect()
}

fn degrees(v: &Value, path: &str) -> Result<(usize, usize), PathError> {
    let a = array(v, path)?;
    if a.len() != 2 {
        return Err(invalid(
            path.into(),
            format!("expected 2 degrees [n, m], found {}", a.len()),
        ));
    }
    let mut d = [0usize; 2];
    for (i, (slot, v)) in d.iter_mut().zip(a).enumerate() {
        let p = format!("{path}[{i}]");
        let x = v
            .as_u64()
            .ok_or_else(|| wrong(p.clone(), "an integer", v))?;
        if !(1..=MAX_DEGREE as u64).contains(&x) {
            return Err((p, LoadErrorKind::Degree(x)));
        }
        *slot = x as usize;
    }
    Ok((d[0], d[1]))
}

fn points(v: &Value, path: &str, want: u64, views: &Views<'_>) -> Result<Vec<[f64; 4]>, PathError> {
    if v.is_object() {
        // Non-finite numbers and weights ≤ 0 are left to the model's
        // validation, which names the point.
        let bytes = binary(v, path, want, POINT_BYTES, "control points", views)?;
        let mut out = Vec::with_capacity(bytes.len() / POINT_BYTES);
        let mut f = f64s_le(bytes);
        while let (Some(x), Some(y), Some(z), Some(w)) = (f.next(), f.next(), f.next(), f.next()) {
            out.push([x, y, z, w]);
        }
        return Ok(out);
    }
    let a = array(v, path)?;
    if a.len() as u64 != want {
        return Err(invalid(
            path.into(),
            format!("expected {want} control points, found {}", a.len()),
        ));
    }
    let mut out = Vec::with_capacity(a.len());
    for (k, p) in a.iter().enumerate() {
        let ppath = format!("{path}[{k}]");
        let c = array(p, &ppath)?;
        if !(3..=4).contains(&c.len()) {
            return Err(invalid(
                ppath,
                format!(
                    "expected [x, y, z] or [x, y, z, w], found {} number(s)",
                    c.len()
                ),
            ));
        }
        let mut q = [0.0, 0.0, 0.0, 1.0];
        for (i, (slot, v)) in q.iter_mut().zip(c).enumerate() {
            *slot = number(v, &format!("{ppath}[{i}]"))?;
        }
        if q[3] <= 0.0 {
            return Err((format!("{ppath}[3]"), LoadErrorKind::Weight(q[3])));
        }
        out.push(q);
    }
    Ok(out)
}

/// The bytes of `want` items of `unit` bytes each in the buffer view that
/// `v`, `{"bufferView": k}` at JSON path `path`, refers to. The size is
/// checked against the view (which lies inside its buffer) before anything
/// is allocated.
fn binary<'a>(
    v: &Value,
    path: &str,
    want: u64,
    unit: usize,
    items: &str,
    views: &Views<'a>,
) -> Result<&'a [u8], PathError> {
    let o = object(v, path)?;
    let ipath = format!("{path}.bufferView");
    let index = field(o, path, "bufferView")?;
    let index = index
        .as_u64()
        .ok_or_else(|| wrong(ipath.clone(), "a buffer view index", index))?;
    let bytes = views
        .f64_data(index, unit)
        .map_err(|(at_index, what)| invalid(if at_index { ipath } else { path.into() }, what))?;
    let found = (bytes.len() / unit) as u64;
    if found != want {
        let size = |n: u64| {
            n.checked_mul(unit as u64)
                .map_or("too many".to_string(), |b| b.to_string())
        };
        return Err(invalid(
            path.into(),
            format!(
                "expected {want} {items} ({} bytes), buffer view {index} holds {found} ({} bytes)",
                size(want),
                bytes.len()
            ),
        ));
    }
    Ok(bytes)
}

/// A JSON number as f64. JSON cannot spell NaN or infinity, but a literal
/// like `1e999` overflows, which serde_json reports as a parse error earlier.
fn number(v: &Value, path: &str) -> Result<f64, PathError> {
    let x = v
        .as_f64()
        .ok_or_else(|| wrong(path.into(), "a number", v))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err((path.into(), LoadErrorKind::NonFinite(x.to_string())))
    }
}

fn field<'v>(
    o: &'v serde_json::Map<String, Value>,
    path: &str,
    key: &str,
) -> Result<&'v Value, PathError> {
    o.get(key)
        .ok_or_else(|| invalid(format!("{path}.{key}"), "missing".into()))
}

fn object<'v>(v: &'v Value, path: &str) -> Result<&'v serde_json::Map<String, Value>, PathError> {
    v.as_object()
        .ok_or_else(|| wrong(path.into(), "an object", v))
}

fn array<'v>(v: &'v Value, path: &str) -> Result<&'v Vec<Value>, PathError> {
    v.as_array()
        .ok_or_else(|| wrong(path.into(), "an array", v))
}

fn invalid(path: String, what: String) -> PathError {
    (path, LoadErrorKind::Invalid(what))
}

/// "expected X, found a string" for a value of the wrong JSON type.
fn wrong(path: String, expected: &str, v: &Value) -> PathError {
    let found = match v {
        Value::Null => "null".to_string(),
        Value::Bool(b) => format!("`{b}`"),
        Value::Number(n) => format!("the number {n}"),
        Value::String(_) => "a string".to_string(),
        Value::Array(_) => "an array".to_string(),
        Value::Object(_) => "an object".to_string(),
    };
    (
        path,
        LoadErrorKind::Syntax {
            expected: expected.to_string(),
            found,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn error(surface: Value) -> PathError {
        let extras = json!({"patchtrace": {"version": 1, "surfaces": [surface]}});
        match parse(&extras, "x", &Views::new(&Value::Null, &[])) {
            Err(e) => e,
            Ok(_) => panic!("must fail"),
        }
    }

    /// Every number is fine, but `w·x` overflows: the model's validation
    /// names the point.
    #[test]
    fn premultiplied_overflow_is_located_at_its_point() {
        let (at, kind) = error(json!({"type": "bezier", "degree": [1, 1],
            "points": [[0, 0, 0], [1e300, 0, 0, 1e10], [0, 1, 0], [1, 1, 0]]}));
        assert_eq!(at, "x.patchtrace.surfaces[0].points[1]");
        assert_eq!(
            kind,
            LoadErrorKind::Surface(SurfaceError::NonFinite { index: 1 })
        );
        let (at, _) = error(json!({"type": "nurbs", "degree": [1, 1], "count": [2, 2],
            "knots_u": [0, 0, 1, 1], "knots_v": [0, 0, 1, 1],
            "points": [[0, 0, 0], [1, 0, 0], [0, 1, -1e300, 1e300], [1, 1, 0]]}));
        assert_eq!(at, "x.patchtrace.surfaces[0].points[2]");
    }

    #[test]
    fn knot_errors_are_located_at_their_vector() {
        let (at, kind) = error(json!({"type": "nurbs", "degree": [1, 1], "count": [2, 2],
            "knots_u": [0, 0, 1, 1], "knots_v": [0, 1, 0, 1],
            "points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]}));
        assert_eq!(at, "x.patchtrace.surfaces[0].knots_v");
        assert!(matches!(
            kind,
            LoadErrorKind::Surface(SurfaceError::Knots { dir: "v", .. })
        ));
    }
}
