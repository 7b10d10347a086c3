//! Ray builders the hard-case families share: plain and grazing rays, points
//! nudged by ulps across a seam, and a mixed bag of hard rays on the sphere
//! and the torus.

use super::reference::Torus;
use super::scenes::{BIG, SMALL};
use super::{Rng, EPS};
use glam::DVec3;
use patchtrace::geometry::Ray;
use std::f64::consts::TAU;

/// A ray from `o` along `d` over (0, ∞).
pub fn ray(o: DVec3, d: DVec3) -> Ray {
    Ray::new(o, d)
}

/// A grazing ray: through surface point `p` (outward normal `n`) along
/// tangent `tg`, tilted `alpha` into the surface; origin `l` before `p`;
/// direction length `k`.
pub fn grazing_ray(p: DVec3, n: DVec3, tg: DVec3, alpha: f64, l: f64, k: f64) -> Ray {
    let d = alpha.cos() * tg - alpha.sin() * n;
    ray(p - l * d, k * d)
}

/// `p` moved by `k` ulps of its magnitude along `dir` (across a seam).
pub fn nudge(p: DVec3, dir: DVec3, k: i32) -> DVec3 {
    p + (k as f64 * EPS * p.length().max(1e-300)) * dir
}

/// A mixed bag of rays in unit coordinates for a sphere of radius 1 or the
/// torus (1, 0.4) at the origin: grazing at 1e-1..1e-3, silhouettes at
/// (1 ± 1e-5) and (1 ± 1e-7), seam points, and rays from inside.
pub fn ray_set(rng: &mut Rng, torus: bool, count: usize) -> Vec<Ray> {
    let tor = Torus {
        c: DVec3::ZERO,
        big: BIG,
        r: SMALL,
    };
    let size = if torus { BIG + SMALL } else { 1.0 };
    let mut rays = Vec::with_capacity(count);
    while rays.len() < count {
        let (p, n) = if torus {
            let seam = rng.next_u64() % 2 == 0;
            let phi = if seam {
                TAU / 3.0 * (rng.next_u64() % 3) as f64
            } else {
                rng.range(0.0, TAU)
            };
            tor.point(phi, rng.range(0.0, TAU))
        } else {
            let n = rng.unit();
            (n, n)
        };
        let k = rng.log_range(0.25, 4.0);
        let r = match rays.len() % 4 {
            0 => {
                let alpha = 10f64.powi(-(1 + (rng.next_u64() % 3) as i32));
                grazing_ray(p, n, rng.tangent(n), alpha, size * rng.range(1.0, 3.0), k)
            }
            1 => {
                // Silhouette: lines at (1 ± δ)·R from the sphere's centre, or
                // at (1 ± δ)·(R + r) from the torus axis in its mid-plane.
                let delta = [1e-5, 1e-7][(rng.next_u64() % 2) as usize];
                let f = 1.0 + delta * if rng.next_u64() % 2 == 0 { 1.0 } else { -1.0 };
                if torus {
                    let phi = rng.range(0.0, TAU);
                    let er = DVec3::new(phi.cos(), phi.sin(), 0.0);
                    let et = DVec3::new(-phi.sin(), phi.cos(), 0.0);
                    ray(size * f * er - 3.0 * size * et, k * et)
                } else {
                    let dn = rng.unit();
                    let e = rng.tangent(dn);
                    ray(f * e - 3.0 * dn, k * dn)
                }
            }
            2 => {
                let w = rng.hemisphere(n, 0.05);
                ray(p + size * rng.range(0.3, 3.0) * w, -k * w)
            }
            _ => {
                let o = if torus {
                    let phi = rng.range(0.0, TAU);
                    DVec3::new(phi.cos(), phi.sin(), 0.0) * BIG
                } else {
                    0.5 * rng.next() * rng.unit()
                };
                ray(o, k * rng.unit())
            }
        };
        if torus && tor.sdf(r.o) < 0.01 * SMALL && rays.len() % 4 != 3 {
            continue;
        }
        rays.push(r);
    }
    rays
}
