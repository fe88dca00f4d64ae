//! N-node counter-flow heat exchanger: effectiveness vs the e-NTU formula as N grows, the
//! steady-state energy balances, and the wall time constant.

mod tf_common;

use tf_common::{last, results_of_text, run};

const EFF_MODEL: &str = "models/tests/tf_hx_effectiveness.ron";

/// Counter-flow effectiveness.
fn eff_ntu(ntu: f64, cr: f64) -> f64 {
    let e = (-ntu * (1.0 - cr)).exp();
    (1.0 - e) / (1.0 - cr * e)
}

fn effectiveness(n: usize) -> (f64, [f64; 4]) {
    let text = std::fs::read_to_string(tf_common::root().join(EFF_MODEL)).unwrap();
    assert!(text.contains("\"N\": 3,"));
    let text = text.replace("\"N\": 3,", &format!("\"N\": {n},"));
    let r = results_of_text(EFF_MODEL, &text);
    let (th_in, tc_in, ch, cc) = (400.0, 300.0, 100.0, 200.0);
    let th_out = last(&r, &format!("hx.T_h_{n}"));
    let tc_out = last(&r, "hx.T_c_1");
    let hot_loss = ch * (th_in - th_out);
    let cold_gain = cc * (tc_out - tc_in);
    let e = (th_in - th_out) / (th_in - tc_in);
    (
        e,
        [
            hot_loss,
            cold_gain,
            last(&r, "hx.Q_hot"),
            last(&r, "hx.Q_cold"),
        ],
    )
}

#[test]
fn effectiveness_tends_to_e_ntu_and_balances_close() {
    let (cmin, cmax, ua) = (100.0, 200.0, 1.0 / (1.0 / 400.0 + 1.0 / 400.0));
    let exact = eff_ntu(ua / cmin, cmin / cmax);
    let (e3, q3) = effectiveness(3);
    let (e24, q24) = effectiveness(24);
    let (err3, err24) = ((e3 - exact).abs(), (e24 - exact).abs());
    eprintln!(
        "e-NTU {exact:.6}; N=3: {e3:.6} (err {err3:.3e}); N=24: {e24:.6} (err {err24:.3e}); ratio {:.2}",
        err3 / err24
    );
    assert!(err3 / err24 >= 4.0, "error must fall 4x from N=3 to N=24");
    for q in [q3, q24] {
        let worst = q
            .iter()
            .map(|x| ((x - q[0]) / q[0]).abs())
            .fold(0.0, f64::max);
        eprintln!("steady state: hot loss {:.9} W, cold gain {:.9} W, wall in {:.9} W, wall out {:.9} W, worst rel {worst:.2e}", q[0], q[1], q[2], q[3]);
        assert!(worst < 1e-9, "balances differ: {q:?}");
    }
}

#[test]
fn wall_time_constant_after_hot_inlet_step() {
    let r = run("models/tests/tf_hx_step.ron");
    let m_core = last(&r, "hx.m_core");
    let tau = m_core * 900.0 / (5.0 + 5.0);
    assert!((m_core - 2700.0 * 0.3 * 0.2 * 0.3 * 0.3).abs() < 1e-9);
    let t = r.column("time").unwrap();
    let n = 3;
    let mean_wall: Vec<f64> = (0..t.len())
        .map(|k| {
            (1..=n)
                .map(|i| r.column(&format!("hx.T_w_{i}")).unwrap()[k])
                .sum::<f64>()
                / n as f64
        })
        .collect();
    // Time at which the wall has covered 1 - 1/e of its 50 K rise.
    let target = 300.0 + 50.0 * (1.0 - (-1.0f64).exp());
    let k = mean_wall
        .iter()
        .position(|&v| v >= target)
        .expect("never reached 63.2 %");
    let f = (target - mean_wall[k - 1]) / (mean_wall[k] - mean_wall[k - 1]);
    let t63 = t[k - 1] + f * (t[k] - t[k - 1]) - 10.0;
    eprintln!(
        "wall: tau measured {t63:.2} s, m_w c_w/(hA_h + hA_c) = {tau:.2} s, rel {:.3e}",
        (t63 - tau) / tau
    );
    assert!(((t63 - tau) / tau).abs() < 0.05);
}

#[test]
fn convection_per_node_follows_gnielinski_and_laminar_nu() {
    let r = run("models/tests/tf_hx_correlation.ron");
    let air = t2t_media::Gas::air();
    // Default geometry: core 0.3 x 0.2 x 0.1 m, metal fraction 0.3, half the void per stream,
    // D_h = 2 mm, N = 3.
    let v_stream = 0.5 * 0.7 * 0.3 * 0.2 * 0.1;
    let (a_flow, a_ht, dh, cp, n) = (v_stream / 0.3, 4.0 * v_stream / 2e-3, 2e-3, 1004.5, 3.0);
    for (side, m, tvar) in [("hot", 0.5, "T_h"), ("cold", 0.05, "T_c")] {
        for i in 1..=3 {
            let t = last(&r, &format!("hx.{tvar}_{i}"));
            let tw = last(&r, &format!("hx.T_w_{i}"));
            let q = if side == "hot" {
                last(&r, &format!("hx.Q_h_{i}"))
            } else {
                -last(&r, &format!("hx.Q_c_{i}"))
            };
            let ha = q / (t - tw);
            let (mu, k) = (air.mu(t, 0.0).unwrap(), air.k(t, 0.0).unwrap());
            let re = m * dh / (a_flow * mu);
            let pr = mu * cp / k;
            let nu = t2t_media::heat::nusselt(re, pr, 3.66);
            let exact = nu * k / dh * a_ht / n;
            eprintln!("hx {side} node {i}: Re {re:.1}, Pr {pr:.4}, Nu {nu:.4}, hA {ha:.6} W/K (correlation {exact:.6})");
            if side == "hot" {
                assert!(re > 3000.0, "hot side should be turbulent: {re}");
                let gn = t2t_media::heat::gnielinski_petukhov(re, pr);
                assert!((nu - gn).abs() < 1e-12 * gn);
            } else {
                assert!(re < 2300.0 && (nu - 3.66).abs() < 1e-12);
            }
            assert!(
                (ha - exact).abs() < 1e-7 * exact,
                "{side} {i}: {ha} vs {exact}"
            );
        }
    }
}
