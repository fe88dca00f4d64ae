//! `t2t-bench`: benchmarks that run peers side by side and report ratios.
fn main() {}
