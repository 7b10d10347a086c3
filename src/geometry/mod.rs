//! Rays and bounding boxes: the small geometric vocabulary shared by every module.

mod aabb;
mod ray;

pub use aabb::{Aabb, AabbPair, BoxRay};
pub use ray::Ray;
