//! End-to-end physics through the `t2t` binary: each test runs a shipped example with `t2t run`,
//! reads `results.csv` and compares with the analytic solution derived here.

use t2t_integration_tests::{model, read_csv, t2t, temp_dir};

/// Runs `t2t run <example> --out <dir> <extra...>` and returns (header, rows).
fn run_example(name: &str, extra: &[&str]) -> (Vec<String>, Vec<Vec<f64>>) {
    let out = temp_dir(name);
    let path = model(&format!("examples/{name}"));
    let mut args: Vec<String> = vec![
        "run".into(),
        path.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    t2t(&out, &args).expect_code(0);
    read_csv(&out.join("results.csv"))
}

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let k = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[k]).collect()
}

#[test]
fn rc_charging_matches_the_exponential() {
    let (h, rows) = run_example("rc_circuit.ron", &["--rtol", "1e-8", "--atol", "1e-12"]);
    let (t, v) = (column(&h, &rows, "time"), column(&h, &rows, "C1.v"));
    // v = V (1 - exp(-t/RC)), V = 10 V, R = 1 kOhm, C = 1 uF.
    let mut checked = 0;
    for (ti, vi) in t.iter().zip(&v) {
        let exact = 10.0 * (1.0 - (-ti / 1e-3).exp());
        if *ti >= 1e-4 {
            assert!(
                ((vi - exact) / exact).abs() < 1e-6,
                "t = {ti}: {vi} vs {exact}"
            );
            checked += 1;
        }
    }
    assert!(checked > 50);
}

#[test]
fn undamped_oscillator_conserves_energy_over_twenty_periods() {
    // The shipped mass-spring-damper with the damper set to zero: w_n = sqrt(c/J) = 10 rad/s.
    let periods = 20.0 * 2.0 * std::f64::consts::PI / 10.0;
    let stop = format!("{periods}");
    let (h, rows) = run_example(
        "mass_spring_damper.ron",
        &[
            "--set",
            "d=0",
            "--stop-time",
            &stop,
            "--rtol",
            "1e-10",
            "--atol",
            "1e-12",
            "--output-interval",
            "1e-3",
        ],
    );
    let (w, phi) = (column(&h, &rows, "J1.w"), column(&h, &rows, "S1.phi_rel"));
    let (j, c) = (1.0, 100.0);
    let energy: Vec<f64> = w
        .iter()
        .zip(&phi)
        .map(|(w, p)| 0.5 * j * w * w + 0.5 * c * p * p)
        .collect();
    let e0 = 0.5 * c * 0.1 * 0.1;
    assert!((energy[0] - e0).abs() < 1e-12);
    let drift = energy
        .iter()
        .map(|e| ((e - e0) / e0).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-6, "energy drift {drift:e}");
    let t = column(&h, &rows, "time");
    assert!((t[t.len() - 1] - periods).abs() < 1e-9);
}

#[test]
fn heat_capacitors_reach_the_energy_conserving_mean() {
    let (h, rows) = run_example(
        "heat_capacitors.ron",
        &["--stop-time", "5000", "--rtol", "1e-10", "--atol", "1e-10"],
    );
    let (t1, t2) = (column(&h, &rows, "M1.T"), column(&h, &rows, "M2.T"));
    // Energy conservation: (C1 T1 + C2 T2)/(C1 + C2) = (1000*400 + 2000*300)/3000 K.
    let mean = (1000.0 * 400.0 + 2000.0 * 300.0) / 3000.0;
    let last = t1.len() - 1;
    assert!(
        ((t1[last] - mean) / mean).abs() < 1e-8,
        "{} vs {mean}",
        t1[last]
    );
    assert!(
        ((t2[last] - mean) / mean).abs() < 1e-8,
        "{} vs {mean}",
        t2[last]
    );
    for i in 0..t1.len() {
        let e = 1000.0 * t1[i] + 2000.0 * t2[i];
        assert!(
            (e - 3000.0 * mean).abs() < 1e-8 * 3000.0 * mean,
            "energy at row {i}"
        );
    }
}

#[test]
fn radiation_cooling_follows_the_implicit_analytic_solution() {
    let (h, rows) = run_example(
        "radiation_cooling.ron",
        &["--rtol", "1e-10", "--atol", "1e-10"],
    );
    let (t, temp) = (column(&h, &rows, "time"), column(&h, &rows, "plate.T"));
    // C dT/dt = -sigma epsA (T^4 - Tb^4) integrates in closed form: with k = sigma epsA / C and
    // G(T) = (ln((T - Tb)/(T + Tb)) - 2 atan(T/Tb)) / (4 Tb^3), t = (G(T0) - G(T)) / k.
    let (sigma, eps_a, c, tb, t0) = (5.670374419e-8, 0.5, 1000.0, 300.0, 1000.0);
    let k = sigma * eps_a / c;
    let g = |x: f64| (((x - tb) / (x + tb)).ln() - 2.0 * (x / tb).atan()) / (4.0 * tb.powi(3));
    for i in 1..t.len() {
        let t_exact = (g(t0) - g(temp[i])) / k;
        assert!(
            ((t_exact - t[i]) / t[i]).abs() < 1e-7,
            "at t = {}: T = {} would be reached at {t_exact}",
            t[i],
            temp[i]
        );
    }
    let last = temp.len() - 1;
    assert!((t[last] - 600.0).abs() < 1e-9);
    assert!(
        (temp[last] - 321.2414345).abs() < 1e-5,
        "T(600 s) = {}",
        temp[last]
    );
}

#[test]
fn choked_isothermal_blowdown_decays_exponentially() {
    let (h, rows) = run_example("plenum_blowdown.ron", &["--rtol", "1e-9", "--atol", "1e-6"]);
    let (t, p) = (column(&h, &rows, "time"), column(&h, &rows, "tank.p"));
    // Choked orifice: m = K p, K = Cd A sqrt(gamma/(R T)) (2/(gamma+1))^((gamma+1)/(2(gamma-1)));
    // isothermal tank: dp/dt = -(R T / V) K p, so p = p0 exp(-t/tau), tau = V / (R T K).
    let (cd, a, gamma, r, temp, v, p0, pb): (f64, f64, f64, f64, f64, f64, f64, f64) =
        (1.0, 1e-4, 1.4, 287.05, 300.0, 0.05, 5e5, 1e5);
    let k = cd
        * a
        * (gamma / (r * temp)).sqrt()
        * (2.0 / (gamma + 1.0)).powf((gamma + 1.0) / (2.0 * (gamma - 1.0)));
    let tau = v / (r * temp * k);
    let pr_crit = (2.0 / (gamma + 1.0)).powf(gamma / (gamma - 1.0));
    let mut checked = 0;
    for (ti, pi) in t.iter().zip(&p) {
        // Choked while p > pb / pr_crit; stay clear of the regularized transition by 2 %.
        if *pi > 1.02 * pb / pr_crit {
            let exact = p0 * (-ti / tau).exp();
            assert!(
                ((pi - exact) / exact).abs() < 1e-5,
                "t = {ti}: {pi} vs {exact}"
            );
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked}");
}
