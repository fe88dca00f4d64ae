//! # t2t-expr: the equation core
//!
//! **Owns:** the hash-consed expression DAG ([`Arena`], [`ExprId`]), symbols ([`SymId`]) that the
//! compiler later gives meaning (unknown, derivative, parameter), constant folding, symbolic partial
//! and total time derivatives, externally defined functions with their own partial derivatives
//! ([`ExternalFunction`]; media, correlations and lookup tables plug in here), the text syntax of
//! equations and parameter expressions ([`parse`]), and compilation of expressions to a flat
//! instruction [`Program`] that evaluates without tree walking or allocation per call.
//!
//! **Never:** knows about components, ports, netlists, files or solvers. It has no notion of which
//! symbol is a state; callers pass that in (a derivative map for total derivatives, a slot map for
//! programs).
//!
//! **Entry points:** [`Arena`] to build expressions, [`Arena::diff`] / [`Arena::time_derivative`],
//! [`parse::parse_expr`] / [`parse::parse_equation`], [`ProgramBuilder`] to compile.

mod external;
pub use external::{max_partial_error, ExternalFunction, FnExternal};
