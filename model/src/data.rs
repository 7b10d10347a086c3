//! The plain scene types: what converters and generators produce and what the
//! renderer's writers take and its patch-file reader gives.
//!
//! Coordinates are Euclidean (`[x, y, z, w]` means the point `(x, y, z)` with
//! weight `w`, *not* premultiplied), in the same order as the patch file format:
//! control point `(i, j)` (i along u, j along v) is at index `j * (n + 1) + i`.

use crate::trim::TrimLoopData;

/// A rational tensor-product Bézier patch as plain numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct PatchData {
    /// Degrees `(n, m)` in u and v.
    pub degree: (usize, usize),
    /// `(n + 1) * (m + 1)` points `[x, y, z, w]`, u fastest.
    pub points: Vec<[f64; 4]>,
    /// Trim loops in `[0, 1]²` (see [`crate::trim`]); empty for the whole
    /// patch.
    pub trim: Vec<TrimLoopData>,
}

/// A NURBS surface as plain numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct NurbsData {
    /// Degrees `(p, q)` in u and v.
    pub degree: (usize, usize),
    /// Control-point counts `(nu, nv)`.
    pub count: (usize, usize),
    /// `nu + p + 1` knots in u.
    pub knots_u: Vec<f64>,
    /// `nv + q + 1` knots in v.
    pub knots_v: Vec<f64>,
    /// `nu * nv` points `[x, y, z, w]`, u fastest.
    pub points: Vec<[f64; 4]>,
    /// Trim loops in the knot domain `[U_p, U_nu] × [V_q, V_nv]` (see
    /// [`crate::trim`]); empty for the whole surface.
    pub trim: Vec<TrimLoopData>,
}

/// One exact surface.
#[derive(Clone, Debug, PartialEq)]
pub enum SurfaceData {
    /// A single rational Bézier patch.
    Bezier(PatchData),
    /// A NURBS surface (split into Bézier pieces by the renderer).
    Nurbs(NurbsData),
}

/// A material, in glTF's metallic-roughness terms.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialData {
    /// Material name.
    pub name: String,
    /// Linear base colour, RGB.
    pub base_color: [f64; 3],
    /// glTF metallic factor (1 = mirror-like metal).
    pub metallic: f64,
    /// glTF roughness factor.
    pub roughness: f64,
    /// KHR_materials_transmission factor (0 = opaque).
    pub transmission: f64,
    /// KHR_materials_ior (glTF default 1.5).
    pub ior: f64,
    /// KHR_materials_volume thickness factor (0 = thin-walled).
    pub thickness: f64,
    /// Linear emitted radiance, RGB (glTF `emissiveFactor`; 0 = none).
    pub emissive: [f64; 3],
    /// The material's textures (none by default).
    pub textures: MaterialTextures,
}

/// An encoded image (PNG or JPEG) as the glTF file embeds it.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageData {
    /// Image name (may be empty).
    pub name: String,
    /// `"image/png"` or `"image/jpeg"`.
    pub mime_type: String,
    /// The encoded file's bytes.
    pub bytes: Vec<u8>,
}

/// How a texture is addressed outside `[0, 1]` (glTF sampler wrap modes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WrapData {
    /// The texture tiles (glTF 10497, the default).
    #[default]
    Repeat,
    /// Coordinates are clamped to the edge texels (33071).
    ClampToEdge,
    /// The texture tiles, every other tile mirrored (33648).
    MirroredRepeat,
}

/// How texels are filtered (glTF `magFilter` / `minFilter`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FilterData {
    /// Bilinear interpolation of the four nearest texels (the default).
    #[default]
    Linear,
    /// The nearest texel.
    Nearest,
}

/// A texture as a material uses it: the image, how it is sampled, and the
/// `KHR_texture_transform` of its texture coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureData {
    /// The image.
    pub image: ImageData,
    /// Wrap mode along s (u) and t (v).
    pub wrap: [WrapData; 2],
    /// Filtering, magnified and minified alike.
    pub filter: FilterData,
    /// `KHR_texture_transform` offset, rotation (radians) and scale; `None`
    /// writes no extension.
    pub transform: Option<TextureTransformData>,
}

impl TextureData {
    /// `image` sampled with glTF's defaults (repeat, linear), untransformed.
    pub fn new(image: ImageData) -> Self {
        TextureData {
            image,
            wrap: [WrapData::Repeat; 2],
            filter: FilterData::Linear,
            transform: None,
        }
    }
}

/// The `KHR_texture_transform` of a texture reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureTransformData {
    /// Offset added last.
    pub offset: [f64; 2],
    /// Counter-clockwise rotation in radians, after the scale.
    pub rotation: f64,
    /// Scale applied first.
    pub scale: [f64; 2],
}

/// The textures of a material (glTF's metallic-roughness set).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialTextures {
    /// `baseColorTexture` (sRGB), times the base colour.
    pub base_color: Option<TextureData>,
    /// `metallicRoughnessTexture` (linear; blue = metallic, green =
    /// roughness), times the factors.
    pub metallic_roughness: Option<TextureData>,
    /// `normalTexture` (linear, tangent space) and its `scale`.
    pub normal: Option<(TextureData, f64)>,
    /// `emissiveTexture` (sRGB), times the emissive colour.
    pub emissive: Option<TextureData>,
}

impl MaterialTextures {
    /// Whether the material has any texture.
    pub fn any(&self) -> bool {
        self.base_color.is_some()
            || self.metallic_roughness.is_some()
            || self.normal.is_some()
            || self.emissive.is_some()
    }
}

impl MaterialData {
    /// An opaque dielectric ("plastic") material.
    pub fn diffuse(name: &str, base_color: [f64; 3], roughness: f64) -> Self {
        MaterialData {
            name: name.to_string(),
            base_color,
            metallic: 0.0,
            roughness,
            transmission: 0.0,
            ior: 1.5,
            thickness: 0.0,
            emissive: [0.0; 3],
            textures: MaterialTextures::default(),
        }
    }

    /// A polished metal (a coloured mirror).
    pub fn mirror(name: &str, base_color: [f64; 3]) -> Self {
        MaterialData {
            name: name.to_string(),
            base_color,
            metallic: 1.0,
            roughness: 0.05,
            transmission: 0.0,
            ior: 1.5,
            thickness: 0.0,
            emissive: [0.0; 3],
            textures: MaterialTextures::default(),
        }
    }

    /// A clear glass with a volume (solid glass, not thin-walled).
    pub fn glass(name: &str, ior: f64) -> Self {
        MaterialData {
            name: name.to_string(),
            base_color: [1.0, 1.0, 1.0],
            metallic: 0.0,
            roughness: 0.0,
            transmission: 1.0,
            ior,
            thickness: 1.0,
            emissive: [0.0; 3],
            textures: MaterialTextures::default(),
        }
    }
}

/// An object: exact surfaces sharing a material and a placement.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectData {
    /// Object (glTF node and mesh) name.
    pub name: String,
    /// The exact surfaces, in object space.
    pub surfaces: Vec<SurfaceData>,
    /// Index into [`SceneData::materials`].
    pub material: usize,
    /// Column-major 4×4 object-to-world matrix (glTF's `matrix` layout).
    pub transform: [f64; 16],
    /// Further placements of the same object (column-major object-to-world
    /// matrices): the surfaces are stored once and placed again, as glTF
    /// nodes sharing a mesh. Empty for an object placed once.
    pub instances: Vec<[f64; 16]>,
}

/// A plain triangle mesh (floors, walls): no exact surface behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshData {
    /// Mesh name.
    pub name: String,
    /// World-space vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// Unit vertex normals, one per position.
    pub normals: Vec<[f64; 3]>,
    /// Texture coordinates (glTF `TEXCOORD_0`), one per position, or none
    /// (empty).
    pub texcoords: Vec<[f64; 2]>,
    /// Triangles as vertex-index triples (counter-clockwise seen from the front).
    pub triangles: Vec<[u32; 3]>,
    /// Index into [`SceneData::materials`].
    pub material: usize,
}

/// A pinhole perspective camera.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraData {
    /// Eye position.
    pub eye: [f64; 3],
    /// Point looked at.
    pub target: [f64; 3],
    /// Up direction.
    pub up: [f64; 3],
    /// Vertical field of view in radians.
    pub yfov: f64,
    /// Width / height.
    pub aspect: f64,
}

/// Where and how a punctual light shines (KHR_lights_punctual), in world
/// space: the one type for the data written ([`LightData::kind`]) and the
/// renderer's scene read back (`patchtrace::scene::Light::kind`).
///
/// Directions need not be unit in data (a writer normalises them, a reader
/// gives unit ones); a zero direction is invalid.
#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// Shines from a point in every direction.
    Point {
        /// World position.
        position: [f64; 3],
    },
    /// Parallel light from infinitely far away.
    Directional {
        /// Direction the light travels in.
        direction: [f64; 3],
    },
    /// A point light restricted to a cone.
    Spot {
        /// World position.
        position: [f64; 3],
        /// Direction of the cone's axis, the way the light travels.
        direction: [f64; 3],
        /// Full intensity inside this angle from the axis (radians).
        inner_cone: f64,
        /// No light outside this angle from the axis (radians).
        outer_cone: f64,
    },
}

/// A punctual light.
#[derive(Clone, Debug, PartialEq)]
pub struct LightData {
    /// Light name.
    pub name: String,
    /// Where and how it shines.
    pub kind: LightKind,
    /// Linear RGB colour.
    pub color: [f64; 3],
    /// glTF intensity (candela for point/spot, lux for directional).
    pub intensity: f64,
}

/// A whole scene as plain data.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SceneData {
    /// Objects with exact surfaces.
    pub objects: Vec<ObjectData>,
    /// Plain triangle meshes.
    pub meshes: Vec<MeshData>,
    /// Materials referenced by objects and meshes.
    pub materials: Vec<MaterialData>,
    /// The camera, if any.
    pub camera: Option<CameraData>,
    /// Lights.
    pub lights: Vec<LightData>,
}

/// The identity transform, column-major.
pub const IDENTITY: [f64; 16] = [
    1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];

/// Column-major transform from z-up data (Newell's teapot) to glTF's y-up:
/// `(x, y, z) ↦ (x, z, −y)`, a rotation by −90° about x, written exactly (no
/// cos(π/2) rounding).
pub const Z_UP_TO_Y_UP: [f64; 16] = [
    1.0, 0.0, 0.0, 0.0, // image of x
    0.0, 0.0, -1.0, 0.0, // image of y
    0.0, 1.0, 0.0, 0.0, // image of z
    0.0, 0.0, 0.0, 1.0,
];

impl SurfaceData {
    /// The surface's trim loops (empty when it is not trimmed).
    pub fn trim(&self) -> &[TrimLoopData] {
        match self {
            SurfaceData::Bezier(b) => &b.trim,
            SurfaceData::Nurbs(n) => &n.trim,
        }
    }
}
