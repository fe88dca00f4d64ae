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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::DaeProblem;

    /// Compares the analytic dF/dy + cj dF/dy' with central differences at (t, y, yp).
    fn check_jacobian<P: DaeProblem>(p: &mut P, t: f64, y: &[f64], yp: &[f64], name: &str) {
        let n = p.size();
        let pat = p.jacobian_pattern();
        pat.validate().unwrap();
        let cj = 37.0;
        let mut vals = vec![0.0; pat.nnz()];
        p.jacobian(t, y, yp, cj, &mut vals).unwrap();
        let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            let eps = 1e-6 * (1.0 + y[j].abs());
            let (mut y1, mut y2) = (y.to_vec(), y.to_vec());
            y1[j] += eps;
            y2[j] -= eps;
            let (mut p1, mut p2) = (yp.to_vec(), yp.to_vec());
            p1[j] += cj * eps;
            p2[j] -= cj * eps;
            p.residual(t, &y1, &p1, &mut rp).unwrap();
            p.residual(t, &y2, &p2, &mut rm).unwrap();
            for i in 0..n {
                let fd = (rp[i] - rm[i]) / (2.0 * eps);
                let an = pat.position(i, j).map(|k| vals[k]).unwrap_or(0.0);
                let scale = 1.0 + an.abs().max(fd.abs());
                assert!(
                    (fd - an).abs() <= 1e-5 * scale,
                    "{name}: J[{i},{j}] analytic {an} vs finite difference {fd}"
                );
            }
        }
    }

    fn perturbed(y: &[f64]) -> Vec<f64> {
        y.iter()
            .enumerate()
            .map(|(i, v)| v * (1.0 + 0.01 * (i as f64 + 1.0)) + 1e-3)
            .collect()
    }

    #[test]
    fn analytic_jacobians_match_finite_differences() {
        let mut s = robertson::setup();
        let y = perturbed(&s.y0);
        check_jacobian(&mut s.problem, 0.0, &y, &s.yp0, "robertson");
        let mut s = hires::setup();
        let y = perturbed(&s.y0);
        check_jacobian(&mut s.problem, 0.0, &y, &s.yp0, "hires");
        let mut s = transistor_amplifier::setup();
        let y = perturbed(&s.y0);
        check_jacobian(&mut s.problem, 0.01, &y, &s.yp0, "transistor_amplifier");
        let mut s = akzo_nobel::setup();
        let y = perturbed(&s.y0);
        check_jacobian(&mut s.problem, 0.0, &y, &s.yp0, "akzo_nobel");
        let mut s = heat1d::setup(7);
        let y = perturbed(&s.y0);
        check_jacobian(&mut s.problem, 0.0, &y, &s.yp0, "heat1d");
        let mut s = brusselator1d::setup(6);
        let y = perturbed(&s.y0);
        check_jacobian(&mut s.problem, 0.0, &y, &s.yp0, "brusselator1d");
        let mut s = bouncing_ball::setup();
        let y = perturbed(&s.y0);
        check_jacobian(&mut s.problem, 0.0, &y, &s.yp0, "bouncing_ball");
    }
}
