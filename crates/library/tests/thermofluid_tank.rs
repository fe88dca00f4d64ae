//! Fuel tank with burn-off and a hot return against the analytic well-mixed solution.

mod tf_common;

use tf_common::{run, t_of_h};

#[test]
fn fuel_tank_matches_analytic_well_mixed_solution() {
    let r = run("models/tests/tf_fuel_tank.ron");
    let jp8 = t2t_media::medium("JP8").unwrap();
    let l = jp8.as_liquid().unwrap();
    let (m0, t0, tr, f, burn) = (1000.0, 290.0, 330.0, 0.5, 0.2);
    let (h0, hr) = (l.h(t0).unwrap(), l.h(tr).unwrap());
    let t = r.column("time").unwrap();
    let m = r.column("tank.m").unwrap();
    let tt = r.column("tank.T").unwrap();
    let mut worst_t: f64 = 0.0;
    let mut worst_m: f64 = 0.0;
    for i in 0..t.len() {
        let m_exact = m0 - burn * t[i];
        worst_m = worst_m.max(((m[i] - m_exact) / m_exact).abs());
        let h = hr - (hr - h0) * (m_exact / m0).powf((f - burn) / burn);
        let t_exact = t_of_h(l, h);
        worst_t = worst_t.max(((tt[i] - t_exact) / t_exact).abs());
    }
    let t_end = *tt.last().unwrap();
    eprintln!("tank: worst rel T error {worst_t:.3e}, worst rel m error {worst_m:.3e}, T_end = {t_end:.4} K");
    assert!(
        t_end > t0 + 5.0,
        "the hot return must heat the tank: {t_end}"
    );
    assert!(worst_t < 1e-6, "T error {worst_t}");
    // The mass falls by the integral of the burned flow exactly (to round-off).
    assert!(worst_m < 1e-12, "m error {worst_m}");
}
