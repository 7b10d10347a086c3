//! A pinhole view as an accelerator can use it to plan its work: how many
//! camera rays a box will meet.

use super::Aabb;
use glam::DVec3;

/// A pinhole camera with its image size and samples per pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraView {
    /// Eye position.
    pub eye: DVec3,
    /// Unit viewing direction.
    pub forward: DVec3,
    /// Unit up direction, orthogonal to `forward`.
    pub up: DVec3,
    /// `tan(yfov / 2)` of a perspective camera (unused by an orthographic
    /// one).
    pub tan_half_fov: f64,
    /// `Some(half height)` of the viewed rectangle for an orthographic
    /// camera (rays along `forward` from the plane through `eye`), `None`
    /// for a perspective one.
    pub ortho_half_height: Option<f64>,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Camera rays per pixel.
    pub samples_per_pixel: u32,
}

impl CameraView {
    /// About how many camera rays enter `b`: the pixels its projection
    /// covers (the screen rectangle of its corners, clipped to the image),
    /// times the samples per pixel. A box reaching behind or level with the
    /// eye may cover any part of the image: it gets every ray.
    ///
    /// ```
    /// use glam::DVec3;
    /// use patchtrace::geometry::{Aabb, CameraView};
    /// let view = CameraView {
    ///     eye: DVec3::ZERO, forward: -DVec3::Z, up: DVec3::Y, tan_half_fov: 1.0,
    ///     ortho_half_height: None, width: 100, height: 100, samples_per_pixel: 4,
    /// };
    /// // A unit square 10 away, centred: a twentieth of the image side,
    /// // 5 × 5 pixels of 4 samples.
    /// let b = Aabb::from_points([DVec3::new(-0.5, -0.5, -10.0), DVec3::new(0.5, 0.5, -10.0)]);
    /// assert!((view.expected_rays(&b) - 100.0).abs() < 1e-9);
    /// ```
    pub fn expected_rays(&self, b: &Aabb) -> f64 {
        let all = self.width as f64 * self.height as f64 * self.samples_per_pixel as f64;
        if b.is_empty() {
            return 0.0;
        }
        let right = self.forward.cross(self.up);
        let aspect = self.width as f64 / self.height as f64;
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        // Orthographic rays leave the camera's plane forwards: a box wholly
        // behind it meets none.
        let mut behind = true;
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 == 0 { b.min.x } else { b.max.x },
                if k & 2 == 0 { b.min.y } else { b.max.y },
                if k & 4 == 0 { b.min.z } else { b.max.z },
            ) - self.eye;
            let z = c.dot(self.forward);
            // Normalised device coordinates in [−1, 1] across the image.
            let (x, y) = match self.ortho_half_height {
                Some(h) => {
                    behind &= !(z > 0.0);
                    (c.dot(right) / (h * aspect), c.dot(self.up) / h)
                }
                None => {
                    if !(z > 0.0) {
                        return all;
                    }
                    let s = z * self.tan_half_fov;
                    (c.dot(right) / (s * aspect), c.dot(self.up) / s)
                }
            };
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if behind && self.ortho_half_height.is_some() {
            return 0.0;
        }
        let w = (x1.min(1.0) - x0.max(-1.0)).max(0.0);
        let h = (y1.min(1.0) - y0.max(-1.0)).max(0.0);
        // The NDC square has area 4.
        all * (w * h / 4.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view() -> CameraView {
        CameraView {
            eye: DVec3::new(1.0, 2.0, 3.0),
            forward: DVec3::X,
            up: DVec3::Z,
            tan_half_fov: 0.5,
            ortho_half_height: None,
            width: 200,
            height: 100,
            samples_per_pixel: 2,
        }
    }

    /// Boxes in view, partly in view, beside it, behind the eye and around
    /// it, against their pixel counts worked out by hand.
    #[test]
    fn expected_rays_count_the_pixels_a_box_covers() {
        let v = view();
        let all = 200.0 * 100.0 * 2.0;
        let at = |lo: [f64; 3], hi: [f64; 3]| {
            let e = v.eye;
            v.expected_rays(&Aabb::from_points([
                e + DVec3::from_array(lo),
                e + DVec3::from_array(hi),
            ]))
        };
        // A flat square 10 ahead, facing the eye, 1 wide: NDC half-widths
        // 0.5 / (10 · 0.5 · 2) = 0.05 across (2 NDC units over 200 pixels)
        // and 0.5 / (10 · 0.5) = 0.1 up (2 units over 100 pixels): 10 × 10
        // pixels, 2 samples each.
        let square = at([10.0, -0.5, -0.5], [10.0, 0.5, 0.5]);
        assert!((square - 200.0).abs() < 1e-9, "{square}");
        // Moved to the image's edge (right is −y here), half of it outside:
        // half the rays.
        let edge = at([10.0, -10.5, -0.5], [10.0, -9.5, 0.5]);
        assert!((edge - 100.0).abs() < 1e-9, "{edge}");
        // Entirely beside the image: none.
        assert_eq!(at([10.0, -40.0, -0.5], [10.0, -30.0, 0.5]), 0.0);
        // Behind the eye, or around it: every ray may meet it.
        assert_eq!(at([-5.0, -1.0, -1.0], [-4.0, 1.0, 1.0]), all);
        assert_eq!(at([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]), all);
        // Nothing: no rays.
        assert_eq!(v.expected_rays(&Aabb::EMPTY), 0.0);
    }

    /// An orthographic view 4 high (8 wide at 200 × 100): a unit square
    /// covers 1/8 of the width and 1/4 of the height, wherever it is ahead;
    /// behind the camera's plane it meets no ray.
    #[test]
    fn orthographic_expected_rays_ignore_distance() {
        let v = CameraView {
            ortho_half_height: Some(2.0),
            ..view()
        };
        let at = |lo: [f64; 3], hi: [f64; 3]| {
            let e = v.eye;
            v.expected_rays(&Aabb::from_points([
                e + DVec3::from_array(lo),
                e + DVec3::from_array(hi),
            ]))
        };
        let pixels = (200.0 / 8.0) * (100.0 / 4.0) * 2.0;
        for x in [1.0, 10.0, 1e6] {
            let r = at([x, -0.5, -0.5], [x, 0.5, 0.5]);
            assert!((r - pixels).abs() < 1e-9, "{x}: {r}");
        }
        // Straddling the plane: still met; wholly behind: not.
        let r = at([-1.0, -0.5, -0.5], [1.0, 0.5, 0.5]);
        assert!((r - pixels).abs() < 1e-9, "{r}");
        assert_eq!(at([-3.0, -0.5, -0.5], [-1.0, 0.5, 0.5]), 0.0);
    }
}
