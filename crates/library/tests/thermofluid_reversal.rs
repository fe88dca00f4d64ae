//! Flow reversal through a pipe, valve and volume chain: simulates through zero flow and
//! conserves mass and energy.

mod tf_common;

use tf_common::run;

#[test]
fn flow_reversal_runs_through_zero_and_conserves() {
    let r = run("models/tests/tf_flow_reversal.ron");
    let col = |n: &str| {
        r.column(n)
            .unwrap_or_else(|| panic!("no column {n}; have {:?}", r.names))
    };
    let t = col("time");
    let m = col("valve.m_flow");
    let n = t.len();
    assert!(
        (t[n - 1] - 200.0).abs() < 1e-9,
        "did not reach the stop time"
    );
    let (m0, m_end) = (m[0], m[n - 1]);
    assert!(
        m0 > 1e-3 && m_end < -1e-3,
        "flow must reverse: {m0} -> {m_end}"
    );
    let stored_m = |k: usize| col("vol.m")[k];
    let stored_e =
        |k: usize| col("vol.U")[k] + col("pipe1.U")[k] + 0.5 * 900.0 * col("pipe1.T_w")[k];
    let mut worst_m: f64 = 0.0;
    let mut worst_e: f64 = 0.0;
    let gross_m = col("left.m_total")
        .iter()
        .chain(col("right.m_total"))
        .fold(0.0f64, |a, x| a.max(x.abs()));
    let gross_e = col("left.H_total")
        .iter()
        .chain(col("right.H_total"))
        .fold(0.0f64, |a, x| a.max(x.abs()));
    for k in 0..n {
        let dm = stored_m(k) - stored_m(0) - col("left.m_total")[k] - col("right.m_total")[k];
        let de = stored_e(k) - stored_e(0) - col("left.H_total")[k] - col("right.H_total")[k];
        worst_m = worst_m.max(dm.abs() / gross_m);
        worst_e = worst_e.max(de.abs() / gross_e);
    }
    eprintln!(
        "reversal: m_flow {m0:.5} -> {m_end:.5} kg/s; throughput {gross_m:.4} kg, {gross_e:.4e} J; \
         worst mass error {worst_m:.2e}, energy error {worst_e:.2e}; T_vol end {:.3} K",
        col("vol.T")[n - 1]
    );
    assert!(worst_m < 1e-9);
    assert!(worst_e < 1e-6);
}
