//! Variable-order, variable-step BDF in fixed-leading-coefficient form (IDA / DASSL family).
//!
//! The structure follows SUNDIALS IDA's `ida.c` (IDAStep, IDASetCoeffs, IDANls, IDATestError,
//! IDAHandleNFlag, IDACompleteStep, IDAGetSolution/IDAGetDky and the root finder IDARootfind),
//! which implements Brenan, Campbell & Petzold, "Numerical Solution of Initial-Value Problems in
//! Differential-Algebraic Equations", SIAM 1996, ch. 5.

use crate::error::SolverError;
use crate::linalg::{LinearSolver, Singular};
use crate::options::{Options, Stats, Tolerance};
use crate::problem::{DaeProblem, Direction, ResidualError, Sparsity, VarKind};

const MXORDP1: usize = 6;
const UROUND: f64 = f64::EPSILON;

/// Why [`Integrator::advance`] or [`Integrator::step`] returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// The requested output time was reached; the solution there is in [`Integrator::solution`].
    Reached(f64),
    /// One or more event indicators crossed zero at this time; see [`Integrator::events`].
    /// The integrator stopped there: change discrete state and call [`Integrator::reinit`], or
    /// simply continue.
    Event(f64),
    /// The stop time was reached.
    StopTime(f64),
    /// One internal step was taken (one-step mode, [`Integrator::step`]).
    Step(f64),
}

/// Which indicator crossed and how, reported at an [`Outcome::Event`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventHit {
    /// Indicator index.
    pub index: usize,
    /// `true` for a rising crossing (negative to non-negative), `false` for falling.
    pub rising: bool,
}

enum NlsFail {
    /// Recoverable: cut the step. `singular` remembers a singular matrix.
    Recoverable {
        singular: Option<Singular>,
    },
    Fatal(SolverError),
}

/// The BDF integrator for one problem. Owns the problem; all work arrays are allocated here.
pub struct Integrator<P: DaeProblem> {
    problem: P,
    n: usize,
    opts: Options,
    kinds: Vec<VarKind>,
    /// 1.0 for components in the local error test, 0.0 otherwise.
    err_mask: Vec<f64>,
    use_mask: bool,
    rtol: Vec<f64>,
    atol: Vec<f64>,
    /// (rtol, atol) when both are scalars (saves two memory streams per step).
    scalar_tol: Option<(f64, f64)>,
    ewt: Vec<f64>,
    // BDF history.
    phi: Vec<Vec<f64>>,
    psi: [f64; MXORDP1],
    alpha: [f64; MXORDP1],
    beta: [f64; MXORDP1],
    sigma: [f64; MXORDP1],
    gamma: [f64; MXORDP1],
    kk: usize,
    kused: usize,
    knew: usize,
    phase: u8,
    ns: usize,
    nst: usize,
    hh: f64,
    hused: f64,
    cj: f64,
    cjold: f64,
    cjlast: f64,
    cjratio: f64,
    ss: f64,
    oldnrm: f64,
    err_k: f64,
    err_km1: f64,
    tn: f64,
    hmax_inv: f64,
    tstop: Option<f64>,
    started: bool,
    force_setup: bool,
    // Vectors.
    yy: Vec<f64>,
    yp: Vec<f64>,
    yy_pred: Vec<f64>,
    yp_pred: Vec<f64>,
    ee: Vec<f64>,
    delta: Vec<f64>,
    // Linear algebra.
    pattern: Sparsity,
    jac: Vec<f64>,
    lin: LinearSolver,
    // Output.
    t_out: f64,
    y_out: Vec<f64>,
    yp_out: Vec<f64>,
    // Events.
    nrt: usize,
    dirs: Vec<Direction>,
    gactive: Vec<bool>,
    glo: Vec<f64>,
    ghi: Vec<f64>,
    gmid: Vec<f64>,
    tlo: f64,
    hits: Vec<EventHit>,
    y_tmp: Vec<f64>,
    yp_tmp: Vec<f64>,
    stats: Stats,
}

fn fail_residual(t: f64, e: ResidualError) -> SolverError {
    let message = match e {
        ResidualError::Recoverable(m) => {
            format!("recoverable failure that could not be recovered: {m}")
        }
        ResidualError::Unrecoverable(m) => m,
    };
    SolverError::ResidualFailure { t, message }
}

impl<P: DaeProblem> Integrator<P> {
    /// Creates an integrator at `t0` with initial values `y0`, `yp0` (lengths `n`).
    ///
    /// The values need not be consistent if [`Integrator::calc_ic`] is called next.
    pub fn new(
        problem: P,
        t0: f64,
        y0: &[f64],
        yp0: &[f64],
        opts: Options,
    ) -> Result<Self, SolverError> {
        let n = problem.size();
        if n == 0 {
            return Err(SolverError::InvalidInput("problem has no unknowns".into()));
        }
        if y0.len() != n || yp0.len() != n {
            return Err(SolverError::InvalidInput(format!(
                "y0 has length {}, yp0 has length {}, problem size is {n}",
                y0.len(),
                yp0.len()
            )));
        }
        if !t0.is_finite() || y0.iter().chain(yp0).any(|v| !v.is_finite()) {
            return Err(SolverError::InvalidInput(
                "non-finite initial time or values".into(),
            ));
        }
        if !(1..=5).contains(&opts.max_order) {
            return Err(SolverError::InvalidInput(format!(
                "max_order = {} must be in 1..=5",
                opts.max_order
            )));
        }
        if opts.max_step.is_nan() || opts.max_step <= 0.0 {
            return Err(SolverError::InvalidInput("max_step must be > 0".into()));
        }
        if let Some(h) = opts.init_step {
            if !(h > 0.0 && h.is_finite()) {
                return Err(SolverError::InvalidInput(
                    "init_step must be finite and > 0".into(),
                ));
            }
        }
        let rtol = opts
            .rtol
            .expand(n, "rtol")
            .map_err(SolverError::InvalidInput)?;
        let atol = opts
            .atol
            .expand(n, "atol")
            .map_err(SolverError::InvalidInput)?;
        if let Some(i) = (0..n).find(|&i| rtol[i] == 0.0 && atol[i] == 0.0) {
            return Err(SolverError::InvalidInput(format!(
                "rtol and atol are both zero for component {i}"
            )));
        }
        let mut kinds = vec![VarKind::Differential; n];
        problem.var_kinds(&mut kinds);
        let pattern = problem.jacobian_pattern();
        if pattern.n != n {
            return Err(SolverError::InvalidPattern(format!(
                "pattern dimension {} differs from problem size {n}",
                pattern.n
            )));
        }
        pattern.validate().map_err(SolverError::InvalidPattern)?;
        crate::linalg::check_kind(n, opts.linear_solver)?;
        let lin =
            LinearSolver::new(&pattern, opts.linear_solver).map_err(SolverError::InvalidPattern)?;
        let use_mask = opts.suppress_alg && kinds.contains(&VarKind::Algebraic);
        let err_mask = kinds
            .iter()
            .map(|k| {
                if opts.suppress_alg && *k == VarKind::Algebraic {
                    0.0
                } else {
                    1.0
                }
            })
            .collect();
        let nrt = problem.num_events();
        let mut dirs = vec![Direction::Both; nrt];
        problem.event_directions(&mut dirs);
        let nnz = pattern.nnz();
        let mut s = Integrator {
            problem,
            n,
            kinds,
            err_mask,
            use_mask,
            scalar_tol: match (&opts.rtol, &opts.atol) {
                (Tolerance::Scalar(r), Tolerance::Scalar(a)) => Some((*r, *a)),
                _ => None,
            },
            rtol,
            atol,
            ewt: vec![0.0; n],
            phi: vec![vec![0.0; n]; MXORDP1],
            psi: [0.0; MXORDP1],
            alpha: [0.0; MXORDP1],
            beta: [0.0; MXORDP1],
            sigma: [0.0; MXORDP1],
            gamma: [0.0; MXORDP1],
            kk: 1,
            kused: 0,
            knew: 1,
            phase: 0,
            ns: 0,
            nst: 0,
            hh: 0.0,
            hused: 0.0,
            cj: 0.0,
            cjold: 0.0,
            cjlast: 0.0,
            cjratio: 1.0,
            ss: 20.0,
            oldnrm: 0.0,
            err_k: 0.0,
            err_km1: 0.0,
            tn: t0,
            hmax_inv: if opts.max_step.is_finite() {
                1.0 / opts.max_step
            } else {
                0.0
            },
            tstop: opts.tstop,
            started: false,
            force_setup: true,
            yy: y0.to_vec(),
            yp: yp0.to_vec(),
            yy_pred: vec![0.0; n],
            yp_pred: vec![0.0; n],
            ee: vec![0.0; n],
            delta: vec![0.0; n],
            pattern,
            jac: vec![0.0; nnz],
            lin,
            t_out: t0,
            y_out: y0.to_vec(),
            yp_out: yp0.to_vec(),
            nrt,
            dirs,
            gactive: vec![true; nrt],
            glo: vec![0.0; nrt],
            ghi: vec![0.0; nrt],
            gmid: vec![0.0; nrt],
            tlo: t0,
            hits: Vec::with_capacity(nrt),
            y_tmp: vec![0.0; n],
            yp_tmp: vec![0.0; n],
            stats: Stats::default(),
            opts,
        };
        s.reset_history();
        Ok(s)
    }

    fn reset_history(&mut self) {
        self.phi[0].copy_from_slice(&self.yy);
        self.phi[1].copy_from_slice(&self.yp);
        self.kk = 1;
        self.kused = 0;
        self.knew = 1;
        self.phase = 0;
        self.ns = 0;
        self.nst = 0;
        self.hused = 0.0;
        self.started = false;
        self.force_setup = true;
        self.ss = 20.0;
        self.t_out = self.tn;
        self.y_out.copy_from_slice(&self.yy);
        self.yp_out.copy_from_slice(&self.yp);
    }

    /// Restarts at `t` from new values (after an event changed discrete state or states were
    /// re-initialized): history is discarded and the next step is taken at order 1 with a
    /// freshly estimated step size. Statistics are kept.
    pub fn reinit(&mut self, t: f64, y: &[f64], yp: &[f64]) -> Result<(), SolverError> {
        if y.len() != self.n || yp.len() != self.n {
            return Err(SolverError::InvalidInput(format!(
                "reinit: y has length {}, yp has length {}, expected {}",
                y.len(),
                yp.len(),
                self.n
            )));
        }
        if !t.is_finite() || y.iter().chain(yp).any(|v| !v.is_finite()) {
            return Err(SolverError::InvalidInput(
                "reinit: non-finite values".into(),
            ));
        }
        self.tn = t;
        self.yy.copy_from_slice(y);
        self.yp.copy_from_slice(yp);
        self.reset_history();
        self.stats.reinits += 1;
        Ok(())
    }

    /// The problem (e.g. to change its discrete state before [`Integrator::reinit`]).
    pub fn problem_mut(&mut self) -> &mut P {
        &mut self.problem
    }

    /// The problem.
    pub fn problem(&self) -> &P {
        &self.problem
    }

    /// Consumes the integrator and returns the problem.
    pub fn into_problem(self) -> P {
        self.problem
    }

    /// The options the integrator was created with (`tstop` may since have changed, see
    /// [`Integrator::set_tstop`]).
    pub fn options(&self) -> &Options {
        &self.opts
    }

    /// Statistics so far.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// Internal time reached by the integrator (end of the last accepted step).
    pub fn current_time(&self) -> f64 {
        self.tn
    }

    /// Internal solution (y, y') at [`Integrator::current_time`].
    pub fn current_state(&self) -> (&[f64], &[f64]) {
        (&self.yy, &self.yp)
    }

    /// The solution (t, y, y') at the time of the last return of `advance`/`step`
    /// (the output time, event time or stop time).
    pub fn solution(&self) -> (f64, &[f64], &[f64]) {
        (self.t_out, &self.y_out, &self.yp_out)
    }

    /// Indicators that crossed zero at the last [`Outcome::Event`].
    pub fn events(&self) -> &[EventHit] {
        &self.hits
    }

    /// Step size of the last accepted step (0 before the first step).
    pub fn last_step(&self) -> f64 {
        self.hused
    }

    /// Order of the last accepted step (0 before the first step).
    pub fn last_order(&self) -> usize {
        self.kused
    }

    /// Sets or clears the stop time.
    pub fn set_tstop(&mut self, tstop: Option<f64>) {
        self.tstop = tstop;
    }

    /// Whether the dense linear solver is used.
    pub fn uses_dense_solver(&self) -> bool {
        self.lin.is_dense()
    }

    // ------------------------------------------------------------------------------------------
    // Norms and weights.

    fn set_ewt(&mut self) {
        for i in 0..self.n {
            self.ewt[i] = 1.0 / (self.rtol[i] * self.phi[0][i].abs() + self.atol[i]);
        }
    }

    fn wrms(&self, v: &[f64]) -> f64 {
        let mut s = 0.0;
        for (x, w) in v.iter().zip(&self.ewt) {
            let p = x * w;
            s += p * p;
        }
        (s / self.n as f64).sqrt()
    }

    /// WRMS norm restricted to error-tested components (divided by the full n, as IDA does).
    fn wrms_err(&self, v: &[f64]) -> f64 {
        if !self.use_mask {
            return self.wrms(v);
        }
        let mut s = 0.0;
        for i in 0..self.n {
            let p = v[i] * self.ewt[i] * self.err_mask[i];
            s += p * p;
        }
        (s / self.n as f64).sqrt()
    }

    fn worst_component(&self, v: &[f64], masked: bool) -> usize {
        let mut best = 0;
        let mut bv = -1.0;
        for i in 0..self.n {
            let m = if masked { self.err_mask[i] } else { 1.0 };
            let x = (v[i] * self.ewt[i] * m).abs();
            if x > bv {
                bv = x;
                best = i;
            }
        }
        best
    }

    // ------------------------------------------------------------------------------------------
    // Start-up.

    fn initialize(&mut self, tout: f64) -> Result<(), SolverError> {
        let tdist = (tout - self.tn).abs();
        let troundoff = 2.0 * UROUND * (self.tn.abs() + tout.abs());
        if tout <= self.tn || tdist < troundoff {
            return Err(SolverError::InvalidInput(format!(
                "tout = {tout} must be after the current time {} (forward integration only)",
                self.tn
            )));
        }
        self.phi[0].copy_from_slice(&self.yy);
        self.phi[1].copy_from_slice(&self.yp);
        self.set_ewt();
        let mut hh = match self.opts.init_step {
            Some(h) => h,
            None => {
                let mut h = 0.001 * tdist;
                let ypnorm = self.wrms_err(&self.phi[1]);
                if ypnorm > 0.5 / h {
                    h = 0.5 / ypnorm;
                }
                h
            }
        };
        let rh = hh * self.hmax_inv;
        if rh > 1.0 {
            hh /= rh;
        }
        if let Some(ts) = self.tstop {
            if ts <= self.tn {
                return Err(SolverError::InvalidInput(format!(
                    "tstop = {ts} is not after the current time {}",
                    self.tn
                )));
            }
            if self.tn + hh > ts {
                hh = (ts - self.tn) * (1.0 - 4.0 * UROUND);
            }
        }
        self.hh = hh;
        for v in self.phi[1].iter_mut() {
            *v *= hh;
        }
        self.kk = 1;
        self.kused = 0;
        self.hused = 0.0;
        self.psi[0] = hh;
        self.cj = 1.0 / hh;
        self.cjold = self.cj;
        self.phase = 0;
        self.ns = 0;
        self.nst = 0;
        self.started = true;
        self.force_setup = true;
        self.root_init()?;
        Ok(())
    }

    // ------------------------------------------------------------------------------------------
    // Public driving functions.

    /// Integrates until `tout` (or an event or the stop time) and stores the interpolated solution
    /// at the returned time (see [`Integrator::solution`]).
    pub fn advance(&mut self, tout: f64) -> Result<Outcome, SolverError> {
        self.drive(tout, false)
    }

    /// Takes one internal step toward `tout` (one-step mode) and returns [`Outcome::Step`] with the
    /// new internal time, or an event/stop-time outcome if one occurs first within the step.
    pub fn step(&mut self, tout: f64) -> Result<Outcome, SolverError> {
        self.drive(tout, true)
    }

    fn drive(&mut self, tout: f64, one_step: bool) -> Result<Outcome, SolverError> {
        if !tout.is_finite() {
            return Err(SolverError::InvalidInput(format!(
                "tout = {tout} is not finite"
            )));
        }
        if !self.started {
            // Output requested at the (re)start time itself, e.g. an event on an output time.
            let troundoff = 2.0 * UROUND * (self.tn.abs() + tout.abs());
            if (tout - self.tn).abs() <= troundoff {
                self.output_at(self.tn);
                self.t_out = tout;
                return Ok(Outcome::Reached(tout));
            }
            self.initialize(tout)?;
        } else {
            // Pending work inside the last step: roots between the last return and min(tn, tout).
            if self.nrt > 0 && self.tlo < self.tn {
                let thi = if one_step { self.tn } else { self.tn.min(tout) };
                if thi > self.tlo && self.root_check(thi)? {
                    return Ok(Outcome::Event(self.t_out));
                }
            }
            if !one_step && tout <= self.tn {
                if tout
                    < self.tn - self.hused * (1.0 + 100.0 * UROUND) - 100.0 * UROUND * self.tn.abs()
                {
                    return Err(SolverError::BadOutputTime {
                        tout,
                        tlo: self.tn - self.hused,
                        thi: self.tn,
                    });
                }
                self.output_at(tout);
                return Ok(Outcome::Reached(tout));
            }
            if let Some(ts) = self.tstop {
                if (self.tn - ts).abs() <= 100.0 * UROUND * (self.tn.abs() + self.hh.abs()) {
                    self.tstop = None;
                    self.output_at(ts);
                    return Ok(Outcome::StopTime(ts));
                }
            }
        }
        let mut nsteps = 0usize;
        loop {
            if nsteps >= self.opts.max_steps {
                self.output_at(self.tn);
                return Err(SolverError::TooManySteps {
                    t: self.tn,
                    max_steps: self.opts.max_steps,
                });
            }
            if let Some(ts) = self.tstop {
                if self.tn + self.hh > ts {
                    self.hh = (ts - self.tn) * (1.0 - 4.0 * UROUND);
                }
            }
            self.take_step()?;
            nsteps += 1;
            if self.nrt > 0 {
                let thi = if one_step || self.tn <= tout {
                    self.tn
                } else {
                    tout
                };
                if self.root_check(thi)? {
                    return Ok(Outcome::Event(self.t_out));
                }
            }
            if let Some(ts) = self.tstop {
                if (self.tn - ts).abs() <= 100.0 * UROUND * (self.tn.abs() + self.hused.abs())
                    && (one_step || ts <= tout)
                {
                    self.tstop = None;
                    self.output_at(ts);
                    return Ok(Outcome::StopTime(ts));
                }
            }
            if one_step {
                self.output_at(self.tn);
                return Ok(Outcome::Step(self.tn));
            }
            if self.tn >= tout {
                self.output_at(tout);
                return Ok(Outcome::Reached(tout));
            }
        }
    }

    fn output_at(&mut self, t: f64) {
        self.t_out = t;
        if t == self.tn {
            self.y_out.copy_from_slice(&self.yy);
            self.yp_out.copy_from_slice(&self.yp);
        } else {
            interpolate(
                &self.phi,
                &self.psi,
                self.kused,
                self.tn,
                t,
                &mut self.y_out,
                &mut self.yp_out,
            );
        }
    }

    /// Evaluates the interpolating polynomial of the last step at `t` (y and y'), like
    /// IDAGetSolution. `t` should lie within the last step `[tn - h, tn]`.
    pub fn interpolate(&self, t: f64, y: &mut [f64], yp: &mut [f64]) -> Result<(), SolverError> {
        if y.len() != self.n || yp.len() != self.n {
            return Err(SolverError::InvalidInput(
                "interpolate: wrong output length".into(),
            ));
        }
        self.check_dense_time(t)?;
        if !self.started || self.nst == 0 {
            y.copy_from_slice(&self.yy);
            yp.copy_from_slice(&self.yp);
            return Ok(());
        }
        interpolate(&self.phi, &self.psi, self.kused, self.tn, t, y, yp);
        Ok(())
    }

    fn check_dense_time(&self, t: f64) -> Result<(), SolverError> {
        let tlo = self.tn - self.hused;
        let tol = 100.0 * UROUND * (self.tn.abs() + self.hused.abs());
        if !t.is_finite() || t < tlo - tol || t > self.tn + tol {
            return Err(SolverError::BadOutputTime {
                tout: t,
                tlo,
                thi: self.tn,
            });
        }
        Ok(())
    }

    /// The `k`-th derivative (k <= order of the last step) of the interpolating polynomial at
    /// `t`, like IDAGetDky.
    pub fn dense_derivative(&self, t: f64, k: usize, out: &mut [f64]) -> Result<(), SolverError> {
        if out.len() != self.n {
            return Err(SolverError::InvalidInput(
                "dense_derivative: wrong output length".into(),
            ));
        }
        let kused = self.kused.max(1);
        if k > kused {
            return Err(SolverError::InvalidInput(format!(
                "derivative order {k} exceeds the current order {kused}"
            )));
        }
        self.check_dense_time(t)?;
        if self.nst == 0 {
            match k {
                0 => out.copy_from_slice(&self.yy),
                1 => out.copy_from_slice(&self.yp),
                _ => out.fill(0.0),
            }
            return Ok(());
        }
        let mut cjk = [0.0f64; MXORDP1];
        let mut cjk_1 = [0.0f64; MXORDP1];
        let delt = t - self.tn;
        for i in 0..=k {
            let mut psij_1;
            if i == 0 {
                cjk[i] = 1.0;
                psij_1 = 0.0;
            } else {
                cjk[i] = cjk[i - 1] * i as f64 / self.psi[i - 1];
                psij_1 = self.psi[i - 1];
            }
            for j in i + 1..=kused {
                cjk[j] = (i as f64 * cjk_1[j - 1] + cjk[j - 1] * (delt + psij_1)) / self.psi[j - 1];
                psij_1 = self.psi[j - 1];
            }
            cjk_1[(i + 1)..=kused].copy_from_slice(&cjk[(i + 1)..=kused]);
        }
        out.fill(0.0);
        for j in k..=kused {
            let c = cjk[j];
            for (o, p) in out.iter_mut().zip(&self.phi[j]) {
                *o += c * p;
            }
        }
        Ok(())
    }

    // ------------------------------------------------------------------------------------------
    // One step (IDAStep).

    fn take_step(&mut self) -> Result<(), SolverError> {
        let saved_t = self.tn;
        let mut ncf = 0usize;
        let mut nef = 0usize;
        if self.nst == 0 {
            self.kk = 1;
            self.kused = 0;
            self.hused = 0.0;
            self.psi[0] = self.hh;
            self.cj = 1.0 / self.hh;
            self.phase = 0;
            self.ns = 0;
        }
        loop {
            let ck = self.set_coeffs();
            self.tn = saved_t + self.hh;
            if self.tn == saved_t || self.hh <= 0.0 {
                self.restore(saved_t);
                return Err(SolverError::StepTooSmall {
                    t: saved_t,
                    h: self.hh,
                });
            }
            let nls = self.nonlinear_solve();
            let result = match nls {
                Ok(()) => {
                    if self.test_error(ck) {
                        Ok(())
                    } else {
                        Err(None)
                    }
                }
                Err(NlsFail::Fatal(e)) => {
                    self.restore(saved_t);
                    return Err(e);
                }
                Err(NlsFail::Recoverable { singular }) => Err(Some(singular)),
            };
            match result {
                Ok(()) => break,
                Err(conv) => {
                    self.restore(saved_t);
                    self.phase = 1;
                    self.stats.rejected_steps += 1;
                    match conv {
                        Some(singular) => {
                            ncf += 1;
                            self.stats.convergence_failures += 1;
                            if ncf >= self.opts.max_conv_failures {
                                if let Some(s) = singular {
                                    return Err(SolverError::SingularMatrix {
                                        t: saved_t,
                                        row: s.row,
                                        col: s.col,
                                    });
                                }
                                return Err(SolverError::ConvergenceFailures {
                                    t: saved_t,
                                    h: self.hh,
                                    failures: ncf,
                                    component: self.worst_component(&self.delta, false),
                                });
                            }
                            self.hh *= 0.25;
                        }
                        None => {
                            nef += 1;
                            self.stats.error_test_failures += 1;
                            if nef >= self.opts.max_error_test_failures {
                                return Err(SolverError::ErrorTestFailures {
                                    t: saved_t,
                                    h: self.hh,
                                    failures: nef,
                                    component: self.worst_component(&self.ee, true),
                                });
                            }
                            if nef == 1 {
                                let err_knew = if self.kk == self.knew {
                                    self.err_k
                                } else {
                                    self.err_km1
                                };
                                self.kk = self.knew;
                                let rr = 0.9
                                    * (2.0 * err_knew + 0.0001).powf(-1.0 / (self.kk as f64 + 1.0));
                                self.hh *= rr.clamp(0.25, 0.9);
                            } else if nef == 2 {
                                self.kk = self.knew;
                                self.hh *= 0.25;
                            } else {
                                self.kk = 1;
                                self.hh *= 0.25;
                            }
                        }
                    }
                    if self.hh < 10.0 * UROUND * saved_t.abs().max(self.hh)
                        || self.hh < f64::MIN_POSITIVE * 1e10
                    {
                        return Err(SolverError::StepTooSmall {
                            t: saved_t,
                            h: self.hh,
                        });
                    }
                }
            }
        }
        self.complete_step();
        Ok(())
    }

    fn set_coeffs(&mut self) -> f64 {
        let kk = self.kk;
        if self.hh != self.hused || kk != self.kused {
            self.ns = 0;
        }
        self.ns = (self.ns + 1).min(self.kused + 2);
        if kk + 1 >= self.ns {
            self.beta[0] = 1.0;
            self.alpha[0] = 1.0;
            let mut temp1 = self.hh;
            self.gamma[0] = 0.0;
            self.sigma[0] = 1.0;
            for i in 1..=kk {
                let temp2 = self.psi[i - 1];
                self.psi[i - 1] = temp1;
                self.beta[i] = self.beta[i - 1] * self.psi[i - 1] / temp2;
                temp1 = temp2 + self.hh;
                self.alpha[i] = self.hh / temp1;
                self.sigma[i] = i as f64 * self.sigma[i - 1] * self.alpha[i];
                self.gamma[i] = self.gamma[i - 1] + self.alpha[i - 1] / self.hh;
            }
            self.psi[kk] = temp1;
        }
        let mut alphas = 0.0;
        let mut alpha0 = 0.0;
        for i in 0..kk {
            alphas -= 1.0 / (i as f64 + 1.0);
            alpha0 -= self.alpha[i];
        }
        self.cjlast = self.cj;
        self.cj = -alphas / self.hh;
        let ck = (self.alpha[kk] + alphas - alpha0).abs().max(self.alpha[kk]);
        if self.ns <= kk {
            for i in self.ns..=kk {
                let b = self.beta[i];
                for v in self.phi[i].iter_mut() {
                    *v *= b;
                }
            }
        }
        ck
    }

    fn restore(&mut self, saved_t: f64) {
        self.tn = saved_t;
        for j in 1..=self.kk {
            self.psi[j - 1] = self.psi[j] - self.hh;
        }
        if self.ns <= self.kk {
            for j in self.ns..=self.kk {
                let b = 1.0 / self.beta[j];
                for v in self.phi[j].iter_mut() {
                    *v *= b;
                }
            }
        }
    }

    fn predict(&mut self) {
        let kk = self.kk;
        let phi = &self.phi;
        let gamma = &self.gamma;
        for i in 0..self.n {
            let mut y = phi[0][i];
            let mut yp = 0.0;
            for j in 1..=kk {
                let p = phi[j][i];
                y += p;
                yp += gamma[j] * p;
            }
            self.yy_pred[i] = y;
            self.yp_pred[i] = yp;
        }
    }

    fn setup(&mut self) -> Result<(), NlsFail> {
        self.stats.jacobian_evals += 1;
        let r = self.problem.jacobian(
            self.tn,
            &self.yy_pred,
            &self.yp_pred,
            self.cj,
            &mut self.jac,
        );
        self.force_setup = false;
        self.cjold = self.cj;
        self.cjratio = 1.0;
        self.ss = 20.0;
        match r {
            Ok(()) => {}
            Err(ResidualError::Recoverable(_)) => {
                self.force_setup = true;
                return Err(NlsFail::Recoverable { singular: None });
            }
            Err(e) => return Err(NlsFail::Fatal(fail_residual(self.tn, e))),
        }
        self.stats.factorizations += 1;
        match self.lin.factor(&self.jac) {
            Ok(()) => Ok(()),
            Err(s) => {
                self.force_setup = true;
                Err(NlsFail::Recoverable { singular: Some(s) })
            }
        }
    }

    /// Predictor plus modified Newton corrector (IDANls + SUNNonlinSol_Newton + idaNlsConvTest).
    fn nonlinear_solve(&mut self) -> Result<(), NlsFail> {
        self.predict();
        self.cjratio = self.cj / self.cjold;
        let temp1 = (1.0 - 0.25) / (1.0 + 0.25);
        let mut call_setup = self.force_setup || self.cjratio < temp1 || self.cjratio > 1.0 / temp1;
        if self.cj != self.cjlast {
            self.ss = 100.0;
        }
        let eps_newt = self.opts.newton_coefficient;
        // ida_nls.c: delnrm <= PT0001 * toldel with toldel = PT0001 * epsNewt (IDASolve).
        let toldel = 0.0001 * 0.0001 * eps_newt;
        loop {
            let mut jcur = false;
            if call_setup {
                self.setup()?;
                jcur = true;
            }
            self.ee.fill(0.0);
            self.yy.copy_from_slice(&self.yy_pred);
            self.yp.copy_from_slice(&self.yp_pred);
            let scale = if self.cjratio != 1.0 {
                2.0 / (1.0 + self.cjratio)
            } else {
                1.0
            };
            let mut m = 0usize;
            let failed_recoverable: bool;
            loop {
                self.stats.residual_evals += 1;
                match self
                    .problem
                    .residual(self.tn, &self.yy, &self.yp, &mut self.delta)
                {
                    Ok(()) => {}
                    Err(ResidualError::Recoverable(_)) => {
                        failed_recoverable = true;
                        break;
                    }
                    Err(e) => return Err(NlsFail::Fatal(fail_residual(self.tn, e))),
                }
                self.stats.newton_iters += 1;
                // Solve J x = F; the correction is d = -x (scaled when J is stale), applied in
                // the same pass as the norm.
                self.lin.solve(&mut self.delta);
                let cj = self.cj;
                let mut s = 0.0;
                let mut finite = true;
                for i in 0..self.n {
                    let d = -self.delta[i] * scale;
                    self.delta[i] = d;
                    self.ee[i] += d;
                    self.yy[i] += d;
                    self.yp[i] += cj * d;
                    let p = d * self.ewt[i];
                    s += p * p;
                    finite &= d.is_finite();
                }
                if !finite {
                    // Numerically singular iteration matrix (zero pivot): cut the step.
                    return Err(NlsFail::Recoverable {
                        singular: Some(Singular {
                            row: None,
                            col: None,
                        }),
                    });
                }
                let delnrm = (s / self.n as f64).sqrt();
                if m == 0 {
                    self.oldnrm = delnrm;
                    if delnrm <= toldel {
                        return Ok(());
                    }
                } else {
                    let rate = (delnrm / self.oldnrm).powf(1.0 / m as f64);
                    if rate > 0.9 {
                        failed_recoverable = true;
                        break;
                    }
                    self.ss = rate / (1.0 - rate);
                }
                if self.ss * delnrm <= eps_newt {
                    return Ok(());
                }
                m += 1;
                if m >= self.opts.max_newton_iters {
                    failed_recoverable = true;
                    break;
                }
            }
            debug_assert!(failed_recoverable);
            if !jcur {
                call_setup = true;
                continue;
            }
            return Err(NlsFail::Recoverable { singular: None });
        }
    }

    /// Local error test (IDATestError); also chooses `knew`. Returns true on success.
    fn test_error(&mut self, ck: f64) -> bool {
        let kk = self.kk;
        // One fused pass for the norms at orders k, k-1 and k-2 (same operations as IDA).
        let (mut s0, mut s1, mut s2) = (0.0f64, 0.0f64, 0.0f64);
        {
            let phik = &self.phi[kk];
            let phikm1 = &self.phi[kk - 1];
            for i in 0..self.n {
                let mut w = self.ewt[i];
                if self.use_mask {
                    w *= self.err_mask[i];
                }
                let e = self.ee[i];
                let a = e * w;
                s0 += a * a;
                if kk > 1 {
                    let d1 = phik[i] + e;
                    let b = d1 * w;
                    s1 += b * b;
                    if kk > 2 {
                        let d2 = d1 + phikm1[i];
                        let c = d2 * w;
                        s2 += c * c;
                    }
                }
            }
        }
        let nf = self.n as f64;
        let enorm_k = (s0 / nf).sqrt();
        self.err_k = self.sigma[kk] * enorm_k;
        let terr_k = (kk as f64 + 1.0) * self.err_k;
        self.knew = kk;
        if kk > 1 {
            let enorm_km1 = (s1 / nf).sqrt();
            self.err_km1 = self.sigma[kk - 1] * enorm_km1;
            let terr_km1 = kk as f64 * self.err_km1;
            if kk > 2 {
                let enorm_km2 = (s2 / nf).sqrt();
                let err_km2 = self.sigma[kk - 2] * enorm_km2;
                let terr_km2 = (kk as f64 - 1.0) * err_km2;
                if terr_km1.max(terr_km2) <= terr_k {
                    self.knew = kk - 1;
                }
            } else if terr_km1 <= 0.5 * terr_k {
                self.knew = kk - 1;
            }
        }
        ck * enorm_k <= 1.0
    }

    /// IDACompleteStep: order and step selection, history update.
    fn complete_step(&mut self) {
        self.nst += 1;
        self.stats.steps += 1;
        let kdiff = self.kk as isize - self.kused as isize;
        self.kused = self.kk;
        self.hused = self.hh;
        self.stats.last_order = self.kk;
        let maxord = self.opts.max_order;
        if self.knew + 1 == self.kk || self.kk == maxord {
            self.phase = 1;
        }
        if self.phase == 0 {
            if self.nst > 1 {
                self.kk += 1;
                let mut hnew = 2.0 * self.hh;
                let tmp = hnew * self.hmax_inv;
                if tmp > 1.0 {
                    hnew /= tmp;
                }
                self.hh = hnew;
            }
        } else {
            #[derive(PartialEq)]
            enum Action {
                Lower,
                Maintain,
                Raise,
            }
            let kk = self.kk;
            let mut err_kp1 = 0.0;
            let action = if self.knew + 1 == kk {
                Action::Lower
            } else if kk == maxord || kk + 1 >= self.ns || kdiff == 1 {
                Action::Maintain
            } else {
                for i in 0..self.n {
                    self.delta[i] = self.ee[i] - self.phi[kk + 1][i];
                }
                let enorm = self.wrms_err(&self.delta);
                err_kp1 = enorm / (kk as f64 + 2.0);
                let terr_k = (kk as f64 + 1.0) * self.err_k;
                let terr_kp1 = (kk as f64 + 2.0) * err_kp1;
                if kk == 1 {
                    if terr_kp1 >= 0.5 * terr_k {
                        Action::Maintain
                    } else {
                        Action::Raise
                    }
                } else {
                    let terr_km1 = kk as f64 * self.err_km1;
                    if terr_km1 <= terr_k.min(terr_kp1) {
                        Action::Lower
                    } else if terr_kp1 >= terr_k {
                        Action::Maintain
                    } else {
                        Action::Raise
                    }
                }
            };
            let err_knew = match action {
                Action::Raise => {
                    self.kk += 1;
                    err_kp1
                }
                Action::Lower => {
                    self.kk -= 1;
                    self.err_km1
                }
                Action::Maintain => self.err_k,
            };
            let mut hnew = self.hh;
            let rr = (2.0 * err_knew + 0.0001).powf(-1.0 / (self.kk as f64 + 1.0));
            if rr >= 2.0 {
                hnew = 2.0 * self.hh;
                let tmp = hnew * self.hmax_inv;
                if tmp > 1.0 {
                    hnew /= tmp;
                }
            } else if rr <= 1.0 {
                hnew = self.hh * rr.clamp(0.5, 0.9);
            }
            self.hh = hnew;
        }
        // History update fused with the new error weights (IDA: phi[kused+1] = ee,
        // phi[kused] += ee, phi[j] += phi[j+1] for j = kused-1..0, then ewt from phi[0]).
        let kused = self.kused;
        let save = kused < maxord;
        let phi = &mut self.phi;
        for i in 0..self.n {
            let e = self.ee[i];
            if save {
                phi[kused + 1][i] = e;
            }
            let mut acc = phi[kused][i] + e;
            phi[kused][i] = acc;
            for j in (0..kused).rev() {
                acc += phi[j][i];
                phi[j][i] = acc;
            }
            self.ewt[i] = match self.scalar_tol {
                Some((r, a)) => 1.0 / (r * acc.abs() + a),
                None => 1.0 / (self.rtol[i] * acc.abs() + self.atol[i]),
            };
        }
    }

    // ------------------------------------------------------------------------------------------
    // Root finding (IDARcheck1/3 + IDARootfind, Illinois algorithm).

    fn eval_g(&mut self, t: f64, at_tn: bool, out_hi: bool) -> Result<(), SolverError> {
        self.stats.event_evals += 1;
        let g = if out_hi {
            &mut self.ghi
        } else {
            &mut self.gmid
        };
        let r = if at_tn {
            self.problem.events(t, &self.yy, &self.yp, g)
        } else {
            interpolate(
                &self.phi,
                &self.psi,
                self.kused,
                self.tn,
                t,
                &mut self.y_tmp,
                &mut self.yp_tmp,
            );
            self.problem.events(t, &self.y_tmp, &self.yp_tmp, g)
        };
        r.map_err(|e| fail_residual(t, e))
    }

    fn root_init(&mut self) -> Result<(), SolverError> {
        if self.nrt == 0 {
            return Ok(());
        }
        self.tlo = self.tn;
        self.eval_g(self.tn, true, true)?;
        self.glo.copy_from_slice(&self.ghi);
        for i in 0..self.nrt {
            self.gactive[i] = self.glo[i] != 0.0;
        }
        Ok(())
    }

    fn crossing(&self, i: usize, a: f64, b: f64) -> bool {
        if !self.gactive[i] {
            return false;
        }
        match self.dirs[i] {
            Direction::Rising => a < 0.0 && b >= 0.0,
            Direction::Falling => a > 0.0 && b <= 0.0,
            Direction::Both => (a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0),
        }
    }

    /// Looks for a zero of the active indicators in (tlo, thi]. On success, stores the event time
    /// and state as output and returns true; otherwise advances tlo to thi.
    fn root_check(&mut self, thi: f64) -> Result<bool, SolverError> {
        let at_tn = thi == self.tn;
        self.eval_g(thi, at_tn, true)?;
        // Reactivate indicators that left zero (their departure is not an event).
        for i in 0..self.nrt {
            if !self.gactive[i] && self.ghi[i] != 0.0 {
                self.gactive[i] = true;
                self.glo[i] = self.ghi[i];
            }
        }
        let mut tlo = self.tlo;
        let mut thi = thi;
        let any = (0..self.nrt).any(|i| self.crossing(i, self.glo[i], self.ghi[i]));
        if !any {
            self.tlo = thi;
            self.glo.copy_from_slice(&self.ghi);
            return Ok(false);
        }
        let ttol = (self.tn.abs() + self.hused.abs()) * UROUND * 100.0;
        let pick = |s: &Self, g: &[f64]| -> Option<usize> {
            let mut imax = None;
            let mut maxfrac = -1.0;
            for i in 0..s.nrt {
                if s.crossing(i, s.glo[i], g[i]) {
                    let frac = if g[i] == 0.0 {
                        f64::INFINITY
                    } else {
                        (g[i] / (g[i] - s.glo[i])).abs()
                    };
                    if frac > maxfrac {
                        maxfrac = frac;
                        imax = Some(i);
                    }
                }
            }
            imax
        };
        let mut imax = pick(self, &self.ghi).unwrap_or(0);
        // Only iterate if no indicator is exactly zero at thi.
        let exact_zero =
            (0..self.nrt).any(|i| self.ghi[i] == 0.0 && self.crossing(i, self.glo[i], 0.0));
        if !exact_zero {
            let mut alph = 1.0f64;
            let mut side = 0u8;
            let mut sideprev;
            let mut iters = 0;
            while (thi - tlo).abs() > ttol && iters < 200 {
                iters += 1;
                sideprev = side;
                let gl = self.glo[imax];
                let gh = self.ghi[imax];
                let mut tmid = thi - (thi - tlo) * gh / (gh - alph * gl);
                if !tmid.is_finite() {
                    tmid = 0.5 * (tlo + thi);
                }
                if (tmid - tlo).abs() < 0.5 * ttol {
                    let fracint = (thi - tlo).abs() / ttol;
                    let fracsub = if fracint > 5.0 { 0.1 } else { 0.5 / fracint };
                    tmid = tlo + fracsub * (thi - tlo);
                }
                if (thi - tmid).abs() < 0.5 * ttol {
                    let fracint = (thi - tlo).abs() / ttol;
                    let fracsub = if fracint > 5.0 { 0.1 } else { 0.5 / fracint };
                    tmid = thi - fracsub * (thi - tlo);
                }
                self.eval_g(tmid, false, false)?;
                let left = pick(self, &self.gmid);
                if let Some(i) = left {
                    // Root in (tlo, tmid].
                    thi = tmid;
                    self.ghi.copy_from_slice(&self.gmid);
                    imax = i;
                    side = 1;
                    if self.ghi[i] == 0.0 {
                        break;
                    }
                } else {
                    // Root in (tmid, thi].
                    tlo = tmid;
                    self.glo.copy_from_slice(&self.gmid);
                    side = 2;
                    imax = pick(self, &self.ghi).unwrap_or(imax);
                }
                alph = if side == sideprev {
                    if side == 2 {
                        alph * 2.0
                    } else {
                        alph * 0.5
                    }
                } else {
                    1.0
                };
            }
        }
        // Report the crossings in (tlo, thi].
        self.hits.clear();
        for i in 0..self.nrt {
            if self.crossing(i, self.glo[i], self.ghi[i]) {
                self.hits.push(EventHit {
                    index: i,
                    rising: self.glo[i] < 0.0,
                });
            }
        }
        self.stats.events += 1;
        self.output_at(thi);
        self.tlo = thi;
        self.glo.copy_from_slice(&self.ghi);
        for i in 0..self.nrt {
            if self.glo[i] == 0.0 {
                self.gactive[i] = false;
            }
        }
        Ok(true)
    }

    // ------------------------------------------------------------------------------------------
    // Consistent initial conditions.

    /// Computes consistent initial conditions at the current time for a semi-explicit index-1
    /// system (IDACalcIC with IDA_YA_YDP_INIT): keeps the differential components of `y`, and
    /// solves F = 0 for the algebraic components of `y` and the derivatives of the differential
    /// ones, by damped Newton. Must be called before the first step (or right after `reinit`).
    pub fn calc_ic(&mut self) -> Result<crate::nonlinear::NewtonReport, SolverError> {
        if self.started {
            return Err(SolverError::InvalidInput(
                "calc_ic must be called before the first step or right after reinit".into(),
            ));
        }
        let n = self.n;
        let mut nominal = vec![1.0; n];
        self.problem.nominal(&mut nominal);
        let mut z = vec![0.0; n];
        for i in 0..n {
            z[i] = match self.kinds[i] {
                VarKind::Differential => self.yp[i],
                VarKind::Algebraic => self.yy[i],
            };
        }
        // Step weights: like IDA's ewt for y, and y-like weights scaled by a unit time for y'.
        let mut w = vec![0.0; n];
        for i in 0..n {
            let base = match self.kinds[i] {
                VarKind::Differential => self.yp[i].abs(),
                VarKind::Algebraic => self.yy[i].abs(),
            };
            w[i] = 1.0 / (self.rtol[i] * base.max(nominal[i] * 1e-3) + self.atol[i]);
        }
        let t = self.tn;
        let mut sys = IcSystem {
            problem: &mut self.problem,
            kinds: &self.kinds,
            t,
            y: self.yy.clone(),
            yp: self.yp.clone(),
            jac0: vec![0.0; self.jac.len()],
            pattern: &self.pattern,
            stats: &mut self.stats,
        };
        let report = crate::nonlinear::damped_newton(
            &mut sys,
            &mut z,
            &w,
            &crate::nonlinear::NewtonOptions {
                linear_solver: self.opts.linear_solver,
                ..crate::nonlinear::NewtonOptions::default()
            },
            t,
            &mut self.lin,
            &mut self.jac,
        )?;
        for i in 0..n {
            match self.kinds[i] {
                VarKind::Differential => self.yp[i] = z[i],
                VarKind::Algebraic => self.yy[i] = z[i],
            }
        }
        self.reset_history();
        Ok(report)
    }
}

struct IcSystem<'a, P: DaeProblem> {
    problem: &'a mut P,
    kinds: &'a [VarKind],
    t: f64,
    y: Vec<f64>,
    yp: Vec<f64>,
    jac0: Vec<f64>,
    pattern: &'a Sparsity,
    stats: &'a mut Stats,
}

impl<P: DaeProblem> IcSystem<'_, P> {
    fn load(&mut self, z: &[f64]) {
        for i in 0..z.len() {
            match self.kinds[i] {
                VarKind::Differential => self.yp[i] = z[i],
                VarKind::Algebraic => self.y[i] = z[i],
            }
        }
    }
}

impl<P: DaeProblem> crate::nonlinear::NewtonSystem for IcSystem<'_, P> {
    fn residual(&mut self, z: &[f64], f: &mut [f64]) -> Result<(), ResidualError> {
        self.load(z);
        self.stats.residual_evals += 1;
        self.problem.residual(self.t, &self.y, &self.yp, f)
    }

    fn jacobian(&mut self, z: &[f64], values: &mut [f64]) -> Result<(), ResidualError> {
        self.load(z);
        self.stats.jacobian_evals += 2;
        self.problem
            .jacobian(self.t, &self.y, &self.yp, 0.0, &mut self.jac0)?;
        self.problem
            .jacobian(self.t, &self.y, &self.yp, 1.0, values)?;
        for j in 0..self.pattern.n {
            for k in self.pattern.col_ptr[j]..self.pattern.col_ptr[j + 1] {
                values[k] = match self.kinds[j] {
                    VarKind::Differential => values[k] - self.jac0[k],
                    VarKind::Algebraic => self.jac0[k],
                };
            }
        }
        Ok(())
    }

    fn pattern(&self) -> &Sparsity {
        self.pattern
    }
}

/// IDAGetSolution: y and y' of the interpolating polynomial at `t`.
fn interpolate(
    phi: &[Vec<f64>],
    psi: &[f64; MXORDP1],
    kused: usize,
    tn: f64,
    t: f64,
    y: &mut [f64],
    yp: &mut [f64],
) {
    let delt = t - tn;
    let mut c = 1.0;
    let mut d = 0.0;
    let mut gam = delt / psi[0];
    y.copy_from_slice(&phi[0]);
    yp.fill(0.0);
    let kord = kused.max(1);
    for j in 1..=kord {
        d = d * gam + c / psi[j - 1];
        c *= gam;
        gam = (delt + psi[j - 1]) / psi[j];
        for ((a, b), p) in y.iter_mut().zip(yp.iter_mut()).zip(&phi[j]) {
            *a += c * p;
            *b += d * p;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::Sparsity;

    /// y' = 3 t^2 (y = t^3): once the order reaches 3 the BDF interpolant is exact for cubics.
    struct Cubic;
    impl DaeProblem for Cubic {
        fn size(&self) -> usize {
            1
        }
        fn var_kinds(&self, k: &mut [VarKind]) {
            k[0] = VarKind::Differential;
        }
        fn residual(
            &mut self,
            t: f64,
            _y: &[f64],
            yp: &[f64],
            r: &mut [f64],
        ) -> Result<(), ResidualError> {
            r[0] = yp[0] - 3.0 * t * t;
            Ok(())
        }
        fn jacobian_pattern(&self) -> Sparsity {
            Sparsity::dense(1)
        }
        fn jacobian(
            &mut self,
            _t: f64,
            _y: &[f64],
            _yp: &[f64],
            cj: f64,
            v: &mut [f64],
        ) -> Result<(), ResidualError> {
            v[0] = cj;
            Ok(())
        }
    }

    #[test]
    fn dense_output_and_derivatives_track_the_solution() {
        let mut sim = Integrator::new(
            Cubic,
            0.0,
            &[0.0],
            &[0.0],
            Options::with_tolerances(1e-10, 1e-12),
        )
        .unwrap();
        sim.advance(2.0).unwrap();
        let t = sim.current_time() - 0.3 * sim.last_step();
        let (mut y, mut yp, mut d2) = ([0.0], [0.0], [0.0]);
        sim.interpolate(t, &mut y, &mut yp).unwrap();
        assert!((y[0] - t * t * t).abs() < 1e-7, "{} vs {}", y[0], t * t * t);
        assert!((yp[0] - 3.0 * t * t).abs() < 1e-6);
        if sim.last_order() >= 2 {
            sim.dense_derivative(t, 2, &mut d2).unwrap();
            assert!((d2[0] - 6.0 * t).abs() < 1e-3, "{} vs {}", d2[0], 6.0 * t);
        }
        assert!(sim.dense_derivative(t, 6, &mut d2).is_err());
        assert!(sim.interpolate(-5.0, &mut y, &mut yp).is_err());
    }

    #[test]
    fn max_step_and_max_order_are_respected() {
        let mut o = Options::with_tolerances(1e-6, 1e-8);
        o.max_step = 0.01;
        o.max_order = 2;
        let mut sim = Integrator::new(Cubic, 0.0, &[0.0], &[0.0], o).unwrap();
        loop {
            let r = sim.step(1.0).unwrap();
            assert!(sim.last_step() <= 0.01 * (1.0 + 1e-12));
            assert!(sim.last_order() <= 2);
            if sim.current_time() >= 1.0 || matches!(r, Outcome::Reached(_)) {
                break;
            }
        }
        let bad = Options {
            max_order: 6,
            ..Options::default()
        };
        assert!(matches!(
            Integrator::new(Cubic, 0.0, &[0.0], &[0.0], bad),
            Err(SolverError::InvalidInput(_))
        ));
    }
}
