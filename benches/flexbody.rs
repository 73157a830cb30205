//! Criterion benches of `flexbody` (filled in with the crate).
#![allow(missing_docs)]

fn main() {}
