//! Times the 1-D Brusselator at several grid sizes (diagnostics for the benchmark).
use std::time::Instant;
use t2t_solve::problems::brusselator1d;
use t2t_solve::{Integrator, Options};

fn main() {
    for n in [100usize, 1000, 10_000] {
        let s = brusselator1d::setup(n);
        let mut best = f64::INFINITY;
        let mut setup = f64::INFINITY;
        for _ in 0..3 {
            let t0 = Instant::now();
            let mut sim = Integrator::new(
                s.problem.clone(),
                0.0,
                &s.y0,
                &s.yp0,
                Options::with_tolerances(1e-6, 1e-8),
            )
            .unwrap();
            let t1 = Instant::now();
            sim.advance(10.0).unwrap();
            best = best.min(t1.elapsed().as_secs_f64());
            setup = setup.min((t1 - t0).as_secs_f64());
        }
        println!("N={n} setup {setup:.6} solve {best:.6}");
    }
}
