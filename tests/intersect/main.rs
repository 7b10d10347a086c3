//! The intersectors against independent answers: clipping against a
//! brute-force finder, the hybrid against clipping (analytic shapes,
//! obstruction detection's cases, the checked-in scenes), property tests
//! tying the methods together, trimmed patches, the geometry core, rays
//! leaving a surface, and instanced objects against their flattened copies.

#[path = "../common/mod.rs"]
mod common;

mod clip_leaving;
mod clip_vs_bruteforce;
mod hybrid_analytic;
mod hybrid_obstruction;
mod hybrid_scenes;
mod hybrid_shadow_walk;
mod hybrid_tangent_pole;
mod instancing;
mod properties;
mod surface;
mod surface_origin_rays;
mod trim_closed_solid;
mod trim_vs_bruteforce;
