//! The example models in `models/examples` use only registered component types, with declared
//! parameter names, documented variables and existing ports. (A light textual check: the netlist
//! loader is not a dependency of this crate.) Also re-derives the analytic answers quoted in the
//! headers of two examples by integrating the components' own equations.

mod mock;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use mock::{build, vals, P};
use t2t_library::standard_registry;

fn ron_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            ron_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "ron") {
            out.push(p);
        }
    }
}

/// The text between the bracket at `open` and its match.
fn group(s: &str, open: usize) -> &str {
    let (o, c) = match &s[open..=open] {
        "(" => ('(', ')'),
        "{" => ('{', '}'),
        _ => ('[', ']'),
    };
    let mut depth = 0;
    for (i, ch) in s[open..].char_indices() {
        if ch == o {
            depth += 1;
        } else if ch == c {
            depth -= 1;
            if depth == 0 {
                return &s[open + 1..open + i];
            }
        }
    }
    panic!("unbalanced brackets");
}

/// Keys (`"key":`) at the top level of a `{...}` body.
fn keys(body: &str) -> Vec<String> {
    let mut v = Vec::new();
    let mut rest = body;
    while let Some(i) = rest.find('"') {
        let after = &rest[i + 1..];
        let j = after.find('"').unwrap();
        let key = &after[..j];
        let tail = after[j + 1..].trim_start();
        if tail.starts_with(':') {
            v.push(key.to_string());
        }
        rest = &after[j + 1..];
        // Skip a value that is a quoted string.
        if let Some(t) = rest.trim_start().strip_prefix(':') {
            let t = t.trim_start();
            if let Some(q) = t.strip_prefix('"') {
                let k = q.find('"').unwrap();
                rest = &q[k + 1..];
            }
        }
    }
    v
}

fn strip_comments(s: &str) -> String {
    s.lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn examples_use_registered_components_correctly() {
    let reg = standard_registry();
    let dir = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/examples"
    ));
    let mut files = Vec::new();
    ron_files(dir, &mut files);
    assert!(files.len() >= 7, "examples missing: {files:?}");
    for f in files {
        let text = strip_comments(&std::fs::read_to_string(&f).unwrap());
        let name = f.display();
        assert!(
            std::fs::read_to_string(&f).unwrap().starts_with("//"),
            "{name}: no comment header"
        );
        let mut types: HashMap<String, String> = HashMap::new();
        let mut at = 0;
        while let Some(i) = text[at..].find("(type: \"") {
            let open = at + i;
            let body = group(&text, open);
            let ty = body["type: \"".len()..]
                .split('"')
                .next()
                .unwrap()
                .to_string();
            let inst = text[..open].trim_end().trim_end_matches(':').trim_end();
            let inst = inst.trim_end_matches('"');
            let inst = &inst[inst.rfind('"').unwrap() + 1..];
            let Some(c) = reg.get(&ty) else {
                // A user-defined type must be declared in the file's `types:`; the compiler
                // checks its use (tests/examples.rs at the workspace level compiles every example).
                assert!(
                    text.contains("types:") && text.contains(&format!("\"{ty}\": (")),
                    "{name}: unknown type {ty}"
                );
                at = open + body.len();
                continue;
            };
            let d = c.decl();
            for (field, check) in [("params: {", 0), ("start: {", 1)] {
                if let Some(k) = body.find(field) {
                    let o = body[..k + field.len()].len() - 1;
                    for key in keys(group(body, o)) {
                        if check == 0 {
                            assert!(
                                d.find_param(&key).is_some(),
                                "{name}: {inst}: no param {key}"
                            );
                        } else {
                            assert!(
                                d.variables.iter().any(|v| v.name == key),
                                "{name}: {inst}: no variable {key}"
                            );
                        }
                    }
                }
            }
            types.insert(inst.to_string(), ty);
            at = open + body.len();
        }
        // Port paths in connections and exposed ports.
        let mut rest = text.as_str();
        while let Some(i) = rest.find('"') {
            let after = &rest[i + 1..];
            let j = after.find('"').unwrap();
            let s = &after[..j];
            if let Some((inst, port)) = s.split_once('.') {
                if let Some(ty) = types.get(inst) {
                    assert!(
                        reg.get(ty).unwrap().decl().find_port(port).is_some(),
                        "{name}: {ty} has no port {port}"
                    );
                }
            }
            rest = &after[j + 1..];
        }
    }
}

#[test]
fn smoke_model_has_every_component() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/tests/ok/all_components_smoke.ron"
    );
    let text = std::fs::read_to_string(path).unwrap();
    for name in standard_registry().names() {
        assert!(
            text.contains(&format!("(type: \"{name}\"")),
            "all_components_smoke.ron lacks {name}"
        );
    }
}

/// plenum_blowdown.ron: integrating dp/dt = R*T/V*(-m(p)) with the orifice's own flow function
/// gives the quoted p(1 s) = 334533 Pa (choked, exponential decay).
#[test]
fn plenum_blowdown_header_numbers() {
    let c = standard_registry().get("GasOrifice").unwrap().clone();
    let m = build(&c, "o", &[("A", P::R(1e-4))]).unwrap();
    let res = m.equation("m_flow =");
    let (r, t, v, cp) = (287.05, 300.0, 0.05, 1004.5);
    let flow = |p: f64| {
        let s = vals(&[
            ("o.a.p", p),
            ("o.b.p", 1e5),
            ("inStream(o.a.h_outflow)", cp * t),
            ("inStream(o.b.h_outflow)", cp * t),
            ("o.m_flow", 0.0),
        ]);
        -m.eval(res, &s, 0.0)
    };
    assert!((flow(5e5) - 0.116668).abs() < 1e-6);
    let f = |p: f64| -r * t / v * flow(p);
    let (mut p, h) = (5e5, 1e-3);
    for _ in 0..1000 {
        let k1 = f(p);
        let k2 = f(p + 0.5 * h * k1);
        let k3 = f(p + 0.5 * h * k2);
        let k4 = f(p + h * k3);
        p += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    assert!((p - 334533.0).abs() < 1.0, "p(1 s) = {p}");
}

/// pi_thermal.ron: the PI equations (evaluated from the built component, each solved for its
/// left-hand side) with the thermal mass settle at the setpoint with 200 W of heating, and the
/// back-calculation keeps the saturated start from winding up far past the setpoint.
#[test]
fn pi_thermal_settles_without_windup() {
    let c = standard_registry().get("PI").unwrap().clone();
    let m = build(
        &c,
        "pi",
        &[
            ("k", P::R(50.0)),
            ("Ti", P::R(100.0)),
            ("y_min", P::R(0.0)),
            ("y_max", P::R(500.0)),
        ],
    )
    .unwrap();
    let order = [
        ("e = ", "pi.e"),
        ("v = ", "pi.v"),
        ("y.u = ", "pi.y.u"),
        ("der(x)", "der(pi.x)"),
    ];
    let eqs: Vec<_> = order.iter().map(|(p, n)| (m.equation(p), *n)).collect();
    let (cap, g, t_amb, t_set) = (1000.0, 5.0, 273.15, 313.15);
    // State (T, x) -> (dT/dt, dx/dt, heater power).
    let rhs = |s: [f64; 2]| {
        let mut v = vals(&[("pi.u_s.u", t_set), ("pi.u_m.u", s[0]), ("pi.x", s[1])]);
        for (e, n) in &eqs {
            v.insert(n.to_string(), 0.0);
            let val = -m.eval(*e, &v, 0.0);
            v.insert(n.to_string(), val);
        }
        let q = v["pi.y.u"];
        ([(q - g * (s[0] - t_amb)) / cap, v["der(pi.x)"]], q)
    };
    let (mut s, h) = ([293.15, 0.0], 0.1);
    let mut t_max: f64 = 0.0;
    for _ in 0..40000 {
        let (k1, _) = rhs(s);
        let (k2, _) = rhs([s[0] + 0.5 * h * k1[0], s[1] + 0.5 * h * k1[1]]);
        let (k3, _) = rhs([s[0] + 0.5 * h * k2[0], s[1] + 0.5 * h * k2[1]]);
        let (k4, _) = rhs([s[0] + h * k3[0], s[1] + h * k3[1]]);
        for i in 0..2 {
            s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        t_max = t_max.max(s[0]);
    }
    let (_, q) = rhs(s);
    assert!((s[0] - t_set).abs() < 1e-3, "T(4000 s) = {}", s[0]);
    assert!((q - 200.0).abs() < 1e-2, "Q = {q}");
    assert!((s[1] - 400.0).abs() < 1e-2, "x = {}", s[1]);
    assert!(t_max < t_set + 2.0, "overshoot to {t_max}");
}
