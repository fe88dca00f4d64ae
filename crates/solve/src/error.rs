//! Typed errors: every failure says where (time, component) and why.

use thiserror::Error;

/// Errors of the integrator, the initial-condition solver and the steady-state solver.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    /// An input had the wrong length or an invalid value.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// The Jacobian pattern supplied by the problem violates the CSC invariants.
    #[error("invalid Jacobian sparsity pattern: {0}")]
    InvalidPattern(String),
    /// The step size fell below the minimum representable step.
    #[error("step size {h:e} too small at t = {t}")]
    StepTooSmall {
        /// Time at which the step could not be taken.
        t: f64,
        /// Attempted step size.
        h: f64,
    },
    /// The local error test failed too many times in one step.
    #[error(
        "error test failed {failures} times at t = {t} (h = {h:e}); worst component {component}"
    )]
    ErrorTestFailures {
        /// Time at the start of the failing step.
        t: f64,
        /// Last attempted step size.
        h: f64,
        /// Number of consecutive failures.
        failures: usize,
        /// Component with the largest weighted local error in the last attempt.
        component: usize,
    },
    /// Newton iterations failed to converge too many times in one step.
    #[error("Newton iteration failed to converge {failures} times at t = {t} (h = {h:e}); worst component {component}")]
    ConvergenceFailures {
        /// Time at the start of the failing step.
        t: f64,
        /// Last attempted step size.
        h: f64,
        /// Number of consecutive failures.
        failures: usize,
        /// Component with the largest weighted Newton correction in the last attempt.
        component: usize,
    },
    /// The iteration matrix is singular; `row` names an equation and `col` a variable if known.
    #[error("singular iteration matrix at t = {t} (equation {row:?}, variable {col:?})")]
    SingularMatrix {
        /// Time at which the matrix was factorized.
        t: f64,
        /// Equation (row) involved in the singularity, if identified.
        row: Option<usize>,
        /// Variable (column) involved in the singularity, if identified.
        col: Option<usize>,
    },
    /// A problem callback failed unrecoverably, or recoverably where no recovery is possible.
    #[error("residual/Jacobian/event callback failed at t = {t}: {message}")]
    ResidualFailure {
        /// Time of the failing evaluation.
        t: f64,
        /// Message from the problem.
        message: String,
    },
    /// More than `max_steps` steps were needed to reach the requested time.
    #[error("maximum number of steps ({max_steps}) reached at t = {t} before tout")]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// The limit that was hit.
        max_steps: usize,
    },
    /// The requested output time is behind the integrator in a way that cannot be interpolated.
    #[error("requested time {tout} is outside the last step [{tlo}, {thi}]")]
    BadOutputTime {
        /// Requested time.
        tout: f64,
        /// Start of the last step.
        tlo: f64,
        /// End of the last step.
        thi: f64,
    },
    /// A damped Newton solve (initial conditions or steady state) did not converge.
    #[error("nonlinear solve failed after {iterations} iterations: {reason}; worst residual in equation {worst_equation} (|F| = {worst_residual:e})")]
    NonlinearSolveFailed {
        /// Why it failed (line search failure, iteration limit, ...).
        reason: String,
        /// Iterations performed.
        iterations: usize,
        /// Index of the largest scaled residual at the last iterate.
        worst_equation: usize,
        /// Its absolute value.
        worst_residual: f64,
    },
}
