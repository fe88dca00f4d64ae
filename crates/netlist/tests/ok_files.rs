//! The example files in models/tests/ok load cleanly.

use std::path::PathBuf;
use t2t_netlist::*;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn load_ok(name: &str) -> Netlist {
    let opts = LoadOptions {
        display_base: Some(root()),
        ..Default::default()
    };
    let (n, diags) = load_with(root().join("models/tests/ok").join(name), &opts);
    let n = n.expect("root parsed");
    assert!(diags.is_empty(), "{}", render_all(&diags, &n.sources));
    n
}

#[test]
fn full_schema_loads() {
    let n = load_ok("netlist_full_schema.ron");
    let m = n.root_file();
    assert_eq!(
        n.sources.name(m.file),
        "models/tests/ok/netlist_full_schema.ron"
    );
    assert_eq!(m.parameters.len(), 6);
    assert_eq!(m.parameters[2].name.value, "tau");
    assert_eq!(m.parameters[2].value.as_str(), Some("R*C"));
    let c1 = m.component("C1").unwrap();
    assert_eq!(c1.fixed[0].value, "v");
    assert_eq!(c1.state_select[0].1.value, StateSelect::Prefer);
    let t = m.user_type("Pendulum").unwrap();
    assert_eq!(t.ports.len(), 7);
    assert_eq!(t.variables.len(), 5);
    assert_eq!(t.equations.len(), 5);
    assert_eq!(t.equations[2].text, "m*der(vx) = -x*F/L");
    let e = m.experiment.as_ref().unwrap();
    assert_eq!(e.stop_time.as_ref().unwrap().value, 1e-2);
    let t1 = m.component("T1").unwrap();
    assert!(matches!(t1.params[0].value.kind, ValueKind::List(ref l) if l.len() == 2));
    assert_eq!(n.files.len(), 2);
    // spans point at the right text
    let (l, c) = n.sources.line_col(m.parameters[0].name.span);
    assert_eq!((l, c), (6, 9));
    assert_eq!(n.sources.snippet(m.parameters[0].name.span), "\"R\"");
    let hx = &m.connections[3].paths[0];
    assert_eq!(hx.segment_name(1), Some("node"));
    assert_eq!(hx.segments[1].name(&hx.text), "node");
    assert_eq!(hx.segments[1].indices, vec![2]);
}

#[test]
fn subsystem_instanced_twice_loads_once() {
    let n = load_ok("netlist_sub_main.ron");
    assert_eq!(n.files.len(), 2);
    let m = n.root_file();
    let fast = m.component("fast").unwrap();
    let slow = m.component("slow").unwrap();
    let f = |c: &Component| match &c.kind {
        Some(ComponentKind::File { file, .. }) => *file,
        _ => None,
    };
    assert_eq!(f(fast), Some(FileIdx(1)));
    assert_eq!(f(slow), Some(FileIdx(1)));
    assert_eq!(slow.params[1].value.as_str(), Some("2e-6"));
    assert_eq!(n.files[1].instance_path, "fast");
    assert_eq!(
        n.file_name(FileIdx(1)),
        "models/tests/ok/netlist_sub_part.ron"
    );
}

#[test]
fn instances_walk_the_hierarchy() {
    let n = load_ok("netlist_sub_main.ron");
    let inst: Vec<(String, usize)> = n.instances().into_iter().map(|(p, f)| (p, f.0)).collect();
    assert_eq!(
        inst,
        [
            ("".to_string(), 0),
            ("fast".to_string(), 1),
            ("slow".to_string(), 1)
        ]
    );
}
