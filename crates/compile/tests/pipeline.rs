//! The compiler pipeline on hand-built flat models (the RON front end is tested end to end in the
//! workspace `tests/`).

use t2t_compile::{compile_flat, CompileError, CompiledModel, Flattener};
use t2t_domain::{ParamDecl, ParamKind, ParamValue, VarOverrides};

fn instance(
    f: &mut Flattener,
    reg: &t2t_domain::Registry,
    path: &str,
    ty: &str,
    params: &[(&str, f64)],
) {
    let c = reg.get(ty).unwrap().clone();
    let decl = c.decl().clone();
    let values: Vec<ParamValue> = decl
        .params
        .iter()
        .map(|p: &ParamDecl| {
            let v = params
                .iter()
                .find(|(n, _)| *n == p.name)
                .map(|x| x.1)
                .unwrap_or(match p.default {
                    t2t_domain::ParamDefault::Number(v) => v,
                    _ => 0.0,
                });
            match p.kind {
                ParamKind::Integer => ParamValue::Integer(v as i64),
                ParamKind::Text => ParamValue::Text("Air".into()),
                _ => {
                    let expr = f.add_parameter(&format!("{path}.{}", p.name), v, &p.unit);
                    ParamValue::Real { value: v, expr }
                }
            }
        })
        .collect();
    f.add_instance(path, c.as_ref(), &values, &VarOverrides::default())
        .unwrap();
}

fn rc() -> Flattener {
    let reg = t2t_library::standard_registry();
    let mut f = Flattener::new();
    instance(&mut f, &reg, "V1", "ConstantVoltage", &[("V", 10.0)]);
    instance(&mut f, &reg, "R1", "Resistor", &[("R", 1000.0)]);
    instance(&mut f, &reg, "C1", "Capacitor", &[("C", 1e-6)]);
    instance(&mut f, &reg, "G", "Ground", &[]);
    f.connect(vec!["V1.p".into(), "R1.p".into()]);
    f.connect(vec!["R1.n".into(), "C1.p".into()]);
    f.connect(vec!["C1.n".into(), "V1.n".into(), "G.p".into()]);
    f
}

/// Central finite differences of the residual program against the compiled Jacobian.
fn check_jacobian(c: &CompiledModel, seed: u64) {
    let n = c.size();
    let mut ws = c.workspaces();
    let mut state = seed;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for _ in 0..3 {
        let y: Vec<f64> = (0..n).map(|i| c.nominal[i] * (1.0 + 0.5 * rnd())).collect();
        let yp: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let cj = 10.0;
        let mut jac = vec![0.0; c.row_idx.len()];
        c.assemble_jacobian(&mut ws, 0.1, &y, &yp, None, cj, &mut jac);
        for j in 0..n {
            let h = 1e-5 * y[j].abs().max(1.0);
            let mut r_up = vec![0.0; n];
            let mut r_dn = vec![0.0; n];
            let (mut yu, mut yd) = (y.clone(), y.clone());
            let (mut pu, mut pd) = (yp.clone(), yp.clone());
            yu[j] += h;
            yd[j] -= h;
            pu[j] += cj * h;
            pd[j] -= cj * h;
            c.eval_residual(&mut ws, 0.1, &yu, &pu, None, &mut r_up);
            c.eval_residual(&mut ws, 0.1, &yd, &pd, None, &mut r_dn);
            for i in 0..n {
                let fd = (r_up[i] - r_dn[i]) / (2.0 * h);
                let exact = (c.col_ptr[j]..c.col_ptr[j + 1])
                    .find(|&k| c.row_idx[k] == i)
                    .map_or(0.0, |k| jac[k]);
                let scale = fd.abs().max(exact.abs()).max(1e-8);
                assert!(
                    (fd - exact).abs() / scale < 1e-6,
                    "J[{i},{j}]: exact {exact}, fd {fd}"
                );
            }
        }
    }
}

#[test]
fn rc_circuit_counts_after_alias_elimination() {
    let flat = rc().finish().unwrap();
    let c = compile_flat(flat).map_err(|e| format!("{e:?}")).unwrap();
    // Hand count: 18 flat variables (6 ports x 2, R1.v, R1.i, C1.v, C1.i, V1.i... see the
    // components) reduce to the resistor voltage, the loop current and the capacitor voltage:
    // every pin potential is a constant (ground, source) or an alias of C1.v, and every pin
    // current an alias of the loop current.
    let mut names: Vec<String> = c
        .structure
        .columns
        .iter()
        .map(|&s| c.flat.name_of(s))
        .collect();
    names.sort();
    assert_eq!(names, ["C1.v", "R1.i", "R1.v"]);
    assert_eq!(c.stats.states, 1);
    assert_eq!(c.stats.equations, 3);
    // Causalization solves R1.v = 10 - C1.v and R1.i = R1.v/R explicitly: the solver integrates
    // the capacitor voltage alone.
    assert_eq!(c.names, ["C1.v"]);
    check_jacobian(&c, 1);
}

#[test]
fn mtk_1358_structurally_nonsingular_example_compiles() {
    // v1 = sin(2*pi*t); v1 - v2 = i1; v2 = i2; i1 = i2  (ModelingToolkit issue #1358)
    let mut f = Flattener::new();
    let comp = t2t_domain::TextComponent {
        decl: t2t_domain::ComponentDecl::new("Mtk1358", "test", "MTK #1358"),
        variables: ["v1", "v2", "i1", "i2"]
            .iter()
            .map(|n| (n.to_string(), t2t_domain::VarAttrs::new("")))
            .collect(),
        equations: vec![
            "v1 = sin(2*pi*time)".into(),
            "v1 - v2 = i1".into(),
            "v2 = i2".into(),
            "i1 = i2".into(),
        ],
        initial_equations: vec![],
        functions: vec![],
    };
    f.add_instance("m", &comp, &[], &VarOverrides::default())
        .unwrap();
    let c = compile_flat(f.finish().unwrap())
        .map_err(|e| format!("{e:?}"))
        .unwrap();
    assert_eq!(c.stats.states, 0);
    check_jacobian(&c, 2);
}

#[test]
fn over_and_under_determined_models_name_the_offenders() {
    let mk = |eqs: &[&str], vars: &[&str]| {
        let mut f = Flattener::new();
        let comp = t2t_domain::TextComponent {
            decl: t2t_domain::ComponentDecl::new("T", "test", "t"),
            variables: vars
                .iter()
                .map(|n| (n.to_string(), t2t_domain::VarAttrs::new("")))
                .collect(),
            equations: eqs.iter().map(|s| s.to_string()).collect(),
            initial_equations: vec![],
            functions: vec![],
        };
        f.add_instance("m", &comp, &[], &VarOverrides::default())
            .unwrap();
        compile_flat(f.finish().unwrap()).unwrap_err()
    };
    let e = mk(
        &["x = 1", "y = 2*x", "z = x + y", "z = 3*y"],
        &["x", "y", "z"],
    );
    match &e[0] {
        CompileError::OverDetermined {
            equations,
            variables,
            ..
        } => {
            assert!(variables.len() + 1 == equations.len(), "{e:?}");
        }
        other => panic!("{other:?}"),
    }
    let e = mk(&["x + y = 1", "z = 2"], &["x", "y", "z"]);
    match &e[0] {
        CompileError::UnderDetermined { variables, .. } => {
            assert!(variables.iter().any(|v| v == "m.x" || v == "m.y"), "{e:?}");
        }
        other => panic!("{other:?}"),
    }
    let _ = ParamDecl::real("a", "", 0.0, "");
}
