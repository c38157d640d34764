//! Code the benchmarks and tests share.

pub mod eval;
