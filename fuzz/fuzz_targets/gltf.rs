//! Fuzz the glTF loader (JSON and GLB): any bytes must give a scene or a
//! located error, never a panic, an unbounded allocation or unbounded time.
#![no_main]
use libfuzzer_sys::fuzz_target;
use patchtrace::scene::{load_gltf_bytes, LoadOptions};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    // A folder with no files: `file` and buffer URIs resolve to nothing.
    let _ = load_gltf_bytes(data, Path::new("/nonexistent-fuzz-dir/fuzz.gltf"), &LoadOptions::default());
});
