//! Damped Newton with backtracking line search, for consistent initial conditions, steady states
//! F(t, y, 0) = 0 and general nonlinear systems G(x) = 0.

use crate::error::SolverError;
use crate::linalg::{LinearSolver, LinearSolverKind};
use crate::problem::{DaeProblem, ResidualError, Sparsity};

/// Options of the damped Newton solver.
#[derive(Clone, Debug)]
pub struct NewtonOptions {
    /// Maximum Newton iterations (default 50).
    pub max_iters: usize,
    /// Relative tolerance of the step test (default 1e-10).
    pub rtol: f64,
    /// Absolute tolerance of the step test, multiplied by each component's nominal value
    /// (default 1e-12).
    pub atol: f64,
    /// Converged when the weighted RMS norm of the Newton step is below this (default 1e-3, i.e.
    /// the update is far below the tolerances).
    pub step_tol: f64,
    /// Converged when every row-scaled residual |F_i| / max_j |J_ij x_nom_j| is below this
    /// (default 1e-13).
    pub residual_tol: f64,
    /// Smallest line-search damping factor before giving up (default 1e-8).
    pub min_damping: f64,
    /// Dense or sparse linear algebra.
    pub linear_solver: LinearSolverKind,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        NewtonOptions {
            max_iters: 50,
            rtol: 1e-10,
            atol: 1e-12,
            step_tol: 1e-3,
            residual_tol: 1e-13,
            min_damping: 1e-8,
            linear_solver: LinearSolverKind::Auto,
        }
    }
}

/// What a successful damped Newton solve did.
#[derive(Clone, Debug, PartialEq)]
pub struct NewtonReport {
    /// Newton iterations (Jacobian factorizations).
    pub iterations: usize,
    /// Residual evaluations, including line-search trials.
    pub residual_evals: usize,
    /// Largest row-scaled residual at the solution.
    pub residual_norm: f64,
}

/// A general nonlinear system G(x) = 0 with an exact sparse Jacobian.
pub trait NonlinearSystem {
    /// Number of unknowns (and equations).
    fn size(&self) -> usize;
    /// Evaluates G(x) into `g`.
    fn residual(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), ResidualError>;
    /// CSC pattern of dG/dx.
    fn jacobian_pattern(&self) -> Sparsity;
    /// Writes dG/dx at `x` in pattern order into `values`.
    fn jacobian(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), ResidualError>;
    /// Nominal magnitudes of the unknowns (default 1).
    fn nominal(&self, nominal: &mut [f64]) {
        nominal.fill(1.0);
    }
}

/// Internal view used by [`damped_newton`].
pub(crate) trait NewtonSystem {
    fn residual(&mut self, z: &[f64], f: &mut [f64]) -> Result<(), ResidualError>;
    fn jacobian(&mut self, z: &[f64], values: &mut [f64]) -> Result<(), ResidualError>;
    fn pattern(&self) -> &Sparsity;
}

fn wrms(v: &[f64], w: &[f64]) -> f64 {
    let n = v.len().max(1) as f64;
    (v.iter().zip(w).map(|(a, b)| (a * b) * (a * b)).sum::<f64>() / n).sqrt()
}

fn scaled_max(f: &[f64], rs: &[f64]) -> (usize, f64) {
    let mut best = (0, 0.0);
    for i in 0..f.len() {
        let v = (f[i] / rs[i]).abs();
        if v > best.1 || v.is_nan() {
            best = (i, v);
        }
    }
    best
}

/// Damped Newton on `sys` from `z`, step weights `w`; `t` is used in error messages only.
pub(crate) fn damped_newton<S: NewtonSystem>(
    sys: &mut S,
    z: &mut [f64],
    w: &[f64],
    opts: &NewtonOptions,
    t: f64,
    lin: &mut LinearSolver,
    jac: &mut [f64],
) -> Result<NewtonReport, SolverError> {
    let n = z.len();
    let mut f = vec![0.0; n];
    let mut ft = vec![0.0; n];
    let mut dx = vec![0.0; n];
    let mut zt = vec![0.0; n];
    let mut rs: Vec<f64> = vec![1.0; n];
    let mut nres = 1usize;
    let fail = |reason: String, it: usize, f: &[f64], rs: &[f64]| {
        let (i, v) = scaled_max(f, rs);
        SolverError::NonlinearSolveFailed {
            reason,
            iterations: it,
            worst_equation: i,
            worst_residual: v * rs[i],
        }
    };
    if let Err(e) = sys.residual(z, &mut f) {
        return Err(SolverError::ResidualFailure {
            t,
            message: format!("residual cannot be evaluated at the initial guess: {e}"),
        });
    }
    if f.iter().any(|v| !v.is_finite()) {
        let i = f.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(SolverError::NonlinearSolveFailed {
            reason: "non-finite residual at the initial guess".into(),
            iterations: 0,
            worst_equation: i,
            worst_residual: f[i],
        });
    }
    for it in 0..opts.max_iters {
        sys.jacobian(z, jac)
            .map_err(|e| SolverError::ResidualFailure {
                t,
                message: format!("Jacobian evaluation failed: {e}"),
            })?;
        if it == 0 {
            let p = sys.pattern();
            rs.fill(0.0);
            for j in 0..p.n {
                for k in p.col_ptr[j]..p.col_ptr[j + 1] {
                    let r = p.row_idx[k];
                    rs[r] = rs[r].max((jac[k] / w[j]).abs());
                }
            }
            for r in rs.iter_mut() {
                if r.is_nan() || *r <= 0.0 || !r.is_finite() {
                    *r = 1.0;
                }
            }
        }
        let (_, fmax) = scaled_max(&f, &rs);
        if fmax <= opts.residual_tol {
            return Ok(NewtonReport {
                iterations: it,
                residual_evals: nres,
                residual_norm: fmax,
            });
        }
        lin.factor(jac).map_err(|s| SolverError::SingularMatrix {
            t,
            row: s.row,
            col: s.col,
        })?;
        for i in 0..n {
            dx[i] = -f[i];
        }
        lin.solve(&mut dx);
        if dx.iter().any(|v| !v.is_finite()) {
            return Err(SolverError::SingularMatrix {
                t,
                row: None,
                col: dx.iter().position(|v| !v.is_finite()),
            });
        }
        let step = wrms(&dx, w);
        let phi0: f64 = f
            .iter()
            .zip(&rs)
            .map(|(a, r)| (a / r) * (a / r))
            .sum::<f64>()
            * 0.5;
        let mut lambda = 1.0f64;
        loop {
            for i in 0..n {
                zt[i] = z[i] + lambda * dx[i];
            }
            nres += 1;
            let ok = sys.residual(&zt, &mut ft).is_ok() && ft.iter().all(|v| v.is_finite());
            if ok {
                let phi1: f64 = ft
                    .iter()
                    .zip(&rs)
                    .map(|(a, r)| (a / r) * (a / r))
                    .sum::<f64>()
                    * 0.5;
                if phi1 <= (1.0 - 2e-4 * lambda) * phi0 || step * lambda <= opts.step_tol {
                    break;
                }
                // Quadratic backtracking, safeguarded to [0.1, 0.5] lambda.
                let denom = 2.0 * (phi1 - phi0 + 2.0 * lambda * phi0);
                let lq = if denom > 0.0 {
                    2.0 * phi0 * lambda * lambda / denom
                } else {
                    0.5 * lambda
                };
                lambda = lq.clamp(0.1 * lambda, 0.5 * lambda);
            } else {
                lambda *= 0.25;
            }
            if lambda < opts.min_damping {
                return Err(fail(
                    "line search failed (no decrease of the residual along the Newton direction)"
                        .into(),
                    it + 1,
                    &f,
                    &rs,
                ));
            }
        }
        z.copy_from_slice(&zt);
        f.copy_from_slice(&ft);
        // A full step below the step tolerance has converged; so has a full Newton step that is
        // already below it when the line search only backtracked because the residual sits at
        // round-off and cannot decrease further.
        if step <= opts.step_tol {
            let (_, fmax) = scaled_max(&f, &rs);
            return Ok(NewtonReport {
                iterations: it + 1,
                residual_evals: nres,
                residual_norm: fmax,
            });
        }
    }
    Err(fail(
        format!("no convergence in {} iterations", opts.max_iters),
        opts.max_iters,
        &f,
        &rs,
    ))
}

struct SteadyAdapter<'a, P: DaeProblem> {
    problem: &'a mut P,
    t: f64,
    zeros: Vec<f64>,
    pattern: Sparsity,
}

impl<P: DaeProblem> NewtonSystem for SteadyAdapter<'_, P> {
    fn residual(&mut self, z: &[f64], f: &mut [f64]) -> Result<(), ResidualError> {
        self.problem.residual(self.t, z, &self.zeros, f)
    }
    fn jacobian(&mut self, z: &[f64], values: &mut [f64]) -> Result<(), ResidualError> {
        self.problem.jacobian(self.t, z, &self.zeros, 0.0, values)
    }
    fn pattern(&self) -> &Sparsity {
        &self.pattern
    }
}

struct GeneralAdapter<'a, S: NonlinearSystem> {
    sys: &'a mut S,
    pattern: Sparsity,
}

impl<S: NonlinearSystem> NewtonSystem for GeneralAdapter<'_, S> {
    fn residual(&mut self, z: &[f64], f: &mut [f64]) -> Result<(), ResidualError> {
        self.sys.residual(z, f)
    }
    fn jacobian(&mut self, z: &[f64], values: &mut [f64]) -> Result<(), ResidualError> {
        self.sys.jacobian(z, values)
    }
    fn pattern(&self) -> &Sparsity {
        &self.pattern
    }
}

fn weights(x: &[f64], nominal: &[f64], opts: &NewtonOptions) -> Vec<f64> {
    x.iter()
        .zip(nominal)
        .map(|(v, nom)| 1.0 / (opts.rtol * v.abs() + opts.atol * nom.abs().max(f64::MIN_POSITIVE)))
        .collect()
}

fn prepare(
    pattern: &Sparsity,
    n: usize,
    opts: &NewtonOptions,
) -> Result<LinearSolver, SolverError> {
    if pattern.n != n {
        return Err(SolverError::InvalidPattern(format!(
            "pattern dimension {} differs from problem size {n}",
            pattern.n
        )));
    }
    pattern.validate().map_err(SolverError::InvalidPattern)?;
    crate::linalg::check_kind(n, opts.linear_solver)?;
    LinearSolver::new(pattern, opts.linear_solver).map_err(SolverError::InvalidPattern)
}

/// Solves the steady state F(t, y, 0) = 0 for all of `y` (initial guess in `y`, solution on
/// return) by damped Newton scaled by the problem's nominal values.
pub fn steady_state<P: DaeProblem>(
    problem: &mut P,
    t: f64,
    y: &mut [f64],
    opts: &NewtonOptions,
) -> Result<NewtonReport, SolverError> {
    let n = problem.size();
    if y.len() != n {
        return Err(SolverError::InvalidInput(format!(
            "y has length {}, problem size is {n}",
            y.len()
        )));
    }
    let pattern = problem.jacobian_pattern();
    let mut lin = prepare(&pattern, n, opts)?;
    let mut nominal = vec![1.0; n];
    problem.nominal(&mut nominal);
    let w = weights(y, &nominal, opts);
    let mut jac = vec![0.0; pattern.nnz()];
    let mut a = SteadyAdapter {
        problem,
        t,
        zeros: vec![0.0; n],
        pattern,
    };
    let first = damped_newton(&mut a, y, &w, opts, t, &mut lin, &mut jac);
    retry_from_last_iterate(first, y, &nominal, opts, |z, w| {
        damped_newton(&mut a, z, w, opts, t, &mut lin, &mut jac)
    })
}

/// Solves a general nonlinear system G(x) = 0 (initial guess in `x`, solution on return).
pub fn solve_nonlinear<S: NonlinearSystem>(
    sys: &mut S,
    x: &mut [f64],
    opts: &NewtonOptions,
) -> Result<NewtonReport, SolverError> {
    let n = sys.size();
    if x.len() != n {
        return Err(SolverError::InvalidInput(format!(
            "x has length {}, system size is {n}",
            x.len()
        )));
    }
    let pattern = sys.jacobian_pattern();
    let mut lin = prepare(&pattern, n, opts)?;
    let mut nominal = vec![1.0; n];
    sys.nominal(&mut nominal);
    let w = weights(x, &nominal, opts);
    let mut jac = vec![0.0; pattern.nnz()];
    let mut a = GeneralAdapter { sys, pattern };
    let first = damped_newton(&mut a, x, &w, opts, f64::NAN, &mut lin, &mut jac);
    retry_from_last_iterate(first, x, &nominal, opts, |z, w| {
        damped_newton(&mut a, z, w, opts, f64::NAN, &mut lin, &mut jac)
    })
}

/// The step test weighs every unknown by its magnitude at the start of a solve. An unknown that
/// starts far below its final size (a derivative guessed as 0) then gets a weight that turns
/// round-off into corrections the test never accepts, and the iteration stalls although the
/// residual sits at round-off. One restart from where the first attempt stopped, with weights
/// taken there, settles it; a real failure fails twice and reports the second attempt.
fn retry_from_last_iterate(
    first: Result<NewtonReport, SolverError>,
    z: &mut [f64],
    nominal: &[f64],
    opts: &NewtonOptions,
    mut again: impl FnMut(&mut [f64], &[f64]) -> Result<NewtonReport, SolverError>,
) -> Result<NewtonReport, SolverError> {
    match first {
        Err(SolverError::NonlinearSolveFailed { .. }) if z.iter().all(|v| v.is_finite()) => {
            let w = weights(z, nominal, opts);
            again(z, &w)
        }
        other => other,
    }
}
