//! Every shipped example compiles; its exact Jacobian equals a central finite difference of the
//! residual program at random points; and its equation, unknown and state counts after alias
//! elimination are the ones derived by hand below from the component equations
//! (`t2t info TYPE` lists them).

// Index loops here mirror the matrix notation J[i][j] of the check.
#![allow(clippy::needless_range_loop)]

use std::path::{Path, PathBuf};

fn examples_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/examples")
}

fn compile(name: &str) -> t2t::Compiled {
    let path = examples_dir().join(name);
    let model = t2t::load(&path).unwrap_or_else(|f| panic!("{name}: {f}"));
    t2t::compile(&model, &t2t::CompileOptions::default()).unwrap_or_else(|f| panic!("{name}: {f}"))
}

/// Largest relative deviation between the compiled Jacobian and central differences.
fn jacobian_error(c: &t2t::CompiledModel, seed: u64) -> f64 {
    let n = c.size();
    let mut ws = c.workspaces();
    let mut state = seed;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut worst: f64 = 0.0;
    for _ in 0..4 {
        let y: Vec<f64> = (0..n).map(|i| c.nominal[i] * (1.0 + 0.3 * rnd())).collect();
        let yp: Vec<f64> = (0..n).map(|i| c.nominal[i] * 0.1 * rnd()).collect();
        let t = 0.37 * (1.0 + rnd());
        let cj = 7.0;
        let mut jac = vec![0.0; c.row_idx.len()];
        c.assemble_jacobian(&mut ws, t, &y, &yp, None, cj, &mut jac);
        let (mut up, mut dn) = (vec![0.0; n], vec![0.0; n]);
        // Central difference of column j with step h: perturbing y_j and y'_j together gives
        // dF/dy + cj dF/dy'.
        let mut central = |j: usize, h: f64, out: &mut Vec<f64>| {
            let (mut yu, mut yd, mut pu, mut pd) = (y.clone(), y.clone(), yp.clone(), yp.clone());
            yu[j] += h;
            yd[j] -= h;
            pu[j] += cj * h;
            pd[j] -= cj * h;
            c.eval_residual(&mut ws, t, &yu, &pu, None, &mut up);
            c.eval_residual(&mut ws, t, &yd, &pd, None, &mut dn);
            out.clear();
            out.extend((0..n).map(|i| (up[i] - dn[i]) / (2.0 * h)));
        };
        // Magnitude of the terms of each row, max_k |J_ik| max(|y_k|, nominal_k): a difference
        // quotient of that row cannot resolve less than about eps * magnitude / h.
        let mut terms = vec![0.0f64; n];
        for k in 0..n {
            for p in c.col_ptr[k]..c.col_ptr[k + 1] {
                let i = c.row_idx[p];
                terms[i] = terms[i].max(jac[p].abs() * y[k].abs().max(c.nominal[k]));
            }
        }
        let (mut fd1, mut fd2) = (Vec::new(), Vec::new());
        for j in 0..n {
            let h = 1e-4 * y[j].abs().max(c.nominal[j]).max(1e-6);
            central(j, h, &mut fd1);
            central(j, h / 4.0, &mut fd2);
            for i in 0..n {
                // Richardson extrapolation removes the O(h^2) truncation error; what the two
                // step sizes still disagree on is the difference quotient's own uncertainty
                // (round-off, or a regularization sharper than the step), which is not held
                // against the exact Jacobian. A wrong entry differs consistently at both steps.
                let fd = (16.0 * fd2[i] - fd1[i]) / 15.0;
                let uncertainty =
                    (fd1[i] - fd2[i]).abs() + 100.0 * f64::EPSILON * terms[i] / (h / 4.0);
                let exact = (c.col_ptr[j]..c.col_ptr[j + 1])
                    .find(|&k| c.row_idx[k] == i)
                    .map_or(0.0, |k| jac[k]);
                let scale = exact.abs().max(fd.abs()).max(1e-12);
                let e = ((fd - exact).abs() - uncertainty).max(0.0) / scale;
                if e > 1e-6 && std::env::var("JACDBG").is_ok() {
                    eprintln!(
                        "row {i} ({}) col {j} ({}): exact {exact} fd {fd} +- {uncertainty}",
                        c.row_origin[i].text, c.names[j]
                    );
                }
                worst = worst.max(e);
            }
        }
    }
    worst
}

struct Expected {
    file: &'static str,
    equations: usize,
    states: usize,
}

/// Hand counts. Notation: a component's equations are listed by `t2t info`; connections add
/// `k-1` across equalities, one flow balance and one `inStream` definition per used stream.
const EXPECTED: &[Expected] = &[
    // V1, R1, C1, G: 18 flat equations in 18 variables. Ground fixes 0 V, the source fixes
    // V1.p.v = 10 V, every pin voltage is then a constant or an alias of C1.v, and every pin
    // current an alias of the loop current R1.i. Left: R1.v = 10 - C1.v, R1.v = R*R1.i,
    // C*der(C1.v) = R1.i. 3 unknowns, 1 state (C1.v).
    Expected {
        file: "rc_circuit.ron",
        equations: 3,
        states: 1,
    },
    // M1, M2 (T, port.T, port.Q_flow each) and K (a, b): port temperatures alias the masses',
    // heat flows alias +-K.a.Q_flow. Left: C1 der(T1) = -Q, C2 der(T2) = Q, Q = G (T1 - T2).
    Expected {
        file: "heat_capacitors.ron",
        equations: 3,
        states: 2,
    },
    // J1 (w, a, b), S1 (phi_rel, a, b), D1 (a, b), F: speeds alias J1.w or the constant 0;
    // J1.a unconnected gives a.tau = 0. Left: J der(w) = J1.b.tau; der(phi) = w;
    // S1.a.tau = c (phi - phi0); D1.a.tau = d w; J1.b.tau + S1.a.tau + D1.a.tau = 0;
    // F.flange.tau = S1.a.tau + D1.a.tau (three-term node: no alias). 6 unknowns, 2 states.
    Expected {
        file: "mass_spring_damper.ron",
        equations: 6,
        states: 2,
    },
    // Two RC stages. Stage 1: R1.v, R1.i, C1.v and C1.i (the middle node has three currents:
    // C1.i = R1.i - stage2.R1.i, no alias). Stage 2: R1.v, R1.i, C1.v (its C1.i aliases R1.i).
    // The ground node joins four pins: G.p.i is left. 8 unknowns, 2 states.
    Expected {
        file: "hierarchical_rc.ron",
        equations: 8,
        states: 2,
    },
    // Isothermal plenum (T is a parameter): p and far are states; all enthalpies are constants
    // (cp*T of the tank, the ambient boundary) or aliases of them; the orifice flow is left.
    Expected {
        file: "plenum_blowdown.ron",
        equations: 3,
        states: 2,
    },
    // mass.T and pi.x are states; the four-port node keeps mass.port.Q_flow (heater flow aliases
    // -pi.y.u, the sensor's is 0); loss.a.Q_flow = G (T - T_amb); PI keeps e, v, y.u; the
    // sensor output aliases mass.T, the setpoint is constant. 7 unknowns, 2 states.
    Expected {
        file: "pi_thermal.ron",
        equations: 7,
        states: 2,
    },
    // Adiabatic plenum: p, T, far states; orifice flow; the tank's inlet enthalpy cp*T (aliased
    // with the orifice's a-side outflow) and its unconnected outlet's cp*T. 6 unknowns, 3 states.
    Expected {
        file: "plenum_adiabatic_fill.ron",
        equations: 6,
        states: 3,
    },
    // Two adiabatic plenums (3 states each), the valve flow, and two enthalpies per tank (cp*T at
    // each port; the valve's outflow enthalpies alias the connected tank ports). 11 unknowns.
    Expected {
        file: "two_tanks_equalize.ron",
        equations: 11,
        states: 6,
    },
    // plate (T, port.T, port.Q_flow), rad (a, b: T and Q_flow each), room (port): the room's
    // port temperature is the constant Tb, plate.port.T and rad.a.T alias plate.T, every heat
    // flow aliases +-rad.a.Q_flow. Left: C der(T) = -rad.a.Q_flow and
    // rad.a.Q_flow = radiation(T, Tb, epsA). 2 unknowns, 1 state.
    Expected {
        file: "radiation_cooling.ron",
        equations: 2,
        states: 1,
    },
    // Index-3 pendulum: 5 equations in x, y, vx, vy, F. Pantelides differentiates the constraint
    // twice and der(x) = vx, der(y) = vy once (4 new equations, 4 new derivative unknowns:
    // der(y), der(vy), der2(x), der2(y) are dummy; der(x), der(vx) are the state derivatives).
    // 9 equations, 9 unknowns, 2 states (x, vx: `state_select: prefer`).
    Expected {
        file: "pendulum.ron",
        equations: 9,
        states: 2,
    },
];

#[test]
fn every_example_has_hand_counted_structure_and_an_exact_jacobian() {
    let mut files: Vec<String> = std::fs::read_dir(examples_dir())
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            (p.extension()? == "ron").then(|| p.file_name().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    files.sort();
    for f in &files {
        let Some(exp) = EXPECTED.iter().find(|e| e.file == f) else {
            panic!("example {f} has no hand-derived counts in tests/examples.rs")
        };
        let c = compile(f);
        let s = c.summary();
        assert_eq!(s.equations, exp.equations, "{f}: equations");
        assert_eq!(s.unknowns, exp.equations, "{f}: unknowns");
        assert_eq!(s.states, exp.states, "{f}: states");
        let err = jacobian_error(c.model(), 7 + f.len() as u64);
        assert!(
            err < 1e-6,
            "{f}: Jacobian differs from central differences by {err:e} (relative)"
        );
    }
}

#[test]
fn the_smoke_model_with_every_component_compiles_with_an_exact_jacobian() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/tests/ok/all_components_smoke.ron");
    let model = t2t::load(&path).unwrap_or_else(|f| panic!("{f}"));
    let c = t2t::compile(&model, &t2t::CompileOptions::default()).unwrap_or_else(|f| panic!("{f}"));
    let err = jacobian_error(c.model(), 3);
    assert!(
        err < 1e-6,
        "Jacobian differs from central differences by {err:e}"
    );
}

/// Every model variable is an output, whatever its instance is called: the compiler's own
/// `aux<k>` unknowns are left out by their exact name, not by a prefix that also matched
/// instances such as `auxC` (whose variables were silently missing from the results).
#[test]
fn outputs_keep_instances_whose_names_start_like_internal_ones() {
    let text = std::fs::read_to_string(examples_dir().join("rc_circuit.ron"))
        .expect("rc_circuit.ron")
        .replace("\"C1\"", "\"auxC\"")
        .replace("C1.", "auxC.");
    let model = t2t::load_str("rc_aux.ron", &text).unwrap_or_else(|f| panic!("{f}"));
    let c = t2t::compile(&model, &t2t::CompileOptions::default()).unwrap_or_else(|f| panic!("{f}"));
    let m = c.model();
    let names: Vec<String> = (0..m.n_outputs()).map(|k| m.output_name(k)).collect();
    for want in ["auxC.v", "auxC.i", "auxC.p.v", "R1.v"] {
        assert!(
            names.iter().any(|n| n == want),
            "{want} missing from {names:?}"
        );
    }
    assert!(!names.iter().any(|n| n.starts_with("inStream(")));
}
