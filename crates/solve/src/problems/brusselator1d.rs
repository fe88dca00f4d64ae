//! 1-D Brusselator (Hairer & Wanner II, Sec. IV.1): A = 1, B = 3, diffusion alpha = 0.02,
//! u_i' = 1 + u_i^2 v_i - 4u_i + c(u_{i-1} - 2u_i + u_{i+1}),
//! v_i' = 3u_i - u_i^2 v_i + c(v_{i-1} - 2v_i + v_{i+1}), c = alpha (N+1)^2,
//! u_0 = u_{N+1} = 1, v_0 = v_{N+1} = 3, u_i(0) = 1 + sin(2 pi x_i), v_i(0) = 3, x_i = i/(N+1),
//! t in [0, 10]; 2N unknowns interleaved (u_1, v_1, u_2, ...), bandwidth 2.

use super::Setup;
use crate::problem::{DaeProblem, ResidualError, Sparsity, VarKind};
use std::f64::consts::PI;

/// The Brusselator with `N` grid points (n = 2N).
#[derive(Clone, Debug)]
pub struct Brusselator1d {
    /// Grid points.
    pub n_points: usize,
    c: f64,
}

impl Brusselator1d {
    /// The problem with `n_points >= 1` grid points.
    pub fn new(n_points: usize) -> Self {
        let n_points = n_points.max(1);
        let np1 = n_points as f64 + 1.0;
        Brusselator1d {
            n_points,
            c: 0.02 * np1 * np1,
        }
    }

    /// The right-hand side f(y).
    pub fn rhs(&self, y: &[f64], f: &mut [f64]) {
        let n = self.n_points;
        let c = self.c;
        for i in 0..n {
            let u = y[2 * i];
            let v = y[2 * i + 1];
            let (ul, vl) = if i == 0 {
                (1.0, 3.0)
            } else {
                (y[2 * i - 2], y[2 * i - 1])
            };
            let (ur, vr) = if i + 1 == n {
                (1.0, 3.0)
            } else {
                (y[2 * i + 2], y[2 * i + 3])
            };
            let uuv = u * u * v;
            f[2 * i] = 1.0 + uuv - 4.0 * u + c * (ul - 2.0 * u + ur);
            f[2 * i + 1] = 3.0 * u - uuv + c * (vl - 2.0 * v + vr);
        }
    }
}

impl DaeProblem for Brusselator1d {
    fn size(&self) -> usize {
        2 * self.n_points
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
        let n = self.n_points;
        let c = self.c;
        for i in 0..n {
            let u = y[2 * i];
            let v = y[2 * i + 1];
            let (ul, vl) = if i == 0 {
                (1.0, 3.0)
            } else {
                (y[2 * i - 2], y[2 * i - 1])
            };
            let (ur, vr) = if i + 1 == n {
                (1.0, 3.0)
            } else {
                (y[2 * i + 2], y[2 * i + 3])
            };
            let uuv = u * u * v;
            r[2 * i] = yp[2 * i] - (1.0 + uuv - 4.0 * u + c * (ul - 2.0 * u + ur));
            r[2 * i + 1] = yp[2 * i + 1] - (3.0 * u - uuv + c * (vl - 2.0 * v + vr));
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        let n = self.n_points;
        let mut col_ptr = Vec::with_capacity(2 * n + 1);
        let mut row_idx = Vec::with_capacity(8 * n);
        col_ptr.push(0);
        for i in 0..n {
            // Column u_i: rows U_{i-1}, U_i, V_i, U_{i+1}.
            if i > 0 {
                row_idx.push(2 * i - 2);
            }
            row_idx.push(2 * i);
            row_idx.push(2 * i + 1);
            if i + 1 < n {
                row_idx.push(2 * i + 2);
            }
            col_ptr.push(row_idx.len());
            // Column v_i: rows V_{i-1}, U_i, V_i, V_{i+1}.
            if i > 0 {
                row_idx.push(2 * i - 1);
            }
            row_idx.push(2 * i);
            row_idx.push(2 * i + 1);
            if i + 1 < n {
                row_idx.push(2 * i + 3);
            }
            col_ptr.push(row_idx.len());
        }
        Sparsity {
            n: 2 * n,
            col_ptr,
            row_idx,
        }
    }
    fn jacobian(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        cj: f64,
        v: &mut [f64],
    ) -> Result<(), ResidualError> {
        let n = self.n_points;
        let c = self.c;
        let mut k = 0;
        for i in 0..n {
            let u = y[2 * i];
            let w = y[2 * i + 1];
            if i > 0 {
                v[k] = -c;
                k += 1;
            }
            v[k] = -2.0 * u * w + 4.0 + 2.0 * c + cj; // dU_i/du_i
            v[k + 1] = 2.0 * u * w - 3.0; // dV_i/du_i
            k += 2;
            if i + 1 < n {
                v[k] = -c;
                k += 1;
            }
            if i > 0 {
                v[k] = -c;
                k += 1;
            }
            v[k] = -u * u; // dU_i/dv_i
            v[k + 1] = u * u + 2.0 * c + cj; // dV_i/dv_i
            k += 2;
            if i + 1 < n {
                v[k] = -c;
                k += 1;
            }
        }
        Ok(())
    }
}

/// Initial values u_i = 1 + sin(2 pi x_i), v_i = 3 and y' = f(y), on [0, 10]; no closed-form
/// reference (the benchmark compares against IDA at tight tolerances).
pub fn setup(n_points: usize) -> Setup<Brusselator1d> {
    let p = Brusselator1d::new(n_points);
    let n = p.n_points;
    let mut y0 = vec![0.0; 2 * n];
    for i in 0..n {
        let x = (i as f64 + 1.0) / (n as f64 + 1.0);
        y0[2 * i] = 1.0 + (2.0 * PI * x).sin();
        y0[2 * i + 1] = 3.0;
    }
    let mut yp0 = vec![0.0; 2 * n];
    p.rhs(&y0, &mut yp0);
    Setup {
        problem: p,
        t0: 0.0,
        t_end: 10.0,
        y0,
        yp0,
        reference: None,
    }
}
