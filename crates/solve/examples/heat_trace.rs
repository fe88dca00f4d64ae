//! Prints the step/order trace of the heat DAE (diagnostics for comparisons with IDA).
use t2t_solve::problems::heat1d;
use t2t_solve::{Integrator, Options, Outcome};

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    let s = heat1d::setup(n);
    let r = s.reference.clone().unwrap_or_default();
    let mut sim = Integrator::new(
        s.problem,
        0.0,
        &s.y0,
        &s.yp0,
        Options::with_tolerances(1e-6, 1e-10),
    )
    .unwrap();
    loop {
        match sim.step(0.1).unwrap() {
            Outcome::Step(t) if t < 0.1 => {
                println!(
                    "t={t:.6e} h={:.6e} q={} {:?}",
                    sim.last_step(),
                    sim.last_order(),
                    sim.stats()
                );
            }
            _ => break,
        }
    }
    sim.advance(0.1).unwrap();
    let y = sim.solution().1;
    let e = y
        .iter()
        .zip(&r)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("err {e:e}");
}
