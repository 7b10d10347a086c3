//! The command line through the binary: limits, `-` for pipes, the
//! README's option lists against `--help`, `trace-rays`, `compare`,
//! `bench-scale`, and `--method embree` with and without the feature.

#[path = "../common/mod.rs"]
mod common;

mod bench_scale;
mod cli_limits;
mod cli_stdio;
mod compare;
mod embree_feature;
mod readme_options;
mod trace_rays_cli;
