//! `.trc` marker files.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use musculoskeletal::motion::MarkerData;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = MarkerData::parse(text, Path::new("fuzz.trc"));
    }
});
