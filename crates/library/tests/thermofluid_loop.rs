//! Closed PAO loop: mass conservation, energy balance over 2 h, bypass valve split.

mod tf_common;

use tf_common::run;

#[test]
fn pao_loop_conserves_mass_and_energy_and_splits_20_100() {
    let r = run("models/tests/tf_pao_loop.ron");
    let col = |n: &str| {
        r.column(n)
            .unwrap_or_else(|| panic!("no column {n}; have {:?}", r.names))
    };
    let t = col("time");
    let m = col("acc.m");
    let m_rel = m
        .iter()
        .map(|x| ((x - m[0]) / m[0]).abs())
        .fold(0.0, f64::max);
    // Stored energy of the loop.
    let stored = |k: usize| {
        col("acc.U")[k]
            + col("plate.U")[k]
            + col("bypass.U")[k]
            + 1.0 * 900.0 * col("bypass.T_w")[k]
            + col("hx.U_hot")[k]
    };
    let q_load = 5000.0;
    let mut worst: f64 = 0.0;
    let n = t.len();
    let heat_in_total = q_load * t[n - 1] + col("pump.E")[n - 1];
    for (k, &tk) in t.iter().enumerate() {
        let balance = q_load * tk + col("pump.E")[k] - col("hx.E_hot")[k];
        let change = stored(k) - stored(0);
        worst = worst.max((change - balance).abs() / heat_in_total);
        if std::env::var("TF_TRACE").is_ok() && k % 10 == 0 {
            eprintln!("t {tk:.0} err {:.3e} J", change - balance);
        }
    }
    // Split: HX leg flow / valve inlet flow.
    let split = |k: usize| col("hx.hot_a.m_flow")[k] / col("valve2.inlet.m_flow")[k];
    let k_closed = t.iter().position(|&x| x >= 3000.0).unwrap();
    let k_open = n - 1;
    eprintln!(
        "loop: mass drift {m_rel:.2e}; energy: heat in {heat_in_total:.6e} J, worst |dU - (Qin - Qout)|/Qin {worst:.2e}; \
         pump flow {:.4} kg/s, work {:.2} W; split open {:.6}, closed {:.6}; T_plate end {:.3} K",
        col("pump.m_flow")[n - 1],
        col("pump.W")[n - 1],
        split(k_open),
        split(k_closed),
        col("plate.T")[n - 1]
    );
    assert!(m_rel < 1e-12, "mass drift {m_rel}");
    assert!(worst < 1e-6, "energy balance {worst}");
    assert!((split(k_open) - 0.2).abs() < 1e-9);
    assert!((split(k_closed) - 1.0).abs() < 1e-9);
    // The load is really rejected to the fuel by the end.
    assert!(col("hx.Q_cold")[n - 1] > 1000.0);
}
