//! Criterion benches of `neuro` (filled in with the crate).
#![allow(missing_docs)]

fn main() {}
