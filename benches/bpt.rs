//! Criterion benchmark of the patch-file (`.bpt`) reader: a text of random
//! rational bicubic patches (full-precision numbers, as a writer of f64 data
//! makes them), generated here, parsed from memory by `parse_bpt` and read
//! from a file (written under Cargo's target folder) by `read_bpt`; the
//! throughput is reported in bytes per second.
//!
//! `cargo bench --bench bpt`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use patchtrace::scene::{parse_bpt, read_bpt};
use std::fmt::Write as _;
use std::hint::black_box;

/// `n` random bicubic patches with weights, in the patch-file format.
fn bpt_text(n: usize) -> String {
    // xorshift64: the same text every run.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut s = format!("# {n} random bicubic patches\n{n}\n");
    for _ in 0..n {
        s.push_str("3 3\n");
        for _ in 0..16 {
            let (x, y, z) = (
                200.0 * next() - 100.0,
                200.0 * next() - 100.0,
                200.0 * next() - 100.0,
            );
            let w = 0.5 + 1.5 * next();
            let _ = writeln!(s, "{x} {y} {z} {w}");
        }
    }
    s
}

fn parse(c: &mut Criterion) {
    let text = bpt_text(20_000);
    let mb = text.len() as f64 / 1e6;
    // One timed parse outside criterion, printed as MB/s for the log.
    let t = std::time::Instant::now();
    let surfaces = parse_bpt(&text, "bench.bpt").unwrap();
    let seconds = t.elapsed().as_secs_f64();
    assert_eq!(surfaces.len(), 20_000);
    println!(
        "parse_bpt: {mb:.1} MB in {:.1} ms = {:.0} MB/s (single run)",
        seconds * 1e3,
        mb / seconds
    );
    let mut g = c.benchmark_group("bpt");
    g.throughput(Throughput::Bytes(text.len() as u64));
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(8));
    g.bench_function("parse 20k random bicubic patches", |b| {
        b.iter(|| parse_bpt(black_box(&text), "bench.bpt").unwrap())
    });
    // The same text as a file: reading in blocks, checking UTF-8, and the
    // parse (from the page cache after the first run).
    let file = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("bench-20k.bpt");
    std::fs::write(&file, &text).unwrap();
    g.bench_function("read 20k random bicubic patches", |b| {
        b.iter(|| read_bpt(black_box(&file)).unwrap())
    });
    g.finish();
    let _ = std::fs::remove_file(&file);
}

criterion_group!(benches, parse);
criterion_main!(benches);
