//! One file per subcommand.

pub mod bench;
pub mod convert;
pub mod info;
pub mod trace_rays;
