//! Integrator options and statistics.

use crate::linalg::LinearSolverKind;

/// A tolerance: one value for every component or one per component.
#[derive(Clone, Debug, PartialEq)]
pub enum Tolerance {
    /// The same value for all components.
    Scalar(f64),
    /// One value per component (length `n`).
    Vector(Vec<f64>),
}

impl From<f64> for Tolerance {
    fn from(v: f64) -> Self {
        Tolerance::Scalar(v)
    }
}

impl From<Vec<f64>> for Tolerance {
    fn from(v: Vec<f64>) -> Self {
        Tolerance::Vector(v)
    }
}

impl Tolerance {
    /// Expands to a vector of length `n`, or explains why it cannot.
    pub(crate) fn expand(&self, n: usize, what: &str) -> Result<Vec<f64>, String> {
        let v = match self {
            Tolerance::Scalar(s) => vec![*s; n],
            Tolerance::Vector(v) => {
                if v.len() != n {
                    return Err(format!("{what} has length {}, expected {n}", v.len()));
                }
                v.clone()
            }
        };
        if let Some(i) = v.iter().position(|x| !x.is_finite() || *x < 0.0) {
            return Err(format!("{what}[{i}] = {} must be finite and >= 0", v[i]));
        }
        Ok(v)
    }
}

/// Options of the BDF integrator (defaults follow SUNDIALS IDA).
#[derive(Clone, Debug)]
pub struct Options {
    /// Relative tolerance (default 1e-6).
    pub rtol: Tolerance,
    /// Absolute tolerance (default 1e-8).
    pub atol: Tolerance,
    /// Largest allowed step size (default unbounded).
    pub max_step: f64,
    /// Initial step size; `None` estimates it as IDA does.
    pub init_step: Option<f64>,
    /// Stop time: the integrator never steps past it (returns [`crate::Outcome::StopTime`]).
    pub tstop: Option<f64>,
    /// Maximum BDF order, 1..=5 (default 5).
    pub max_order: usize,
    /// Exclude algebraic components from the local error test (IDA's suppressalg; default false).
    pub suppress_alg: bool,
    /// Dense or sparse linear algebra (default automatic: dense for n <= 32).
    pub linear_solver: LinearSolverKind,
    /// Maximum number of steps in one `advance` call (default 100000).
    pub max_steps: usize,
    /// Maximum Newton iterations per step attempt (default 4).
    pub max_newton_iters: usize,
    /// Maximum convergence failures in one step (default 10).
    pub max_conv_failures: usize,
    /// Maximum error-test failures in one step (default 10).
    pub max_error_test_failures: usize,
    /// Newton convergence coefficient (IDA's epcon, default 0.33).
    pub newton_coefficient: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            rtol: Tolerance::Scalar(1e-6),
            atol: Tolerance::Scalar(1e-8),
            max_step: f64::INFINITY,
            init_step: None,
            tstop: None,
            max_order: 5,
            suppress_alg: false,
            linear_solver: LinearSolverKind::Auto,
            max_steps: 100_000,
            max_newton_iters: 4,
            max_conv_failures: 10,
            max_error_test_failures: 10,
            newton_coefficient: 0.33,
        }
    }
}

impl Options {
    /// Options with scalar tolerances `rtol`, `atol` and defaults otherwise.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Options {
            rtol: Tolerance::Scalar(rtol),
            atol: Tolerance::Scalar(atol),
            ..Options::default()
        }
    }
}

/// Counters accumulated over the life of an integrator (including across `reinit`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Residual evaluations (integrator Newton iterations and `calc_ic`; event-function calls
    /// are counted in `event_evals`).
    pub residual_evals: usize,
    /// Jacobian evaluations (`calc_ic` uses two per Newton iteration: cj = 0 and cj = 1).
    pub jacobian_evals: usize,
    /// Numeric LU factorizations.
    pub factorizations: usize,
    /// Newton iterations (linear solves) in the integrator.
    pub newton_iters: usize,
    /// Step attempts rejected because Newton did not converge.
    pub convergence_failures: usize,
    /// Step attempts rejected by the local error test.
    pub error_test_failures: usize,
    /// Rejected step attempts (convergence plus error-test failures).
    pub rejected_steps: usize,
    /// Event-indicator evaluations.
    pub event_evals: usize,
    /// Events reported.
    pub events: usize,
    /// Order used on the last step.
    pub last_order: usize,
    /// Number of `reinit` calls.
    pub reinits: usize,
}
