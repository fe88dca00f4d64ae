//! A ball falling under gravity, h' = v, v' = -g, with the event indicator h (falling crossings
//! only). At an impact the caller reverses the velocity with restitution e and re-initializes.

use super::Setup;
use crate::problem::{DaeProblem, Direction, ResidualError, Sparsity, VarKind};

/// The bouncing ball (n = 2: height, velocity).
#[derive(Clone, Debug)]
pub struct BouncingBall {
    /// Gravitational acceleration.
    pub gravity: f64,
    /// Coefficient of restitution applied at each impact.
    pub restitution: f64,
}

impl BouncingBall {
    /// State right after an impact: same height, velocity reversed and scaled by restitution.
    pub fn bounce(&self, y: &[f64]) -> [f64; 2] {
        [y[0], -self.restitution * y[1]]
    }

    /// Derivative of a state (h' = v, v' = -g).
    pub fn derivative(&self, y: &[f64]) -> [f64; 2] {
        [y[1], -self.gravity]
    }

    /// Analytic impact times for a drop from height `h0` at rest at t = 0.
    pub fn impact_times(&self, h0: f64, count: usize) -> Vec<f64> {
        let t1 = (2.0 * h0 / self.gravity).sqrt();
        let mut v = self.gravity * t1;
        let mut t = t1;
        let mut out = Vec::with_capacity(count);
        for _ in 0..count {
            out.push(t);
            v *= self.restitution;
            t += 2.0 * v / self.gravity;
        }
        out
    }
}

impl DaeProblem for BouncingBall {
    fn size(&self) -> usize {
        2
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
        r[0] = yp[0] - y[1];
        r[1] = yp[1] + self.gravity;
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        Sparsity::dense(2)
    }
    fn jacobian(
        &mut self,
        _t: f64,
        _y: &[f64],
        _yp: &[f64],
        cj: f64,
        v: &mut [f64],
    ) -> Result<(), ResidualError> {
        v.copy_from_slice(&[cj, 0.0, -1.0, cj]);
        Ok(())
    }
    fn num_events(&self) -> usize {
        1
    }
    fn events(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), ResidualError> {
        g[0] = y[0];
        Ok(())
    }
    fn event_directions(&self, d: &mut [Direction]) {
        d[0] = Direction::Falling;
    }
}

/// Drop from h = 1 at rest, g = 9.81, restitution 0.8, on [0, 3].
pub fn setup() -> Setup<BouncingBall> {
    let p = BouncingBall {
        gravity: 9.81,
        restitution: 0.8,
    };
    Setup {
        yp0: vec![0.0, -p.gravity],
        problem: p,
        t0: 0.0,
        t_end: 3.0,
        y0: vec![1.0, 0.0],
        reference: None,
    }
}
