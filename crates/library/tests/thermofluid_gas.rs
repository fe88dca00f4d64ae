//! Gas side: adiabatic filling of an evacuated tank (T -> gamma*T0) and adiabatic choked
//! blowdown (closed-form p(t)), both through the media-crate orifice law of `GasValve`.

mod tf_common;

use tf_common::{last, run};

const GAMMA: f64 = 1.4;
const R: f64 = 287.05;

#[test]
fn filling_an_evacuated_tank_ends_at_gamma_t0() {
    let r = run("models/tests/tf_gas_fill.ron");
    let (t_end, p_end) = (last(&r, "tank.T"), last(&r, "tank.p"));
    let exact = GAMMA * 300.0;
    let rel = (t_end - exact) / exact;
    eprintln!(
        "fill: T_end = {t_end:.6} K (gamma*T0 = {exact}), rel {rel:.3e}; p_end = {p_end:.1} Pa"
    );
    assert!((p_end - 5e5).abs() < 5e5 * 1e-3, "tank not filled: {p_end}");
    assert!(rel.abs() < 1e-4);
}

#[test]
fn choked_blowdown_follows_the_closed_form() {
    let r = run("models/tests/tf_gas_blowdown.ron");
    // k from the orifice and tank parameters of the model.
    let (cd, area, v, t0, p0, p_amb): (f64, f64, f64, f64, f64, f64) =
        (0.8, 2e-5, 0.05, 300.0, 5e5, 1e5);
    let c = cd
        * area
        * (GAMMA / R).sqrt()
        * (2.0 / (GAMMA + 1.0)).powf((GAMMA + 1.0) / (2.0 * (GAMMA - 1.0)));
    let k = c * R * t0.sqrt() / v;
    let pr_crit = (2.0 / (GAMMA + 1.0)).powf(GAMMA / (GAMMA - 1.0));
    let t = r.column("time").unwrap();
    let p = r.column("tank.p").unwrap();
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for i in 0..t.len() {
        if p[i] * pr_crit <= p_amb * 1.001 {
            break;
        }
        let exact = p0 * (1.0 + (GAMMA - 1.0) / 2.0 * k * t[i]).powf(-2.0 * GAMMA / (GAMMA - 1.0));
        worst = worst.max(((p[i] - exact) / exact).abs());
        n += 1;
    }
    eprintln!("blowdown: k = {k:.6e} 1/s, {n} choked samples, worst rel p error {worst:.3e}");
    assert!(n > 20, "too few choked samples: {n}");
    assert!(worst < 1e-4);
}
