//! Criterion benches of `musculoskeletal` (filled in with the crate).
#![allow(missing_docs)]

fn main() {}
