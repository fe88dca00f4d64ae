//! Benchmark and test problems shared by the tests and `t2t-bench` (one definition each).
//!
//! Every module provides a problem type implementing [`crate::DaeProblem`], a `setup` function
//! returning a [`Setup`] (initial values, end time and reference solution where one is known).
//! Sources: the Test Set for IVP Solvers (F. Mazzia, C. Magherini, Univ. of Bari, release 2.4,
//! <https://archimede.uniba.it/~testset/>) for Robertson, HIRES, the transistor amplifier and
//! Akzo Nobel; the scalable heat and Brusselator problems are defined in `docs/solver.md`.

// Reference values are quoted with all published digits.
#![allow(clippy::excessive_precision)]

pub mod akzo_nobel;
pub mod bouncing_ball;
pub mod brusselator1d;
pub mod heat1d;
pub mod hires;
pub mod robertson;
pub mod transistor_amplifier;

/// Initial data, time span and reference solution of a test problem.
#[derive(Clone, Debug)]
pub struct Setup<P> {
    /// The problem.
    pub problem: P,
    /// Initial time.
    pub t0: f64,
    /// Final time.
    pub t_end: f64,
    /// Initial values (consistent).
    pub y0: Vec<f64>,
    /// Initial derivatives (consistent).
    pub yp0: Vec<f64>,
    /// Reference solution at `t_end`, if known in closed form or from the literature.
    pub reference: Option<Vec<f64>>,
}

/// Writes the values of a small dense-pattern Jacobian from a row-major closure `a(i, j)`.
pub(crate) fn fill_dense(n: usize, values: &mut [f64], a: &[[f64; 8]; 8]) {
    for j in 0..n {
        for i in 0..n {
            values[j * n + i] = a[i][j];
        }
    }
}
