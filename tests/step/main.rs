//! STEP import: the converter against OpenCASCADE's reading of the
//! checked-in models, bad and unsupported files, and the models through the
//! command line and the glTF validator.

#[path = "../common/mod.rs"]
mod common;

mod step_errors;
mod step_fixtures;
mod step_reference;
