//! Rays, bounding boxes and views: the small geometric vocabulary shared by
//! every module.

mod aabb;
mod ray;
mod view;

pub(crate) use aabb::{max_num, min_num};
pub use aabb::{Aabb, AabbPair, BoxRay};
pub use ray::Ray;
pub use view::CameraView;
