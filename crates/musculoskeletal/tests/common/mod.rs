//! Shared helpers of the OpenSim comparison tests: the repository root and fixture loading.
#![allow(dead_code)]

use serde_json::Value;

/// The repository root (tests read `assets/` from there).
pub const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../");

/// A JSON fixture from `assets/reference/musculoskeletal/`.
pub fn json(name: &str) -> Value {
    let p = format!("{ROOT}assets/reference/musculoskeletal/{name}");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

/// A JSON array of numbers.
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
