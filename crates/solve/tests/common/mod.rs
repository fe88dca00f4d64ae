//! Shared helpers for the integration tests.
#![allow(dead_code)]

use t2t_solve::problems::Setup;
use t2t_solve::{DaeProblem, Integrator, Options, Outcome, Stats};

/// Integrates a setup to its end time and returns the final state and statistics.
pub fn run<P: DaeProblem>(setup: Setup<P>, opts: Options) -> (Vec<f64>, Stats) {
    let t_end = setup.t_end;
    let mut sim =
        Integrator::new(setup.problem, setup.t0, &setup.y0, &setup.yp0, opts).expect("setup");
    match sim.advance(t_end).expect("integration") {
        Outcome::Reached(t) => assert_eq!(t, t_end),
        o => panic!("unexpected outcome {o:?}"),
    }
    (sim.solution().1.to_vec(), sim.stats().clone())
}

/// Max over components of |y - r|.
pub fn max_abs_err(y: &[f64], r: &[f64]) -> f64 {
    y.iter()
        .zip(r)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// Minimum number of significant correct digits over components: -log10(|y - r| / |r|).
pub fn min_digits(y: &[f64], r: &[f64]) -> f64 {
    y.iter()
        .zip(r)
        .map(|(a, b)| -(((a - b) / b).abs().max(1e-300)).log10())
        .fold(f64::INFINITY, f64::min)
}

/// Max over components of |y - r| / max(|r|).
pub fn max_rel_err(y: &[f64], r: &[f64]) -> f64 {
    let scale = r.iter().map(|v| v.abs()).fold(0.0, f64::max);
    max_abs_err(y, r) / scale
}
