//! STEP (ISO 10303-21; AP203, AP214, AP242) to exact scene data: every
//! B-rep face as a trimmed rational NURBS surface ([`read_step`]).
//!
//! One concept per file: `exchange` cuts the file into entity instances and
//! parses them with `ruststep`; `graph` gives typed access to their
//! parameters; `placement` points, directions, frames and units; `spline`
//! B-spline curves as Bézier segments; `curves` edge curves and PCURVEs;
//! `surfaces` the surfaces and their NURBS; `trims` and `fit` the trim
//! loops from the face bounds; `topology` the solids, shells, faces and
//! edges; `assembly` the product structure; `styles` the colours.
//!
//! What comes out: one object per (solid, colour) of each placed
//! representation, in the file's length unit, its node matrix taking it to
//! metres (glTF's unit) and placing it in the assembly; materials from the
//! colours (default grey where there is none). What is not supported is
//! listed in [`StepImport::warnings`] with its entity number; see
//! `docs/step.md`.

mod assembly;
mod curves;
mod error;
mod exchange;
mod fit;
mod graph;
mod placement;
mod spline;
mod styles;
mod surfaces;
mod topology;
mod trims;

pub use error::{StepError, StepPlace, StepWarning};
pub use exchange::MAX_NESTING;
pub use trims::FIT_TOLERANCE;

use graph::Graph;
use patchtrace_model::{MaterialData, ObjectData, SceneData};
use std::collections::HashMap;

/// A converted STEP file.
#[derive(Clone, Debug)]
pub struct StepImport {
    /// Objects (one per solid and colour of each placed representation) and
    /// their materials; no camera or lights.
    pub scene: SceneData,
    /// What was left out, by entity.
    pub warnings: Vec<StepWarning>,
    /// The file's `FILE_SCHEMA` names.
    pub schemas: Vec<String>,
    /// Faces converted.
    pub faces: usize,
}

/// Convert the STEP file `bytes` (named `file` in errors).
///
/// # Errors
/// A file that is not an exchange structure or cannot be parsed, an entity
/// with wrong data (a missing or mistyped parameter, a reference to nothing,
/// bad knots or weights), or a file without any face that converts; each
/// names the file, the line and the entity `#N`.
pub fn read_step(bytes: &[u8], file: &str) -> Result<StepImport, StepError> {
    let text = String::from_utf8_lossy(bytes);
    let ex = exchange::parse_exchange(&text, file)?;
    let schemas = ex.schemas.clone();
    let g = Graph::new(ex, file);
    let mut warnings = Vec::new();
    let colours = styles::colours(&g, &mut warnings);
    let placed = assembly::placed_representations(&g, &mut warnings).map_err(|e| g.error(e))?;
    let size = topology::model_size(&g);
    let mut scene = SceneData::default();
    scene
        .materials
        .push(MaterialData::diffuse("default", [0.7, 0.7, 0.72], 0.45));
    let mut material_of: HashMap<[u64; 3], usize> = HashMap::new();
    let mut faces = 0usize;
    for p in &placed {
        let solids =
            topology::solids(&g, p, size, &colours, &mut warnings).map_err(|e| g.error(e))?;
        for solid in solids {
            faces += solid.faces;
            for (colour, surfaces) in solid.by_colour {
                let material = match colour {
                    None => 0,
                    Some(c) => *material_of.entry(c.map(f64::to_bits)).or_insert_with(|| {
                        scene.materials.push(MaterialData::diffuse(
                            &format!("colour {:.3} {:.3} {:.3}", c[0], c[1], c[2]),
                            styles::linear(c),
                            0.45,
                        ));
                        scene.materials.len() - 1
                    }),
                };
                let mut matrices = p.placements.iter().map(|m| m.to_cols_array());
                let Some(first) = matrices.next() else {
                    continue;
                };
                scene.objects.push(ObjectData {
                    name: solid.name.clone(),
                    surfaces,
                    material,
                    transform: first,
                    instances: matrices.collect(),
                });
            }
        }
    }
    if scene.objects.is_empty() {
        return Err(StepError {
            file: file.to_string(),
            place: StepPlace::File,
            what: if warnings.is_empty() {
                "no B-rep face found (no MANIFOLD_SOLID_BREP, BREP_WITH_VOIDS or SHELL_BASED_SURFACE_MODEL in a shape representation)".into()
            } else {
                format!(
                    "no face could be converted: {}",
                    warnings
                        .iter()
                        .map(|w| w.to_string())
                        .collect::<Vec<_>>()
                        .join("; ")
                )
            },
        });
    }
    Ok(StepImport {
        scene,
        warnings,
        schemas,
        faces,
    })
}
