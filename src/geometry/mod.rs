//! Rays and bounding boxes: the small geometric vocabulary shared by every module.

mod aabb;
mod ray;

pub(crate) use aabb::{max_num, min_num};
pub use aabb::{Aabb, AabbPair, BoxRay};
pub use ray::Ray;
