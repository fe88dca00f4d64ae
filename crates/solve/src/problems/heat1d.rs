//! 1-D heat equation as a DAE: unknowns u_0..u_{N+1}, boundary equations 0 = u_0 and
//! 0 = u_{N+1} (algebraic), interior u_j' = (u_{j-1} - 2u_j + u_{j+1}) / h^2, h = 1/(N+1),
//! u_j(0) = sin(pi x_j), t in [0, 0.1]. The semi-discrete system has the exact solution
//! u_j(t) = exp(-lambda t) sin(pi x_j), lambda = 4/h^2 sin^2(pi h / 2), for every N.

use super::Setup;
use crate::problem::{DaeProblem, ResidualError, Sparsity, VarKind};
use std::f64::consts::PI;

/// The heat DAE with `N` interior points (n = N + 2).
#[derive(Clone, Debug)]
pub struct Heat1d {
    /// Interior points.
    pub n_interior: usize,
    inv_h2: f64,
}

impl Heat1d {
    /// The problem with `n_interior >= 1` interior grid points.
    pub fn new(n_interior: usize) -> Self {
        let n_interior = n_interior.max(1);
        let h = 1.0 / (n_interior as f64 + 1.0);
        Heat1d {
            n_interior,
            inv_h2: 1.0 / (h * h),
        }
    }

    /// The decay rate lambda of the exact semi-discrete solution.
    pub fn lambda(&self) -> f64 {
        let h = 1.0 / (self.n_interior as f64 + 1.0);
        4.0 / (h * h) * (PI * h / 2.0).sin().powi(2)
    }

    /// The exact semi-discrete solution at time `t`.
    pub fn exact(&self, t: f64) -> Vec<f64> {
        let m = self.n_interior + 2;
        let h = 1.0 / (self.n_interior as f64 + 1.0);
        let d = (-self.lambda() * t).exp();
        (0..m)
            .map(|j| {
                if j == 0 || j == m - 1 {
                    0.0
                } else {
                    d * (PI * j as f64 * h).sin()
                }
            })
            .collect()
    }
}

impl DaeProblem for Heat1d {
    fn size(&self) -> usize {
        self.n_interior + 2
    }
    fn var_kinds(&self, k: &mut [VarKind]) {
        k.fill(VarKind::Differential);
        let m = k.len();
        k[0] = VarKind::Algebraic;
        k[m - 1] = VarKind::Algebraic;
    }
    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ResidualError> {
        let m = y.len();
        r[0] = y[0];
        r[m - 1] = y[m - 1];
        let c = self.inv_h2;
        for j in 1..m - 1 {
            r[j] = yp[j] - c * (y[j - 1] - 2.0 * y[j] + y[j + 1]);
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        // Column j holds rows j-1 (if interior), j, j+1 (if interior).
        let m = self.size();
        let mut col_ptr = Vec::with_capacity(m + 1);
        let mut row_idx = Vec::with_capacity(3 * m);
        col_ptr.push(0);
        for j in 0..m {
            if j >= 2 {
                row_idx.push(j - 1);
            }
            row_idx.push(j);
            if j + 2 < m {
                row_idx.push(j + 1);
            }
            col_ptr.push(row_idx.len());
        }
        Sparsity {
            n: m,
            col_ptr,
            row_idx,
        }
    }
    fn jacobian(
        &mut self,
        _t: f64,
        _y: &[f64],
        _yp: &[f64],
        cj: f64,
        v: &mut [f64],
    ) -> Result<(), ResidualError> {
        // Column j holds rows j-1 (if interior), j, j+1 (if interior), in increasing order.
        let m = self.size();
        let c = self.inv_h2;
        let mut k = 0;
        for j in 0..m {
            if j >= 2 {
                v[k] = -c; // row j-1 interior
                k += 1;
            }
            v[k] = if j == 0 || j == m - 1 {
                1.0
            } else {
                2.0 * c + cj
            };
            k += 1;
            if j + 2 < m {
                v[k] = -c; // row j+1 interior
                k += 1;
            }
        }
        Ok(())
    }
}

/// Initial values from the exact solution at t = 0, on [0, 0.1].
pub fn setup(n_interior: usize) -> Setup<Heat1d> {
    let p = Heat1d::new(n_interior);
    let y0 = p.exact(0.0);
    let lam = p.lambda();
    let yp0 = y0.iter().map(|u| -lam * u).collect();
    let reference = Some(p.exact(0.1));
    Setup {
        problem: p,
        t0: 0.0,
        t_end: 0.1,
        y0,
        yp0,
        reference,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pattern_matches_entry_list() {
        let p = Heat1d::new(5);
        let m = p.size();
        let mut e = vec![(0, 0), (m - 1, m - 1)];
        for i in 1..m - 1 {
            e.extend([(i, i - 1), (i, i), (i, i + 1)]);
        }
        assert_eq!(p.jacobian_pattern(), Sparsity::from_entries(m, &e));
    }
}
