//! Prints the step/order trace of Robertson (diagnostics for comparisons with IDA).
use t2t_solve::problems::robertson;
use t2t_solve::{Integrator, Options, Outcome, Tolerance};

fn main() {
    let rtol: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1e-6);
    let s = robertson::setup();
    let a = rtol * 1e-6;
    let mut o = Options::with_tolerances(rtol, a);
    o.atol = Tolerance::Vector(vec![a, a * 1e-4, a]);
    o.tstop = Some(s.t_end);
    o.max_steps = 1_000_000;
    let mut sim = Integrator::new(s.problem, 0.0, &s.y0, &s.yp0, o).unwrap();
    loop {
        let r = sim.step(s.t_end).unwrap();
        println!(
            "t={:.6e} h={:.6e} q={} jac={}",
            sim.current_time(),
            sim.last_step(),
            sim.last_order(),
            sim.stats().jacobian_evals
        );
        if matches!(r, Outcome::StopTime(_)) {
            break;
        }
    }
}
