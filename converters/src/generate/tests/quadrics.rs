//! Tests of the exact quadric patches (torus, sphere, flat patch) against the
//! analytic surfaces, and of the z-up to y-up turn.

use super::*;
use crate::generate::pieces::teapot_transform;
use crate::generate::{flat_patch, sphere_patches, torus_patches};
use glam::DMat4;
use patchtrace_model::Z_UP_TO_Y_UP;
use std::f64::consts::{FRAC_1_SQRT_2, PI};

#[test]
fn torus_lies_on_the_analytic_torus_and_covers_it() {
    let mut rng = Lcg(12345);
    for (big, r) in [(1.0, 0.25), (3.0, 1.2), (0.16, 0.03), (250.0, 40.0)] {
        let patches = torus_patches(big, r);
        assert_eq!(patches.len(), 12);
        let scale = (big + r) * (big + r);
        for (k, p) in patches.iter().enumerate() {
            assert_eq!(p.degree, (2, 2));
            assert_eq!(p.points.len(), 9);
            let (a, b) = (k % 3, k / 3);
            for _ in 0..300 {
                let (u, v) = (rng.next(), rng.next());
                let [x, y, z] = eval_patch(p, u, v);
                let rho = x.hypot(y);
                let implicit = (rho - big).powi(2) + z * z - r * r;
                assert!(
                    implicit.abs() <= 1e-12 * scale,
                    "{implicit} at {k} ({u},{v})"
                );
                // Patch (a, b) covers main angles [120a, 120(a+1)] and tube
                // angles [90b, 90(b+1)] degrees: together the whole torus.
                let main = y.atan2(x).rem_euclid(2.0 * PI).to_degrees();
                let tube = z.atan2(rho - big).rem_euclid(2.0 * PI).to_degrees();
                let inside = |angle: f64, lo: f64, width: f64| {
                    let d = (angle - lo).rem_euclid(360.0);
                    d <= width + 1e-9 || d >= 360.0 - 1e-9
                };
                assert!(inside(main, 120.0 * a as f64, 120.0), "main {main} in {k}");
                assert!(inside(tube, 90.0 * b as f64, 90.0), "tube {tube} in {k}");
            }
        }
    }
}

#[test]
fn torus_weights_are_the_exact_conic_weights() {
    let h = FRAC_1_SQRT_2;
    for p in torus_patches(2.0, 0.5) {
        let w: Vec<f64> = p.points.iter().map(|q| q[3]).collect();
        let expected = [1.0, 0.5, 1.0, h, 0.5 * h, h, 1.0, 0.5, 1.0];
        assert_eq!(w, expected);
    }
}

#[test]
fn torus_normals_point_away_from_the_tube_centre() {
    let mut rng = Lcg(777);
    let (big, r) = (2.0, 0.7);
    for (k, p) in torus_patches(big, r).into_iter().enumerate() {
        let s = SurfaceData::Bezier(p);
        for _ in 0..100 {
            let (u, v) = (0.02 + 0.96 * rng.next(), 0.02 + 0.96 * rng.next());
            let q = eval_surface(&s, u, v);
            let rho = q[0].hypot(q[1]);
            let centre = [big * q[0] / rho, big * q[1] / rho, 0.0];
            let c = cosine(fd_normal(&s, u, v), sub(q, centre));
            assert!(c > 1.0 - 1e-6, "patch {k} ({u},{v}): cos {c}");
        }
    }
}

/// Adjacent patches of a closed `cols × rows` grid (u closed, v closed or
/// ending in poles) share their edge control points exactly.
fn assert_watertight(patches: &[PatchData], cols: usize, rows: usize, v_closed: bool) {
    for b in 0..rows {
        for a in 0..cols {
            let p = &patches[b * cols + a];
            let right = &patches[b * cols + (a + 1) % cols];
            for j in 0..3 {
                assert_eq!(p.points[j * 3 + 2], right.points[j * 3], "u seam {a},{b}");
            }
            if v_closed || b + 1 < rows {
                let up = &patches[((b + 1) % rows) * cols + a];
                for i in 0..3 {
                    assert_eq!(p.points[6 + i], up.points[i], "v seam {a},{b}");
                }
            }
        }
    }
}

#[test]
fn torus_is_watertight_by_equal_coordinates() {
    assert_watertight(&torus_patches(1.0, 0.3), 3, 4, true);
    assert_watertight(&torus_patches(0.16, 0.03), 3, 4, true);
}

#[test]
fn sphere_lies_on_the_analytic_sphere() {
    let mut rng = Lcg(99);
    for radius in [1.0, 0.24, 7.5] {
        let patches = sphere_patches(radius);
        assert_eq!(patches.len(), 8);
        for (k, p) in patches.iter().enumerate() {
            assert_eq!(p.degree, (2, 2));
            for _ in 0..300 {
                let q = eval_patch(p, rng.next(), rng.next());
                let implicit = dot(q, q) - radius * radius;
                assert!(
                    implicit.abs() <= 1e-12 * radius * radius,
                    "{implicit} in {k}"
                );
                // Patches 0–3 are the southern, 4–7 the northern hemisphere.
                assert!(if k < 4 { q[2] <= 1e-12 } else { q[2] >= -1e-12 });
            }
        }
    }
}

#[test]
fn sphere_normals_point_outward_and_poles_collapse() {
    let mut rng = Lcg(4242);
    let radius = 1.5;
    let patches = sphere_patches(radius);
    for (k, p) in patches.iter().enumerate() {
        let pole_row = if k < 4 { 0 } else { 6 };
        let pole = [0.0, 0.0, if k < 4 { -radius } else { radius }, 1.0];
        for i in 0..3 {
            assert_eq!(p.points[pole_row + i][..3], pole[..3]);
        }
        let s = SurfaceData::Bezier(p.clone());
        for _ in 0..100 {
            let (u, v) = (0.02 + 0.96 * rng.next(), 0.05 + 0.9 * rng.next());
            let q = eval_surface(&s, u, v);
            let c = cosine(fd_normal(&s, u, v), q);
            assert!(c > 1.0 - 1e-6, "patch {k}: cos {c}");
        }
    }
    assert_watertight(&patches, 4, 2, false);
}

#[test]
fn flat_patch_corners_and_front() {
    let p = flat_patch([1.0, 2.0, 3.0], [0.0, 0.0, -2.0], [0.0, 1.5, 0.0]);
    assert_eq!(p.degree, (1, 1));
    assert_eq!(p.points[3], [1.0, 3.5, 1.0, 1.0]);
    let s = SurfaceData::Bezier(p);
    assert!(cosine(fd_normal(&s, 0.5, 0.5), [1.0, 0.0, 0.0]) > 1.0 - 1e-9);
    let q = eval_surface(&s, 0.25, 0.5);
    assert!(norm(sub(q, [1.0, 2.75, 2.5])) < 1e-12);
}

#[test]
fn z_up_to_y_up_is_the_stated_rotation() {
    assert_eq!(apply(&Z_UP_TO_Y_UP, [1.0, 2.0, 3.0]), [1.0, 3.0, -2.0]);
    let m = teapot_transform([1.0, 0.0, 0.0], 0.0).to_cols_array();
    let q = apply(&m, [4.0, 0.0, 8.0]);
    assert!(norm(sub(q, [2.0, 2.0, 0.0])) < 1e-12);
    // A quarter turn about y takes +x to -z.
    let q = apply(
        &DMat4::from_rotation_y(0.5 * PI).to_cols_array(),
        [1.0, 0.0, 0.0],
    );
    assert!(norm(sub(q, [0.0, 0.0, -1.0])) < 1e-12);
}
