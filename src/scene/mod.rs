//! Scenes: exact surfaces, triangle meshes, materials, camera and lights, in
//! world space, as loaded from a patch file (`.bpt`) or glTF 2.0.
//!
//! Surfaces are numbered in one documented order (see `docs/formats.md`): for
//! a patch file, file order; for glTF, the order in which the default scene's
//! nodes are visited depth first (children in array order), and within a node's
//! mesh, primitives in order and their `extras.patchtrace.surfaces` in order.
//! `patchtrace info` lists them in that order.
//!
//! ```
//! use patchtrace::scene::{load_scene, LoadOptions};
//! let dir = std::env::temp_dir().join(format!("patchtrace-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! let file = dir.join("square.bpt");
//! std::fs::write(&file, "1\n1 1\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n").unwrap();
//! let scene = load_scene(&file, &LoadOptions::default()).unwrap();
//! assert_eq!(scene.surfaces.len(), 1);
//! assert_eq!(scene.patches[0].patch.eval(0.5, 0.5).x, 0.5);
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

mod atomic;
mod bpt;
mod build;
mod data;
mod error;
mod glb;
mod gltf_animation;
mod gltf_buffers;
mod gltf_extras;
mod gltf_read;
mod gltf_textures;
mod gltf_write;
mod json_fmt;
mod paths;
mod range;
pub mod texture;
pub mod topology;
mod types;

pub use atomic::write_atomically;
pub use bpt::{bpt_to_string, parse_bpt, read_bpt, write_bpt};
pub use data::{frame_scene_data, scene_data_from_surfaces, Z_UP_TO_Y_UP};
pub use error::{LoadError, LoadErrorKind, Location, WriteError};
pub use gltf_textures::{MAX_SCENE_TEXTURE_PIXELS, MAX_TEXTURE_PIXELS, MAX_TEXTURE_SIDE};
pub use gltf_write::{animated_gltf_to_bytes, gltf_to_bytes, write_animated_gltf, write_gltf};
/// Where and how a punctual light shines: one type for the data written and
/// the scene read ([`Light::kind`]).
pub use patchtrace_model::LightKind;
pub use range::MAX_COORDINATE;
pub use types::{
    Camera, InstancedObject, Light, Material, Placement, Projection, Scene, ScenePatch,
    SurfaceInfo, SurfaceKind, TriangleMesh,
};

use std::path::Path;

/// How to load a scene: how permissive to be, and at what time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadOptions {
    /// Let a scene reference files by absolute path or outside its own
    /// folder (`../x.bpt`). Off by default, so that opening a scene file can
    /// not make the renderer read arbitrary files. URLs are never fetched.
    pub allow_external_files: bool,
    /// glTF: the index of the scene (in `scenes`) to load instead of the
    /// default one. Patch files have one scene and ignore this.
    pub scene: Option<usize>,
    /// Patch files: their points are z-up (like Newell's teapot) and are
    /// turned y-up ([`Z_UP_TO_Y_UP`]) as they load. glTF is y-up by
    /// definition and ignores this.
    pub z_up: bool,
    /// Scene time in seconds at which glTF animations pose their nodes
    /// (every animation of the file plays at once, from time 0; see
    /// `docs/formats.md`). `None`: the nodes' own transforms, unanimated.
    /// Patch files have no animation.
    pub time: Option<f64>,
}

/// Load a glTF scene (JSON or GLB, told apart by content) from bytes already
/// in memory, as if read from `path` (named in errors; relative URIs resolve
/// against its folder). The entry point for fuzzing the loader.
///
/// # Errors
/// As [`load_scene`].
pub fn load_gltf_bytes(bytes: &[u8], path: &Path, opts: &LoadOptions) -> Result<Scene, LoadError> {
    gltf_read::load_gltf_bytes(bytes, path, opts)
}

/// Load a scene, choosing the format by extension: `.bpt` (patch file),
/// `.gltf` or `.glb` (glTF 2.0), case-insensitively.
///
/// A patch file gives one surface per record, all with material 0 (the
/// default material, the only one), named after the file stem, with no camera
/// and no lights (see [`Scene::camera_or_framing`]).
///
/// # Errors
/// A [`LoadError`] naming the file, the location in it (line or JSON path) and
/// what is wrong; [`LoadErrorKind::UnknownExtension`] for other extensions.
pub fn load_scene(path: &Path, opts: &LoadOptions) -> Result<Scene, LoadError> {
    if path.as_os_str() == "-" {
        return Err(LoadError::new(
            path,
            Location::File,
            LoadErrorKind::Invalid(
                "cannot read a scene from standard input (its relative files resolve against \
                 its folder): name a .bpt, .gltf or .glb file"
                    .into(),
            ),
        ));
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match ext.as_str() {
        "bpt" => {
            let surfaces = read_bpt(path)?;
            let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            let transform = if opts.z_up {
                glam::DMat4::from_cols_array(&Z_UP_TO_Y_UP)
            } else {
                glam::DMat4::IDENTITY
            };
            let mut b = build::SceneBuilder::new(vec![Material::default()]);
            // By value: each surface's points are freed once its patches are
            // built, so the data is not held twice.
            for (k, s) in surfaces.into_iter().enumerate() {
                let first = b.scene.patches.len();
                b.add_surface(&s, &transform, 0, name).map_err(|e| {
                    // The parser validated every surface and the identity (or
                    // a rotation) cannot overflow; kept so that nothing can
                    // panic.
                    LoadError::new(
                        path,
                        Location::File,
                        LoadErrorKind::Invalid(format!("surface {k}: {e}")),
                    )
                })?;
                if let Some(v) = b.scene.patches[first..]
                    .iter()
                    .find_map(|p| range::box_beyond(&p.patch.bounds()))
                {
                    return Err(LoadError::new(
                        path,
                        Location::File,
                        LoadErrorKind::Invalid(range::beyond_message(&format!("surface {k}"), v)),
                    ));
                }
            }
            Ok(b.scene)
        }
        "gltf" | "glb" => gltf_read::load_gltf(path, opts),
        _ => Err(LoadError::new(
            path,
            Location::File,
            LoadErrorKind::UnknownExtension(ext),
        )),
    }
}
