//! Keyframe animation as plain data: what moves (the camera or an object),
//! which of its properties, and its keys, as glTF animations hold them.

/// The node of a written scene a channel moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnimationTarget {
    /// The camera.
    Camera,
    /// Object `k` of [`crate::SceneData::objects`], at its first placement
    /// (its `transform`).
    Object(usize),
}

/// The node property a channel sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnimatedProperty {
    /// Translation, `[x, y, z, _]`.
    Translation,
    /// Rotation, a unit quaternion `[x, y, z, w]`.
    Rotation,
    /// Scale, `[x, y, z, _]`.
    Scale,
}

/// How values between keys are found (glTF's sampler interpolations).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// The value of the key at or before the time.
    Step,
    /// Linear (spherical linear for rotations).
    Linear,
    /// Cubic Hermite spline: each key has an in-tangent, a value and an
    /// out-tangent, in that order in [`ChannelData::values`].
    CubicSpline,
}

/// One property of one node over time.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelData {
    /// What moves.
    pub target: AnimationTarget,
    /// Which property.
    pub property: AnimatedProperty,
    /// How to interpolate.
    pub interpolation: Interpolation,
    /// Key times in seconds, strictly increasing.
    pub times: Vec<f64>,
    /// One value a key (three for [`Interpolation::CubicSpline`]); the
    /// fourth number is unused for translation and scale.
    pub values: Vec<[f64; 4]>,
}

/// A named set of channels that play together.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationData {
    /// Animation name.
    pub name: String,
    /// Its channels (at most one per target and property).
    pub channels: Vec<ChannelData>,
}
