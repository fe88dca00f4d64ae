//! HIRES (Schäfer 1975), an 8-species stiff ODE written implicitly as y' - f(y) = 0.
//! Reference at t = 321.8122 from the Test Set for IVP Solvers (`hiressol`).

use super::{fill_dense, Setup};
use crate::problem::{DaeProblem, ResidualError, Sparsity, VarKind};

/// Reference solution at t = 321.8122 (Test Set for IVP Solvers, HIRES).
pub const REFERENCE: [f64; 8] = [
    0.7371312573325668e-3,
    0.1442485726316185e-3,
    0.5888729740967575e-4,
    0.1175651343283149e-2,
    0.2386356198831331e-2,
    0.6238968252742796e-2,
    0.2849998395185769e-2,
    0.2850001604814231e-2,
];

/// The HIRES problem (n = 8, all differential).
#[derive(Clone, Debug, Default)]
pub struct Hires;

/// The right-hand side f(y).
pub fn rhs(y: &[f64], f: &mut [f64]) {
    f[0] = -1.71 * y[0] + 0.43 * y[1] + 8.32 * y[2] + 0.0007;
    f[1] = 1.71 * y[0] - 8.75 * y[1];
    f[2] = -10.03 * y[2] + 0.43 * y[3] + 0.035 * y[4];
    f[3] = 8.32 * y[1] + 1.71 * y[2] - 1.12 * y[3];
    f[4] = -1.745 * y[4] + 0.43 * y[5] + 0.43 * y[6];
    f[5] = -280.0 * y[5] * y[7] + 0.69 * y[3] + 1.71 * y[4] - 0.43 * y[5] + 0.69 * y[6];
    f[6] = 280.0 * y[5] * y[7] - 1.81 * y[6];
    f[7] = -280.0 * y[5] * y[7] + 1.81 * y[6];
}

impl DaeProblem for Hires {
    fn size(&self) -> usize {
        8
    }
    fn var_kinds(&self, k: &mut [VarKind]) {
        k.fill(VarKind::Differential);
    }
    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ResidualError> {
        rhs(y, r);
        for i in 0..8 {
            r[i] = yp[i] - r[i];
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        Sparsity::dense(8)
    }
    fn jacobian(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        cj: f64,
        v: &mut [f64],
    ) -> Result<(), ResidualError> {
        let mut a = [[0.0; 8]; 8];
        a[0][0] = -1.71;
        a[0][1] = 0.43;
        a[0][2] = 8.32;
        a[1][0] = 1.71;
        a[1][1] = -8.75;
        a[2][2] = -10.03;
        a[2][3] = 0.43;
        a[2][4] = 0.035;
        a[3][1] = 8.32;
        a[3][2] = 1.71;
        a[3][3] = -1.12;
        a[4][4] = -1.745;
        a[4][5] = 0.43;
        a[4][6] = 0.43;
        a[5][3] = 0.69;
        a[5][4] = 1.71;
        a[5][5] = -280.0 * y[7] - 0.43;
        a[5][6] = 0.69;
        a[5][7] = -280.0 * y[5];
        a[6][5] = 280.0 * y[7];
        a[6][6] = -1.81;
        a[6][7] = 280.0 * y[5];
        a[7][5] = -280.0 * y[7];
        a[7][6] = 1.81;
        a[7][7] = -280.0 * y[5];
        for (i, row) in a.iter_mut().enumerate() {
            for x in row.iter_mut() {
                *x = -*x;
            }
            row[i] += cj;
        }
        fill_dense(8, v, &a);
        Ok(())
    }
}

/// y(0) = (1, 0, 0, 0, 0, 0, 0, 0.0057) on [0, 321.8122].
pub fn setup() -> Setup<Hires> {
    let y0 = vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0057];
    let mut yp0 = vec![0.0; 8];
    rhs(&y0, &mut yp0);
    Setup {
        problem: Hires,
        t0: 0.0,
        t_end: 321.8122,
        y0,
        yp0,
        reference: Some(REFERENCE.to_vec()),
    }
}
