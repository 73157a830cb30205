//! Criterion benches (manipulator): filled in by its issue.
fn main() {}
