//! Every external function's first and second partial derivatives against central finite
//! differences (`t2t_expr::max_partial_error`, 1e-6 relative) on grids over the valid range, plus
//! exactness checks against closed-form identities.

#![allow(clippy::cloned_ref_to_slice_refs)]

use std::sync::Arc;

use t2t_expr::{max_partial_error, ExternalFunction};
use t2t_media::atmos::{atmosphere_function, flight_function, AtmosQuantity, FlightQuantity};
use t2t_media::flow::{isentropic_function, orifice_function, Isentropic, OrificeGas};
use t2t_media::heat::{correlation_function, Correlation};
use t2t_media::liquid::{Curve, Viscosity};
use t2t_media::turbo::{machine_t_out_const_gamma_function, machine_t_out_function};
use t2t_media::{medium, medium_names, Gas, GasProp, LiquidProp};

const TOL: f64 = 1e-6;

/// Largest relative error of the exact partials of `f` at `p` against a Richardson-extrapolated
/// central difference `(4 D(h/2) − D(h))/3` with `h = rel_step·|x_i|` (`rel_step·1e-3` at 0;
/// error O(h⁴), so the reference itself is accurate to ~1e-10; a plain central difference with a 1e-6 step, as in
/// `t2t_expr::max_partial_error`, has rounding noise of 1e-16·|f|/h that exceeds 1e-6 of small
/// derivatives such as ∂s°/∂far or d²T_out/dT_in²). Derivatives below `floor` in magnitude
/// are compared absolutely.
fn richardson_error(f: &dyn ExternalFunction, p: &[f64], floor: f64, rel_step: &[f64]) -> f64 {
    let mut worst: f64 = 0.0;
    let mut w = p.to_vec();
    for i in 0..f.arity() {
        let exact = f.partial(i).map_or(0.0, |d| d.eval(p));
        let rs = rel_step[i.min(rel_step.len() - 1)];
        let h = rs * if p[i] != 0.0 { p[i].abs() } else { 1e-3 };
        let mut central = |h: f64| {
            w[i] = p[i] + h;
            let up = f.eval(&w);
            w[i] = p[i] - h;
            let dn = f.eval(&w);
            w[i] = p[i];
            (up - dn) / (2.0 * h)
        };
        let (d1, d2) = (central(h), central(h / 2.0));
        let fd = (4.0 * d2 - d1) / 3.0;
        let scale = exact.abs().max(fd.abs()).max(floor);
        worst = worst.max((exact - fd).abs() / scale);
    }
    worst
}

/// Checks first and second partials of `f` at every point (`floor`: see [`richardson_error`]),
/// and the first partials also with `t2t_expr::max_partial_error` at a 1e-4 relative tolerance
/// (the most its fixed 1e-6 step resolves everywhere).
fn check(f: &Arc<dyn ExternalFunction>, points: &[Vec<f64>], floor: f64) {
    check_step(f, points, floor, &[1e-3]);
}

/// [`check`] with given relative finite-difference steps (one per argument, or one for all). Sample points must lie at least a
/// few steps away from the points where a correlation is only C1 (blend edges, table knots,
/// the orifice's Δp = 0 and ±δ), because there the second derivative jumps by design (C1
/// continuity there is checked in `tests/smoothness.rs`).
fn check_step(f: &Arc<dyn ExternalFunction>, points: &[Vec<f64>], floor: f64, rel_step: &[f64]) {
    assert!(!points.is_empty());
    for p in points {
        assert_eq!(p.len(), f.arity(), "{}", f.name());
        assert!(
            f.check(p).is_ok(),
            "{} sample point {p:?} outside valid range: {:?}",
            f.name(),
            f.check(p)
        );
        let v = f.eval(p);
        assert!(v.is_finite(), "{} at {p:?} = {v}", f.name());
        let e1 = richardson_error(&**f, p, floor, rel_step);
        assert!(
            e1 < TOL,
            "{} first partials at {p:?}: error {e1:e}",
            f.name()
        );
        let e0 = max_partial_error(&**f, p, floor.max(1e-9 * v.abs()));
        assert!(
            e0 < 1e-4,
            "{} first partials (max_partial_error) at {p:?}: {e0:e}",
            f.name()
        );
        for i in 0..f.arity() {
            if let Some(d) = f.partial(i) {
                let e2 = richardson_error(&*d, p, floor, rel_step);
                assert!(
                    e2 < TOL,
                    "{} second partials d{i}/* at {p:?}: error {e2:e}",
                    d.name()
                );
            }
        }
    }
}

fn grid(axes: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut out = vec![vec![]];
    for ax in axes {
        let mut next = Vec::new();
        for p in &out {
            for &x in ax {
                let mut q = p.clone();
                q.push(x);
                next.push(q);
            }
        }
        out = next;
    }
    out
}

fn lin(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * (i as f64 + 0.55) / n as f64)
        .collect()
}

#[test]
fn gas_functions() {
    let temps = {
        let mut t = lin(200.0, 6000.0, 23);
        // Inside the 950–1050 K blend (which is C2 at its edges, so stay 5 K away from them).
        t.extend([940.0, 957.0, 975.0, 1000.3, 1025.0, 1043.0, 1061.0]);
        t
    };
    for gas in [Gas::air(), Gas::combustion(12.0, 23.0)] {
        let fars = if gas.has_far() {
            vec![0.002, 0.013, 0.031, 0.06]
        } else {
            vec![]
        };
        let with_far = |mut axes: Vec<Vec<f64>>| {
            if gas.has_far() {
                axes.push(fars.clone());
            }
            grid(&axes)
        };
        for prop in [GasProp::Cp, GasProp::H, GasProp::S0, GasProp::Gamma] {
            check(&gas.function(prop), &with_far(vec![temps.clone()]), 1e-9);
        }
        let ps = vec![2.0e4, 1.0e5, 3.3e6];
        for prop in [GasProp::S, GasProp::Rho] {
            check(
                &gas.function(prop),
                &with_far(vec![temps.clone(), ps.clone()]),
                1e-12,
            );
        }
        if gas.has_far() {
            check(&gas.function(GasProp::R), &grid(&[fars.clone()]), 1e-9);
        }
        // Transport: away from the CEA range joins (1000 K; 1073.2 K for H2O) blend edges.
        let t_tr = vec![
            210.0, 330.0, 480.0, 700.0, 930.0, 1000.4, 1040.0, 1073.0, 1100.0, 1500.0, 2600.0,
            4400.0,
        ];
        check(
            &gas.function(GasProp::Mu),
            &with_far(vec![t_tr.clone()]),
            1e-15,
        );
        check(
            &gas.function(GasProp::K),
            &with_far(vec![t_tr.clone()]),
            1e-12,
        );
        // Inverses: sample at states computed from valid temperatures.
        let far_list = if gas.has_far() {
            fars.clone()
        } else {
            vec![0.0]
        };
        let mut hp = Vec::new();
        let mut sp = Vec::new();
        for &t in temps.iter().filter(|&&t| t > 201.0 && t < 5990.0) {
            for &far in &far_list {
                let h = gas.h(t, far).unwrap();
                let s = gas.s(t, 4.0e5, far).unwrap();
                if gas.has_far() {
                    hp.push(vec![h, far]);
                    sp.push(vec![s, 4.0e5, far]);
                } else {
                    hp.push(vec![h]);
                    sp.push(vec![s, 4.0e5]);
                }
            }
        }
        check(&gas.function(GasProp::TFromH), &hp, 1e-12);
        // s ~ 7e3 J/(kg K): a 1e-3 step in s moves T by ~6 K, across the blend edges; use 1e-4
        // for s (and keep 1e-3 for p and far, where a smaller step is rounding-dominated).
        check_step(
            &gas.function(GasProp::TFromS),
            &sp,
            1e-12,
            &[1e-4, 1e-3, 1e-3],
        );
    }
}

/// The hyper-dual derivatives are exact, not approximations: identities hold to rounding.
#[test]
fn gas_derivative_identities_are_exact() {
    let cg = Gas::combustion(12.0, 23.0);
    let h = cg.function(GasProp::H);
    let cp = cg.function(GasProp::Cp);
    let tfh = cg.function(GasProp::TFromH);
    let tfs = cg.function(GasProp::TFromS);
    for t in [250.0, 700.0, 980.0, 1020.0, 1800.0, 4000.0] {
        let far = 0.025;
        let a = [t, far];
        let c = cp.eval(&a);
        assert!((h.partial(0).unwrap().eval(&a) - c).abs() <= 1e-12 * c);
        let hv = h.eval(&a);
        let d = tfh.partial(0).unwrap().eval(&[hv, far]);
        assert!((d * c - 1.0).abs() < 1e-12, "dT/dh * cp = {}", d * c);
        // dT/dp at constant s = R T / (p cp).
        let p = 7.0e5;
        let s = cg.s(t, p, far).unwrap();
        let dtdp = tfs.partial(1).unwrap().eval(&[s, p, far]);
        let expect = cg.r(far) * t / (p * c);
        assert!((dtdp / expect - 1.0).abs() < 1e-6, "{dtdp} vs {expect}");
        // Second derivative d²T/dh² = −cp'(T)/cp³.
        let dcp = cp.partial(0).unwrap().eval(&a);
        let d2 = tfh.partial(0).unwrap().partial(0).unwrap().eval(&[hv, far]);
        assert!((d2 / (-dcp / c.powi(3)) - 1.0).abs() < 1e-9, "{d2}");
    }
}

#[test]
fn atmosphere_functions() {
    // Avoid layer boundaries, where the temperature slope jumps (property of the standard).
    let alts: Vec<f64> = [
        -4000.0, 3000.0, 10_000.0, 15_000.0, 25_000.0, 40_000.0, 49_000.0, 60_000.0, 75_000.0,
        83_000.0,
    ]
    .to_vec();
    for geometric in [false, true] {
        for q in [
            AtmosQuantity::T,
            AtmosQuantity::P,
            AtmosQuantity::Rho,
            AtmosQuantity::A,
        ] {
            check(
                &atmosphere_function(q, geometric),
                &grid(&[alts.clone(), vec![-20.0, 3.7, 15.0]]),
                1e-14,
            );
        }
    }
}

#[test]
fn flight_functions() {
    let m = lin(0.05, 3.0, 9);
    let t = vec![216.65, 288.15];
    let p = vec![2.0e4, 101_325.0];
    {
        check(
            &flight_function(FlightQuantity::Tas, 1.4, 287.05),
            &grid(&[m.clone(), t.clone()]),
            1e-12,
        );
    }
    check(
        &flight_function(FlightQuantity::Q, 1.4, 287.05),
        &grid(&[p.clone(), m.clone()]),
        1e-12,
    );
    check(
        &flight_function(FlightQuantity::Tt, 1.4, 287.05),
        &grid(&[t.clone(), m.clone()]),
        1e-12,
    );
    check(
        &flight_function(FlightQuantity::Pt, 1.4, 287.05),
        &grid(&[p.clone(), m.clone()]),
        1e-12,
    );
    check(
        &flight_function(FlightQuantity::RamRecovery, 1.4, 287.05),
        &grid(&[m.clone()]),
        1e-12,
    );
}

#[test]
fn isentropic_functions() {
    let m = lin(0.05, 4.0, 13);
    for rel in [
        Isentropic::TRatio,
        Isentropic::PRatio,
        Isentropic::RhoRatio,
        Isentropic::AreaRatio,
        Isentropic::MassFlowParameter,
    ] {
        for g in [1.3, 1.4] {
            check(&isentropic_function(rel, g), &grid(&[m.clone()]), 1e-12);
        }
    }
    check(
        &isentropic_function(Isentropic::MachFromPRatio, 1.4),
        &grid(&[lin(0.01, 0.99, 13)]),
        1e-12,
    );
}

#[test]
fn orifice_function_all_regimes() {
    let f = orifice_function(OrificeGas::default());
    let p1 = 5.0e5;
    // Choked, unchoked, inside the regularisation band (|Δp| < 2500 Pa), reverse flow.
    let p2 = vec![
        1.0e5, 2.0e5, 3.0e5, 4.0e5, 4.9e5, 4.99e5, 4.998e5, 5.0013e5, 5.002e5, 5.2e5, 7.0e5, 1.2e6,
    ];
    let pts = grid(&[
        vec![p1],
        p2,
        vec![400.0],
        vec![310.0],
        vec![1e-4],
        vec![0.8],
    ]);
    check_step(&f, &pts, 1e-15, &[1e-5]);
}

#[test]
fn liquid_orifice_function_all_regimes() {
    let f = t2t_media::flow::liquid_orifice_function(100.0);
    let pts = grid(&[
        vec![-2e5, -350.0, -40.0, 13.0, 60.0, 700.0, 3e6],
        vec![790.0],
        vec![2e-4],
        vec![0.65],
    ]);
    check_step(&f, &pts, 1e-15, &[1e-4]);
}

#[test]
fn correlation_functions() {
    use Correlation::*;
    let re_t = lin(3000.0, 1e6, 9);
    let pr = vec![0.7, 1.2, 5.0, 60.0];
    check(
        &correlation_function(Gnielinski),
        &grid(&[re_t.clone(), pr.clone(), vec![0.02, 0.03]]),
        1e-12,
    );
    check(
        &correlation_function(GnielinskiPetukhov),
        &grid(&[re_t.clone(), pr.clone()]),
        1e-12,
    );
    check(
        &correlation_function(GnielinskiGas),
        &grid(&[lin(1e4, 1e6, 7), vec![0.7, 1.3], vec![1e-3, 0.01, 0.2]]),
        1e-12,
    );
    check(
        &correlation_function(GnielinskiLiquid),
        &grid(&[lin(3e3, 1e6, 7), vec![2.0, 80.0], vec![1e-3, 0.01, 0.2]]),
        1e-12,
    );
    check(
        &correlation_function(PetukhovF),
        &grid(&[re_t.clone()]),
        1e-12,
    );
    let re_f = lin(4000.0, 1e7, 9);
    let rr = vec![2e-6, 1e-5, 1e-3, 0.02];
    check(
        &correlation_function(HaalandF),
        &grid(&[re_f.clone(), rr.clone()]),
        1e-12,
    );
    check(
        &correlation_function(ColebrookF),
        &grid(&[re_f.clone(), rr.clone()]),
        1e-12,
    );
    // All-regime blends, including points inside the 2300–3000 transition.
    let re_all = vec![
        10.0, 500.0, 2000.0, 2350.0, 2500.0, 2650.0, 2950.0, 3100.0, 2e4, 3e5,
    ];
    check(
        &correlation_function(FrictionBlend),
        &grid(&[re_all.clone(), rr.clone(), vec![64.0, 57.0]]),
        1e-12,
    );
    check(
        &correlation_function(NusseltBlend),
        &grid(&[re_all.clone(), pr.clone(), vec![3.66, 5.33]]),
        1e-12,
    );
    let alpha = lin(0.0, 1.0, 9);
    for c in [ShahLondonNuH1, ShahLondonNuT, ShahLondonFRe] {
        check(&correlation_function(c), &grid(&[alpha.clone()]), 1e-12);
    }
    check(
        &correlation_function(Htc),
        &grid(&[vec![3.66, 250.0], vec![0.026, 0.14], vec![1e-3, 5e-3]]),
        1e-12,
    );
    check(
        &correlation_function(EntranceFactor),
        &grid(&[vec![1e-3, 0.01, 0.3]]),
        1e-12,
    );
    check(
        &correlation_function(HydraulicDiameter),
        &grid(&[vec![1e-6, 4e-5], vec![4e-3, 0.03]]),
        1e-12,
    );
    check(
        &correlation_function(HydraulicDiameterRect),
        &grid(&[vec![1e-3, 2e-3], vec![5e-3, 9e-3]]),
        1e-12,
    );
    check(
        &correlation_function(HydraulicDiameterOffsetStrip),
        &grid(&[vec![1.5e-3], vec![6e-3, 9e-3], vec![3e-3], vec![1e-4, 2e-4]]),
        1e-12,
    );
}

#[test]
fn turbomachinery_functions() {
    let comp = grid(&[lin(220.0, 700.0, 4), lin(1.2, 30.0, 4), vec![0.7, 0.9]]);
    let turb = grid(&[lin(700.0, 1900.0, 4), lin(0.05, 0.8, 4), vec![0.8, 0.92]]);
    // Floor 1e-9 K per unit argument: d²T_out/dT_in² is nearly zero (T_out ∝ T_in at constant cp).
    check(&machine_t_out_const_gamma_function(true, 1.4), &comp, 1e-9);
    check(
        &machine_t_out_const_gamma_function(false, 1.33),
        &turb,
        1e-9,
    );
    // Variable cp: keep the exit and isentropic temperatures 5 K away from the C2 edges of the
    // 950–1050 K NASA blend.
    let away = |t: f64| (t - 950.0).abs() > 5.0 && (t - 1050.0).abs() > 5.0;
    let keep = |gas: &Gas, pts: &[Vec<f64>], compressor: bool| -> Vec<Vec<f64>> {
        pts.iter()
            .filter(|p| {
                let far = p.get(3).copied().unwrap_or(0.0);
                let t_out = if compressor {
                    t2t_media::turbo::compressor_t_out(gas, p[0], p[1], p[2], far)
                } else {
                    t2t_media::turbo::turbine_t_out(gas, p[0], p[1], p[2], far)
                }
                .unwrap();
                let t_s = t2t_media::turbo::isentropic_t_out(gas, p[0], p[1], far).unwrap();
                away(t_out) && away(t_s) && away(p[0])
            })
            .cloned()
            .collect()
    };
    let air = Gas::air();
    check(
        &machine_t_out_function(&air, true),
        &keep(&air, &comp, true),
        1e-9,
    );
    check(
        &machine_t_out_function(&air, false),
        &keep(&air, &turb, false),
        1e-9,
    );
    let cg = Gas::combustion(12.0, 23.0);
    let add_far = |pts: &Vec<Vec<f64>>| {
        pts.iter()
            .flat_map(|p| [0.002, 0.02, 0.045].map(|f| [p.clone(), vec![f]].concat()))
            .collect::<Vec<_>>()
    };
    let t_pts = keep(&cg, &add_far(&turb), false);
    let c_pts = keep(&cg, &add_far(&comp), true);
    assert!(t_pts.len() > 60 && c_pts.len() > 60);
    check(&machine_t_out_function(&cg, false), &t_pts, 1e-9);
    check(&machine_t_out_function(&cg, true), &c_pts, 1e-9);
}

#[test]
fn liquid_functions() {
    for name in medium_names() {
        let m = medium(&name).unwrap();
        let Some(l) = m.as_liquid() else { continue };
        // Table knots (C1 points) of every curve; keep the sample points 1 K away.
        let mut knots = Vec::new();
        for c in [&l.rho, &l.cp, &l.k] {
            if let Curve::Pchip(p) | Curve::LogPchip(p) = c {
                knots.extend_from_slice(p.knots());
            }
        }
        if let Viscosity::Dynamic(Curve::LogPchip(p)) | Viscosity::Dynamic(Curve::Pchip(p)) = &l.mu
        {
            knots.extend_from_slice(p.knots());
        }
        let temps: Vec<f64> = lin(l.t_min, l.t_max, 23)
            .into_iter()
            .filter(|t| knots.iter().all(|k| (t - k).abs() > 1.0))
            .collect();
        assert!(temps.len() > 12, "{name}: too few sample points");
        for prop in [
            LiquidProp::Rho,
            LiquidProp::Cp,
            LiquidProp::H,
            LiquidProp::Mu,
            LiquidProp::Nu,
            LiquidProp::K,
            LiquidProp::Pr,
        ] {
            let f = l.function(prop);
            let floor = match prop {
                LiquidProp::Rho | LiquidProp::Cp => 1e-7,
                LiquidProp::H => 1e-6,
                LiquidProp::Mu => 1e-15,
                LiquidProp::Nu => 1e-18,
                LiquidProp::K => 1e-13,
                LiquidProp::Pr => 1e-8,
            };
            check(&f, &grid(&[temps.clone()]), floor);
        }
        // h is the exact integral of cp: dh/dT = cp to rounding.
        let h = l.function(LiquidProp::H);
        for &t in &temps {
            let cp = l.cp(t).unwrap();
            assert!(
                (h.partial(0).unwrap().eval(&[t]) - cp).abs() <= 1e-9 * cp,
                "{name} at {t}"
            );
        }
    }
}

/// Third and fourth derivatives are exact too (hyper-dual orders up to 4): d³h/dT³ = d²cp/dT².
#[test]
fn higher_order_partials() {
    let air = Gas::air();
    let h = air.function(GasProp::H);
    let cp = air.function(GasProp::Cp);
    let h3 = h
        .partial(0)
        .unwrap()
        .partial(0)
        .unwrap()
        .partial(0)
        .unwrap();
    let cp2 = cp.partial(0).unwrap().partial(0).unwrap();
    for t in [300.0, 700.0, 1500.0] {
        let (a, b) = (h3.eval(&[t]), cp2.eval(&[t]));
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1e-12), "{a} {b}");
    }
    let h4 = h3.partial(0).unwrap();
    let h5 = h4.partial(0).unwrap();
    assert!(h5.eval(&[700.0]).is_finite());
    assert!(h5.partial(0).is_none());
}
