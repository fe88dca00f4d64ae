//! Typed errors for every algorithm in the crate.

use crate::{EqId, VarId};

/// Every failure this crate reports. No function in the crate panics on bad input; it returns one
/// of these instead.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StructureError {
    /// A variable id is outside `0..n_vars`.
    #[error("variable {var} out of range (n_vars = {n_vars})")]
    VarOutOfRange {
        /// Offending id.
        var: VarId,
        /// Number of variables.
        n_vars: usize,
    },
    /// An equation id is outside `0..n_eqs`.
    #[error("equation {eq} out of range (n_eqs = {n_eqs})")]
    EqOutOfRange {
        /// Offending id.
        eq: EqId,
        /// Number of equations.
        n_eqs: usize,
    },
    /// An input slice has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    LengthMismatch {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// More ids or entries than fit in `u32`.
    #[error("{what} too large: {got} (max {max})")]
    TooLarge {
        /// Which quantity.
        what: &'static str,
        /// Requested size.
        got: usize,
        /// Maximum.
        max: usize,
    },
    /// A matching is inconsistent with the incidence (see [`crate::verify`]).
    #[error("invalid matching: {0}")]
    InvalidMatching(String),
    /// An algorithm that needs every equation matched (e.g. BLT) got an unmatched one.
    #[error("equation {0} is not matched")]
    UnmatchedEquation(EqId),
    /// A matching passed as maximum admits an augmenting path.
    #[error("matching is not maximum: augmenting path from {eq} to {var}")]
    NotMaximum {
        /// Start of an augmenting path.
        eq: EqId,
        /// End of an augmenting path.
        var: VarId,
    },
    /// The system (with each variable identified with all its derivatives) has no matching that
    /// covers every equation; Pantelides would not terminate. `eqs`/`vars` is a small offending
    /// over-determined subset (`eqs.len() == vars.len() + 1`).
    #[error("structurally singular system: equations {eqs:?} involve only variables {vars:?}")]
    StructurallySingular {
        /// Offending equations.
        eqs: Vec<EqId>,
        /// The variables (chain representatives) they involve.
        vars: Vec<VarId>,
    },
    /// The derivative links `der_of` do not form simple chains (cycle, or a variable that is the
    /// derivative of two variables, or a self-derivative).
    #[error("invalid derivative chain at variable {0}")]
    InvalidDerivativeChain(VarId),
    /// An equation would be differentiated more often than the configured limit.
    #[error("equation {eq} would be differentiated more than {limit} times")]
    DifferentiationLimit {
        /// Original equation.
        eq: EqId,
        /// Limit.
        limit: u32,
    },
    /// A differentiation callback returned a variable that cannot occur in the derivative of the
    /// equation (only its variables and their derivatives can).
    #[error("differentiated incidence of {eq} contains {var}, which is neither a variable of {eq} nor a derivative of one")]
    InvalidDifferentiatedIncidence {
        /// Equation being differentiated.
        eq: EqId,
        /// Offending variable.
        var: VarId,
    },
    /// No static state selection exists that honours the state priorities.
    #[error("static state selection impossible ({reason}): equations {eqs:?}, candidate derivatives {vars:?}")]
    StateSelection {
        /// Why.
        reason: &'static str,
        /// Equations of the level that could not be covered.
        eqs: Vec<EqId>,
        /// Variables involved.
        vars: Vec<VarId>,
    },
    /// The caller's numeric check rejected the structural choice: dynamic state selection needed.
    #[error("dynamic state selection required: equations {eqs:?}, candidate derivatives {candidates:?}, structural choice {chosen:?}")]
    DynamicStateSelection {
        /// Equations of the level.
        eqs: Vec<EqId>,
        /// Candidate derivative variables.
        candidates: Vec<VarId>,
        /// The structural choice that was rejected.
        chosen: Vec<VarId>,
    },
    /// A block given to tearing is malformed (duplicate or out-of-range ids).
    #[error("invalid block: {0}")]
    InvalidBlock(String),
    /// A verifier found a violated invariant.
    #[error("verification failed: {0}")]
    Verify(String),
}

/// Result alias used throughout the crate.
pub type Result<T, E = StructureError> = std::result::Result<T, E>;
