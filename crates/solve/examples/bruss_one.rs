//! Runs the Brusselator at one grid size repeatedly (profiling helper).
use t2t_solve::problems::brusselator1d;
use t2t_solve::{Integrator, Options};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let reps: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let s = brusselator1d::setup(n);
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        let mut sim = Integrator::new(
            s.problem.clone(),
            0.0,
            &s.y0,
            &s.yp0,
            Options::with_tolerances(1e-6, 1e-8),
        )
        .unwrap();
        sim.advance(10.0).unwrap();
    }
    println!(
        "N={n}: {:.6} s per solve",
        t0.elapsed().as_secs_f64() / reps as f64
    );
}
