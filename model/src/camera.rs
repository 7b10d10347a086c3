//! Camera placement: the view frame of a look-at camera, a view framing a
//! ball from a fixed direction, and a view fitted to points from a given
//! direction. Pure geometry on glam's f64 vectors, shared by the renderer
//! (its `Camera`, the glTF writer's camera node, the framing of bare patch
//! files) and the scene generators.

use crate::CameraData;
use glam::DVec3;

/// An orthonormal, right-handed view frame: `right = forward × up`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewFrame {
    /// Unit viewing direction.
    pub forward: DVec3,
    /// Unit direction to the right of the image, `forward × up`.
    pub right: DVec3,
    /// Unit up direction of the image, orthogonal to `forward`.
    pub up: DVec3,
}

impl ViewFrame {
    /// The frame looking along `forward` (unit) whose up direction is
    /// `up_hint` made orthogonal to it. `up_hint` need not be unit or
    /// orthogonal; when it is (nearly) parallel to `forward`, so that
    /// `|forward × up_hint|² < 1e-20`, some direction orthogonal to `forward`
    /// is taken as right instead.
    ///
    /// ```
    /// use glam::DVec3;
    /// use patchtrace_model::ViewFrame;
    /// let f = ViewFrame::new(-DVec3::Z, DVec3::new(0.0, 2.0, 1.0));
    /// assert_eq!((f.right, f.up), (DVec3::X, DVec3::Y));
    /// ```
    pub fn new(forward: DVec3, up_hint: DVec3) -> Self {
        let mut right = forward.cross(up_hint);
        if right.length_squared() < 1e-20 {
            right = forward.any_orthonormal_vector();
        }
        let right = right.normalize();
        ViewFrame {
            forward,
            right,
            up: right.cross(forward),
        }
    }
}

/// The eye of a camera that frames the ball of `radius` about `centre` from
/// the front-left-above, with y up: on the ray from `centre` along
/// `(−0.55, 0.45, 1)`, at 1.05 times the distance at which the ball just
/// fills the vertical field of view `yfov` (radians). A radius below the
/// smallest positive normal number counts as that, so the distance is never
/// zero (though next to a centre far from the origin it rounds away: frame a
/// single point with care).
///
/// ```
/// use glam::DVec3;
/// use patchtrace_model::framing_eye;
/// let eye = framing_eye(DVec3::ZERO, 1.0, 0.7);
/// let d = eye.length();
/// assert!((d * (0.35f64).sin() - 1.05).abs() < 1e-12);
/// assert!(eye.x < 0.0 && eye.y > 0.0 && eye.z > 0.0);
/// ```
pub fn framing_eye(centre: DVec3, radius: f64, yfov: f64) -> DVec3 {
    let r = radius.max(f64::MIN_POSITIVE);
    let dir = DVec3::new(-0.55, 0.45, 1.0).normalize();
    let dist = r / (0.5 * yfov).sin() * 1.05;
    centre + dist * dir
}

impl CameraData {
    /// A camera at `eye` looking at `target`, with y up.
    pub fn y_up(eye: [f64; 3], target: [f64; 3], yfov: f64, aspect: f64) -> Self {
        CameraData {
            eye,
            target,
            up: [0.0, 1.0, 0.0],
            yfov,
            aspect,
        }
    }

    /// A y-up camera looking at `target` from the direction `towards_eye`
    /// (unit), just far enough for all `points` to be in view
    /// with `margin` (> 1) to spare, the target then slid sideways to centre
    /// the points' image.
    ///
    /// A point at offset q from the target, at depth `d − q·e` from an eye at
    /// distance d, is in view iff |q·right| ≤ tan(hfov/2)·depth and
    /// |q·up| ≤ tan(yfov/2)·depth; this takes the smallest d meeting both for
    /// every point (non-finite points are ignored). Fitting control points
    /// frames the surfaces too: they lie in the points' convex hull and the
    /// view frustum is convex. (Unlike [`framing_eye`], which frames a ball
    /// from a fixed direction, this fits the view to the points themselves.)
    ///
    /// ```
    /// use glam::DVec3;
    /// use patchtrace_model::CameraData;
    /// let points = [DVec3::new(-1.0, 0.0, 0.0), DVec3::new(1.0, 1.0, 0.0)];
    /// let c = CameraData::fit(&points, DVec3::ZERO, DVec3::Z, 0.6, 1.0, 1.1);
    /// assert!(c.eye[2] > 0.0 && c.up == [0.0, 1.0, 0.0]);
    /// ```
    pub fn fit(
        points: &[DVec3],
        target: DVec3,
        towards_eye: DVec3,
        yfov: f64,
        aspect: f64,
        margin: f64,
    ) -> Self {
        let e = towards_eye;
        let ViewFrame { right, up, .. } = ViewFrame::new(-e, DVec3::Y);
        let ty = (0.5 * yfov).tan();
        let tx = ty * aspect;
        let mut target = target;
        let mut dist: f64 = 1e-3;
        // Fit the distance, then slide the target sideways to centre the
        // image of the points (perspective makes it lopsided) and fit again.
        for round in 0..4 {
            dist = 1e-3;
            for &p in points {
                let q = p - target;
                let need = q.dot(e) + margin * (q.dot(right).abs() / tx).max(q.dot(up).abs() / ty);
                if need.is_finite() {
                    dist = dist.max(need);
                }
            }
            if round == 3 {
                break;
            }
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for &p in points {
                let q = p - target;
                let depth = dist - q.dot(e);
                let image = [q.dot(right) / depth, q.dot(up) / depth];
                if image.iter().all(|c| c.is_finite()) {
                    for k in 0..2 {
                        lo[k] = lo[k].min(image[k]);
                        hi[k] = hi[k].max(image[k]);
                    }
                }
            }
            if lo[0] > hi[0] {
                break;
            }
            // Image offsets at the target's depth are world offsets times 1/dist.
            let (sx, sy) = (0.5 * (lo[0] + hi[0]) * dist, 0.5 * (lo[1] + hi[1]) * dist);
            target += sx * right + sy * up;
        }
        Self::y_up(
            (target + dist * e).to_array(),
            target.to_array(),
            yfov,
            aspect,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
    fn unit(a: [f64; 3]) -> [f64; 3] {
        let l = dot(a, a).sqrt();
        a.map(|x| x / l)
    }

    /// Frame coordinates (x, y in [−1, 1] when in view) of `p` seen by `c`,
    /// from the camera's own eye, target and up.
    fn image(c: &CameraData, p: DVec3) -> (f64, f64) {
        let f = unit([0, 1, 2].map(|k| c.target[k] - c.eye[k]));
        let r = unit(cross(f, c.up));
        let u = cross(r, f);
        let d = [p.x - c.eye[0], p.y - c.eye[1], p.z - c.eye[2]];
        let z = dot(d, f);
        assert!(z > 0.0, "{p} behind the camera");
        let ty = (0.5 * c.yfov).tan();
        (dot(d, r) / z / (ty * c.aspect), dot(d, u) / z / ty)
    }

    #[test]
    fn view_frames_are_orthonormal_and_right_handed() {
        for (f, up) in [
            (DVec3::new(1.0, -2.0, 0.5), DVec3::Y),
            (DVec3::new(0.0, 0.0, -1.0), DVec3::new(0.3, 1.0, 0.0)),
            (DVec3::new(-3.0, 0.1, 2.0), DVec3::new(0.0, 5.0, 5.0)),
            // Up parallel to the view, and nearly so: another right is found.
            (DVec3::Y, DVec3::Y),
            (DVec3::Y, DVec3::new(1e-11, 1.0, 0.0)),
            (DVec3::NEG_Z, DVec3::Z),
        ] {
            let f = f.normalize();
            let v = ViewFrame::new(f, up);
            assert_eq!(v.forward, f);
            for (a, b) in [(v.forward, v.right), (v.right, v.up), (v.up, v.forward)] {
                assert!(a.dot(b).abs() < 1e-15, "{a} {b}");
                assert!((a.length() - 1.0).abs() < 1e-15);
            }
            assert!((v.forward.cross(v.up) - v.right).length() < 1e-15);
            // Up leans towards the hint whenever the hint is usable.
            if f.cross(up).length_squared() >= 1e-20 {
                assert!(v.up.dot(up) > 0.0);
            }
        }
    }

    #[test]
    fn framing_puts_the_ball_in_the_middle_of_the_view_and_all_of_it_in_view() {
        for (centre, radius, yfov) in [
            (DVec3::ZERO, 1.0, 0.7),
            (DVec3::new(10.0, -3.0, 2.0), 0.25, 0.4),
            (DVec3::new(-1e3, 5.0, 7.0), 300.0, 1.2),
        ] {
            let eye = framing_eye(centre, radius, yfov);
            let to_eye = [0, 1, 2].map(|k| eye[k] - centre[k]);
            let dist = dot(to_eye, to_eye).sqrt();
            // From the front-left-above, along the stated direction.
            let dir = unit([-0.55, 0.45, 1.0]);
            for k in 0..3 {
                assert!((to_eye[k] / dist - dir[k]).abs() < 1e-12);
            }
            // The ball subtends the field of view with 5% to spare.
            assert!(((radius / dist) - (0.5 * yfov).sin() / 1.05).abs() < 1e-12);
            assert!((radius / dist).asin() < 0.5 * yfov);
        }
        // A point at the origin: the eye still leaves it.
        assert_ne!(framing_eye(DVec3::ZERO, 0.0, 0.7), DVec3::ZERO);
    }

    #[test]
    fn fitted_views_show_every_point_tightly() {
        // Points of a lopsided cloud (an independent hand-made set).
        let mut points = Vec::new();
        for i in 0..7 {
            for j in 0..5 {
                let (s, t) = (i as f64 / 6.0, j as f64 / 4.0);
                points.push(DVec3::new(
                    2.0 * s - 0.3,
                    0.8 * t * t,
                    -0.5 + s * t - 0.2 * s,
                ));
            }
        }
        points.push(DVec3::new(f64::NAN, 0.0, 0.0)); // ignored
        let (az, el) = (0.6f64, 0.4f64);
        let e = DVec3::new(-az.sin() * el.cos(), el.sin(), az.cos() * el.cos());
        for (aspect, margin) in [(1.0, 1.1), (4.0 / 3.0, 1.25), (0.5, 1.05)] {
            let c = CameraData::fit(&points, DVec3::new(0.5, 0.3, 0.0), e, 0.6, aspect, margin);
            assert_eq!((c.up, c.yfov, c.aspect), ([0.0, 1.0, 0.0], 0.6, aspect));
            // Looking along −e.
            let f = unit([0, 1, 2].map(|k| c.target[k] - c.eye[k]));
            assert!(dot(f, (-e).to_array()) > 1.0 - 1e-12);
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for &p in points.iter().filter(|p| p.is_finite()) {
                let (x, y) = image(&c, p);
                assert!(x.abs() <= 1.0 && y.abs() <= 1.0, "{p} out of view");
                lo = [lo[0].min(x), lo[1].min(y)];
                hi = [hi[0].max(x), hi[1].max(y)];
            }
            // Tight: some point reaches about 1/margin of the frame.
            let reach = hi[0].max(-lo[0]).max(hi[1]).max(-lo[1]);
            assert!(
                reach > 0.95 / margin && reach <= 1.0 / margin + 1e-9,
                "{reach}"
            );
            // And centred, in the direction that limits it.
            let centred = |a: f64, b: f64| (a + b).abs() < 0.05 * (b - a);
            assert!(
                centred(lo[0], hi[0]) || centred(lo[1], hi[1]),
                "{lo:?} {hi:?}"
            );
        }
    }

    #[test]
    fn y_up_cameras() {
        let c = CameraData::y_up([1.0, 2.0, 3.0], [0.0; 3], 0.5, 2.0);
        assert_eq!(
            c,
            CameraData {
                eye: [1.0, 2.0, 3.0],
                target: [0.0; 3],
                up: [0.0, 1.0, 0.0],
                yfov: 0.5,
                aspect: 2.0
            }
        );
    }
}
