//! Turning plain surface data into numbered world-space scene surfaces.
//!
//! Both readers go through [`SceneBuilder`], so the `.bpt` and glTF paths
//! number surfaces, split NURBS and bake transforms the same way.

use super::types::{Scene, ScenePatch, SurfaceInfo, SurfaceKind};
use crate::surface::{BezierPiece, NurbsSurface, RationalBezierPatch, SurfaceError};
use glam::DMat4;
use patchtrace_model::SurfaceData;

/// A surface validated and split into Bézier pieces (object space).
pub(crate) struct Pieces {
    pub kind: SurfaceKind,
    pub degree: (usize, usize),
    pub domain: ((f64, f64), (f64, f64)),
    pub pieces: Vec<BezierPiece>,
}

/// Validate `s` and split it into rational Bézier pieces over `[0, 1]²`, each
/// with its parameter rectangle in the surface's own domain.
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
            })
        }
    }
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

    /// Append surface `s`, mapped to world space by `m`, as the next surface.
    ///
    /// On error nothing is appended.
    pub fn add_surface(
        &mut self,
        s: &SurfaceData,
        m: &DMat4,
        material: usize,
        name: &str,
    ) -> Result<(), SurfaceError> {
        let p = surface_pieces(s)?;
        let index = self.scene.surfaces.len();
        let mut patches = Vec::with_capacity(p.pieces.len());
        for piece in p.pieces {
            // The identity is skipped so untransformed data keeps its exact bits.
            let patch = if *m == DMat4::IDENTITY {
                piece.patch
            } else {
                piece.patch.transformed(m)?
            };
            patches.push(ScenePatch {
                patch,
                surface: index,
                u_range: piece.u_range,
                v_range: piece.v_range,
            });
        }
        self.scene.surfaces.push(SurfaceInfo {
            kind: p.kind,
            degree: p.degree,
            domain: p.domain,
            material,
            name: name.to_string(),
            first_patch: self.scene.patches.len(),
            patch_count: patches.len(),
        });
        self.scene.patches.extend(patches);
        Ok(())
    }
}
