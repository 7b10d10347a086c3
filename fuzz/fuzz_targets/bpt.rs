//! Fuzz the patch-file parser: any text must give surfaces or a located
//! error, never a panic, an unbounded allocation or unbounded time.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(surfaces) = patchtrace::scene::parse_bpt(text, "fuzz.bpt") {
            // What parses must also write back.
            let _ = patchtrace::scene::bpt_to_string(&surfaces);
        }
    }
});
