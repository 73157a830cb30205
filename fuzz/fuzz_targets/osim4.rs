//! `.osim` import (both format generations share the reader; the corpora differ) and the
//! model build: any input gives a model or a typed error, never a panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use musculoskeletal::{Model, PathData, osim};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(desc) = osim::import_str(text, Path::new("fuzz.osim")) else {
        return;
    };
    let Ok(model) = Model::new(desc) else {
        return;
    };
    // the default pose: lengths and moment arms must not panic either
    let q = model.default_coordinates();
    let mut path = PathData::new(&model);
    let _ = model.muscle_lengths(&mut path, &q);
});
