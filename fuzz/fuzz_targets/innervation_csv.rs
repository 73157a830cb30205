//! The innervation table CSV of the neuromuscular study.
#![no_main]

use apps::neuromuscular::innervation::InnervationTable;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = InnervationTable::parse(text, "fuzz.csv");
    }
});
