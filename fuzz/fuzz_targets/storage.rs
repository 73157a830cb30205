//! `.mot` / `.sto` storage files (the first byte picks the `.mot` rules), and the writer's
//! round trip: whatever parses must write and read back to the same table.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use musculoskeletal::motion::Storage;

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let is_mot = first & 1 == 1;
    let Ok(s) = Storage::parse(text, Path::new("fuzz.sto"), is_mot) else {
        return;
    };
    let out = s.to_sto_string();
    let back = Storage::parse(&out, Path::new("fuzz-out.sto"), false)
        .unwrap_or_else(|e| panic!("written table does not read back: {e}\n{out}"));
    assert_eq!(back.labels(), s.labels());
    assert_eq!(back.time(), s.time());
    assert_eq!(back.values(), s.values());
});
