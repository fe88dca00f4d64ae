//! The transistor amplifier (Test Set for IVP Solvers, `transamp.F` rev. 1.3), index 1, in the
//! published form M y' = f(t, y) with a singular constant M, written as F = M y' - f(t, y).
//! Reference at t = 0.2 from the Test Set.

use super::{fill_dense, Setup};
use crate::problem::{DaeProblem, ResidualError, Sparsity, VarKind};

/// Reference solution at t = 0.2 (Test Set for IVP Solvers, transistor amplifier).
pub const REFERENCE: [f64; 8] = [
    -0.5562145012262709e-2,
    0.3006522471903042e1,
    0.2849958788608128e1,
    0.2926422536206241e1,
    0.2704617865010554e1,
    0.2761837778393145e1,
    0.4770927631616772e1,
    0.1236995868091548e1,
];

const UB: f64 = 6.0;
const UF: f64 = 0.026;
const ALPHA: f64 = 0.99;
const BETA: f64 = 1e-6;
const R0: f64 = 1000.0;
const R: f64 = 9000.0;
const C: [f64; 5] = [1e-6, 2e-6, 3e-6, 4e-6, 5e-6];

/// The transistor amplifier (n = 8; every component appears in M y', M has rank 5).
#[derive(Clone, Debug, Default)]
pub struct TransistorAmplifier;

fn ue(t: f64) -> f64 {
    0.1 * (200.0 * std::f64::consts::PI * t).sin()
}

fn check(y: &[f64]) -> Result<(), ResidualError> {
    // As in transamp.F: the exponential is not evaluated for arguments above 300.
    if (y[1] - y[2]) / UF > 300.0 || (y[4] - y[5]) / UF > 300.0 {
        return Err(ResidualError::Recoverable(
            "transistor exponent above 300".into(),
        ));
    }
    Ok(())
}

/// The right-hand side f(t, y).
pub fn rhs(t: f64, y: &[f64], f: &mut [f64]) {
    let g23 = BETA * (((y[1] - y[2]) / UF).exp() - 1.0);
    let g56 = BETA * (((y[4] - y[5]) / UF).exp() - 1.0);
    f[0] = (y[0] - ue(t)) / R0;
    f[1] = y[1] / R + (y[1] - UB) / R + (1.0 - ALPHA) * g23;
    f[2] = y[2] / R - g23;
    f[3] = (y[3] - UB) / R + ALPHA * g23;
    f[4] = y[4] / R + (y[4] - UB) / R + (1.0 - ALPHA) * g56;
    f[5] = y[5] / R - g56;
    f[6] = (y[6] - UB) / R + ALPHA * g56;
    f[7] = y[7] / R;
}

fn mass(yp: &[f64], m: &mut [f64]) {
    m[0] = -C[0] * yp[0] + C[0] * yp[1];
    m[1] = C[0] * yp[0] - C[0] * yp[1];
    m[2] = -C[1] * yp[2];
    m[3] = -C[2] * yp[3] + C[2] * yp[4];
    m[4] = C[2] * yp[3] - C[2] * yp[4];
    m[5] = -C[3] * yp[5];
    m[6] = -C[4] * yp[6] + C[4] * yp[7];
    m[7] = C[4] * yp[6] - C[4] * yp[7];
}

impl DaeProblem for TransistorAmplifier {
    fn size(&self) -> usize {
        8
    }
    fn var_kinds(&self, k: &mut [VarKind]) {
        k.fill(VarKind::Differential);
    }
    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ResidualError> {
        check(y)?;
        let mut f = [0.0; 8];
        rhs(t, y, &mut f);
        mass(yp, r);
        for i in 0..8 {
            r[i] -= f[i];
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
        check(y)?;
        let d23 = BETA / UF * ((y[1] - y[2]) / UF).exp();
        let d56 = BETA / UF * ((y[4] - y[5]) / UF).exp();
        let mut a = [[0.0; 8]; 8];
        // df/dy
        a[0][0] = 1.0 / R0;
        a[1][1] = 2.0 / R + (1.0 - ALPHA) * d23;
        a[1][2] = -(1.0 - ALPHA) * d23;
        a[2][1] = -d23;
        a[2][2] = 1.0 / R + d23;
        a[3][1] = ALPHA * d23;
        a[3][2] = -ALPHA * d23;
        a[3][3] = 1.0 / R;
        a[4][4] = 2.0 / R + (1.0 - ALPHA) * d56;
        a[4][5] = -(1.0 - ALPHA) * d56;
        a[5][4] = -d56;
        a[5][5] = 1.0 / R + d56;
        a[6][4] = ALPHA * d56;
        a[6][5] = -ALPHA * d56;
        a[6][6] = 1.0 / R;
        a[7][7] = 1.0 / R;
        for row in a.iter_mut() {
            for x in row.iter_mut() {
                *x = -*x;
            }
        }
        // + cj M
        let pairs = [(0usize, 0usize), (3, 2), (6, 4)];
        for &(i, c) in &pairs {
            a[i][i] -= cj * C[c];
            a[i][i + 1] += cj * C[c];
            a[i + 1][i] += cj * C[c];
            a[i + 1][i + 1] -= cj * C[c];
        }
        a[2][2] -= cj * C[1];
        a[5][5] -= cj * C[3];
        fill_dense(8, v, &a);
        Ok(())
    }
}

/// Initial values from `transamp.F` (y'(0) partly "determined numerically" there) on [0, 0.2].
pub fn setup() -> Setup<TransistorAmplifier> {
    let y0 = vec![0.0, UB / 2.0, UB / 2.0, UB, UB / 2.0, UB / 2.0, UB, 0.0];
    let yp0 = vec![
        51.338775,
        51.338775,
        -y0[1] / (C[1] * R),
        -24.9757667,
        -24.9757667,
        -y0[4] / (C[3] * R),
        -10.00564453,
        -10.00564453,
    ];
    Setup {
        problem: TransistorAmplifier,
        t0: 0.0,
        t_end: 0.2,
        y0,
        yp0,
        reference: Some(REFERENCE.to_vec()),
    }
}
