//! The compressible orifice flow function: reference values, symmetry, smoothness and exact
//! derivatives against central finite differences.

mod mock;

use mock::{build, vals, Mock, P};
use t2t_library::standard_registry;

const CP: f64 = 1004.5;

fn orifice(over: &[(&str, P)]) -> Mock {
    let c = standard_registry().get("GasOrifice").unwrap().clone();
    let mut o = vec![("A", P::R(1e-4)), ("Cd", P::R(1.0))];
    o.extend(over.iter().cloned());
    build(&c, "o", &o).unwrap()
}

/// Named state of the orifice: (p_a, p_b, T_a, T_b) with T from inStream(h)/cp.
fn state(pa: f64, pb: f64, ta: f64, tb: f64) -> std::collections::HashMap<String, f64> {
    vals(&[
        ("o.a.p", pa),
        ("o.b.p", pb),
        ("inStream(o.a.h_outflow)", CP * ta),
        ("inStream(o.b.h_outflow)", CP * tb),
        ("o.m_flow", 0.0),
    ])
}

/// The flow function `f(p_a, p_b, h_a, h_b)`: the residual `m_flow - f` at m_flow = 0, negated.
fn flow(m: &Mock, pa: f64, pb: f64, ta: f64, tb: f64) -> f64 {
    -m.eval(m.equation("m_flow ="), &state(pa, pb, ta, tb), 0.0)
}

#[test]
fn reference_values_choked_and_subsonic() {
    let m = orifice(&[]);
    let choked = flow(&m, 5e5, 1e5, 400.0, 300.0);
    assert!((choked - 0.101037).abs() < 5e-7, "choked {choked}");
    // Deeper below critical stays choked.
    assert!((flow(&m, 5e5, 2e4, 400.0, 300.0) - choked).abs() < 1e-15);
    let sub = flow(&m, 5e5, 4e5, 400.0, 300.0);
    assert!((sub - 0.082730).abs() < 5e-7, "subsonic {sub}");
    // Textbook formula without regularization.
    let (g, r) = (1.4_f64, 287.05);
    let pr = 0.8_f64;
    let exact = 1e-4
        * 5e5
        * (2.0 * g / ((g - 1.0) * r * 400.0) * (pr.powf(2.0 / g) - pr.powf((g + 1.0) / g))).sqrt();
    assert!((sub - exact).abs() < 1e-6 * exact);
}

#[test]
fn reverse_flow_by_symmetry() {
    let m = orifice(&[]);
    for (pa, pb) in [(5e5, 1e5), (5e5, 4e5), (1e5 + 50.0, 1e5), (1e5 + 1e3, 1e5)] {
        let f = flow(&m, pa, pb, 400.0, 300.0);
        let r = flow(&m, pb, pa, 300.0, 400.0);
        assert!(
            (f + r).abs() < 1e-14 * (1.0 + f.abs()),
            "{pa} {pb}: {f} vs {r}"
        );
        assert!(f > 0.0);
    }
    assert_eq!(flow(&m, 1e5, 1e5, 400.0, 300.0), 0.0);
}

/// Central finite difference of the flow in each argument against the symbolic derivative.
fn check_derivatives(m: &mut Mock, pa: f64, pb: f64, ta: f64, tb: f64) {
    let res = m.equation("m_flow =");
    let names = [
        "o.a.p",
        "o.b.p",
        "inStream(o.a.h_outflow)",
        "inStream(o.b.h_outflow)",
    ];
    let base = state(pa, pb, ta, tb);
    for n in names {
        let s = m.sym(n);
        let d = m.arena.diff(res, s).unwrap();
        let exact = -m.eval(d, &base, 0.0);
        let x = base[n];
        let h = 1e-7 * x.abs();
        let mut plus = base.clone();
        plus.insert(n.into(), x + h);
        let mut minus = base.clone();
        minus.insert(n.into(), x - h);
        let fd = -(m.eval(res, &plus, 0.0) - m.eval(res, &minus, 0.0)) / (2.0 * h);
        let scale = exact.abs().max(fd.abs()).max(1e-12);
        assert!(
            (exact - fd).abs() <= 1e-5 * scale + 1e-13,
            "d/d{n} at ({pa}, {pb}, {ta}, {tb}): exact {exact}, fd {fd}"
        );
    }
}

#[test]
fn derivatives_are_exact() {
    let mut m = orifice(&[]);
    let points = [
        (5e5, 1e5, 400.0, 300.0),         // choked
        (5e5, 4e5, 400.0, 300.0),         // subsonic
        (2e5, 1.9e5, 350.0, 300.0),       // subsonic, small ratio
        (1e5 + 500.0, 1e5, 400.0, 300.0), // above dp_small, regRoot transition
        (1e5 + 30.0, 1e5, 400.0, 300.0),  // inside the regularization, blended T
        (1e5 + 1e-3, 1e5, 400.0, 300.0),  // next to zero
        (1e5, 5e5, 300.0, 400.0),         // reverse choked
        (4e5, 5e5, 300.0, 400.0),         // reverse subsonic
        (1e5 - 30.0, 1e5, 400.0, 300.0),  // reverse, inside the regularization
    ];
    for (pa, pb, ta, tb) in points {
        check_derivatives(&mut m, pa, pb, ta, tb);
    }
}

#[test]
fn c1_through_zero_pressure_difference() {
    let mut m = orifice(&[]);
    let res = m.equation("m_flow =");
    let s = m.sym("o.a.p");
    let d = m.arena.diff(res, s).unwrap();
    let slope = |dp: f64| -m.eval(d, &state(1e5 + dp, 1e5, 400.0, 300.0), 0.0);
    let (l, z, r) = (slope(-1e-6), slope(0.0), slope(1e-6));
    assert!(z > 0.0 && z.is_finite());
    assert!(
        (l - z).abs() < 1e-6 * z && (r - z).abs() < 1e-6 * z,
        "{l} {z} {r}"
    );
    // Value continuous and monotone through zero.
    let f = |dp: f64| flow(&m, 1e5 + dp, 1e5, 400.0, 300.0);
    let mut last = f(-2e3);
    for k in -199..=200 {
        let v = f(k as f64 * 10.0);
        assert!(v > last, "not increasing at dp = {}", k * 10);
        last = v;
    }
}

#[test]
fn enthalpy_and_composition_pass_through() {
    let m = orifice(&[]);
    let e = m.equation("a.h_outflow");
    let v = vals(&[("o.a.h_outflow", 3e5), ("inStream(o.b.h_outflow)", 3e5)]);
    assert_eq!(m.eval(e, &v, 0.0), 0.0);
    m.equation("b.far_outflow = inStream(a.far_outflow)");
}

#[test]
fn finite_at_poor_guesses() {
    let mut m = orifice(&[]);
    let res = m.equation("m_flow =");
    let syms: Vec<_> = ["o.a.p", "o.b.p", "inStream(o.a.h_outflow)"]
        .iter()
        .map(|n| m.sym(n))
        .collect();
    let ders: Vec<_> = syms
        .iter()
        .map(|&s| m.arena.diff(res, s).unwrap())
        .collect();
    for (pa, pb, ta, tb) in [
        (0.0, 0.0, 0.0, 0.0),
        (1e5, 0.0, 0.0, 300.0),
        (0.0, 1e5, 300.0, 0.0),
        (1e5, 1e5, 0.0, 0.0),
        (-1e3, 1e5, -5.0, 300.0),
    ] {
        let s = state(pa, pb, ta, tb);
        assert!(m.eval(res, &s, 0.0).is_finite(), "({pa}, {pb}, {ta}, {tb})");
        for &d in &ders {
            assert!(
                m.eval(d, &s, 0.0).is_finite(),
                "derivative at ({pa}, {pb}, {ta}, {tb})"
            );
        }
    }
}
