//! # t2t-solve: numerics for implicit DAEs
//!
//! **Owns:** the variable-order BDF integrator for F(t, y, y') = 0, Newton iterations, sparse and
//! dense linear algebra, event location, consistent initialization and steady-state solves.
//!
//! **Never:** depends on the modeling crates (expressions, components, netlists). A tool builder
//! hands it any implicit DAE through its problem trait, [`DaeProblem`].
//!
//! The integrator follows SUNDIALS IDA (variable-order 1..5, variable-step BDF in
//! fixed-leading-coefficient form, modified Newton with Jacobian reuse, IDA's step and order
//! selection, Illinois root finding on the interpolant). See `docs/solver.md`.
//!
//! ## Example: the simulation loop
//!
//! A ball dropped from 1 m bounces with restitution 0.8; the loop advances to output times,
//! handles events by changing the state and calling [`Integrator::reinit`], and reads statistics.
//!
//! ```
//! use t2t_solve::{Integrator, Options, Outcome, problems::bouncing_ball};
//!
//! let setup = bouncing_ball::setup();
//! let mut opts = Options::with_tolerances(1e-8, 1e-10);
//! opts.max_step = 0.1;
//! let mut sim = Integrator::new(setup.problem, 0.0, &setup.y0, &setup.yp0, opts)?;
//! sim.calc_ic()?; // consistent y' (here already consistent)
//! let mut outputs = Vec::new();
//! let mut bounces = Vec::new();
//! let mut t_next = 0.1;
//! while t_next <= 2.0 + 1e-12 {
//!     match sim.advance(t_next)? {
//!         Outcome::Reached(t) => {
//!             outputs.push((t, sim.solution().1[0]));
//!             t_next += 0.1;
//!         }
//!         Outcome::Event(t) => {
//!             bounces.push(t);
//!             let y = sim.problem().bounce(sim.solution().1);
//!             let yp = sim.problem().derivative(&y);
//!             sim.reinit(t, &y, &yp)?;
//!         }
//!         Outcome::StopTime(_) | Outcome::Step(_) => unreachable!(),
//!     }
//! }
//! let exact = sim.problem().impact_times(1.0, bounces.len());
//! assert!((bounces[0] - exact[0]).abs() < 1e-7);
//! assert!(sim.stats().steps > 0 && outputs.len() == 20);
//! # Ok::<(), t2t_solve::SolverError>(())
//! ```

// Index loops mirror the published algorithms (IDA, BCP) and keep several arrays in lockstep.
#![allow(clippy::needless_range_loop)]

mod error;
mod integrator;
mod linalg;
mod nonlinear;
mod options;
mod problem;
pub mod problems;

pub use error::SolverError;
pub use integrator::{EventHit, Integrator, Outcome};
pub use linalg::LinearSolverKind;
pub use nonlinear::{solve_nonlinear, steady_state, NewtonOptions, NewtonReport, NonlinearSystem};
pub use options::{Options, Stats, Tolerance};
pub use problem::{DaeProblem, Direction, ResidualError, Sparsity, VarKind};
