//! Every standard component builds, is locally balanced and behaves physically.

mod mock;

use std::sync::Arc;

use mock::{build, vals, Mock, P};
use t2t_domain::{Component, Domain, ParamKind, VarKind};
use t2t_library::{components_markdown, standard_components, standard_registry};

fn comp(name: &str) -> Arc<dyn Component> {
    standard_registry()
        .get(name)
        .unwrap_or_else(|| panic!("{name} not registered"))
        .clone()
}

/// The balance rule of the crate documentation: #equations = #locals + #port flow variables +
/// #port stream variables + #output signals.
fn expected_equations(c: &dyn Component, m: &Mock) -> usize {
    let mut n = m.vars.len();
    for p in &c.decl().ports {
        n += p
            .domain
            .variables()
            .iter()
            .filter(|v| matches!(v.kind, VarKind::Flow | VarKind::Stream))
            .count();
        if p.domain == Domain::SignalOut {
            n += 1;
        }
    }
    n
}

fn check_balanced(c: &Arc<dyn Component>, over: &[(&str, P)]) {
    let name = &c.decl().name;
    let m = build(c, "x", over).unwrap_or_else(|e| panic!("{name} does not build: {e}"));
    assert_eq!(
        m.equations.len(),
        expected_equations(c.as_ref(), &m),
        "{name} is not balanced: {} equations, {} locals",
        m.equations.len(),
        m.vars.len()
    );
    // Every port variable used belongs to a declared port of the right domain.
    for key in m.ports.keys().chain(m.in_streams.keys()) {
        let rest = key.strip_prefix("x.").unwrap();
        let (port, var) = rest.rsplit_once('.').unwrap();
        let p = c
            .decl()
            .find_port(port)
            .unwrap_or_else(|| panic!("{name}: undeclared port {port}"));
        assert!(p.domain.variables().iter().any(|v| v.name == var));
    }
    // Every local variable is documented (so `start:`/`fixed:` in RON can name it).
    for (path, attrs, _) in &m.vars {
        let local = path.strip_prefix("x.").unwrap();
        assert!(
            c.decl().variables.iter().any(|v| v.name == local),
            "{name}: variable {local} undocumented"
        );
        assert!(!attrs.doc.is_empty(), "{name}: variable {local} has no doc");
    }
    // Every declared port is used by an equation.
    for p in &c.decl().ports {
        let prefix = format!("x.{}.", p.name);
        assert!(
            m.ports.keys().any(|k| k.starts_with(&prefix)),
            "{name}: port {} unused",
            p.name
        );
    }
}

#[test]
fn every_component_builds_with_defaults_and_is_balanced() {
    let all = standard_components();
    assert_eq!(
        standard_registry().names().count(),
        all.len(),
        "duplicate names"
    );
    for c in &all {
        check_balanced(c, &[]);
    }
    check_balanced(&comp("GasPlenum"), &[("isothermal", P::I(1))]);
}

#[test]
fn declarations_are_documented() {
    for c in standard_components() {
        let d = c.decl();
        assert!(!d.summary().is_empty(), "{}", d.name);
        assert!(d.doc.lines().count() >= 1);
        assert!(
            !d.equations.is_empty(),
            "{}: no equations documented",
            d.name
        );
        for p in &d.ports {
            assert!(!p.doc.is_empty(), "{}.{}", d.name, p.name);
        }
        for p in &d.params {
            assert!(!p.doc.is_empty(), "{}.{}", d.name, p.name);
        }
    }
}

#[test]
fn bad_parameter_values_are_errors_not_panics() {
    for c in standard_components() {
        let d = c.decl().clone();
        for p in d.params.iter().filter(|p| p.kind == ParamKind::Real) {
            for v in [f64::NAN, f64::INFINITY, -1e300, -1.0, 0.0, 1e-300, 1e300] {
                let r = build(&c, "x", &[(p.name.as_str(), P::R(v))]);
                if v.is_nan() {
                    assert!(r.is_err(), "{}.{} accepts NaN", d.name, p.name);
                }
                if p.min == Some(f64::MIN_POSITIVE) && v <= 0.0 {
                    assert!(r.is_err(), "{}.{} accepts {v}", d.name, p.name);
                }
            }
        }
    }
    // Structural checks beyond ranges.
    assert!(build(&comp("PI"), "x", &[("k", P::R(0.0))]).is_err());
    assert!(build(
        &comp("PI"),
        "x",
        &[("y_min", P::R(2.0)), ("y_max", P::R(1.0))]
    )
    .is_err());
    assert!(build(
        &comp("Limiter"),
        "x",
        &[("u_min", P::R(2.0)), ("u_max", P::R(1.0))]
    )
    .is_err());
    assert!(build(&comp("GasOrifice"), "x", &[("gamma", P::R(1.0))]).is_err());
    assert!(build(&comp("GasPlenum"), "x", &[("cp", P::R(200.0))]).is_err());
    assert!(build(&comp("GasPlenum"), "x", &[("isothermal", P::I(2))]).is_err());
    let tt = comp("TimeTable");
    assert!(build(
        &tt,
        "x",
        &[
            ("time", P::L(vec![0.0, 0.0])),
            ("values", P::L(vec![1.0, 2.0]))
        ]
    )
    .is_err());
    assert!(build(
        &tt,
        "x",
        &[("time", P::L(vec![0.0, 1.0])), ("values", P::L(vec![1.0]))]
    )
    .is_err());
    assert!(build(
        &tt,
        "x",
        &[("time", P::L(vec![])), ("values", P::L(vec![]))]
    )
    .is_err());
    assert!(build(
        &tt,
        "x",
        &[
            ("time", P::L(vec![0.0, 1.0])),
            ("values", P::L(vec![1.0, f64::NAN]))
        ]
    )
    .is_err());
}

#[test]
fn components_md_is_up_to_date() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/components.md");
    let want = components_markdown();
    if std::env::var("T2T_BLESS").is_ok_and(|v| v == "1") {
        std::fs::write(path, &want).unwrap();
        return;
    }
    let have = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        have == want,
        "docs/components.md is stale; run `T2T_BLESS=1 cargo test -p t2t-library`"
    );
}

fn near(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

// ---- electrical -------------------------------------------------------------------------------

#[test]
fn resistor_obeys_ohms_law() {
    let m = build(&comp("Resistor"), "r", &[("R", P::R(50.0))]).unwrap();
    let e = m.equation("v = R*i");
    let v = vals(&[("r.v", 100.0), ("r.i", 2.0)]);
    assert!(near(m.eval(e, &v, 0.0), 0.0, 1e-14));
}

#[test]
fn capacitor_and_inductor_have_their_states() {
    let m = build(&comp("Capacitor"), "c", &[("C", P::R(1e-6))]).unwrap();
    let e = m.equation("C*der(v)");
    // C*dv/dt = i: with i = 1e-3 A, dv/dt = 1000 V/s.
    let v = vals(&[("der(c.v)", 1000.0), ("c.i", 1e-3)]);
    assert!(m.eval(e, &v, 0.0).abs() < 1e-15);
    let m = build(&comp("Inductor"), "l", &[("L", P::R(2.0))]).unwrap();
    let e = m.equation("L*der(i)");
    let v = vals(&[("der(l.i)", 3.0), ("l.v", 6.0)]);
    assert!(m.eval(e, &v, 0.0).abs() < 1e-15);
}

#[test]
fn current_source_follows_modelica_sign() {
    let m = build(&comp("ConstantCurrent"), "s", &[("I", P::R(2.0))]).unwrap();
    let e = m.equation("p.i = I");
    assert_eq!(m.eval(e, &vals(&[("s.p.i", 2.0)]), 0.0), 0.0);
}

// ---- thermal --------------------------------------------------------------------------------

#[test]
fn thermal_components() {
    let m = build(&comp("ThermalMass"), "m", &[("C", P::R(500.0))]).unwrap();
    let e = m.equation("C*der(T)");
    assert_eq!(
        m.eval(
            e,
            &vals(&[("der(m.T)", 2.0), ("m.port.Q_flow", 1000.0)]),
            0.0
        ),
        0.0
    );
    assert_eq!(m.vars[0].1.start, Some(293.15));
    let m = build(&comp("ThermalConductor"), "g", &[("G", P::R(10.0))]).unwrap();
    let e = m.equation("a.Q_flow = G");
    let v = vals(&[("g.a.T", 350.0), ("g.b.T", 300.0), ("g.a.Q_flow", 500.0)]);
    assert_eq!(m.eval(e, &v, 0.0), 0.0);
    // A positive input heats what is connected: the flow into the source is negative.
    let m = build(&comp("PrescribedHeatFlow"), "q", &[]).unwrap();
    let e = m.equation("port.Q_flow");
    assert_eq!(
        m.eval(e, &vals(&[("q.port.Q_flow", -5.0), ("q.u.u", 5.0)]), 0.0),
        0.0
    );
}

// ---- rotational -----------------------------------------------------------------------------

#[test]
fn spring_and_damper_oppose_motion() {
    let m = build(&comp("Spring"), "s", &[("c", P::R(100.0))]).unwrap();
    let e = m.equation("a.tau = c");
    // phi_rel = 0.1 rad: the torque into flange a is +10 N.m (the spring pulls a back with -10).
    assert_eq!(
        m.eval(e, &vals(&[("s.a.tau", 10.0), ("s.phi_rel", 0.1)]), 0.0),
        0.0
    );
    let m = build(&comp("Damper"), "d", &[("d", P::R(2.0))]).unwrap();
    let e = m.equation("a.tau = d");
    let v = vals(&[("d.a.tau", 6.0), ("d.a.w", 4.0), ("d.b.w", 1.0)]);
    assert_eq!(m.eval(e, &v, 0.0), 0.0);
    let m = build(&comp("Inertia"), "j", &[("J", P::R(0.5))]).unwrap();
    let e = m.equation("J*der(w)");
    let v = vals(&[("der(j.w)", 4.0), ("j.a.tau", 3.0), ("j.b.tau", -1.0)]);
    assert_eq!(m.eval(e, &v, 0.0), 0.0);
}

// ---- signals --------------------------------------------------------------------------------

/// Value of output `y.u` at `time` given other values, from the residual `y.u - f(...)`.
fn output(m: &Mock, eq_prefix: &str, inst: &str, others: &[(&str, f64)], time: f64) -> f64 {
    let e = m.equation(eq_prefix);
    let mut v = vals(others);
    v.insert(format!("{inst}.y.u"), 0.0);
    -m.eval(e, &v, time)
}

#[test]
fn sources_step_ramp_table() {
    let m = build(
        &comp("Step"),
        "s",
        &[
            ("height", P::R(2.0)),
            ("offset", P::R(1.0)),
            ("start_time", P::R(0.5)),
        ],
    )
    .unwrap();
    assert_eq!(output(&m, "y.u", "s", &[], 0.4), 1.0);
    assert_eq!(output(&m, "y.u", "s", &[], 0.5), 3.0);
    let m = build(
        &comp("Ramp"),
        "r",
        &[
            ("height", P::R(4.0)),
            ("duration", P::R(2.0)),
            ("offset", P::R(1.0)),
            ("start_time", P::R(1.0)),
        ],
    )
    .unwrap();
    for (t, y) in [(0.0, 1.0), (1.0, 1.0), (2.0, 3.0), (3.0, 5.0), (9.0, 5.0)] {
        assert!(near(output(&m, "y.u", "r", &[], t), y, 1e-14), "t = {t}");
    }
    let m = build(
        &comp("TimeTable"),
        "t",
        &[
            ("time", P::L(vec![0.0, 1.0, 3.0])),
            ("values", P::L(vec![0.0, 10.0, 0.0])),
        ],
    )
    .unwrap();
    for (t, y) in [(-1.0, 0.0), (0.5, 5.0), (2.0, 5.0), (4.0, 0.0)] {
        assert!(near(output(&m, "y.u", "t", &[], t), y, 1e-14), "t = {t}");
    }
}

#[test]
fn blocks_gain_add_feedback_limiter() {
    let m = build(&comp("Gain"), "g", &[("k", P::R(3.0))]).unwrap();
    assert_eq!(output(&m, "y.u", "g", &[("g.u.u", 2.0)], 0.0), 6.0);
    let m = build(&comp("Add"), "a", &[("k1", P::R(2.0)), ("k2", P::R(-1.0))]).unwrap();
    assert_eq!(
        output(&m, "y.u", "a", &[("a.u1.u", 2.0), ("a.u2.u", 1.0)], 0.0),
        3.0
    );
    let m = build(&comp("Feedback"), "f", &[]).unwrap();
    assert_eq!(
        output(&m, "y.u", "f", &[("f.u1.u", 2.0), ("f.u2.u", 0.5)], 0.0),
        1.5
    );
    let m = build(
        &comp("Limiter"),
        "l",
        &[("u_min", P::R(-1.0)), ("u_max", P::R(2.0))],
    )
    .unwrap();
    for (u, y) in [(-5.0, -1.0), (0.5, 0.5), (7.0, 2.0)] {
        assert_eq!(output(&m, "y.u", "l", &[("l.u.u", u)], 0.0), y);
    }
}

#[test]
fn pi_integrates_when_unsaturated_and_back_calculates_when_saturated() {
    let m = build(
        &comp("PI"),
        "c",
        &[
            ("k", P::R(2.0)),
            ("Ti", P::R(5.0)),
            ("Ni", P::R(0.5)),
            ("y_min", P::R(0.0)),
            ("y_max", P::R(10.0)),
        ],
    )
    .unwrap();
    let v_eq = m.equation("v = k");
    let y_eq = m.equation("y.u = min");
    let x_eq = m.equation("der(x)");
    // Unsaturated: e = 1, x = 10 -> v = 2*(1 + 2) = 6 = y; der(x) = e = 1.
    let mut v = vals(&[
        ("c.e", 1.0),
        ("c.x", 10.0),
        ("c.v", 6.0),
        ("c.y.u", 6.0),
        ("der(c.x)", 1.0),
    ]);
    for e in [v_eq, y_eq, x_eq] {
        assert!(m.eval(e, &v, 0.0).abs() < 1e-14);
    }
    // Saturated high: e = 1, x = 50 -> v = 22, y = 10, der(x) = 1 + (10 - 22)/(2*0.5) = -11:
    // the integrator unwinds although the error is positive.
    v.insert("c.x".into(), 50.0);
    v.insert("c.v".into(), 22.0);
    v.insert("c.y.u".into(), 10.0);
    v.insert("der(c.x)".into(), -11.0);
    for e in [v_eq, y_eq, x_eq] {
        assert!(m.eval(e, &v, 0.0).abs() < 1e-12);
    }
}

// ---- fluid ----------------------------------------------------------------------------------

#[test]
fn boundaries_set_their_streams() {
    let m = build(
        &comp("GasBoundaryPT"),
        "b",
        &[("p", P::R(2e5)), ("T", P::R(400.0))],
    )
    .unwrap();
    let e = m.equation("port.h_outflow");
    assert!(
        m.eval(e, &vals(&[("b.port.h_outflow", 401800.0)]), 0.0)
            .abs()
            < 1e-9
    );
    let m = build(&comp("GasBoundaryMassFlowT"), "s", &[("m_flow", P::R(0.3))]).unwrap();
    let e = m.equation("port.m_flow");
    assert_eq!(m.eval(e, &vals(&[("s.port.m_flow", -0.3)]), 0.0), 0.0);
}

#[test]
fn plenum_balances() {
    let (vol, r, cp) = (0.2, 287.05, 1004.5);
    let m = build(&comp("GasPlenum"), "v", &[("V", P::R(vol))]).unwrap();
    let (p, t, dp, dt) = (3e5, 350.0, 1e4, -5.0);
    // Mass: d(pV/RT)/dt = V/(R T) dp/dt - p V/(R T^2) dT/dt.
    let dm = vol / (r * t) * dp - p * vol / (r * t * t) * dt;
    let e = m.equation("der(m)");
    let vs = vals(&[
        ("v.p", p),
        ("v.T", t),
        ("der(v.p)", dp),
        ("der(v.T)", dt),
        ("v.inlet.m_flow", dm - 0.1),
        ("v.outlet.m_flow", 0.1),
    ]);
    assert!(m.eval(e, &vs, 0.0).abs() < 1e-14);
    // Energy, inflow at the inlet (carries inStream h), outflow at the outlet (carries cp*T).
    let e = m.equation("(cp - R)/R*V*der(p)");
    let (h_in, mi, mo, q) = (cp * 500.0, 0.4, -0.3, 250.0);
    let rhs = mi * h_in + mo * cp * t + q;
    let mut vs = vals(&[
        ("v.T", t),
        ("der(v.p)", rhs * r / ((cp - r) * vol)),
        ("v.inlet.m_flow", mi),
        ("v.outlet.m_flow", mo),
        ("inStream(v.inlet.h_outflow)", h_in),
        ("inStream(v.outlet.h_outflow)", 1e9),
        ("v.heat.Q_flow", q),
    ]);
    assert!(m.eval(e, &vs, 0.0).abs() < 1e-9 * rhs.abs());
    // Reversed flows swap which stream enters.
    vs.insert("v.inlet.m_flow".into(), -mi);
    vs.insert("v.outlet.m_flow".into(), -mo);
    vs.insert("inStream(v.outlet.h_outflow)".into(), h_in);
    vs.insert("inStream(v.inlet.h_outflow)".into(), 1e9);
    vs.insert(
        "der(v.p)".into(),
        (-mi * cp * t - mo * h_in + q) * r / ((cp - r) * vol),
    );
    assert!(m.eval(e, &vs, 0.0).abs() < 1e-6);
    // Isothermal: dp/dt = R T / V * sum(m_flow), no energy equation, no T variable.
    let m = build(
        &comp("GasPlenum"),
        "v",
        &[
            ("V", P::R(vol)),
            ("isothermal", P::I(1)),
            ("T_start", P::R(300.0)),
        ],
    )
    .unwrap();
    assert!(m.vars.iter().all(|(n, _, _)| n != "v.T"));
    let e = m.equation("der(m)");
    let vs = vals(&[
        ("v.p", p),
        ("der(v.p)", r * 300.0 / vol * 0.05),
        ("v.inlet.m_flow", 0.08),
        ("v.outlet.m_flow", -0.03),
    ]);
    assert!(m.eval(e, &vs, 0.0).abs() < 1e-14);
}

#[test]
fn plenum_flag_accepts_real_zero_one() {
    let c = comp("GasPlenum");
    assert!(build(&c, "v", &[("isothermal", P::R(1.0))]).is_ok());
    assert!(build(&c, "v", &[("isothermal", P::R(0.5))]).is_err());
}

#[test]
fn plenum_mixes_fuel_air_ratio() {
    let m = build(&comp("GasPlenum"), "v", &[("V", P::R(1.0))]).unwrap();
    let e = m.equation("der(m*far)");
    let (p, t, r) = (1e5, 300.0, 287.05);
    let mass = p / (r * t);
    // Inflow of 0.1 kg/s at far 0.02 into gas at far 0.01, outflow 0.1 kg/s: d(far)/dt =
    // 0.1*(0.02 - 0.01)/m when the mass is constant.
    let dfar = 0.1 * (0.02 - 0.01) / mass;
    let v = vals(&[
        ("v.p", p),
        ("v.T", t),
        ("v.far", 0.01),
        ("der(v.p)", 0.0),
        ("der(v.T)", 0.0),
        ("der(v.far)", dfar),
        ("v.inlet.m_flow", 0.1),
        ("v.outlet.m_flow", -0.1),
        ("inStream(v.inlet.far_outflow)", 0.02),
        ("inStream(v.outlet.far_outflow)", 0.5),
    ]);
    assert!(m.eval(e, &v, 0.0).abs() < 1e-15);
}
