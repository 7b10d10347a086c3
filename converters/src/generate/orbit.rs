//! The animated teapot: [`super::teapot_scene`] with its camera orbiting the
//! vertical axis through the teapot once, as a glTF animation.

use super::teapot::teapot_scene;
use glam::{DMat3, DQuat, DVec3};
use patchtrace_model::{
    AnimatedProperty, AnimationData, AnimationTarget, ChannelData, Interpolation, PatchData,
    SceneData, ViewFrame,
};

/// Seconds the camera takes to go once round.
pub const ORBIT_SECONDS: f64 = 4.0;

/// Keys of the orbit: one every 45°, the last back where it started.
const ORBIT_KEYS: usize = 9;

/// The teapot scene and an animation turning its camera about the y axis
/// (through the teapot's footprint centre, the origin) at a constant rate,
/// once in [`ORBIT_SECONDS`], starting from the still scene's view.
///
/// Rotation keys every 45° are interpolated `LINEAR` (spherical: a uniform
/// turn); the eye's translation keys are `CUBICSPLINE` with the circle's
/// tangents lengthened to make each 45° piece the usual cubic arc of a
/// circle, so between keys it stays within 5·10⁻⁶ of the circle's radius
/// At the keys both are exact (to f32, as glTF stores them).
pub fn teapot_orbit_scene(patches: Vec<PatchData>) -> (SceneData, Vec<AnimationData>) {
    let scene = teapot_scene(patches);
    let Some(camera) = &scene.camera else {
        return (scene, Vec::new());
    };
    let eye = DVec3::from_array(camera.eye);
    let forward = (DVec3::from_array(camera.target) - eye).normalize();
    // The camera node's own rotation: glTF cameras look down local −Z, +Y up.
    let v = ViewFrame::new(forward, DVec3::from_array(camera.up));
    let start = DQuat::from_mat3(&DMat3::from_cols(v.right, v.up, -v.forward)).normalize();
    let rate = std::f64::consts::TAU / ORBIT_SECONDS;
    // The turn between keys.
    let step = std::f64::consts::TAU / (ORBIT_KEYS - 1) as f64;
    let mut times = Vec::with_capacity(ORBIT_KEYS);
    let mut rotations = Vec::with_capacity(ORBIT_KEYS);
    let mut translations = Vec::with_capacity(3 * ORBIT_KEYS);
    for k in 0..ORBIT_KEYS {
        let t = ORBIT_SECONDS * k as f64 / (ORBIT_KEYS - 1) as f64;
        let turn = DQuat::from_rotation_y(rate * t);
        let p = turn * eye;
        // The turning point's velocity (the angular velocity × p), lengthened
        // so that each piece is the usual cubic arc of a circle (tangents
        // 4·tan(θ/4) long for an arc of θ, not θ): the eye stays far closer
        // to the circle.
        let tangent = (DVec3::Y * rate).cross(p) * (4.0 * (step / 4.0).tan() / step);
        let q = (turn * start).normalize();
        times.push(t);
        rotations.push(q.to_array());
        for x in [tangent, p, tangent] {
            translations.push(x.extend(0.0).to_array());
        }
    }
    let channel = |property, interpolation, values| ChannelData {
        target: AnimationTarget::Camera,
        property,
        interpolation,
        times: times.clone(),
        values,
    };
    let orbit = AnimationData {
        name: "camera orbit".into(),
        channels: vec![
            channel(AnimatedProperty::Rotation, Interpolation::Linear, rotations),
            channel(
                AnimatedProperty::Translation,
                Interpolation::CubicSpline,
                translations,
            ),
        ],
    };
    (scene, vec![orbit])
}
