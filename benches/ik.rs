//! Criterion benches (ik): filled in by its issue.
fn main() {}
