//! Turning plain surface data into numbered world-space scene surfaces.
//!
//! Both readers go through [`SceneBuilder`], so the `.bpt` and glTF paths
//! number surfaces, split NURBS and bake transforms the same way.
//!
//! Validation and splitting each happen once: the readers check every
//! surface with the model's [`SurfaceData::validate`] as they parse it (no
//! splitting), and the builder builds and splits it, once. The surface
//! constructors apply the same checks as `validate`, so for data from a
//! reader the only errors left are those validation cannot foresee: a
//! transform that overflows or, being projective, makes a weight ≤ 0. The
//! glTF writer builds and splits each surface once too, for its fallback mesh.

use super::types::{Scene, ScenePatch, SurfaceInfo, SurfaceKind};
use crate::surface::{BezierPiece, NurbsSurface, RationalBezierPatch, SurfaceError};
use crate::trim::Trim;
use glam::{DAffine2, DMat4};
use patchtrace_model::trim::validate_trim;
use patchtrace_model::{SurfaceData, TrimLoopData};
use std::sync::Arc;

/// A surface validated and split into Bézier pieces (object space).
pub(crate) struct Pieces {
    pub kind: SurfaceKind,
    pub degree: (usize, usize),
    pub domain: ((f64, f64), (f64, f64)),
    pub pieces: Vec<BezierPiece>,
    /// The trimmed region, when the surface has trim loops.
    pub trim: Option<Arc<Trim>>,
}

/// Build `s` and split it into rational Bézier pieces over `[0, 1]²`, each
/// with its parameter rectangle in the surface's own domain.
///
/// The constructors check what [`SurfaceData::validate`] checks, so this
/// fails, with the same error, exactly when `s` does not validate.
pub(crate) fn surface_pieces(s: &SurfaceData) -> Result<Pieces, SurfaceError> {
    match s {
        SurfaceData::Bezier(b) => {
            let patch = RationalBezierPatch::from_euclidean(b.degree.0, b.degree.1, &b.points)?;
            Ok(Pieces {
                kind: SurfaceKind::Bezier,
                degree: b.degree,
                domain: ((0.0, 1.0), (0.0, 1.0)),
                pieces: vec![BezierPiece {
                    patch,
                    u_range: (0.0, 1.0),
                    v_range: (0.0, 1.0),
                }],
                trim: trim_of(&b.trim, ((0.0, 1.0), (0.0, 1.0)))?,
            })
        }
        SurfaceData::Nurbs(n) => {
            let surface = NurbsSurface::from_euclidean(
                n.degree,
                n.count,
                n.knots_u.clone(),
                n.knots_v.clone(),
                &n.points,
            )?;
            Ok(Pieces {
                kind: SurfaceKind::Nurbs,
                degree: n.degree,
                domain: surface.domain(),
                pieces: surface.to_bezier(),
                trim: trim_of(&n.trim, surface.domain())?,
            })
        }
    }
}

/// The region of `loops` over `domain`, checked first (the surface
/// constructors check the rest of what `validate` checks); `None` for no
/// loops.
fn trim_of(
    loops: &[TrimLoopData],
    domain: ((f64, f64), (f64, f64)),
) -> Result<Option<Arc<Trim>>, SurfaceError> {
    if loops.is_empty() {
        return Ok(None);
    }
    validate_trim(loops, domain).map_err(SurfaceError::Trim)?;
    Ok(Some(Arc::new(Trim::new(loops, domain))))
}

/// Accumulates surfaces in their documented order.
pub(crate) struct SceneBuilder {
    pub scene: Scene,
}

impl SceneBuilder {
    /// An empty scene with these materials (index 0 must exist).
    pub fn new(materials: Vec<super::Material>) -> Self {
        SceneBuilder {
            scene: Scene {
                materials,
                ..Scene::default()
            },
        }
    }

    /// Append surface `s`, mapped to world space by `m`, as the next surface:
    /// built and split once.
    ///
    /// On error nothing is appended: `s` does not validate (data that no
    /// reader checked, like [`super::scene_data_from_surfaces`]'s), or `m`
    /// makes a point non-finite or a weight ≤ 0.
    pub fn add_surface(
        &mut self,
        s: &SurfaceData,
        m: &DMat4,
        material: usize,
        name: &str,
    ) -> Result<(), SurfaceError> {
        let scene = &mut self.scene;
        push_surface(
            &mut scene.surfaces,
            &mut scene.patches,
            s,
            m,
            material,
            name,
        )
    }
}

/// Append surface `s`, mapped by `m`, to `surfaces` and its pieces to
/// `patches` (the scene's own, or an instanced object's): built and split
/// once. On error nothing is appended.
pub(crate) fn push_surface(
    surfaces: &mut Vec<SurfaceInfo>,
    patches: &mut Vec<ScenePatch>,
    s: &SurfaceData,
    m: &DMat4,
    material: usize,
    name: &str,
) -> Result<(), SurfaceError> {
    let p = surface_pieces(s)?;
    let index = surfaces.len();
    let mut pieces = Vec::with_capacity(p.pieces.len());
    for piece in p.pieces {
        // The identity is skipped so untransformed data keeps its exact bits.
        let patch = if *m == DMat4::IDENTITY {
            piece.patch
        } else {
            piece.patch.transformed(m)?
        };
        pieces.push(ScenePatch {
            patch,
            surface: index,
            u_range: piece.u_range,
            v_range: piece.v_range,
            trim: p.trim.clone(),
        });
    }
    surfaces.push(SurfaceInfo {
        kind: p.kind,
        degree: p.degree,
        domain: p.domain,
        material,
        name: name.to_string(),
        first_patch: patches.len(),
        patch_count: pieces.len(),
        texcoord: DAffine2::IDENTITY,
    });
    patches.extend(pieces);
    Ok(())
}
