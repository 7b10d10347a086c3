//! `render`'s choice of camera: `--camera NAME|INDEX` among the scene's,
//! then the `--look-at` and `--fov` overrides.

use anyhow::{bail, Result};
use glam::DVec3;
use patchtrace::scene::{Camera, Projection, Scene};
use patchtrace_model::ViewFrame;

/// Framing cameras' vertical field of view (radians), as
/// [`Scene::camera_or_framing`] uses.
const FRAMING_YFOV: f64 = 0.7;

/// The camera options of `render`.
#[derive(clap::Args, Clone, Debug, Default, serde::Serialize)]
pub struct ViewArgs {
    /// Which of the scene's cameras to use: its number (as `info` lists
    /// them, in traversal order) or its name (its node's, else the glTF
    /// camera's) [default: the first].
    #[arg(long, value_name = "NAME|INDEX")]
    pub camera: Option<String>,
    /// Place the camera at EYE looking at AT with UP up (nine numbers,
    /// comma-separated: ex,ey,ez,ax,ay,az,ux,uy,uz); its projection stays
    /// the chosen camera's.
    #[arg(long, value_name = "EYE,AT,UP", allow_hyphen_values = true)]
    pub look_at: Option<String>,
    /// Vertical field of view in degrees, in (0, 180) (perspective cameras).
    #[arg(long, value_name = "DEG")]
    pub fov: Option<f64>,
}

impl ViewArgs {
    /// Check the options' own form (before the scene is loaded).
    ///
    /// # Errors
    /// A malformed `--look-at` or a `--fov` outside (0, 180).
    pub fn check(&self) -> Result<()> {
        if let Some(s) = &self.look_at {
            look_at(s)?;
        }
        if let Some(f) = self.fov {
            if !(f > 0.0 && f < 180.0) {
                bail!("--fov must be in (0, 180) degrees, not {f}");
            }
        }
        Ok(())
    }

    /// The camera to render `scene` from.
    ///
    /// # Errors
    /// `--camera` naming no camera (or a name shared by several), a
    /// `--look-at` whose eye and target coincide, or `--fov` for an
    /// orthographic camera.
    pub fn camera(&self, scene: &Scene) -> Result<Camera> {
        let mut camera = match &self.camera {
            Some(spec) => pick(scene, spec)?,
            // Framing with the asked field of view, so the scene fills it.
            None => match (&scene.camera, self.fov) {
                (None, Some(f)) if self.look_at.is_none() => {
                    Camera::framing(&scene.bounds(), f.to_radians())
                }
                _ => scene
                    .camera
                    .clone()
                    .unwrap_or_else(|| Camera::framing(&scene.bounds(), FRAMING_YFOV)),
            },
        };
        if let Some(s) = &self.look_at {
            let (eye, at, up) = look_at(s)?;
            let frame = ViewFrame::new((at - eye).normalize(), up);
            camera.position = eye;
            camera.forward = frame.forward;
            camera.up = frame.up;
        }
        if let Some(f) = self.fov {
            if let Projection::Orthographic { .. } = camera.projection {
                bail!(
                    "--fov is for perspective cameras; camera {:?} is orthographic",
                    camera.name
                );
            }
            camera.projection = Projection::Perspective {
                yfov: f.to_radians(),
            };
        }
        Ok(camera)
    }
}

/// The scene's camera `spec`: a number in [`Scene::cameras`], else a name.
fn pick(scene: &Scene, spec: &str) -> Result<Camera> {
    let n = scene.cameras.len();
    if n == 0 {
        bail!("--camera {spec}: the scene has no cameras");
    }
    if let Ok(k) = spec.parse::<usize>() {
        return match scene.cameras.get(k) {
            Some(c) => Ok(c.clone()),
            None => bail!(
                "--camera {k}: the scene has {n} camera(s), numbered 0 to {}",
                n - 1
            ),
        };
    }
    let matching: Vec<usize> = (0..n).filter(|&k| scene.cameras[k].name == spec).collect();
    match matching[..] {
        [k] => Ok(scene.cameras[k].clone()),
        [] => {
            let names: Vec<String> = scene
                .cameras
                .iter()
                .enumerate()
                .map(|(k, c)| format!("{k}: {:?}", c.name))
                .collect();
            bail!(
                "--camera {spec:?}: no camera has that name (the scene's: {})",
                names.join(", ")
            )
        }
        _ => {
            bail!("--camera {spec:?}: cameras {matching:?} all have that name; pick one by number")
        }
    }
}

/// `--look-at ex,ey,ez,ax,ay,az,ux,uy,uz`.
fn look_at(s: &str) -> Result<(DVec3, DVec3, DVec3)> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 9 {
        bail!(
            "--look-at needs nine comma-separated numbers (eye, target, up), not {} in {s:?}",
            parts.len()
        );
    }
    let mut v = [0.0; 9];
    for (k, p) in parts.iter().enumerate() {
        v[k] = match p.parse::<f64>() {
            Ok(x) if x.is_finite() => x,
            _ => bail!("--look-at: {p:?} (number {}) is not a finite number", k + 1),
        };
    }
    let eye = DVec3::new(v[0], v[1], v[2]);
    let at = DVec3::new(v[3], v[4], v[5]);
    let up = DVec3::new(v[6], v[7], v[8]);
    let limit = patchtrace::scene::MAX_COORDINATE;
    if !(eye.abs().max_element() <= limit && at.abs().max_element() <= limit) {
        bail!("--look-at: the eye and the target must lie within ±{limit:e}");
    }
    let dir = at - eye;
    if dir.try_normalize().is_none() {
        bail!("--look-at: the eye {eye} and the target {at} must differ");
    }
    if !(up.length_squared() > 0.0) || !up.is_finite() {
        bail!("--look-at: the up direction {up} must be non-zero");
    }
    Ok((eye, at, up))
}
