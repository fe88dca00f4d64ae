//! Unit-level tests of the public API: parsing, spans, helpers, loader behavior.

use t2t_netlist::*;

fn ok(text: &str) -> Netlist {
    let (n, d) = load_str("mem.ron", text);
    let n = n.expect("parsed");
    assert!(d.is_empty(), "{}", render_all(&d, &n.sources));
    n
}

fn errs(text: &str) -> (Netlist, Vec<Diagnostic>) {
    let (n, d) = load_str("mem.ron", text);
    (n.expect("parsed"), d)
}

fn codes_of(d: &[Diagnostic]) -> Vec<&'static str> {
    d.iter().map(|d| d.code.id).collect()
}

#[test]
fn parses_minimal_and_unnamed() {
    let n = ok("Model()");
    assert!(n.root_file().components.is_empty());
    let n = ok("(components: {\"G\": (type: \"Ground\")})");
    assert_eq!(n.root_file().components[0].name.value, "G");
}

#[test]
fn values_keep_kind_span_and_raw() {
    let n = ok(
        r#"Model(parameters: { "a": 1e-6, "b": "R*C", "c": true, "d": [[0, 1.5], [2, 3]], "e": -4 })"#,
    );
    let p = &n.root_file().parameters;
    assert_eq!(p[0].value.as_number(), Some(1e-6));
    assert_eq!(p[0].value.raw(&n.sources), "1e-6");
    assert_eq!(p[1].value.as_str(), Some("R*C"));
    assert_eq!(p[1].value.raw(&n.sources), "\"R*C\"");
    assert_eq!(p[2].value.kind, ValueKind::Bool(true));
    match &p[3].value.kind {
        ValueKind::List(rows) => {
            assert_eq!(rows.len(), 2);
            assert!(matches!(&rows[0].kind, ValueKind::List(r) if r[1].as_number() == Some(1.5)));
        }
        k => panic!("{k:?}"),
    }
    assert_eq!(p[4].value.as_number(), Some(-4.0));
    assert_eq!(n.sources.snippet(p[3].value.span), "[[0, 1.5], [2, 3]]");
}

#[test]
fn components_preserve_file_order() {
    let n = ok(
        r#"Model(components: { "z": (type: "A"), "a": (type: "B"), "m": (file: "x.ron") })"#
            .replace("(file: \"x.ron\")", "(type: \"C\")")
            .as_str(),
    );
    let names: Vec<_> = n
        .root_file()
        .components
        .iter()
        .map(|c| c.name.value.as_str())
        .collect();
    assert_eq!(names, ["z", "a", "m"]);
}

#[test]
fn some_and_none_are_transparent() {
    let n = ok(r#"Model(doc: Some("hi"), experiment: None)"#);
    assert_eq!(n.root_file().doc.as_ref().unwrap().value, "hi");
    assert!(n.root_file().experiment.is_none());
}

#[test]
fn comments_raw_strings_and_raw_idents() {
    let n = ok("// c\nModel(/* a /* nested */ b */ doc: r#\"say \"hi\"\"#, components: {\"G\": (r#type: \"Ground\")})");
    assert_eq!(n.root_file().doc.as_ref().unwrap().value, "say \"hi\"");
    assert!(
        matches!(&n.root_file().components[0].kind, Some(ComponentKind::Type(t)) if t.value == "Ground")
    );
}

#[test]
fn line_col_is_one_based_chars() {
    let n = ok("Model(\n  doc: \"\u{e9}\u{e9}\", parameters: {\"x\": 1})");
    let m = n.root_file();
    assert_eq!(n.sources.line_col(m.parameters[0].name.span), (2, 27));
}

#[test]
fn offset_within_string_accounts_for_quote_and_escapes() {
    let src = "Model(types: {\"T\": (equations: [\"a\\t= \\\"b\\\" + \\u{e9}c\"])})";
    let n = ok(src);
    let eq = &n.root_file().types[0].equations[0];
    assert_eq!(eq.text, "a\t= \"b\" + \u{e9}c");
    let at = |i: usize| {
        n.sources
            .snippet(eq.span.offset_within_string(&n.sources, i))
            .to_string()
    };
    assert_eq!(at(0), "a");
    assert_eq!(at(1), "\\t");
    assert_eq!(at(2), "=");
    assert_eq!(at(4), "\\\"");
    assert_eq!(at(5), "b");
    let e_acute = eq.text.find('\u{e9}').unwrap();
    assert_eq!(at(e_acute), "\\u{e9}");
    assert_eq!(at(e_acute + 2), "c");
    // past the end: the closing quote
    assert_eq!(at(eq.text.len()), "\"");
    let r = eq.span.range_within_string(&n.sources, 5, 6);
    assert_eq!(n.sources.snippet(r), "b");
    let (l, c) = n
        .sources
        .line_col(eq.span.offset_within_string(&n.sources, 2));
    assert_eq!((l, c), (1, src.find("= ").unwrap() + 1));
}

#[test]
fn reports_all_errors_at_once() {
    let (_, d) = errs(
        r#"Model(
        components: { "R1": (typ: "Resistor"), "G": (type: "Ground", file: "g.ron") },
        connections: [["R2.p", "G.p"], ["G.p"]],
        experiment: (stop_time: -1.0),
    )"#,
    );
    let c = codes_of(&d);
    for want in ["E0101", "E0106", "E0105", "E0301", "E0302", "E0306"] {
        assert!(c.contains(&want), "{want} missing in {c:?}");
    }
}

#[test]
fn unknown_field_has_hint_and_expected_list() {
    let (n, d) = errs(r#"Model(components: { "R1": (type: "Resistor", paramz: {}) })"#);
    assert_eq!(d.len(), 1);
    assert_eq!(d[0].code, codes::UNKNOWN_FIELD);
    assert_eq!(d[0].netlist_path.as_deref(), Some("R1"));
    assert!(d[0]
        .hint
        .as_ref()
        .unwrap()
        .starts_with("did you mean `params`?"));
    let r = d[0].render(&n.sources);
    assert!(
        r.starts_with(
            "error[E0101]: unknown field `paramz` in component `R1`\n --> mem.ron:1:46\n"
        ),
        "{r}"
    );
    assert!(r.contains("^^^^^^ unknown field"), "{r}");
}

#[test]
fn wrong_root_struct_and_unquoted_keys() {
    let (_, d) = errs(r#"Modle(parameters: { R: 1.0 })"#);
    assert_eq!(codes_of(&d), ["E0104", "E0104"]);
}

#[test]
fn fixed_without_start_in_user_type() {
    let (_, d) =
        errs(r#"Model(types: { "T": (variables: { "x": (fixed: true) }, equations: ["x = 1"]) })"#);
    assert_eq!(codes_of(&d), ["E0305"]);
}

#[test]
fn connection_may_use_exposed_port() {
    ok(
        r#"Model(components: {"R": (type: "R")}, connections: [["R.p", "inlet"]], ports: {"inlet": "R.n"})"#,
    );
}

#[test]
fn syntax_error_reported_once_with_position() {
    let (n, d) = errs("Model(\n  components: {\n    \"R1\": (type: \"Resistor\"\n  },\n)");
    assert_eq!(d.len(), 1);
    assert_eq!(d[0].code, codes::SYNTAX);
    let (l, _) = n.sources.line_col(d[0].primary);
    assert_eq!(l, 4);
    assert!(n.root_file().components.is_empty());
}

#[test]
fn missing_root_file_is_io_error() {
    let (n, d) = load("/nonexistent/dir/x.ron");
    assert!(n.is_none());
    assert_eq!(d[0].code, codes::IO);
    let r = d[0].render(&SourceMap::new());
    assert!(r.starts_with("error[E0002]: cannot read"), "{r}");
}

#[test]
fn helpers() {
    assert_eq!(
        did_you_mean("paramz", ["type", "params", "file"]),
        Some("params".into())
    );
    assert_eq!(did_you_mean("xyz", ["type", "params"]), None);
    assert_eq!(did_you_mean("r1", ["R1", "G"]), Some("R1".into()));
    assert_eq!(edit_distance("kitten", "sitting"), 3);
    assert!(
        is_identifier("_a1") && !is_identifier("1a") && !is_identifier("a-b") && !is_identifier("")
    );
    let p = parse_path("hx.node[2].T").unwrap();
    assert_eq!(p.len(), 3);
    assert_eq!(p[1].indices, [2]);
    assert_eq!(p[1].range, 3..10);
    assert_eq!(p[1].name("hx.node[2].T"), "node");
    assert!(
        parse_path("a..b").is_err() && parse_path("a.").is_err() && parse_path("a[x]").is_err()
    );
    assert_eq!(top_level_equals("der(x) = f(y=2)").len(), 1);
    assert_eq!(top_level_equals("a == b").len(), 0);
    assert_eq!(top_level_equals("a <= b").len(), 0);
    assert_eq!(top_level_equals("a = b = c").len(), 2);
}

#[test]
fn compiler_can_build_diagnostics() {
    const UNKNOWN_TYPE: Code = Code::new("E0501", "unknown-component-type");
    let n = ok(r#"Model(components: { "R1": (type: "Resistr") })"#);
    let c = &n.root_file().components[0];
    let Some(ComponentKind::Type(t)) = &c.kind else {
        panic!()
    };
    let d = Diagnostic::error(
        UNKNOWN_TYPE,
        format!("unknown component type `{}`", t.value),
        t.span,
    )
    .with_primary_label("not in the registry")
    .with_path(c.name.value.clone())
    .with_hint_opt(did_you_mean_hint(&t.value, ["Resistor", "Capacitor"]));
    let r = d.render(&n.sources);
    assert!(
        r.contains("error[E0501]: unknown component type `Resistr`"),
        "{r}"
    );
    assert!(r.contains("= hint: did you mean `Resistor`?"), "{r}");
}

#[test]
fn number_forms_accepted_by_both_parsers() {
    for lit in [
        "0x1F", "1_000.5", "+1", "-inf", "NaN", "1e3", "1E-3", ".5", "10", "-0.0", "inf",
    ] {
        let (n, d) = load_str("mem.ron", &format!("Model(parameters: {{ \"a\": {lit} }})"));
        let n = n.unwrap();
        assert!(d.is_empty(), "{lit}: {}", render_all(&d, &n.sources));
        let v = n.root_file().parameters[0].value.as_number().unwrap();
        assert!(v.is_nan() || v.abs() > 0.0 || lit == "-0.0", "{lit} -> {v}");
    }
    let n = ok("Model(parameters: { \"a\": 0x1F, \"b\": 1_000.5 })");
    assert_eq!(n.root_file().parameters[0].value.as_number(), Some(31.0));
    assert_eq!(n.root_file().parameters[1].value.as_number(), Some(1000.5));
}

#[test]
fn virtual_files_subsystems_and_cycles() {
    let (n, d) = load_virtual(
        "m/main.ron",
        &[
            (
                "m/main.ron",
                r#"Model(components: { "a": (file: "sub/../part.ron", params: { "k": 1.0 }), "b": (file: "./part.ron") }, connections: [["a.p", "b.p"]])"#,
            ),
            (
                "m/part.ron",
                r#"Model(parameters: { "k": 2.0 }, components: { "R": (type: "R") }, ports: { "p": "R.p" })"#,
            ),
        ],
    );
    let n = n.unwrap();
    assert!(d.is_empty(), "{}", render_all(&d, &n.sources));
    assert_eq!(n.files.len(), 2);
    assert_eq!(n.file_name(FileIdx(1)), "m/part.ron");

    let (n, d) = load_virtual(
        "x.ron",
        &[
            ("x.ron", r#"Model(components: { "y": (file: "y.ron") })"#),
            ("y.ron", r#"Model(components: { "z": (file: "z.ron") })"#),
            ("z.ron", r#"Model(components: { "x": (file: "x.ron") })"#),
        ],
    );
    let n = n.unwrap();
    assert_eq!(codes_of(&d), ["E0202"]);
    assert_eq!(d[0].labels.len(), 2);
    assert!(
        d[0].message
            .contains("`x.ron` -> `y.ron` -> `z.ron` -> `x.ron`"),
        "{}",
        d[0].message
    );
    assert_eq!(d[0].netlist_path.as_deref(), Some("y.z.x"));
    let _ = render_all(&d, &n.sources);

    let (n, d) = load_virtual(
        "x.ron",
        &[
            ("x.ron", r#"Model(components: { "y": (file: "yy.ron") })"#),
            ("y.ron", "Model()"),
        ],
    );
    assert_eq!(codes_of(&d), ["E0201"]);
    assert!(
        d[0].hint
            .as_ref()
            .unwrap()
            .contains("did you mean `y.ron`?"),
        "{}",
        render_all(&d, &n.unwrap().sources)
    );
}

#[test]
fn subsystem_syntax_error_reported_once() {
    let (n, d) = load_virtual(
        "x.ron",
        &[
            (
                "x.ron",
                r#"Model(components: { "a": (file: "s.ron"), "b": (file: "s.ron") })"#,
            ),
            ("s.ron", "Model(("),
        ],
    );
    let n = n.unwrap();
    assert_eq!(codes_of(&d), ["E0001"]);
    assert_eq!(n.sources.name(d[0].primary.file), "s.ron");
    assert!(n
        .root_file()
        .components
        .iter()
        .all(|c| matches!(c.kind, Some(ComponentKind::File { file: None, .. }))));
}

#[test]
fn no_cascading_errors_for_bad_connection_entries() {
    let (_, d) = errs(
        r#"Model(components: { "R": (type: "R"), "G": (type: "G") }, connections: [ "R.p", ["R.n", 3] ])"#,
    );
    assert_eq!(codes_of(&d), ["E0104", "E0104"]);
}

#[test]
fn escapes_accepted_by_both_parsers() {
    let n = ok(r#"Model(doc: "\x41\u{e9}\0\'\"\\\n\t\r")"#);
    assert_eq!(
        n.root_file().doc.as_ref().unwrap().value,
        "A\u{e9}\0'\"\\\n\t\r"
    );
    let n = ok("Model(doc: r##\"a \"# b\"##)");
    assert_eq!(n.root_file().doc.as_ref().unwrap().value, "a \"# b");
}

/// A large generated-style model (over the size above which plain files skip the `ron` pass).
fn large_model(extra: &str) -> String {
    let mut s = String::from("Model(\n    components: {\n");
    for i in 0..12_000 {
        s.push_str(&format!(
            "        \"M{i}\": (type: \"ThermalMass\", params: {{ \"C\": 1000.0 }}, start: {{ \"T\": 350.0 }}, fixed: [\"T\"]),\n"
        ));
    }
    s.push_str("    },\n    connections: [\n");
    for i in 1..12_000 {
        s.push_str(&format!("        [\"M{}.port\", \"M{i}.port\"],\n", i - 1));
    }
    s.push_str(extra);
    s.push_str("    ],\n)\n");
    assert!(s.len() > 1 << 20);
    s
}

#[test]
fn large_plain_file_loads() {
    let n = ok(&large_model(""));
    assert_eq!(n.root_file().components.len(), 12_000);
    assert_eq!(n.root_file().connections.len(), 11_999);
}

#[test]
fn large_file_outside_the_plain_subset_is_still_checked_by_ron() {
    // Our parser takes U+00A0 as whitespace, ron does not: ron's verdict must still be reported.
    let (_, d) = errs(&large_model("        [\"M0.port\",\u{a0}\"M2.port\"],\n"));
    assert_eq!(codes_of(&d), ["E0001"], "{d:?}");
    // A comment makes the file non-plain but is fine for both.
    let n = ok(&large_model("        // last\n"));
    assert_eq!(n.root_file().connections.len(), 11_999);
}
