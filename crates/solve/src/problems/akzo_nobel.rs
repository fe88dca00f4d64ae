//! Chemical Akzo Nobel (Test Set for IVP Solvers), index-1 DAE with five differential species and
//! one algebraic equation 0 = Ks y1 y4 - y6. Reference at t = 180 from the Test Set.
//! The rates contain sqrt(y2): the residual reports a recoverable error for y2 < 0.

use super::{fill_dense, Setup};
use crate::problem::{DaeProblem, ResidualError, Sparsity, VarKind};

/// Reference solution at t = 180 (Test Set for IVP Solvers, chemical Akzo Nobel).
pub const REFERENCE: [f64; 6] = [
    0.1150794920661702,
    0.1203831471567715e-2,
    0.1611562887407974,
    0.3656156421249283e-3,
    0.1708010885264404e-1,
    0.4873531310307455e-2,
];

const K1: f64 = 18.7;
const K2: f64 = 0.58;
const K3: f64 = 0.09;
const K4: f64 = 0.42;
const KBIG: f64 = 34.4;
const KLA: f64 = 3.3;
const PCO2: f64 = 0.9;
const H: f64 = 737.0;
/// The equilibrium constant Ks of the algebraic equation.
pub const KS: f64 = 115.83;

/// The Akzo Nobel problem (n = 6, y6 algebraic).
#[derive(Clone, Debug, Default)]
pub struct AkzoNobel;

/// The right-hand side (f1..f5 and the algebraic f6 = Ks y1 y4 - y6).
pub fn rhs(y: &[f64], f: &mut [f64]) -> Result<(), ResidualError> {
    if y[1].is_nan() || y[1] < 0.0 {
        return Err(ResidualError::Recoverable(format!(
            "sqrt of negative y2 = {}",
            y[1]
        )));
    }
    let s = y[1].sqrt();
    let r1 = K1 * y[0].powi(4) * s;
    let r2 = K2 * y[2] * y[3];
    let r3 = K2 / KBIG * y[0] * y[4];
    let r4 = K3 * y[0] * y[3] * y[3];
    let r5 = K4 * y[5] * y[5] * s;
    let fin = KLA * (PCO2 / H - y[1]);
    f[0] = -2.0 * r1 + r2 - r3 - r4;
    f[1] = -0.5 * r1 - r4 - 0.5 * r5 + fin;
    f[2] = r1 - r2 + r3;
    f[3] = -r2 + r3 - 2.0 * r4;
    f[4] = r2 - r3 + r5;
    f[5] = KS * y[0] * y[3] - y[5];
    Ok(())
}

impl DaeProblem for AkzoNobel {
    fn size(&self) -> usize {
        6
    }
    fn var_kinds(&self, k: &mut [VarKind]) {
        k.fill(VarKind::Differential);
        k[5] = VarKind::Algebraic;
    }
    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ResidualError> {
        rhs(y, r)?;
        for i in 0..5 {
            r[i] = yp[i] - r[i];
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        Sparsity::dense(6)
    }
    fn jacobian(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        cj: f64,
        v: &mut [f64],
    ) -> Result<(), ResidualError> {
        if y[1].is_nan() || y[1] <= 0.0 {
            return Err(ResidualError::Recoverable(format!(
                "Jacobian needs y2 > 0, got {}",
                y[1]
            )));
        }
        let s = y[1].sqrt();
        // Rate derivatives d r_k / d y_j.
        let dr1 = [
            4.0 * K1 * y[0].powi(3) * s,
            0.5 * K1 * y[0].powi(4) / s,
            0.0,
            0.0,
            0.0,
            0.0,
        ];
        let dr2 = [0.0, 0.0, K2 * y[3], K2 * y[2], 0.0, 0.0];
        let dr3 = [K2 / KBIG * y[4], 0.0, 0.0, 0.0, K2 / KBIG * y[0], 0.0];
        let dr4 = [K3 * y[3] * y[3], 0.0, 0.0, 2.0 * K3 * y[0] * y[3], 0.0, 0.0];
        let dr5 = [
            0.0,
            0.5 * K4 * y[5] * y[5] / s,
            0.0,
            0.0,
            0.0,
            2.0 * K4 * y[5] * s,
        ];
        let mut a = [[0.0; 8]; 8];
        for j in 0..6 {
            let df = [
                -2.0 * dr1[j] + dr2[j] - dr3[j] - dr4[j],
                -0.5 * dr1[j] - dr4[j] - 0.5 * dr5[j] + if j == 1 { -KLA } else { 0.0 },
                dr1[j] - dr2[j] + dr3[j],
                -dr2[j] + dr3[j] - 2.0 * dr4[j],
                dr2[j] - dr3[j] + dr5[j],
            ];
            for i in 0..5 {
                a[i][j] = -df[i];
            }
        }
        for (i, row) in a.iter_mut().enumerate().take(5) {
            row[i] += cj;
        }
        a[5][0] = KS * y[3];
        a[5][3] = KS * y[0];
        a[5][5] = -1.0;
        fill_dense(6, v, &a);
        Ok(())
    }
}

/// y(0) = (0.444, 0.00123, 0, 0.007, 0, Ks 0.444 0.007), y'(0) = f(y(0)), on [0, 180].
pub fn setup() -> Setup<AkzoNobel> {
    let y0 = vec![0.444, 0.00123, 0.0, 0.007, 0.0, KS * 0.444 * 0.007];
    let mut f = vec![0.0; 6];
    rhs(&y0, &mut f).expect("initial values are in the domain");
    let mut yp0 = f.clone();
    yp0[5] = 0.0;
    Setup {
        problem: AkzoNobel,
        t0: 0.0,
        t_end: 180.0,
        y0,
        yp0,
        reference: Some(REFERENCE.to_vec()),
    }
}
