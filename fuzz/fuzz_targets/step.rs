//! Fuzz the STEP reader: any bytes must give converted scene data or a
//! located error, never a panic, an unbounded allocation or unbounded time.
#![no_main]
use libfuzzer_sys::fuzz_target;
use patchtrace_converters::step::read_step;

fuzz_target!(|data: &[u8]| {
    let _ = read_step(data, "fuzz.step");
});
