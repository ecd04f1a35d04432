//! The `flexkin` command line.
fn main() {}
