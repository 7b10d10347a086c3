//! Generators of exact quadric patches and of the paper's test scenes.
//!
//! Everything here is deterministic (no randomness at all; the fields' turns
//! are a hash of the copy's index), so files written from these scenes are
//! byte-identical from run to run.
//!
//! Conventions: patches follow [`patchtrace_model::PatchData`] (Euclidean `[x, y, z, w]`,
//! control point `(i, j)` at `j * (n + 1) + i`) and are oriented so that
//! ∂P/∂u × ∂P/∂v points outward. Scenes are y-up (glTF) in metre-ish units,
//! with a floor at y = 0; Newell's z-up teapot is turned y-up by its object
//! transform.
//!
//! One concept per file: `quadrics` holds the exact patches (rational
//! circles, surfaces of revolution, torus, sphere, flat parallelogram);
//! `pieces` the parts scenes share (the z-up turn and teapot placement,
//! clearance, lights, floor, objects, materials); and every generated scene
//! has a file of its own: `teapot`, `orbit` (the teapot with its camera
//! animated), `rings` (with the ring layout: chains,
//! towers and gimbals), `mirrors`, `gallery` (with its curved NURBS
//! mirrors), `textured` (textured exact surfaces and a textured mesh, with
//! `png`, the encoder of their small textures), `trimmed` (trimmed faces: a
//! holed plate, a cylinder cut at a slant), and `field` (many copies of one object, for the scale
//! benchmark). A new scene goes in a new file, re-exported here. The unit tests
//! are in `tests/`.

mod field;
mod gallery;
mod mirrors;
mod orbit;
mod pieces;
mod png;
mod quadrics;
mod rings;
mod teapot;
mod textured;
mod trimmed;

pub use field::{field_scene, FieldLayout};
pub use gallery::gallery_scene;
pub use mirrors::mirrors_scene;
pub use orbit::{teapot_orbit_scene, ORBIT_SECONDS};
pub use png::png_rgb8;
pub use quadrics::{flat_patch, sphere_patches, torus_patches};
pub use rings::rings_scene;
pub use teapot::teapot_scene;
pub use textured::{checker_png, textured_scene};
pub use trimmed::{
    circle_trim, holed_plate, line_trim, rectangle_trim, slanted_cylinder, trimmed_scene,
};

#[cfg(test)]
mod tests;
