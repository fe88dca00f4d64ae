//! Index reduction, state selection, tearing and consistent initialization, driven through the
//! library facade on the RON models in `models/examples` and `models/tests/ok`. Every expected
//! value is analytic or from a published model, computed in the test.

use std::path::Path;

fn model_path(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn compile_with(rel: &str, opts: &t2t::CompileOptions) -> t2t::Compiled {
    let model = t2t::load(&model_path(rel)).unwrap_or_else(|f| panic!("{rel}: {f}"));
    t2t::compile(&model, opts).unwrap_or_else(|f| panic!("{rel}: {f}"))
}

fn run(rel: &str) -> (t2t::Compiled, t2t::Results) {
    let c = compile_with(rel, &t2t::CompileOptions::default());
    let out = run_compiled(&c);
    (c, out)
}

fn run_compiled(c: &t2t::Compiled) -> t2t::Results {
    let opts = t2t::SimOptions::from_experiment(&c.experiment());
    let out = t2t::simulate(c, &opts, &mut |_| true);
    assert!(out.error.is_none(), "simulation failed: {:?}", out.error);
    out.results
}

fn col<'a>(r: &'a t2t::Results, name: &str) -> &'a [f64] {
    r.column(name)
        .unwrap_or_else(|| panic!("no column {name}; have {:?}", r.names))
}

/// Complete elliptic integral of the first kind K(k) by the arithmetic-geometric mean
/// (Abramowitz & Stegun 17.6): K = pi / (2 AGM(1, sqrt(1 - k^2))).
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..40 {
        let (an, bn) = ((a + b) / 2.0, (a * b).sqrt());
        a = an;
        b = bn;
    }
    std::f64::consts::PI / (2.0 * a)
}

/// Times where `x` crosses zero upward, located by cubic Hermite interpolation on (x, dx/dt).
fn upward_zero_crossings(t: &[f64], x: &[f64], v: &[f64]) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 1..t.len() {
        if x[i - 1] < 0.0 && x[i] >= 0.0 {
            let h = t[i] - t[i - 1];
            let p = |s: f64| {
                let (h00, h10, h01, h11) = (
                    2.0 * s.powi(3) - 3.0 * s * s + 1.0,
                    s.powi(3) - 2.0 * s * s + s,
                    -2.0 * s.powi(3) + 3.0 * s * s,
                    s.powi(3) - s * s,
                );
                h00 * x[i - 1] + h10 * h * v[i - 1] + h01 * x[i] + h11 * h * v[i]
            };
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if p(mid) < 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            out.push(t[i - 1] + h * 0.5 * (lo + hi));
        }
    }
    out
}

#[test]
fn index3_pendulum_keeps_the_constraint_energy_and_exact_period() {
    let (c, r) = run("models/examples/pendulum.ron");
    assert_eq!(c.experiment().rtol, Some(1e-8));
    assert_eq!(c.experiment().stop_time, Some(10.0));
    let (t, x, y, vx, vy) = (
        &r.time,
        col(&r, "p.x"),
        col(&r, "p.y"),
        col(&r, "p.vx"),
        col(&r, "p.vy"),
    );
    let (l, g, m) = (1.0, 9.81, 1.0);
    let e0 = m * g * y[0] + 0.5 * m * (vx[0] * vx[0] + vy[0] * vy[0]);
    let mut worst_c: f64 = 0.0;
    let mut worst_e: f64 = 0.0;
    for i in 0..t.len() {
        worst_c = worst_c.max((x[i] * x[i] + y[i] * y[i] - l * l).abs());
        let e = m * g * y[i] + 0.5 * m * (vx[i] * vx[i] + vy[i] * vy[i]);
        worst_e = worst_e.max(((e - e0) / e0).abs());
    }
    assert!(worst_c < 1e-7, "constraint drift {worst_c:e}");
    assert!(worst_e < 1e-5, "energy drift {worst_e:e}");
    // Exact large-amplitude period T = 4 sqrt(L/g) K(sin(theta0/2)).
    let exact = 4.0 * (l / g).sqrt() * elliptic_k((0.5f64 / 2.0).sin());
    let cross = upward_zero_crossings(t, x, vx);
    assert!(cross.len() >= 4, "{cross:?}");
    let period = (cross[cross.len() - 1] - cross[0]) / (cross.len() - 1) as f64;
    assert!(
        ((period - exact) / exact).abs() < 1e-6,
        "period {period} vs exact {exact}"
    );
    let report = c.structure_report();
    assert!(report.contains("2x  x^2 + y^2 = L^2"), "{report}");
}

#[test]
fn parallel_capacitors_charge_as_one() {
    let (_, r) = run("models/tests/ok/idx_parallel_capacitors.ron");
    let tau = 1000.0 * 3e-6;
    for name in ["C1.v", "C2.v"] {
        let v = col(&r, name);
        for (i, &t) in r.time.iter().enumerate() {
            let exact = 10.0 * (1.0 - (-t / tau).exp());
            assert!(
                (v[i] - exact).abs() <= 1e-6 * 10.0,
                "{name} at {t}: {} vs {exact}",
                v[i]
            );
        }
    }
}

#[test]
fn thermal_mass_tied_to_a_prescribed_temperature_takes_c_dt_dt() {
    let (c, r) = run("models/tests/ok/idx_thermal_tied.ron");
    assert_eq!(c.summary().states, 0, "the tied temperature is no state");
    let q = col(&r, "mass.port.Q_flow");
    let tm = col(&r, "mass.T");
    let mut checked = 0;
    for (i, &t) in r.time.iter().enumerate() {
        let exact_t = 300.0 + 100.0 * ((t - 10.0) / 100.0).clamp(0.0, 1.0);
        assert!((tm[i] - exact_t).abs() < 1e-9 * exact_t, "T at {t}");
        if t > 10.5 && t < 109.5 {
            assert!((q[i] - 500.0).abs() < 1e-6 * 500.0, "Q at {t}: {}", q[i]);
            checked += 1;
        } else if !(9.5..=110.5).contains(&t) {
            assert!(q[i].abs() < 1e-6 * 500.0, "Q at {t}: {}", q[i]);
        }
    }
    assert!(checked > 100);
}

#[test]
fn speed_driven_inertia_needs_torque_j_dw_dt() {
    let (_, r) = run("models/tests/ok/idx_speed_driven_inertia.ron");
    let tau = col(&r, "J1.a.tau");
    let (j, a, w) = (0.5, 10.0, 2.0);
    for (i, &t) in r.time.iter().enumerate() {
        let exact = j * a * w * (w * t).cos();
        assert!(
            (tau[i] - exact).abs() <= 1e-6 * j * a * w,
            "tau at {t}: {} vs {exact}",
            tau[i]
        );
    }
}

#[test]
fn arbitrarily_high_structural_index_model_simulates() {
    let (_, r) = run("models/tests/ok/idx_arbitrarily_high.ron");
    let (v1, v3) = (col(&r, "m.v1"), col(&r, "m.v3"));
    for (i, &t) in r.time.iter().enumerate() {
        // v3 = R i = -R sin t; C der(v1) = C der(v3) + i  =>  v1 = cos t - sin t - 1 (R = C = 1).
        assert!((v3[i] + t.sin()).abs() < 1e-6, "v3 at {t}");
        assert!(
            (v1[i] - (t.cos() - t.sin() - 1.0)).abs() < 1e-6,
            "v1 at {t}: {}",
            v1[i]
        );
    }
}

#[test]
fn structurally_singular_model_names_equations_and_variables() {
    let model = t2t::load(&model_path("models/tests/ok/idx_singular.ron")).unwrap();
    let err = t2t::compile(&model, &t2t::CompileOptions::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("under-determined"), "{err}");
    assert!(err.contains("s.y1") || err.contains("s.y2"), "{err}");
    assert!(
        err.contains("der(x)*y1 + x") || err.contains("40*x + x^2 - y2"),
        "{err}"
    );
    assert!(err.contains("idx_singular.ron:"), "{err}");
}

#[test]
fn mtk_tearing_chain_tears_to_one_residual_and_solves() {
    let (c, r) = run("models/tests/ok/idx_tearing_chain.ron");
    let report = c.structure_report();
    assert!(report.contains("torn: 1 tear variable(s)"), "{report}");
    assert!(report.contains("1 residual equation(s)"), "{report}");
    let last = r.time.len() - 1;
    let u: Vec<f64> = (1..=5).map(|k| col(&r, &format!("c.u{k}"))[last]).collect();
    let hyp = |a: f64, b: f64| (a * a + b * b).sqrt();
    let res = [
        u[0] - u[4].sin(),
        u[1] - u[0].cos(),
        u[2] - hyp(u[0], u[1]),
        u[3] - hyp(u[1], u[2]),
        u[4] - hyp(u[3], u[0]),
    ];
    for (k, r) in res.iter().enumerate() {
        assert!(r.abs() < 1e-10, "residual {k} = {r:e}");
    }
}

#[test]
fn inconsistent_fixed_starts_of_an_index2_model_name_the_conflict() {
    let c = compile_with(
        "models/tests/ok/idx_inconsistent_start.ron",
        &t2t::CompileOptions::default(),
    );
    let out = t2t::simulate(&c, &t2t::SimOptions::default(), &mut |_| true);
    let err = out.error.expect("must fail");
    assert!(err.contains("inconsistent initial conditions"), "{err}");
    assert!(err.contains("0 = 3*x - y"), "{err}");
    assert!(err.contains("m.x = 3") && err.contains("m.y = 1"), "{err}");
}

#[test]
fn steady_state_initialization_starts_at_rest() {
    let (_, r) = run("models/tests/ok/init_steady_network.ron");
    let (t1, t2) = (col(&r, "M1.T"), col(&r, "M2.T"));
    // Analytic steady state: T2 = 300 + 100/5, T1 = T2 + 100/10.
    assert!((t1[0] - 330.0).abs() < 1e-9 * 330.0, "{}", t1[0]);
    assert!((t2[0] - 320.0).abs() < 1e-9 * 320.0, "{}", t2[0]);
    // All derivatives vanish: the temperatures do not move over the run.
    for i in 0..r.time.len() {
        assert!(
            (t1[i] - t1[0]).abs() < 1e-9 * 330.0 && (t2[i] - t2[0]).abs() < 1e-9 * 320.0,
            "moved at {}",
            r.time[i]
        );
    }
}

#[test]
fn trim_finds_the_valve_opening_that_holds_the_temperature_target() {
    let opts = t2t::CompileOptions {
        free: vec!["hot.A".into()],
        ..Default::default()
    };
    let c = compile_with("models/tests/ok/trim_mixing_valve.ron", &opts);
    let r = run_compiled(&c);
    let (tt, mh, mc) = (
        col(&r, "tank.T"),
        col(&r, "hot.m_flow"),
        col(&r, "cold.m_flow"),
    );
    let area = col(&r, "hot.A");
    for i in 0..r.time.len() {
        assert!(
            (tt[i] - 400.0).abs() < 1e-6 * 400.0,
            "T = {} at {}",
            tt[i],
            r.time[i]
        );
        // Independent check: the steady energy balance with equal cp needs equal flows.
        assert!(
            (mh[i] - mc[i]).abs() < 1e-6 * mc[i].abs(),
            "flows {} vs {}",
            mh[i],
            mc[i]
        );
    }
    // Same upstream pressure and back pressure on both valves, so m ~ A / sqrt(T0): equal flows
    // need A_hot = A_cold sqrt(T_hot / T_cold).
    let expected = 1e-5 * (500.0f64 / 300.0).sqrt();
    assert!(
        (area[0] - expected).abs() < 1e-6 * expected,
        "hot.A = {} vs {expected}",
        area[0]
    );
}
