//! The `t2t` command line.
fn main() {}
