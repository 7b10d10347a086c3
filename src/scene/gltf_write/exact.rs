//! The exact data a written glTF carries: surfaces as `extras.patchtrace`
//! entries (JSON numbers, or f64 buffer views in `.glb`, runs of Bézier
//! patches as one entry), and placements as `EXT_mesh_gpu_instancing`.

use super::*;
use patchtrace_model::TrimLoopData;

impl Writer {
    /// The `EXT_mesh_gpu_instancing` attributes of placements `trs`: f32
    /// TRANSLATION, ROTATION (unit quaternions) and SCALE accessors.
    pub(super) fn instancing(&mut self, trs: &[Trs]) -> Value {
        let mut accessor = |values: Vec<f32>, ty: &str, count: usize| {
            let offset = self.bin.len();
            for v in &values {
                self.bin.extend_from_slice(&v.to_le_bytes());
            }
            self.views.push(json!({
                "buffer": 0, "byteOffset": offset, "byteLength": self.bin.len() - offset
            }));
            self.accessors.push(json!({
                "bufferView": self.views.len() - 1, "componentType": FLOAT, "count": count, "type": ty
            }));
            self.accessors.len() - 1
        };
        let n = trs.len();
        let t = accessor(trs.iter().flat_map(|p| p.translation).collect(), "VEC3", n);
        let r = accessor(trs.iter().flat_map(|p| p.rotation).collect(), "VEC4", n);
        let s = accessor(trs.iter().flat_map(|p| p.scale).collect(), "VEC3", n);
        json!({"TRANSLATION": t, "ROTATION": r, "SCALE": s})
    }

    /// The `extras.patchtrace` entries of `surfaces`, in order. In GLB a run
    /// of Bézier patches of one degree is one entry with `"patches": N` and
    /// all their points in one buffer view: a million patches cost a few
    /// bytes of JSON, not a million entries and views.
    pub(super) fn surfaces_json(&mut self, surfaces: &[SurfaceData]) -> Vec<Value> {
        let mut out = Vec::new();
        let mut k = 0;
        while k < surfaces.len() {
            let run = match &surfaces[k] {
                // Trimmed patches are entries of their own.
                SurfaceData::Bezier(b) if self.binary && b.trim.is_empty() => surfaces[k..]
                    .iter()
                    .take_while(|s| {
                        matches!(s, SurfaceData::Bezier(c) if c.degree == b.degree && c.trim.is_empty())
                    })
                    .count(),
                _ => 1,
            };
            if run == 1 {
                out.push(self.surface_json(&surfaces[k]));
            } else {
                let SurfaceData::Bezier(b) = &surfaces[k] else {
                    unreachable!("runs are of Bézier patches")
                };
                let view = self.f64_view(surfaces[k..k + run].iter().flat_map(|s| match s {
                    SurfaceData::Bezier(p) => p.points.as_flattened().iter().copied(),
                    SurfaceData::Nurbs(_) => [].iter().copied(),
                }));
                out.push(json!({
                    "type": "bezier",
                    "degree": [b.degree.0, b.degree.1],
                    "patches": run,
                    "points": {"bufferView": view},
                }));
            }
            k += run;
        }
        out
    }

    /// `extras.patchtrace` entry of one surface: its numbers inline (JSON
    /// text) or in buffer views (GLB).
    pub(super) fn surface_json(&mut self, s: &SurfaceData) -> Value {
        // `points`: `xs` holds [x, y, z, w] points, written as JSON arrays of 4.
        let mut numbers = |xs: &[f64], points: bool| -> Value {
            if self.binary {
                json!({"bufferView": self.f64_view(xs.iter().copied())})
            } else if points {
                xs.chunks(4).map(nums).collect()
            } else {
                nums(xs)
            }
        };
        let mut entry = match s {
            SurfaceData::Bezier(b) => json!({
                "type": "bezier",
                "degree": [b.degree.0, b.degree.1],
                "points": numbers(b.points.as_flattened(), true),
            }),
            SurfaceData::Nurbs(n) => json!({
                "type": "nurbs",
                "degree": [n.degree.0, n.degree.1],
                "count": [n.count.0, n.count.1],
                "knots_u": numbers(&n.knots_u, false),
                "knots_v": numbers(&n.knots_v, false),
                "points": numbers(n.points.as_flattened(), true),
            }),
        };
        if !s.trim().is_empty() {
            entry["trim"] = trim_json(s.trim());
        }
        entry
    }

    /// A buffer view of little-endian f64s, 8-byte aligned in the buffer, no
    /// target (no accessor reads it: it is the exact data of the extras).
    pub(super) fn f64_view(&mut self, xs: impl Iterator<Item = f64>) -> usize {
        while self.bin.len() % 8 != 0 {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        for x in xs {
            self.bin.extend_from_slice(&x.to_le_bytes());
        }
        self.views.push(json!({
            "buffer": 0, "byteOffset": offset, "byteLength": self.bin.len() - offset
        }));
        self.views.len() - 1
    }
}

/// The `trim` of an entry: loops of curves, always inline JSON (trims are
/// small), `w` written only for rational curves, `knots` only when given.
fn trim_json(trim: &[TrimLoopData]) -> Value {
    trim.iter()
        .map(|lp| {
            lp.iter()
                .map(|c| {
                    let rational = c.points.iter().any(|p| p[2] != 1.0);
                    let n = if rational { 3 } else { 2 };
                    let pts: Value = c.points.iter().map(|p| nums(&p[..n])).collect();
                    let mut curve = json!({"degree": c.degree, "points": pts});
                    if let Some(k) = &c.knots {
                        curve["knots"] = nums(k);
                    }
                    curve
                })
                .collect::<Value>()
        })
        .collect()
}

/// A placement as `EXT_mesh_gpu_instancing` stores it, in f32.
pub(super) struct Trs {
    translation: [f32; 3],
    rotation: [f32; 4],
    scale: [f32; 3],
}

/// Placement `m` (column-major) as translation · rotation · scale, when it is
/// one: affine, its recomposition equal to `m` to [`TRS_TOLERANCE`], and
/// every number finite in f32. A mirroring placement gets a negative x scale.
pub(super) fn trs(m: &[f64; 16]) -> Option<Trs> {
    if m[3] != 0.0 || m[7] != 0.0 || m[11] != 0.0 || m[15] != 1.0 {
        return None; // projective
    }
    let a = DMat4::from_cols_array(m);
    // `!(x > 0)` also refuses NaN.
    if !(a.determinant().abs() > 0.0) {
        return None; // singular: no rotation to speak of
    }
    let (scale, rotation, translation) = a.to_scale_rotation_translation();
    let back = DMat4::from_scale_rotation_translation(scale, rotation, translation);
    // Relative to the linear part: the translation comes back exactly.
    let size = [0, 1, 2, 4, 5, 6, 8, 9, 10]
        .iter()
        .fold(0.0f64, |s, &i| s.max(m[i].abs()));
    let err = a
        .to_cols_array()
        .iter()
        .zip(back.to_cols_array())
        .fold(0.0f64, |e, (x, y)| e.max((x - y).abs()));
    // `!(a <= b)` also refuses NaN (a singular matrix).
    if !(err <= TRS_TOLERANCE * size) {
        return None;
    }
    let q = rotation.normalize().as_quat();
    let out = Trs {
        translation: translation.as_vec3().to_array(),
        rotation: q.to_array(),
        scale: scale.as_vec3().to_array(),
    };
    let finite = out
        .translation
        .iter()
        .chain(&out.rotation)
        .chain(&out.scale)
        .all(|x| x.is_finite());
    // A scale that underflows f32 would collapse the object.
    (finite && out.scale.iter().all(|&s| s != 0.0)).then_some(out)
}
