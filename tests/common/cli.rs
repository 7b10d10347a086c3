//! Running the built binary from tests: with a time bound (the harness's
//! own, not a timed assertion) and optional standard input.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The repository root (the binary runs there, so `scenes/…` resolves).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

/// Run `patchtrace args` with `stdin` as its standard input; killed (and
/// the test failed) after 120 s.
pub fn run_with_input(args: &[&str], stdin: &[u8]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_patchtrace"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    let bytes = stdin.to_vec();
    let feeder = std::thread::spawn(move || {
        // The command may exit without reading: a broken pipe is fine.
        let _ = input.write_all(&bytes);
    });
    let out = child.stdout.take().unwrap();
    let err = child.stderr.take().unwrap();
    let read = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let (out, err) = (read(Box::new(out)), read(Box::new(err)));
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("patchtrace {args:?} still running after 120 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    feeder.join().unwrap();
    Output {
        status,
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    }
}

/// Run `patchtrace args` with empty standard input.
pub fn run(args: &[&str]) -> Output {
    run_with_input(args, b"")
}

/// Run `patchtrace args`, which must succeed; returns its standard error.
pub fn ok(args: &[&str]) -> String {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "patchtrace {args:?} failed: {err}");
    err
}

/// Run `patchtrace args`, which must fail with status 1 and `message` in
/// its standard error.
pub fn refused(args: &[&str], message: &str) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(
        err.contains(message),
        "{args:?}: expected {message:?} in: {err}"
    );
    assert!(!err.contains("panicked"), "{args:?}: {err}");
}

/// One channel of an EXR file's first layer, as f32 values row by row.
pub fn exr_channel(path: &Path, name: &str) -> Vec<f32> {
    use exr::prelude::{read, ReadChannels, ReadLayers};
    let img = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .unwrap();
    let c = img
        .layer_data
        .channel_data
        .list
        .iter()
        .find(|c| c.name.to_string() == name)
        .unwrap_or_else(|| panic!("no channel {name} in {}", path.display()));
    c.sample_data.values_as_f32().collect()
}

/// A PNG file's RGB bytes and size.
pub fn png_rgb(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let img = image::load_from_memory(bytes).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    (w, h, img.into_raw())
}
