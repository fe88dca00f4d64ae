//! Every blend, switch and table knot is continuous in value and slope (C1), so that a Newton
//! solver never sees a jump. Each check evaluates the function and its exact partial just below
//! and just above the switch point.

use std::sync::Arc;

use t2t_expr::ExternalFunction;
use t2t_media::atmos::{atmosphere_function, flight_function, AtmosQuantity, FlightQuantity};
use t2t_media::flow::{critical_pressure_ratio, orifice_function, OrificeGas};
use t2t_media::heat::{correlation_function, Correlation};
use t2t_media::{medium, Gas, GasProp, LiquidProp};

/// Relative jumps `(value, slope)` of `f` in argument `i` across `x0` (points `x0 ± 1e-9·|x0|`).
/// A C0 break shows as a value jump of order 1, a C1 break as a slope jump of order 1; a smooth
/// function gives jumps of order 1e-9.
fn jumps(f: &Arc<dyn ExternalFunction>, args: &[f64], i: usize, x0: f64) -> (f64, f64) {
    jumps_eps(f, args, i, x0, 1e-9)
}

fn jumps_eps(
    f: &Arc<dyn ExternalFunction>,
    args: &[f64],
    i: usize,
    x0: f64,
    rel: f64,
) -> (f64, f64) {
    let eps = rel * x0.abs().max(1e-6);
    let mut lo = args.to_vec();
    let mut hi = args.to_vec();
    lo[i] = x0 - eps;
    hi[i] = x0 + eps;
    let d = f.partial(i).expect("non-constant");
    let (vl, vh) = (f.eval(&lo), f.eval(&hi));
    let (sl, sh) = (d.eval(&lo), d.eval(&hi));
    let vs = vl.abs().max(vh.abs()).max(1e-300);
    // Slopes are compared on the natural scale max(|f'|, |f|/|x0|), so that a slope that is zero
    // on one side (choking, M = 1, the laminar end of a blend) does not count as a jump.
    let ss = sl.abs().max(sh.abs()).max(vs / x0.abs().max(1e-300));
    // Value jump beyond the change the mean slope explains over the 2ε interval.
    let jv = (vh - vl - 0.5 * (sl + sh) * 2.0 * eps).abs() / vs;
    (jv, (sh - sl).abs() / ss)
}

fn assert_c1(f: &Arc<dyn ExternalFunction>, args: &[f64], i: usize, x0: f64) {
    let (jv, js) = jumps(f, args, i, x0);
    assert!(
        jv < 1e-7,
        "{} value jump {jv:e} at arg {i} = {x0}",
        f.name()
    );
    assert!(
        js < 1e-5,
        "{} slope jump {js:e} at arg {i} = {x0}",
        f.name()
    );
}

#[test]
fn nasa_range_blend_is_c1() {
    for gas in [Gas::air(), Gas::combustion(12.0, 23.0)] {
        let args: Vec<f64> = if gas.has_far() {
            vec![0.0, 0.03]
        } else {
            vec![0.0]
        };
        for prop in [GasProp::Cp, GasProp::H, GasProp::S0, GasProp::Gamma] {
            let f = gas.function(prop);
            for t in [950.0, 1000.0, 1050.0] {
                assert_c1(&f, &args, 0, t);
            }
        }
        // Transport: CEA ranges joined at 1000 K (1073.2 K for H2O), blended ±50 K.
        for prop in [GasProp::Mu, GasProp::K] {
            let f = gas.function(prop);
            for t in [950.0, 1000.0, 1023.2, 1050.0, 1073.2, 1123.2] {
                assert_c1(&f, &args, 0, t);
            }
        }
        // h and s° are C1 at the constant-cp extensions below 200 K and above 6000 K (cp itself
        // is only C0 there: its slope drops to zero outside the data).
        for prop in [GasProp::H, GasProp::S0] {
            let f = gas.function(prop);
            assert_c1(&f, &args, 0, 200.0);
            assert_c1(&f, &args, 0, 6000.0);
        }
        let (jv, _) = jumps(&gas.function(GasProp::Cp), &args, 0, 200.0);
        assert!(jv < 1e-7);
    }
}

#[test]
fn transition_blends_are_c1() {
    let fb = correlation_function(Correlation::FrictionBlend);
    let nb = correlation_function(Correlation::NusseltBlend);
    for re in [2300.0, 3000.0] {
        for rr in [0.0, 1e-4] {
            assert_c1(&fb, &[0.0, rr, 64.0], 0, re);
        }
        for pr in [0.7, 7.0] {
            assert_c1(&nb, &[0.0, pr, 3.66], 0, re);
        }
    }
    // Inside the blend the values lie between the laminar and the turbulent value.
    let f = fb.eval(&[2650.0, 0.0, 64.0]);
    let lam: f64 = 64.0 / 2650.0;
    let turb = correlation_function(Correlation::ColebrookF).eval(&[2650.0, 0.0]);
    assert!(f > lam.min(turb) && f < lam.max(turb));
}

#[test]
fn orifice_is_c1_at_choking_and_regularisation() {
    let gas = OrificeGas::default();
    let f = orifice_function(gas);
    let p1 = 5.0e5;
    let base = [p1, 0.0, 400.0, 330.0, 1e-4, 0.9];
    // Choking point, in p2 and (for fixed p2) in p1.
    let p2c = p1 * critical_pressure_ratio(1.4);
    assert_c1(&f, &base, 1, p2c);
    let mut b2 = base;
    b2[1] = 2.0e5;
    assert_c1(&f, &b2, 0, 2.0e5 / critical_pressure_ratio(1.4));
    // Regularisation band edges ±δ (δ = 0.005·mean pressure) and zero Δp, with unequal
    // temperatures on the two sides.
    // Edge: p1 − p2 = 0.005 (p1 + p2)/2  ⇒  p2 = p1 (1 − 0.0025)/(1 + 0.0025).
    let p2_plus = p1 * (1.0 - 0.0025) / (1.0 + 0.0025);
    let p2_minus = p1 * (1.0 + 0.0025) / (1.0 - 0.0025);
    for p2 in [p2_plus, p1, p2_minus] {
        assert_c1(&f, &base, 1, p2);
    }
    // Monotone decreasing in p2 through the band.
    let mut last = f64::INFINITY;
    for k in 0..=200 {
        let p2 = p1 * (0.99 + 0.0001 * k as f64);
        let mut a = base;
        a[1] = p2;
        let m = f.eval(&a);
        assert!(m < last, "not monotone at p2 = {p2}");
        last = m;
    }
}

#[test]
fn liquid_tables_are_c1_at_knots_and_ends() {
    for (name, prop, t_c) in [
        ("JP8", LiquidProp::Rho, 0.0),
        ("JP8", LiquidProp::Rho, 20.0),
        ("JP8", LiquidProp::Cp, 60.0),
        ("JP8", LiquidProp::Cp, 31.3), // first cp knot: linear extension below
        ("JP8", LiquidProp::H, 31.3),
        ("JP8", LiquidProp::Mu, 50.0),
        ("JP8", LiquidProp::Mu, 20.0),
        ("JP8", LiquidProp::K, 49.3),
        ("PAO-Sleiti", LiquidProp::Mu, 19.3),
        ("PAO-Sleiti", LiquidProp::Rho, 41.1),
        ("PAO-Sleiti", LiquidProp::Cp, 42.0),
        ("PAO-Sleiti", LiquidProp::K, 60.4),
    ] {
        let m = medium(name).unwrap();
        let f = m.as_liquid().unwrap().function(prop);
        assert_c1(&f, &[0.0], 0, t_c + 273.15);
    }
}

/// MIL-E-5007D recovery `1 − 0.075 (M − 1)^1.35` is C1 at M = 1, but its slope only vanishes like
/// (M − 1)^0.35: the slope jump shrinks as the probe interval shrinks.
#[test]
fn ram_recovery_is_c1_at_mach_1() {
    let f = flight_function(FlightQuantity::RamRecovery, 1.4, 287.05);
    let (jv, js9) = jumps_eps(&f, &[0.0], 0, 1.0, 1e-9);
    let (_, js6) = jumps_eps(&f, &[0.0], 0, 1.0, 1e-6);
    assert!(jv < 1e-9);
    assert!(js9 < 1e-4 && js9 < 0.1 * js6, "{js9:e} {js6:e}");
}

/// USSA-76 pressure is C1 across layer boundaries (dp/dH = −ρ g0); temperature is continuous
/// but its slope changes by design (the lapse rate of the standard).
#[test]
fn atmosphere_pressure_is_c1_at_layer_boundaries() {
    let p = atmosphere_function(AtmosQuantity::P, false);
    let t = atmosphere_function(AtmosQuantity::T, false);
    for h in [11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0] {
        assert_c1(&p, &[0.0, 0.0], 0, h);
        let (jv, _) = jumps(&t, &[0.0, 0.0], 0, h);
        assert!(jv < 1e-7, "T jump at {h}");
    }
}

/// Negative control: the checker does detect a slope break (the USSA-76 lapse-rate change at
/// 11 km) and a value break (the cp of the constant-cp extension has a slope break at 200 K).
#[test]
fn checker_detects_breaks() {
    let t = atmosphere_function(AtmosQuantity::T, false);
    let (_, js) = jumps(&t, &[0.0, 0.0], 0, 11_000.0);
    assert!(js > 0.1, "{js}");
    let cp = Gas::air().function(GasProp::Cp);
    let (_, js) = jumps(&cp, &[0.0], 0, 200.0);
    assert!(js > 1e-3, "{js}");
}

#[test]
fn liquid_orifice_is_c1() {
    let f = t2t_media::flow::liquid_orifice_function(100.0);
    for dp in [-100.0, 0.0, 100.0] {
        let (jv, js) = jumps(&f, &[0.0, 800.0, 1e-4, 0.7], 0, dp);
        assert!(jv < 1e-7 && js < 1e-5, "{dp}: {jv:e} {js:e}");
    }
}
