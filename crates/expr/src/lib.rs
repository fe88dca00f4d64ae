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

mod arena;
mod diff;
mod display;
mod external;
mod function;
pub mod parse;
mod program;
mod scratch;
mod table;

pub use arena::{
    eval_binary, eval_unary, Arena, Binary, ExprId, FuncId, Node, RelOp, SymId, Unary,
};
pub use diff::DiffError;
pub use external::{max_partial_error, ExternalFunction, FnExternal};
pub use function::{ExprFunction, FunctionError};
pub use program::{
    EvalContext, Program, ProgramError, ProgramJacobian, RelationTable, Slot, Workspace,
};
pub use table::{Extrapolation, Table1D, Table2D, TableError};

/// The closest name to `name` among `candidates` by edit distance, if one is close enough to be a
/// plausible typo (distance at most a third of the name's length, and at least 1).
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

/// Levenshtein distance between two strings (by chars).
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}
