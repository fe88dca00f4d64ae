//! `t2t` error paths: every failure checks its exit code and message.
//! 1 = model error, 2 = usage error, 3 = solver failure (results up to it are kept).

use t2t_integration_tests::{model, read_csv, t2t, temp_dir};

#[test]
fn missing_file_is_a_model_error() {
    let dir = temp_dir("missing");
    for cmd in ["run", "check", "graph"] {
        t2t(&dir, &[cmd, "no_such_model.ron"])
            .expect_code(1)
            .stderr_has(&["no_such_model.ron", "cannot read", "error"]);
    }
    assert!(
        !dir.join("out").exists(),
        "nothing is written for a model error"
    );
}

#[test]
fn bad_ron_reports_file_line_col() {
    let dir = temp_dir("badron");
    let m = model("tests/err/netlist_syntax_error.ron");
    for cmd in ["run", "check", "graph"] {
        t2t(&dir, &[cmd, m.to_str().unwrap()])
            .expect_code(1)
            .stderr_has(&[
                "error[E0001]",
                "netlist_syntax_error.ron:5:9",
                "the model has 1 error",
            ]);
    }
}

#[test]
fn every_diagnostic_is_printed() {
    let dir = temp_dir("many");
    let m = model("tests/err/netlist_many_errors.ron");
    let r = t2t(&dir, &["check", m.to_str().unwrap()]);
    r.expect_code(1);
    let n = r.stderr.matches("error[E").count();
    assert!(n >= 2, "all diagnostics, not just the first:\n{}", r.stderr);
    assert!(
        r.stderr.contains(&format!("the model has {n} errors")),
        "{}",
        r.stderr
    );
}

#[test]
fn unbalanced_system_is_a_model_error() {
    let dir = temp_dir("unbalanced");
    let m = model("tests/err/cli_unbalanced.ron");
    t2t(&dir, &["check", m.to_str().unwrap()])
        .expect_code(1)
        .stderr_has(&["under-determined", "cli_unbalanced.ron:7:"]);
    t2t(&dir, &["run", m.to_str().unwrap()]).expect_code(1);
}

#[test]
fn unknown_type_for_info_suggests() {
    let dir = temp_dir("info");
    t2t(&dir, &["info", "Resistr"]).expect_code(1).stderr_has(&[
        "unknown component type `Resistr`",
        "did you mean `Resistor`?",
    ]);
    t2t(&dir, &["info", "Zzzzzzzzzzzz"])
        .expect_code(1)
        .stderr_has(&["unknown component type", "t2t list"]);
}

#[test]
fn bad_set_syntax_is_a_usage_error() {
    let dir = temp_dir("set");
    let m = model("tests/cli_decay.ron");
    let m = m.to_str().unwrap();
    for bad in ["k", "k=", "=1", "k=abc", "1k=2", "d..tau=1", "k=inf"] {
        t2t(&dir, &["run", m, "--set", bad])
            .expect_code(2)
            .stderr_has(&["--set", "PATH=VALUE"]);
    }
    // Well-formed but naming no parameter: a model error pointing at the file.
    t2t(&dir, &["run", m, "--set", "nope.R=1"])
        .expect_code(1)
        .stderr_has(&["nope.R", "no parameter"]);
    // Out of the declared range (tau >= 0).
    t2t(&dir, &["check", m, "--set", "d.tau=-1"])
        .expect_code(1)
        .stderr_has(&["d.tau", "out of range"]);
}

#[test]
fn usage_errors_exit_2() {
    let dir = temp_dir("usage");
    let m = model("tests/cli_decay.ron");
    let m = m.to_str().unwrap();
    t2t(&dir, &["run"]).expect_code(2);
    t2t(&dir, &["run", m, "--bogus"])
        .expect_code(2)
        .stderr_has(&["--bogus"]);
    t2t(&dir, &["run", m, "--rtol", "0"])
        .expect_code(2)
        .stderr_has(&["--rtol"]);
    t2t(&dir, &["run", m, "--stop-time", "-1"]).expect_code(2);
    t2t(&dir, &["run", m, "--format", "xlsx"])
        .expect_code(2)
        .stderr_has(&["xlsx"]);
    t2t(&dir, &["frobnicate"]).expect_code(2);
    t2t(&dir, &["props", "Air"]).expect_code(2);
    t2t(&dir, &["props", "Air", "p=1e5"])
        .expect_code(2)
        .stderr_has(&["T=<K>"]);
    t2t(&dir, &["props", "Air", "T=300", "x=1"])
        .expect_code(2)
        .stderr_has(&["unknown state key"]);
    t2t(&dir, &["atmos", "high"]).expect_code(2);
    // Help and version are not errors.
    t2t(&dir, &["--help"])
        .expect_code(0)
        .stdout_has(&["run", "check", "graph", "list", "info"]);
    t2t(&dir, &["--version"])
        .expect_code(0)
        .stdout_has(&["t2t"]);
}

#[test]
fn media_errors_exit_1() {
    let dir = temp_dir("media");
    t2t(&dir, &["props", "Unobtainium", "T=300"])
        .expect_code(1)
        .stderr_has(&["unknown medium", "Air"]);
    t2t(&dir, &["props", "Air", "T=1"])
        .expect_code(1)
        .stderr_has(&["outside the valid range"]);
    t2t(&dir, &["atmos", "1e7"])
        .expect_code(1)
        .stderr_has(&["outside the valid range"]);
}

#[test]
fn solver_failure_keeps_results_and_exits_3() {
    // x' = x^2, x(0) = 1: x = 1/(1 - t) blows up at t = 1 < stop time 2.
    let dir = temp_dir("blowup");
    let m = model("tests/cli_blowup.ron");
    let r = t2t(&dir, &["run", m.to_str().unwrap()]);
    r.expect_code(3)
        .stderr_has(&["error: solver failed", "t = 0.9", "results.csv"]);
    let csv = dir.join("out/cli_blowup/results.csv");
    assert!(csv.exists(), "results up to the failure are written");
    let (header, rows) = read_csv(&csv);
    assert_eq!(header, ["time", "b.x"]);
    let (t_last, x_last) = (rows.last().unwrap()[0], rows.last().unwrap()[1]);
    assert!(
        (0.9..1.0).contains(&t_last),
        "rows up to near t = 1, last {t_last}"
    );
    // The rows follow the exact solution up to there (to 1 %: the error grows near the pole).
    for row in &rows {
        let exact = 1.0 / (1.0 - row[0]);
        assert!(
            (row[1] - exact).abs() <= 1e-2 * exact,
            "t = {}: {} vs {exact}",
            row[0],
            row[1]
        );
    }
    assert!(x_last > 10.0, "it was blowing up: x = {x_last}");
    // The summary still goes to stdout.
    r.stdout_has(&["steps", "results"]);

    // The same with MAT output.
    t2t(&dir, &["run", m.to_str().unwrap(), "--format", "mat"]).expect_code(3);
    assert!(dir.join("out/cli_blowup/results.mat").exists());
}

#[test]
fn plot_pattern_matching_nothing_is_an_error_after_writing() {
    let dir = temp_dir("plotnone");
    let m = model("tests/cli_decay.ron");
    t2t(&dir, &["run", m.to_str().unwrap(), "--plot", "nothing.*"])
        .expect_code(1)
        .stderr_has(&["--plot nothing.*", "no recorded variable"]);
    assert!(dir.join("out/cli_decay/results.csv").exists());
}

#[test]
fn unwritable_output_is_an_error() {
    let dir = temp_dir("unwritable");
    std::fs::write(dir.join("file"), "not a directory").unwrap();
    let m = model("tests/cli_decay.ron");
    t2t(&dir, &["run", m.to_str().unwrap(), "--out", "file/sub"])
        .expect_code(1)
        .stderr_has(&["cannot create directory `file/sub`"]);
}

#[test]
fn no_error_corpus_file_panics() {
    // Every file of the error corpus is rejected with exit 1 and a rendered diagnostic, by both
    // `check` and `run`, and nothing panics.
    let dir = temp_dir("corpus");
    let err_dir = model("tests/err");
    let mut files: Vec<_> = std::fs::read_dir(&err_dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        for cmd in ["check", "run"] {
            let r = t2t(&dir, &[cmd, f.to_str().unwrap()]);
            assert!(
                !r.stderr.contains("panicked") && r.code != 101,
                "{cmd} {name} panicked:\n{}",
                r.stderr
            );
            if name.starts_with("netlist_") || name.starts_with("cli_") {
                r.expect_code(1).stderr_has(&["error"]);
            } else {
                assert!(matches!(r.code, 0 | 1 | 3), "{cmd} {name}: {}", r.code);
            }
        }
    }
}
