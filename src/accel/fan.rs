//! A fan of rays: rays from one origin in (nearly) one plane, such as a
//! scanline of primary rays from a pinhole camera. The BVH is walked once
//! for the whole fan (a box no ray of it can enter is culled for all), and
//! each ray then tests only the leaves the fan reached, and of those only
//! the ones its plane of the fan's pencil meets (see [`Pencil`]).

use crate::geometry::{max_num, min_num, Aabb, AabbPair, Ray};
use glam::DVec3;

/// Rays from a common origin whose directions lie within a thin wedge: at
/// most `sin_off` out of the plane with unit normal `n`, and on the inner
/// side (to within `sin_side`) of the two half-planes through the first and
/// last direction.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RayFan {
    o: DVec3,
    n: DVec3,
    sin_off: f64,
    /// Inward unit normals of the wedge's two sides.
    side: [DVec3; 2],
    sin_side: f64,
    /// Between the first and last directions.
    mid: DVec3,
    /// `|n|` and `|side|` per component (for box extents).
    n_abs: DVec3,
    side_abs: [DVec3; 2],
    /// Which plane through the fan's axis each ray lies in.
    pencil: Pencil,
}

/// The planes through a fan's origin that contain its normal `n`: a pencil,
/// each plane named by the coordinate `s(x) = (p·x)/(m·x)` of its points
/// (`m` the unit middle direction, `p = n × m`). A ray from the origin lies
/// in one plane, so its points all have its direction's coordinate; a box
/// in front of the origin spans the coordinates of its corners (`s` is a
/// ratio of linear functions, monotone along every segment). A ray whose
/// coordinate lies outside a box's range cannot enter the box: two
/// comparisons instead of a box test, for the rays of a fan that pass
/// beside one of its leaves.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pencil {
    o: DVec3,
    m: DVec3,
    p: DVec3,
}

impl Pencil {
    /// The coordinate of the plane holding direction `d` (NaN or infinite
    /// when `d` is at a right angle to the middle or beyond: such a ray is
    /// never culled, see [`Pencil::may_hold`]).
    #[inline]
    pub(crate) fn coordinate(&self, d: DVec3) -> f64 {
        self.p.dot(d) / self.m.dot(d)
    }

    /// A range holding the coordinates of the points of `b`, padded far
    /// beyond the rounding of these sums; the whole line when some point of
    /// the box may lie within about 89.9° of a right angle to the middle
    /// direction, or behind.
    pub(crate) fn range(&self, b: &Aabb) -> (f64, f64) {
        // Interval bounds of the numerator `p·x` and the denominator `m·x`
        // over the box (centre `c`, half-extents `e`), then of their ratio:
        // looser than the corners' own ratios, and a fifth of the work.
        let c = b.center() - self.o;
        let e = 0.5 * (b.max - b.min);
        let (pc, pe) = (self.p.dot(c), self.p.abs().dot(e));
        let (mc, me) = (self.m.dot(c), self.m.abs().dot(e));
        let (n_lo, n_hi, d_lo, d_hi) = (pc - pe, pc + pe, mc - me, mc + me);
        // (Also refuses NaN.)
        if !(d_lo > 1e-3 * (c.abs() + e).element_sum()) {
            return (f64::NEG_INFINITY, f64::INFINITY);
        }
        let lo = n_lo / if n_lo >= 0.0 { d_hi } else { d_lo };
        let hi = n_hi / if n_hi >= 0.0 { d_lo } else { d_hi };
        // Each bound is off by a few ulps of `(|p|·|x| + |s|·|m|·|x|)/(m·x)`
        // at a point `x` of the box, below 1e-12·(1 + |s|) with the box's
        // slope bounded as above.
        let pad = 1e-9 * (1.0 + lo.abs().max(hi.abs()));
        (lo - pad, hi + pad)
    }

    /// Whether a ray of coordinate `s` may enter a box of coordinate range
    /// `(lo, hi)` (true for a NaN coordinate).
    #[inline]
    pub(crate) fn may_hold((lo, hi): (f64, f64), s: f64) -> bool {
        !(s < lo || s > hi)
    }
}

/// The widest a fan may be out of its plane (radians, about): beyond that
/// the rays are not a scanline and the fan would cull little.
const MAX_SIN_OFF: f64 = 1e-3;

impl RayFan {
    /// The fan of `rays`, if they form one: at least two rays, one origin
    /// (bit for bit), finite directions that span a plane they lie close
    /// to, all starting at `tmin >= 0` and turning by less than a half-turn.
    pub(crate) fn new(rays: &[Ray]) -> Option<Self> {
        let (first, last) = (rays.first()?, rays.last()?);
        let o = first.o;
        let unit = |d: DVec3| d.try_normalize();
        let (d0, d1) = (unit(first.d)?, unit(last.d)?);
        let n = d0.cross(d1).try_normalize()?;
        // Inward: the first side faces the last direction and vice versa.
        let side = [n.cross(d0), d1.cross(n)];
        if !(side[0].dot(d1) > 0.0 && side[1].dot(d0) > 0.0) {
            return None;
        }
        let side = side.map(|m| m.normalize());
        // The largest out-of-plane and outside components over the shortest
        // direction bound every ray's sines (no root or division per ray).
        let (mut off, mut out, mut len2) = (0.0f64, 0.0f64, f64::INFINITY);
        for r in rays {
            if r.o != o || !(r.tmin >= 0.0) || !r.d.is_finite() {
                return None;
            }
            // (Finite by now: one `maxsd` each, no NaN fix-ups.)
            off = max_num(off, n.dot(r.d).abs());
            out = max_num(max_num(out, -side[0].dot(r.d)), -side[1].dot(r.d));
            len2 = min_num(len2, r.d.length_squared());
        }
        let len = len2.sqrt();
        let (sin_off, sin_side) = (off / len, out / len);
        // (Also refuses a zero direction.)
        if !(sin_off <= MAX_SIN_OFF && sin_side <= MAX_SIN_OFF) {
            return None;
        }
        let m = (d0 + d1).normalize();
        Some(RayFan {
            o,
            n,
            sin_off,
            side,
            sin_side,
            mid: d0 + d1,
            n_abs: n.abs(),
            side_abs: side.map(|m| m.abs()),
            pencil: Pencil {
                o,
                m,
                p: n.cross(m),
            },
        })
    }

    /// The pencil of planes through the fan's origin and normal.
    #[inline]
    pub(crate) fn pencil(&self) -> &Pencil {
        &self.pencil
    }

    /// Whether some ray of the fan may enter `b` (false only when none can).
    ///
    /// A point `x = o + t·d` of a ray (`t >= 0`) lies within `sin_off·|x−o|`
    /// of the plane and no further than `sin_side·|x−o|` outside either side;
    /// `|x−o|` is at most `r`, the 1-norm distance from `o` to the box's
    /// centre plus its half-extents (no square roots; `r` only scales the
    /// tiny allowances). The box is culled when all of it is further out,
    /// with a margin of `1e-9·r` for the rounding of these sums.
    #[inline]
    pub(crate) fn may_enter(&self, b: &Aabb) -> bool {
        let c = b.center() - self.o;
        let e = 0.5 * (b.max - b.min);
        self.may_enter_centred(c.to_array(), e.to_array())
    }

    /// [`RayFan::may_enter`] for both boxes of a pair.
    #[inline]
    pub(crate) fn may_enter_pair(&self, p: &AabbPair) -> [bool; 2] {
        let (c, e) = p.centres_and_half_extents();
        let o = self.o;
        let lane = |j: usize| {
            let cj = [c[0][j] - o.x, c[1][j] - o.y, c[2][j] - o.z];
            self.may_enter_centred(cj, [e[0][j], e[1][j], e[2][j]])
        };
        [lane(0), lane(1)]
    }

    /// How far along the fan's middle direction the centres of both boxes
    /// of a pair lie (for visiting the nearer first).
    #[inline]
    pub(crate) fn depth_pair(&self, p: &AabbPair) -> [f64; 2] {
        let (c, _) = p.centres_and_half_extents();
        let (o, m) = (self.o, self.mid);
        let lane = |j: usize| m.x * (c[0][j] - o.x) + m.y * (c[1][j] - o.y) + m.z * (c[2][j] - o.z);
        [lane(0), lane(1)]
    }

    /// The test for a box of centre `o + c` and half-extents `e`.
    #[inline(always)]
    fn may_enter_centred(&self, c: [f64; 3], e: [f64; 3]) -> bool {
        let dot = |m: DVec3, v: [f64; 3]| m.x * v[0] + m.y * v[1] + m.z * v[2];
        let r = c[0].abs() + c[1].abs() + c[2].abs() + e[0] + e[1] + e[2];
        let pad = 1e-9 * r;
        // Distance range of the box from the plane, then from each side.
        let s = dot(self.n, c).abs() - dot(self.n_abs, e);
        let out_of_plane = s > self.sin_off * r + pad;
        let side_pad = self.sin_side * r + pad;
        let out0 = dot(self.side[0], c) + dot(self.side_abs[0], e) < -side_pad;
        let out1 = dot(self.side[1], c) + dot(self.side_abs[1], e) < -side_pad;
        !(out_of_plane | out0 | out1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Lcg;

    fn scanline(o: DVec3, n: usize, tilt: f64) -> Vec<Ray> {
        (0..n)
            .map(|i| {
                let x = -0.4 + 0.8 * i as f64 / (n - 1) as f64;
                Ray::new(o, DVec3::new(x, tilt, -1.0))
            })
            .collect()
    }

    /// A box any ray of the fan enters is never culled; boxes far off the
    /// fan's plane or beside its wedge are. No ray that enters a box lies
    /// outside the box's range of pencil planes; many rays that miss do.
    #[test]
    fn fans_cull_only_boxes_no_ray_enters() {
        let mut rng = Lcg(17);
        let o = DVec3::new(0.3, 1.2, 4.0);
        let rays = scanline(o, 16, 0.25);
        let fan = RayFan::new(&rays).expect("a scanline is a fan");
        let (mut culled, mut entered, mut beside) = (0, 0, 0);
        for _ in 0..20_000 {
            let c = DVec3::new(
                rng.next() * 6.0 - 3.0,
                rng.next() * 6.0 - 2.0,
                rng.next() * -8.0,
            );
            let h = DVec3::new(rng.next(), rng.next(), rng.next()) * 0.3 + DVec3::splat(1e-3);
            let b = Aabb::from_points([c - h, c + h]);
            let hit = rays.iter().any(|r| {
                let inv = DVec3::ONE / r.d;
                b.ray_interval(r, inv).is_some()
            });
            if hit {
                entered += 1;
                assert!(fan.may_enter(&b), "culled a box a ray enters: {b:?}");
            } else if !fan.may_enter(&b) {
                culled += 1;
            }
            // A ray that enters the box lies in a plane of the pencil that
            // meets it.
            let range = fan.pencil().range(&b);
            for r in &rays {
                if b.ray_interval(r, DVec3::ONE / r.d).is_some() {
                    let s = fan.pencil().coordinate(r.d);
                    assert!(Pencil::may_hold(range, s), "{s} outside {range:?}");
                } else if !Pencil::may_hold(range, fan.pencil().coordinate(r.d)) {
                    beside += 1;
                }
            }
            // The pair test (the BVH walk's) says the same of each box.
            let other = Aabb::from_points([c + h, c + 2.0 * h + DVec3::splat(0.5)]);
            let pair = fan.may_enter_pair(&AabbPair::new(&b, &other));
            assert_eq!(pair, [fan.may_enter(&b), fan.may_enter(&other)]);
        }
        assert!(entered > 200, "{entered}");
        assert!(culled > 10_000, "culled only {culled}");
        assert!(
            beside > 20_000,
            "the pencil ruled out only {beside} ray/box pairs"
        );
    }

    /// Rays that are not a fan get none.
    #[test]
    fn non_fans_are_refused() {
        let o = DVec3::ZERO;
        assert!(RayFan::new(&scanline(o, 1, 0.0)).is_none());
        let mut rays = scanline(o, 8, 0.1);
        rays[3].o.x += 1e-12;
        assert!(RayFan::new(&rays).is_none(), "two origins");
        let mut rays = scanline(o, 8, 0.1);
        rays[4].d.y += 0.05;
        assert!(RayFan::new(&rays).is_none(), "off the plane");
        let rays = [Ray::new(o, DVec3::X), Ray::new(o, -DVec3::X)];
        assert!(RayFan::new(&rays).is_none(), "a half-turn");
        let mut rays = scanline(o, 8, 0.1);
        rays[2].d = DVec3::ZERO;
        assert!(RayFan::new(&rays).is_none(), "a zero direction");
        rays[2].d = DVec3::new(f64::NAN, 0.0, -1.0);
        assert!(RayFan::new(&rays).is_none(), "a NaN direction");
    }
}
