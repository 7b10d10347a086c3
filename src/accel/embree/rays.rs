//! Rays into Embree and hits out: the sanitising Embree needs, single rays,
//! 16-wide packets and occlusion.

use super::{sys, EmbreeAccel, TESSELLATION_MESH};
use crate::accel::{Hit, Prim, TraceContext};
use crate::geometry::Ray;

impl EmbreeAccel {
    /// The ray in Embree's form, or `None` for a ray Embree must not see
    /// (the Debian build aborts on NaN/Inf directions or negative `tnear`):
    /// non-finite or zero direction, non-finite origin, empty interval.
    /// A negative `tmin` is raised to 0.
    fn embree_ray(ray: &Ray) -> Option<sys::RTCRay> {
        if !ray.is_valid() {
            return None;
        }
        let o = ray.o.as_vec3();
        let d = ray.d.as_vec3();
        if !o.is_finite() || !d.is_finite() || d.length_squared() == 0.0 {
            return None;
        }
        let tnear = ray.tmin.max(0.0) as f32;
        let tfar = ray.tmax as f32;
        if !tnear.is_finite() || tfar.is_nan() || tfar <= tnear {
            return None;
        }
        Some(sys::RTCRay {
            org_x: o.x,
            org_y: o.y,
            org_z: o.z,
            tnear,
            dir_x: d.x,
            dir_y: d.y,
            dir_z: d.z,
            time: 0.0,
            tfar,
            mask: u32::MAX,
            id: 0,
            flags: 0,
        })
    }

    /// The hit Embree reports at `t` on triangle `tri` with barycentrics
    /// `(u, v)`: of the world's tessellation, or of an instanced object's
    /// when `inst` (Embree's top-level instance geometry ID) is set.
    fn hit(&self, t: f32, inst: u32, tri: u32, u: f32, v: f32) -> Hit {
        let prim = if inst == sys::RTC_INVALID_GEOMETRY_ID {
            Prim::Triangle {
                mesh: TESSELLATION_MESH,
                tri,
            }
        } else {
            Prim::Placed {
                instance: self.instance_of_geometry[inst as usize],
                prim: tri,
            }
        };
        Hit {
            t: t as f64,
            prim,
            u: u as f64,
            v: v as f64,
        }
    }

    pub(super) fn intersect(&self, ray: &Ray, flags: i32, ctx: &mut TraceContext) -> Option<Hit> {
        ctx.stats.rays += 1;
        let r = Self::embree_ray(ray)?;
        let mut rh = sys::RTCRayHit {
            ray: r,
            hit: sys::RTCHit {
                geom_id: sys::RTC_INVALID_GEOMETRY_ID,
                prim_id: sys::RTC_INVALID_GEOMETRY_ID,
                inst_id: [sys::RTC_INVALID_GEOMETRY_ID],
                ..Default::default()
            },
        };
        let mut c = sys::RTCIntersectContext::new(flags);
        // SAFETY: a committed scene, a valid (sanitised) ray and context.
        unsafe { sys::rtcIntersect1(self.handles.top, &mut c, &mut rh) };
        if rh.hit.geom_id == sys::RTC_INVALID_GEOMETRY_ID {
            return None;
        }
        Some(self.hit(
            rh.ray.tfar,
            rh.hit.inst_id[0],
            rh.hit.prim_id,
            rh.hit.u,
            rh.hit.v,
        ))
    }

    pub(super) fn occluded1(&self, ray: &Ray, ctx: &mut TraceContext) -> bool {
        ctx.stats.rays += 1;
        let Some(mut r) = Self::embree_ray(ray) else {
            return false;
        };
        let mut c = sys::RTCIntersectContext::new(sys::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
        // SAFETY: as in `intersect`.
        unsafe { sys::rtcOccluded1(self.handles.top, &mut c, &mut r) };
        r.tfar == f32::NEG_INFINITY
    }

    /// Up to 16 coherent rays in one `rtcIntersect16` call; rays Embree must
    /// not see (see [`EmbreeAccel::embree_ray`]) get inactive lanes and no
    /// hit, as with one ray at a time.
    pub(super) fn intersect16(
        &self,
        rays: &[Ray],
        hits: &mut [Option<Hit>],
        ctx: &mut TraceContext,
    ) {
        debug_assert!(rays.len() <= 16 && rays.len() == hits.len());
        ctx.stats.rays += rays.len() as u64;
        let mut valid = sys::Valid16([0; 16]);
        let mut rh = sys::RTCRayHit16 {
            ray: sys::RTCRay16 {
                org_x: [0.0; 16],
                org_y: [0.0; 16],
                org_z: [0.0; 16],
                tnear: [0.0; 16],
                dir_x: [0.0; 16],
                dir_y: [0.0; 16],
                dir_z: [1.0; 16],
                time: [0.0; 16],
                tfar: [0.0; 16],
                mask: [u32::MAX; 16],
                id: [0; 16],
                flags: [0; 16],
            },
            hit: sys::RTCHit16 {
                ng_x: [0.0; 16],
                ng_y: [0.0; 16],
                ng_z: [0.0; 16],
                u: [0.0; 16],
                v: [0.0; 16],
                prim_id: [sys::RTC_INVALID_GEOMETRY_ID; 16],
                geom_id: [sys::RTC_INVALID_GEOMETRY_ID; 16],
                inst_id: [[sys::RTC_INVALID_GEOMETRY_ID; 16]],
            },
        };
        for (l, ray) in rays.iter().enumerate() {
            let Some(r) = Self::embree_ray(ray) else {
                continue;
            };
            valid.0[l] = -1;
            let q = &mut rh.ray;
            (q.org_x[l], q.org_y[l], q.org_z[l]) = (r.org_x, r.org_y, r.org_z);
            (q.dir_x[l], q.dir_y[l], q.dir_z[l]) = (r.dir_x, r.dir_y, r.dir_z);
            (q.tnear[l], q.tfar[l]) = (r.tnear, r.tfar);
        }
        let mut c = sys::RTCIntersectContext::new(sys::RTC_INTERSECT_CONTEXT_FLAG_COHERENT);
        // SAFETY: a committed scene; a 64-byte aligned mask and packet whose
        // active lanes hold sanitised rays; a valid context.
        unsafe { sys::rtcIntersect16(valid.0.as_ptr(), self.handles.top, &mut c, &mut rh) };
        for (l, h) in hits.iter_mut().enumerate() {
            let hit = valid.0[l] != 0 && rh.hit.geom_id[l] != sys::RTC_INVALID_GEOMETRY_ID;
            *h = hit.then(|| {
                let g = &rh.hit;
                self.hit(
                    rh.ray.tfar[l],
                    g.inst_id[0][l],
                    g.prim_id[l],
                    g.u[l],
                    g.v[l],
                )
            });
        }
    }
}
