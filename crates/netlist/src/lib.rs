//! # t2t-netlist: the RON netlist format
//!
//! **Owns:** the schema of RON model files, loading them (with subsystem files), and diagnostics
//! that point at file:line:col.
//!
//! **Never:** instantiates components or builds equations; it returns a checked syntax tree.
