//! Times integrator setup (pattern, validation, symbolic LU, allocation) for the heat DAE.
use std::time::Instant;
use t2t_solve::problems::heat1d;
use t2t_solve::{DaeProblem, Integrator, Options};

fn main() {
    for n in [100usize, 1000, 10_000] {
        let s = heat1d::setup(n);
        let mut tp = f64::INFINITY;
        let mut tn = f64::INFINITY;
        let mut ts = f64::INFINITY;
        for _ in 0..20 {
            let t0 = Instant::now();
            let p = s.problem.jacobian_pattern();
            tp = tp.min(t0.elapsed().as_secs_f64());
            std::hint::black_box(p);
            let t0 = Instant::now();
            let mut sim = Integrator::new(
                s.problem.clone(),
                0.0,
                &s.y0,
                &s.yp0,
                Options::with_tolerances(1e-6, 1e-10),
            )
            .unwrap();
            tn = tn.min(t0.elapsed().as_secs_f64());
            let t0 = Instant::now();
            sim.advance(0.1).unwrap();
            ts = ts.min(t0.elapsed().as_secs_f64());
        }
        println!(
            "N={n} pattern {tp:.6} new {tn:.6} solve {ts:.6} ratio {:.3}",
            tn / ts
        );
    }
}
