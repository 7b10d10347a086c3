//! The pinhole camera as the renderer uses it: image size and pixel → ray.

use crate::geometry::{CameraView, Ray};
use crate::scene::{Camera, Projection};

/// The image size used when neither width nor height is given and the camera
/// fixes no aspect ratio (and the width when only the aspect is known).
pub const DEFAULT_SIZE: u32 = 512;

/// The image size from the requested width and height and the camera's
/// aspect ratio (width / height), if it has one.
///
/// * both given: as given;
/// * one given: the other from the aspect ratio (rounded, at least 1), or
///   the same (a square image) without one;
/// * none given: width [`DEFAULT_SIZE`], height from the aspect ratio, or
///   [`DEFAULT_SIZE`] × [`DEFAULT_SIZE`] without one, so that the default
///   image frames the scene as its camera intends.
///
/// A non-finite or non-positive aspect ratio counts as none.
///
/// ```
/// use patchtrace::render::image_size;
/// assert_eq!(image_size(None, None, Some(4.0 / 3.0)), (512, 384));
/// assert_eq!(image_size(None, Some(300), Some(4.0 / 3.0)), (400, 300));
/// assert_eq!(image_size(Some(640), None, None), (640, 640));
/// assert_eq!(image_size(Some(640), Some(100), Some(4.0 / 3.0)), (640, 100));
/// assert_eq!(image_size(None, None, None), (512, 512));
/// ```
pub fn image_size(width: Option<u32>, height: Option<u32>, aspect: Option<f64>) -> (u32, u32) {
    let aspect = aspect.filter(|a| a.is_finite() && *a > 0.0);
    let from_w = |w: u32| match aspect {
        Some(a) => ((w as f64 / a).round() as u32).max(1),
        None => w,
    };
    let from_h = |h: u32| match aspect {
        Some(a) => ((h as f64 * a).round().min(u32::MAX as f64) as u32).max(1),
        None => h,
    };
    match (width, height) {
        (Some(w), Some(h)) => (w, h),
        (Some(w), None) => (w, from_w(w)),
        (None, Some(h)) => (from_h(h), h),
        (None, None) => (DEFAULT_SIZE, from_w(DEFAULT_SIZE)),
    }
}

/// A camera bound to an image size: turns film positions into primary rays.
///
/// The projection uses the image's own aspect ratio (width / height) with the
/// camera's vertical field of view (or, orthographic, its vertical extent),
/// so pixels are square even when the image size does not match the
/// camera's declared aspect ratio: the image then shows more or less of the
/// scene across than the camera declares, never a squashed view.
#[derive(Clone, Debug)]
pub struct RenderCamera {
    camera: Camera,
    width: u32,
    height: u32,
    aspect: f64,
    /// [`Camera::frame`], once (a `tan` per ray was 1% of a render).
    frame: Option<(f64, glam::DVec3)>,
}

impl RenderCamera {
    /// Bind `camera` to a `width` × `height` image.
    ///
    /// # Panics
    /// If `width` or `height` is zero.
    pub fn new(camera: &Camera, width: u32, height: u32) -> Self {
        assert!(width > 0 && height > 0, "empty image {width}x{height}");
        RenderCamera {
            camera: camera.clone(),
            width,
            height,
            aspect: width as f64 / height as f64,
            frame: camera.frame(),
        }
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The primary ray through film position `(x, y)`, in pixels from the
    /// image's top-left corner (pixel `(i, j)` covers `[i, i+1] × [j, j+1]`,
    /// its centre is `(i + ½, j + ½)`). The direction is unit length, so `t`
    /// is the distance from the eye (from the camera's plane, for an
    /// orthographic camera, whose rays leave that plane); the ray covers
    /// `(0, ∞)`.
    #[inline]
    pub fn ray(&self, x: f64, y: f64) -> Ray {
        let ndc_x = 2.0 * x / self.width as f64 - 1.0;
        let ndc_y = 1.0 - 2.0 * y / self.height as f64;
        Ray::new(
            self.camera.origin(ndc_x, ndc_y, self.aspect),
            self.camera
                .direction_in(self.frame, ndc_x, ndc_y, self.aspect),
        )
    }

    /// This camera and image with `spp` samples per pixel, as an
    /// accelerator plans for it ([`crate::accel::Accelerator::plan_view`]).
    pub fn view(&self, spp: u32) -> CameraView {
        CameraView {
            eye: self.camera.position,
            forward: self.camera.forward,
            up: self.camera.up,
            tan_half_fov: self.camera.yfov().map_or(0.0, |f| (0.5 * f).tan()),
            ortho_half_height: match self.camera.projection {
                Projection::Orthographic { half_height } => Some(half_height),
                Projection::Perspective { .. } => None,
            },
            width: self.width,
            height: self.height,
            samples_per_pixel: spp,
        }
    }

    /// One ray through every pixel centre, row by row from the top: each row
    /// is a scanline of coherent rays (the paper's benchmark set-up).
    pub fn pixel_centre_rows(&self) -> Vec<Vec<Ray>> {
        (0..self.height)
            .map(|y| {
                (0..self.width)
                    .map(|x| self.ray(x as f64 + 0.5, y as f64 + 0.5))
                    .collect()
            })
            .collect()
    }
}
