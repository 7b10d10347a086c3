//! The in-memory scene.

use crate::geometry::Aabb;
use crate::surface::RationalBezierPatch;
use glam::DVec3;
use patchtrace_model::{framing_eye, LightKind, ViewFrame};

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
        }
    }
}

/// A pinhole perspective camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub position: DVec3,
    /// Unit viewing direction.
    pub forward: DVec3,
    /// Unit up direction, orthogonal to `forward`.
    pub up: DVec3,
    /// Vertical field of view, radians.
    pub yfov: f64,
    /// Width / height, when the file fixes it; otherwise the image's.
    pub aspect: Option<f64>,
}

impl Camera {
    /// A camera at `eye` looking at `target`.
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
            yfov,
            aspect: None,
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

    /// Unit direction of the ray through image-plane point `(x, y)` in
    /// normalised device coordinates, `x, y ∈ [−1, 1]`, y up.
    #[inline]
    pub fn direction(&self, x: f64, y: f64, aspect: f64) -> DVec3 {
        let h = (0.5 * self.yfov).tan();
        let right = self.forward.cross(self.up);
        (self.forward + (x * h * aspect) * right + (y * h) * self.up).normalize()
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

/// A whole scene in world space.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    /// Input surfaces in the documented order.
    pub surfaces: Vec<SurfaceInfo>,
    /// World-space Bézier pieces of all surfaces, grouped by surface.
    pub patches: Vec<ScenePatch>,
    /// Plain triangle meshes.
    pub meshes: Vec<TriangleMesh>,
    /// Materials; index 0 always exists (the default material when the file
    /// defines none).
    pub materials: Vec<Material>,
    /// The file's first perspective camera, if any.
    pub camera: Option<Camera>,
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
            });
            scene.patches.push(ScenePatch {
                patch,
                surface: i,
                u_range: (0.0, 1.0),
                v_range: (0.0, 1.0),
            });
        }
        scene
    }

    /// Bounds of every patch and mesh.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in &self.patches {
            b = b.union(p.patch.bounds());
        }
        for m in &self.meshes {
            for &p in &m.positions {
                b = b.including(p);
            }
        }
        b
    }

    /// The file's camera, or one that frames the scene.
    pub fn camera_or_framing(&self) -> Camera {
        self.camera
            .clone()
            .unwrap_or_else(|| Camera::framing(&self.bounds(), 0.7))
    }
}
