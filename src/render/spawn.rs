//! Spawning secondary rays without world-space epsilons.
//!
//! After pbrt's `OffsetRayOrigin`: the hit point `p` is known only to within
//! `p_error` per coordinate (the accelerator's conservative bound), so the true
//! surface point lies in the box `p ± p_error`. The origin is pushed along the
//! geometric normal, to the side the new ray leaves to, by
//! `OFFSET_SCALE · p_error · (|n.x| + |n.y| + |n.z|)`, which clears that box
//! (the box's extent along `n`), and then rounded one ulp further away from
//! `p` per coordinate so rounding in the addition cannot pull it back. The
//! ray then covers `(0, tmax)`: no `tmin` epsilon either.

use crate::accel::SurfaceInteraction;
use crate::geometry::Ray;
use glam::DVec3;

/// How many error-box extents the origin is pushed out by.
pub const OFFSET_SCALE: f64 = 2.0;

/// The origin of a ray leaving the surface at `si` in direction `dir`.
pub fn offset_origin(si: &SurfaceInteraction, dir: DVec3) -> DVec3 {
    let n = si.ng;
    let err = if si.p_error.is_finite() {
        si.p_error.max(0.0)
    } else {
        0.0
    };
    let d = OFFSET_SCALE * err * (n.x.abs() + n.y.abs() + n.z.abs());
    let mut offset = d * n;
    if dir.dot(n) < 0.0 {
        offset = -offset;
    }
    let mut o = si.p + offset;
    for k in 0..3 {
        if offset[k] > 0.0 {
            o[k] = next_up(o[k]);
        } else if offset[k] < 0.0 {
            o[k] = next_down(o[k]);
        }
    }
    o
}

/// A ray leaving the surface at `si` in direction `dir`, over `(0, ∞)`.
pub fn spawn_ray(si: &SurfaceInteraction, dir: DVec3) -> Ray {
    Ray::new(offset_origin(si, dir), dir)
}

/// A shadow ray from the surface at `si` towards the point `target`: the
/// direction is `target − origin`, so the ray covers `(0, 1)` and ends at
/// the target.
pub fn spawn_ray_to(si: &SurfaceInteraction, target: DVec3) -> Ray {
    let o = offset_origin(si, target - si.p);
    Ray::with_range(o, target - o, 0.0, 1.0)
}

/// The next representable number above `x` (`f64::next_up`, which needs a
/// newer compiler than the crate's minimum).
pub fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

/// The next representable number below `x`.
pub fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn si(p: DVec3, ng: DVec3, p_error: f64) -> SurfaceInteraction {
        SurfaceInteraction {
            p,
            ng,
            ns: ng,
            material: 0,
            surface: None,
            uv: (0.0, 0.0),
            p_error,
            st: glam::DVec2::ZERO,
            dpds: DVec3::ZERO,
            dpdt: DVec3::ZERO,
        }
    }

    #[test]
    fn ulp_steps() {
        assert!(next_up(1.0) > 1.0 && next_up(1.0) - 1.0 == f64::EPSILON);
        assert!(next_down(1.0) < 1.0);
        assert!(next_up(-0.0) > 0.0);
        assert!(next_up(-1.0) > -1.0);
        assert_eq!(next_down(next_up(3.5)), 3.5);
    }

    #[test]
    fn origin_leaves_the_error_box_on_the_ray_side() {
        let n = DVec3::new(1.0, 2.0, 2.0) / 3.0;
        let s = si(DVec3::new(1.0, -2.0, 3.0), n, 1e-9);
        for dir in [n, -n, DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, -1.0, 0.0)] {
            let o = offset_origin(&s, dir);
            let side = (o - s.p).dot(n);
            assert!(side * dir.dot(n) > 0.0, "{dir}");
            // Every corner of the error box is strictly behind the origin.
            for c in 0..8 {
                let e = DVec3::new(
                    if c & 1 == 0 { -1.0 } else { 1.0 },
                    if c & 2 == 0 { -1.0 } else { 1.0 },
                    if c & 4 == 0 { -1.0 } else { 1.0 },
                ) * s.p_error;
                let q = s.p + e;
                assert!((o - q).dot(n) * dir.dot(n).signum() > 0.0);
            }
        }
        // Zero error (an exact point) leaves the origin on the surface.
        let z = si(DVec3::ONE, DVec3::Y, 0.0);
        assert_eq!(offset_origin(&z, DVec3::Y), DVec3::ONE);
        let r = spawn_ray_to(&s, DVec3::new(0.0, 5.0, 0.0));
        assert_eq!((r.tmin, r.tmax), (0.0, 1.0));
        assert!((r.at(1.0) - DVec3::new(0.0, 5.0, 0.0)).length() < 1e-14);
    }
}
