//! One file per subcommand.

pub mod bench;
pub mod bench_scale;
pub mod checks;
pub mod compare;
pub mod convert;
pub mod info;
pub mod merge;
pub mod picture;
pub mod render;
pub mod tiles;
pub mod trace_rays;
pub mod view;
