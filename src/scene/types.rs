//! The in-memory scene.

use super::texture::MaterialTexturing;
use crate::geometry::Aabb;
use crate::surface::{RationalBezierPatch, SurfaceError};
use crate::trim::{RectClass, Trim, TrimTest};
use glam::{DAffine2, DAffine3, DMat4, DVec2, DVec3, DVec4};
use patchtrace_model::{framing_eye, LightKind, ViewFrame};
use std::sync::Arc;

/// Whether an input surface was a single Bézier patch or a NURBS surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceKind {
    /// A rational Bézier patch.
    Bezier,
    /// A NURBS surface (split into Bézier pieces).
    Nurbs,
}

/// One input surface, as the user numbered it.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceInfo {
    /// Bézier or NURBS.
    pub kind: SurfaceKind,
    /// Degrees `(p, q)`.
    pub degree: (usize, usize),
    /// Its parameter domain `((u0, u1), (v0, v1))`: `[0, 1]²` for a Bézier
    /// patch, the knot range for NURBS. Hits are reported in this domain.
    pub domain: ((f64, f64), (f64, f64)),
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// Name of the node or mesh it came from (may be empty).
    pub name: String,
    /// Index of its first piece in [`Scene::patches`].
    pub first_patch: usize,
    /// Number of Bézier pieces it was split into.
    pub patch_count: usize,
    /// Its texture coordinates: `(s, t)` from `(u, v)` normalised to
    /// `[0, 1]²` over [`SurfaceInfo::domain`] (the identity unless the file
    /// maps them; see `docs/formats.md`).
    pub texcoord: DAffine2,
}

impl SurfaceInfo {
    /// The map from the surface's own `(u, v)` to its texture coordinates
    /// `(s, t)`: normalisation over the domain, then [`SurfaceInfo::texcoord`].
    pub fn uv_to_st(&self) -> DAffine2 {
        let ((u0, u1), (v0, v1)) = self.domain;
        let normalise = DAffine2::from_scale_angle_translation(
            DVec2::new(1.0 / (u1 - u0), 1.0 / (v1 - v0)),
            0.0,
            DVec2::new(-u0 / (u1 - u0), -v0 / (v1 - v0)),
        );
        self.texcoord * normalise
    }
}

/// A world-space rational Bézier piece of an input surface.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenePatch {
    /// The piece over `[0, 1]²`, transformed to world space.
    pub patch: RationalBezierPatch,
    /// Index into [`Scene::surfaces`].
    pub surface: usize,
    /// The piece's u interval in the surface's own domain.
    pub u_range: (f64, f64),
    /// The piece's v interval in the surface's own domain.
    pub v_range: (f64, f64),
    /// The surface's trimmed region, shared by its pieces; `None` for an
    /// untrimmed surface (the whole domain).
    pub trim: Option<Arc<Trim>>,
}

impl ScenePatch {
    /// Map piece parameters `(s, t) ∈ [0, 1]²` to the surface's own `(u, v)`.
    #[inline]
    pub fn to_surface_uv(&self, s: f64, t: f64) -> (f64, f64) {
        (
            self.u_range.0 + s * (self.u_range.1 - self.u_range.0),
            self.v_range.0 + t * (self.v_range.1 - self.v_range.0),
        )
    }

    /// The trim as this piece sees it (`None` when the surface is not
    /// trimmed).
    #[inline]
    pub fn trim_test(&self) -> Option<TrimTest<'_>> {
        self.trim
            .as_deref()
            .map(|t| TrimTest::new(t, self.u_range, self.v_range))
    }

    /// Whether the piece is wholly trimmed away (so no ray can hit it).
    pub fn trimmed_away(&self) -> bool {
        self.trim_test()
            .is_some_and(|t| t.classify(0.0, 1.0, 0.0, 1.0) == RectClass::Out)
    }
}

/// A plain triangle mesh in world space (a floor, a wall): no exact surface
/// behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleMesh {
    /// Mesh name (may be empty).
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Unit vertex normals, one per position, when the file has them.
    pub normals: Option<Vec<DVec3>>,
    /// Texture coordinates (`TEXCOORD_0`), one per position, when the file
    /// has them.
    pub texcoords: Option<Vec<DVec2>>,
    /// Tangents (`TANGENT`: unit `xyz` in world space, `w = ±1` the
    /// bitangent's sign), one per position, when the file has them.
    pub tangents: Option<Vec<DVec4>>,
    /// Triangles as vertex-index triples.
    pub triangles: Vec<[u32; 3]>,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A material, from glTF metallic-roughness with transmission/ior/volume.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name (may be empty).
    pub name: String,
    /// Linear base colour.
    pub base_color: DVec3,
    /// Metallic factor: 1 makes a mirror tinted by the base colour.
    pub metallic: f64,
    /// Roughness factor: sets the highlight's width.
    pub roughness: f64,
    /// Transmission factor (KHR_materials_transmission): 1 is clear glass.
    pub transmission: f64,
    /// Index of refraction (KHR_materials_ior, default 1.5).
    pub ior: f64,
    /// Volume thickness (KHR_materials_volume); 0 means thin-walled.
    pub thickness: f64,
    /// Linear emitted radiance (`emissiveFactor`, times
    /// `KHR_materials_emissive_strength`).
    pub emissive: DVec3,
    /// Its textures.
    pub textures: MaterialTexturing,
}

impl Default for Material {
    /// A neutral grey plastic, for patch files that carry no material (glTF's
    /// own default, white metal, would render a bare teapot as a dark mirror).
    fn default() -> Self {
        Material {
            name: "default".into(),
            base_color: DVec3::splat(0.8),
            metallic: 0.0,
            roughness: 0.5,
            transmission: 0.0,
            ior: 1.5,
            thickness: 0.0,
            emissive: DVec3::ZERO,
            textures: MaterialTexturing::default(),
        }
    }
}

/// How a camera projects the scene onto its image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// A pinhole: rays leave the eye, spread over the vertical field of view
    /// `yfov` (radians, in (0, π)).
    Perspective {
        /// Vertical field of view, radians.
        yfov: f64,
    },
    /// Parallel rays along the viewing direction, leaving the camera's plane
    /// (the plane through its position, orthogonal to `forward`) from a
    /// rectangle `2 · half_height` high (glTF `ymag` is `half_height`).
    Orthographic {
        /// Half the height of the viewed rectangle, in scene units (> 0).
        half_height: f64,
    },
}

/// A camera: a perspective pinhole or an orthographic view.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Eye position (the centre of the image plane for an orthographic
    /// camera).
    pub position: DVec3,
    /// Unit viewing direction.
    pub forward: DVec3,
    /// Unit up direction, orthogonal to `forward`.
    pub up: DVec3,
    /// Perspective or orthographic, with its vertical extent.
    pub projection: Projection,
    /// Width / height, when the file fixes it; otherwise the image's.
    pub aspect: Option<f64>,
    /// The camera's name: its glTF node's, else the glTF camera's (may be
    /// empty).
    pub name: String,
}

impl Camera {
    /// A perspective camera at `eye` looking at `target`, with vertical field
    /// of view `yfov` (radians).
    ///
    /// `up` need not be orthogonal to the view direction; it must not be
    /// parallel to it (then another up is chosen: [`ViewFrame::new`]). `eye`
    /// and `target` must differ.
    pub fn look_at(eye: DVec3, target: DVec3, up: DVec3, yfov: f64) -> Self {
        let frame = ViewFrame::new((target - eye).normalize(), up);
        Camera {
            position: eye,
            forward: frame.forward,
            up: frame.up,
            projection: Projection::Perspective { yfov },
            aspect: None,
            name: String::new(),
        }
    }

    /// A camera that frames `bounds` from the front-left-above, the whole box
    /// (its circumscribed ball) in view, with y up (glTF convention):
    /// [`framing_eye`] looking at the box's centre.
    pub fn framing(bounds: &Aabb, yfov: f64) -> Self {
        let c = bounds.center();
        let eye = framing_eye(c, 0.5 * bounds.diagonal(), yfov);
        Self::look_at(eye, c, DVec3::Y, yfov)
    }

    /// The vertical field of view of a perspective camera (radians); `None`
    /// for an orthographic one.
    pub fn yfov(&self) -> Option<f64> {
        match self.projection {
            Projection::Perspective { yfov } => Some(yfov),
            Projection::Orthographic { .. } => None,
        }
    }

    /// Unit direction of the ray through image-plane point `(x, y)` in
    /// normalised device coordinates, `x, y ∈ [−1, 1]`, y up, for an image
    /// of width / height `aspect`: `forward` for every point of an
    /// orthographic camera.
    #[inline]
    pub fn direction(&self, x: f64, y: f64, aspect: f64) -> DVec3 {
        self.direction_in(self.frame(), x, y, aspect)
    }

    /// What [`Camera::direction`] computes once per camera: for a perspective
    /// camera, `tan(yfov / 2)` and the right vector.
    #[inline]
    pub fn frame(&self) -> Option<(f64, DVec3)> {
        match self.projection {
            Projection::Perspective { yfov } => {
                Some(((0.5 * yfov).tan(), self.forward.cross(self.up)))
            }
            Projection::Orthographic { .. } => None,
        }
    }

    /// [`Camera::direction`] with its [`Camera::frame`] given.
    #[inline]
    pub fn direction_in(&self, frame: Option<(f64, DVec3)>, x: f64, y: f64, aspect: f64) -> DVec3 {
        match frame {
            Some((h, right)) => {
                (self.forward + (x * h * aspect) * right + (y * h) * self.up).normalize()
            }
            None => self.forward,
        }
    }

    /// Where the ray through image-plane point `(x, y)` (as for
    /// [`Camera::direction`]) starts: the eye for a perspective camera, the
    /// point `(x · half_height · aspect, y · half_height)` of the camera's
    /// plane for an orthographic one.
    #[inline]
    pub fn origin(&self, x: f64, y: f64, aspect: f64) -> DVec3 {
        match self.projection {
            Projection::Perspective { .. } => self.position,
            Projection::Orthographic { half_height } => {
                let right = self.forward.cross(self.up);
                self.position + (x * half_height * aspect) * right + (y * half_height) * self.up
            }
        }
    }
}

/// A punctual light.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Name (may be empty).
    pub name: String,
    /// Kind and placement in world space, the model's [`LightKind`] (the
    /// glTF reader gives unit directions).
    pub kind: LightKind,
    /// Linear RGB colour.
    pub color: DVec3,
    /// glTF intensity: candela for point and spot, lux for directional.
    pub intensity: f64,
}

/// An exact object placed more than once (a glTF mesh that several nodes
/// share, or a node with `EXT_mesh_gpu_instancing`): its surfaces stored
/// once, in object space, and its placements.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InstancedObject {
    /// The mesh's name (may be empty).
    pub name: String,
    /// Its surfaces in object space; [`SurfaceInfo::first_patch`] indexes
    /// [`InstancedObject::patches`].
    pub surfaces: Vec<SurfaceInfo>,
    /// Object-space Bézier pieces of its surfaces; [`ScenePatch::surface`]
    /// indexes [`InstancedObject::surfaces`].
    pub patches: Vec<ScenePatch>,
    /// Where it stands in the world, in the documented order.
    pub placements: Vec<Placement>,
}

/// One placement of an [`InstancedObject`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Object to world: an invertible affine map.
    pub to_world: DAffine3,
    /// The number of the placement's first surface in the scene's
    /// documented order: its `k`-th surface is `first_surface + k`.
    pub first_surface: usize,
}

/// A whole scene in world space.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Input surfaces in the documented order, but for those of instanced
    /// objects (numbered after these: see [`Placement::first_surface`]).
    pub surfaces: Vec<SurfaceInfo>,
    /// World-space Bézier pieces of [`Scene::surfaces`], grouped by surface.
    pub patches: Vec<ScenePatch>,
    /// Exact objects placed more than once, each stored once in object
    /// space.
    pub instanced: Vec<InstancedObject>,
    /// Plain triangle meshes.
    pub meshes: Vec<TriangleMesh>,
    /// Materials; index 0 always exists (the default material when the file
    /// defines none).
    pub materials: Vec<Material>,
    /// The camera renderers use unless told otherwise: the file's first
    /// camera (perspective or orthographic) in traversal order, if any.
    pub camera: Option<Camera>,
    /// Every camera of the file, in traversal order (one per node with a
    /// camera; the first is [`Scene::camera`]).
    pub cameras: Vec<Camera>,
    /// Punctual lights.
    pub lights: Vec<Light>,
}

impl Scene {
    /// A scene of bare patches: each its own surface over `[0, 1]²`, all
    /// with the default material, no camera, no lights (tests, embedders).
    ///
    /// ```
    /// use glam::DVec3;
    /// use patchtrace::scene::Scene;
    /// use patchtrace::surface::RationalBezierPatch;
    /// let p = RationalBezierPatch::from_points(1, 1, &[DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::ONE]).unwrap();
    /// let s = Scene::from_patches(vec![p]);
    /// assert_eq!((s.surfaces.len(), s.patches.len()), (1, 1));
    /// ```
    pub fn from_patches(patches: Vec<RationalBezierPatch>) -> Self {
        let mut scene = Scene {
            materials: vec![Material::default()],
            ..Default::default()
        };
        for (i, patch) in patches.into_iter().enumerate() {
            scene.surfaces.push(SurfaceInfo {
                kind: SurfaceKind::Bezier,
                degree: patch.degree(),
                domain: ((0.0, 1.0), (0.0, 1.0)),
                material: 0,
                name: String::new(),
                first_patch: i,
                patch_count: 1,
                texcoord: DAffine2::IDENTITY,
            });
            scene.patches.push(ScenePatch {
                patch,
                surface: i,
                u_range: (0.0, 1.0),
                v_range: (0.0, 1.0),
                trim: None,
            });
        }
        scene
    }

    /// Bounds of every patch and mesh, placed ones included.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in &self.patches {
            b = b.union(p.patch.bounds());
        }
        for o in &self.instanced {
            let local = o
                .patches
                .iter()
                .fold(Aabb::EMPTY, |a, p| a.union(p.patch.bounds()));
            for pl in &o.placements {
                b = b.union(local.transformed(&pl.to_world));
            }
        }
        for m in &self.meshes {
            for &p in &m.positions {
                b = b.including(p);
            }
        }
        b
    }

    /// Every surface, instanced ones counted once per placement.
    pub fn surface_count(&self) -> usize {
        self.surfaces.len()
            + self
                .instanced
                .iter()
                .map(|o| o.surfaces.len() * o.placements.len())
                .sum::<usize>()
    }

    /// Every Bézier piece, instanced ones counted once per placement.
    pub fn patch_count(&self) -> usize {
        self.patches.len()
            + self
                .instanced
                .iter()
                .map(|o| o.patches.len() * o.placements.len())
                .sum::<usize>()
    }

    /// The scene with every placement's surfaces copied out into
    /// [`Scene::surfaces`] and [`Scene::patches`], numbered as the placements
    /// number them: what a consumer that knows no instancing (a `.bpt`
    /// writer, a flat tessellation) needs.
    ///
    /// # Errors
    /// A placed control point that overflows to infinity.
    pub fn flattened(&self) -> Result<Scene, SurfaceError> {
        let mut flat = Scene {
            surfaces: self.surfaces.clone(),
            patches: self.patches.clone(),
            instanced: Vec::new(),
            meshes: self.meshes.clone(),
            materials: self.materials.clone(),
            camera: self.camera.clone(),
            cameras: self.cameras.clone(),
            lights: self.lights.clone(),
        };
        for o in &self.instanced {
            for pl in &o.placements {
                let m = DMat4::from(pl.to_world);
                for (k, s) in o.surfaces.iter().enumerate() {
                    debug_assert_eq!(flat.surfaces.len(), pl.first_surface + k);
                    let first_patch = flat.patches.len();
                    for sp in &o.patches[s.first_patch..s.first_patch + s.patch_count] {
                        flat.patches.push(ScenePatch {
                            patch: sp.patch.transformed(&m)?,
                            surface: pl.first_surface + sp.surface,
                            ..sp.clone()
                        });
                    }
                    flat.surfaces.push(SurfaceInfo {
                        first_patch,
                        ..s.clone()
                    });
                }
            }
        }
        Ok(flat)
    }

    /// The file's camera, or one that frames the scene.
    pub fn camera_or_framing(&self) -> Camera {
        self.camera
            .clone()
            .unwrap_or_else(|| Camera::framing(&self.bounds(), 0.7))
    }
}
