//! Event location: bouncing ball impact times (analytic) and threshold crossings in both directions.

use t2t_solve::problems::bouncing_ball;
use t2t_solve::{
    DaeProblem, Direction, Integrator, Options, Outcome, ResidualError, Sparsity, VarKind,
};

#[test]
fn bouncing_ball_hits_ground_at_analytic_times() {
    let s = bouncing_ball::setup();
    let exact = s.problem.impact_times(1.0, 6);
    let mut sim = Integrator::new(
        s.problem,
        0.0,
        &s.y0,
        &s.yp0,
        Options::with_tolerances(1e-10, 1e-12),
    )
    .unwrap();
    let mut hits = Vec::new();
    while hits.len() < exact.len() {
        match sim.advance(10.0).unwrap() {
            Outcome::Event(t) => {
                let ev = sim.events();
                assert_eq!(ev.len(), 1);
                assert_eq!(ev[0].index, 0);
                assert!(!ev[0].rising);
                let (_, y, _) = sim.solution();
                assert!(y[0].abs() < 1e-9, "height at impact {}", y[0]);
                hits.push(t);
                let y2 = sim.problem().bounce(y);
                let yp2 = sim.problem().derivative(&y2);
                sim.reinit(t, &y2, &yp2).unwrap();
                // An output requested exactly at the restart time returns the new state.
                assert_eq!(sim.advance(t).unwrap(), Outcome::Reached(t));
                assert_eq!(sim.solution().1[1], y2[1]);
            }
            o => panic!("unexpected {o:?}"),
        }
    }
    for (h, e) in hits.iter().zip(&exact) {
        eprintln!("impact {h:.12} exact {e:.12} diff {:e}", h - e);
        assert!((h - e).abs() <= 1e-8, "impact at {h}, exact {e}");
    }
    assert_eq!(sim.stats().events, exact.len());
}

/// y = sin(t) written as y' = cos(t); indicator y - 0.5 crosses at pi/6 (up), 5pi/6 (down), ...
struct Sine {
    dir: Direction,
}

impl DaeProblem for Sine {
    fn size(&self) -> usize {
        1
    }
    fn var_kinds(&self, k: &mut [VarKind]) {
        k[0] = VarKind::Differential;
    }
    fn residual(
        &mut self,
        t: f64,
        _y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), ResidualError> {
        r[0] = yp[0] - t.cos();
        Ok(())
    }
    fn jacobian_pattern(&self) -> Sparsity {
        Sparsity::dense(1)
    }
    fn jacobian(
        &mut self,
        _t: f64,
        _y: &[f64],
        _yp: &[f64],
        cj: f64,
        v: &mut [f64],
    ) -> Result<(), ResidualError> {
        v[0] = cj;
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
        g[0] = y[0] - 0.5;
        Ok(())
    }
    fn event_directions(&self, d: &mut [Direction]) {
        d[0] = self.dir;
    }
}

fn crossings(dir: Direction, outputs: &[f64]) -> Vec<(f64, bool)> {
    let mut sim = Integrator::new(
        Sine { dir },
        0.0,
        &[0.0],
        &[1.0],
        Options::with_tolerances(1e-9, 1e-11),
    )
    .unwrap();
    let mut found = Vec::new();
    let mut k = 0;
    while k < outputs.len() {
        match sim.advance(outputs[k]).unwrap() {
            Outcome::Reached(_) => k += 1,
            Outcome::Event(t) => {
                assert_eq!(sim.events().len(), 1);
                found.push((t, sim.events()[0].rising));
            }
            o => panic!("{o:?}"),
        }
    }
    found
}

#[test]
fn threshold_crossings_reported_once_each_with_direction() {
    use std::f64::consts::PI;
    // Output times deliberately dense so several outputs fall inside one step.
    let outputs: Vec<f64> = (1..=130).map(|i| i as f64 * 0.1).collect();
    let both = crossings(Direction::Both, &outputs);
    let expect = [PI / 6.0, 5.0 * PI / 6.0, 13.0 * PI / 6.0, 17.0 * PI / 6.0];
    assert_eq!(both.len(), expect.len(), "{both:?}");
    for (i, ((t, rising), e)) in both.iter().zip(&expect).enumerate() {
        assert!((t - e).abs() < 1e-7, "crossing {i} at {t}, expected {e}");
        assert_eq!(*rising, i % 2 == 0);
    }
    let up = crossings(Direction::Rising, &outputs);
    assert_eq!(up.len(), 2);
    assert!(up.iter().all(|c| c.1));
    let down = crossings(Direction::Falling, &outputs);
    assert_eq!(down.len(), 2);
    assert!(down.iter().all(|c| !c.1));
    assert!((down[0].0 - 5.0 * PI / 6.0).abs() < 1e-7);
}

#[test]
fn stop_time_and_one_step_mode() {
    let mut o = Options::with_tolerances(1e-8, 1e-10);
    o.tstop = Some(1.0);
    let mut sim = Integrator::new(
        Sine {
            dir: Direction::Both,
        },
        0.0,
        &[0.0],
        &[1.0],
        o,
    )
    .unwrap();
    let mut last = 0.0;
    let mut steps = 0;
    loop {
        match sim.step(5.0).unwrap() {
            Outcome::Step(t) => {
                assert!(t > last && t < 1.0);
                last = t;
                steps += 1;
                // Dense output inside the last step agrees with sin.
                let tm = t - 0.5 * sim.last_step();
                let (mut y, mut yp) = ([0.0], [0.0]);
                sim.interpolate(tm, &mut y, &mut yp).unwrap();
                assert!((y[0] - tm.sin()).abs() < 1e-6);
                let mut d = [0.0];
                sim.dense_derivative(tm, 1, &mut d).unwrap();
                assert!((d[0] - yp[0]).abs() < 1e-12);
            }
            Outcome::Event(_) => {}
            Outcome::StopTime(t) => {
                assert_eq!(t, 1.0);
                assert!((sim.solution().1[0] - 1f64.sin()).abs() < 1e-7);
                break;
            }
            o => panic!("{o:?}"),
        }
    }
    assert!(steps > 5);
    assert_eq!(sim.current_time(), sim.solution().0.max(sim.current_time()));
    assert!(sim.current_time() <= 1.0);
}
