//! Robertson's chemical kinetics as a semi-explicit index-1 DAE (SUNDIALS `idaRoberts_dns` form).
//!
//! y1' = -0.04 y1 + 1e4 y2 y3, y2' = 0.04 y1 - 1e4 y2 y3 - 3e7 y2^2, 0 = y1 + y2 + y3 - 1.
//! Reference at t = 1e11 from the Test Set for IVP Solvers (problem ROBER, `robersol`).

use super::Setup;
use crate::problem::{DaeProblem, ResidualError, Sparsity, VarKind};

/// Reference solution at t = 1e11 (Test Set for IVP Solvers, ROBER).
pub const REFERENCE_1E11: [f64; 3] = [
    0.2083340149701255e-07,
    0.8333360770334713e-13,
    0.9999999791665050,
];

/// The Robertson DAE (n = 3, y3 algebraic).
#[derive(Clone, Debug, Default)]
pub struct Robertson;

impl DaeProblem for Robertson {
    fn size(&self) -> usize {
        3
    }
    fn var_kinds(&self, k: &mut [VarKind]) {
        k.copy_from_slice(&[
            VarKind::Differential,
            VarKind::Differential,
            VarKind::Algebraic,
        ]);
    }
    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ResidualError> {
        r[0] = yp[0] + 0.04 * y[0] - 1e4 * y[1] * y[2];
        r[1] = yp[1] - 0.04 * y[0] + 1e4 * y[1] * y[2] + 3e7 * y[1] * y[1];
        r[2] = y[0] + y[1] + y[2] - 1.0;
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        Sparsity::dense(3)
    }
    fn jacobian(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        cj: f64,
        v: &mut [f64],
    ) -> Result<(), ResidualError> {
        // Column-major dense 3x3.
        v[0] = 0.04 + cj;
        v[1] = -0.04;
        v[2] = 1.0;
        v[3] = -1e4 * y[2];
        v[4] = 1e4 * y[2] + 6e7 * y[1] + cj;
        v[5] = 1.0;
        v[6] = -1e4 * y[1];
        v[7] = 1e4 * y[1];
        v[8] = 1.0;
        Ok(())
    }
}

/// Initial values y = (1, 0, 0), y' = (-0.04, 0.04, 0) on [0, 1e11].
pub fn setup() -> Setup<Robertson> {
    Setup {
        problem: Robertson,
        t0: 0.0,
        t_end: 1e11,
        y0: vec![1.0, 0.0, 0.0],
        yp0: vec![-0.04, 0.04, 0.0],
        reference: Some(REFERENCE_1E11.to_vec()),
    }
}
