//! FEM benchmarks (placeholder; filled in below).
fn main() {}
