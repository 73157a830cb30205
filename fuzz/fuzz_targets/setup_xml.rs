//! The setup and loads `.xml` files: IK setup, AnalyzeTool (SO) setup, ID setup and
//! external loads (the first byte picks the reader).
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use musculoskeletal::ik::InverseKinematicsSetup;
use musculoskeletal::motion::{AnalyzeSetup, ExternalLoads, InverseDynamicsSetup};

fuzz_target!(|data: &[u8]| {
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    // a directory that does not exist, so no referenced file is ever read
    let path = Path::new("/nonexistent-fuzz-dir/setup.xml");
    match first % 4 {
        0 => drop(InverseKinematicsSetup::parse(text, path)),
        1 => drop(AnalyzeSetup::parse(text, path)),
        2 => drop(InverseDynamicsSetup::parse(text, path)),
        _ => drop(ExternalLoads::parse(text, path)),
    }
});
