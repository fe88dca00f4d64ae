//! # t2t: load, compile and simulate RON models
//!
//! The facade that tool builders use: [`load`], [`compile`], [`simulate`], results as columns.
