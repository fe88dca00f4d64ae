//! `t2t` mechanics end to end: flags, defaults, output files, plots, the inspection commands and
//! Ctrl-C. Physics checks of the example models live in other test files.

use std::path::Path;
use std::time::Duration;

use t2t_integration_tests::{model, read_csv, t2t, t2t_bin, temp_dir};

fn decay() -> String {
    model("tests/cli_decay.ron").to_str().unwrap().to_string()
}

fn last(rows: &[Vec<f64>]) -> &[f64] {
    rows.last().expect("at least one row")
}

#[test]
fn run_uses_the_model_experiment_by_default() {
    let dir = temp_dir("run-default");
    let r = t2t(&dir, &["run", &decay()]);
    r.expect_code(0).stdout_has(&[
        "1 states",
        "steps",
        "wall time",
        "results.csv",
        "201 rows x 2 variables",
    ]);
    let (header, rows) = read_csv(&dir.join("out/cli_decay/results.csv"));
    assert_eq!(header, ["time", "d.x", "d.y"]);
    // stop_time 2 and output_interval 0.01 from the file.
    assert_eq!(rows.len(), 201);
    assert_eq!(rows[0], [0.0, 1.0, 2.0]);
    let end = last(&rows);
    assert!((end[0] - 2.0).abs() < 1e-12);
    // tau = k = 0.5: x(2) = exp(-4), y = 2 x.
    assert!((end[1] - (-4.0f64).exp()).abs() < 1e-6, "{end:?}");
    assert!((end[2] - 2.0 * end[1]).abs() < 1e-12);
    for w in rows.windows(2) {
        assert!(w[1][0] > w[0][0], "time increases");
    }
}

#[test]
fn flags_override_the_experiment() {
    let dir = temp_dir("run-flags");
    t2t(
        &dir,
        &[
            "run",
            &decay(),
            "--stop-time",
            "1",
            "--output-interval",
            "0.1",
            "--rtol",
            "1e-9",
            "--atol",
            "1e-12",
            "--out",
            "custom",
        ],
    )
    .expect_code(0);
    // Asking for absurdly many rows is refused before simulating.
    t2t(&dir, &["run", &decay(), "--output-interval", "1e-12"])
        .expect_code(2)
        .stderr_has(&["result rows"]);
    let (_, rows) = read_csv(&dir.join("custom/results.csv"));
    assert_eq!(rows.len(), 11);
    let end = last(&rows);
    assert!((end[0] - 1.0).abs() < 1e-12);
    assert!((end[1] - (-2.0f64).exp()).abs() < 1e-7, "{end:?}");
}

#[test]
fn set_overrides_model_and_component_parameters() {
    let dir = temp_dir("run-set");
    let m = decay();
    let x_end = |name: &str, args: &[&str]| {
        let out = dir.join(name);
        let mut a = vec!["run", m.as_str(), "--out", out.to_str().unwrap()];
        a.extend_from_slice(args);
        t2t(&dir, &a).expect_code(0);
        last(&read_csv(&out.join("results.csv")).1)[1]
    };
    // Model parameter k (tau = k): x(2) = exp(-1).
    assert!((x_end("k", &["--set", "k=2"]) - (-1.0f64).exp()).abs() < 1e-6);
    // Component parameter by netlist path wins over the binding: x(2) = exp(-2).
    let x = x_end("tau", &["--set", "d.tau=1", "--set", "k=3"]);
    assert!((x - (-2.0f64).exp()).abs() < 1e-6, "{x}");
}

#[test]
fn vars_select_columns() {
    let dir = temp_dir("run-vars");
    t2t(&dir, &["run", &decay(), "--vars", "*.x"]).expect_code(0);
    let (header, _) = read_csv(&dir.join("out/cli_decay/results.csv"));
    assert_eq!(header, ["time", "d.x"]);
    t2t(&dir, &["run", &decay(), "--vars", "d.y,d.x"]).expect_code(0);
    let (header, _) = read_csv(&dir.join("out/cli_decay/results.csv"));
    assert_eq!(
        header,
        ["time", "d.x", "d.y"],
        "model order, not pattern order"
    );
    // A pattern that matches nothing warns; the run still succeeds.
    let r = t2t(&dir, &["run", &decay(), "--vars", "d.?", "--vars", "zz*"]);
    r.expect_code(0).stderr_has(&["warning: --vars zz*"]);
}

#[test]
fn plots_are_png_and_svg_with_labels() {
    let dir = temp_dir("run-plot");
    let r = t2t(&dir, &["run", &decay(), "--plot", "d.*", "--vars", "d.x"]);
    r.expect_code(0).stdout_has(&["plot.png", "plot.svg"]);
    let out = dir.join("out/cli_decay");
    let png = std::fs::read(out.join("plot.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        png.len() > 10_000,
        "a rendered picture, {} bytes",
        png.len()
    );
    let svg = std::fs::read_to_string(out.join("plot.svg")).unwrap();
    for want in ["<svg", "time [s]", "d.x [m]", "d.y [m]", "value [m]"] {
        assert!(svg.contains(want), "svg lacks {want:?}");
    }
    // Plotted variables are simulated even when --vars leaves them out of the result file.
    let (header, _) = read_csv(&out.join("results.csv"));
    assert_eq!(header, ["time", "d.x"]);

    // A pattern of a group that matches nothing is a warning when others match.
    t2t(&dir, &["run", &decay(), "--plot", "d.x,nothing"])
        .expect_code(0)
        .stderr_has(&["warning: --plot nothing"]);

    // Several groups: one file pair per group.
    t2t(&dir, &["run", &decay(), "--plot", "d.x", "--plot", "*.y"]).expect_code(0);
    for f in [
        "plot_d.x.png",
        "plot_d.x.svg",
        "plot_all.y.png",
        "plot_all.y.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
}

#[test]
fn mat_format_writes_results_mat() {
    let dir = temp_dir("run-mat");
    t2t(&dir, &["run", &decay(), "--format", "mat"])
        .expect_code(0)
        .stdout_has(&["results.mat"]);
    let b = std::fs::read(dir.join("out/cli_decay/results.mat")).unwrap();
    assert_eq!(i32::from_le_bytes(b[0..4].try_into().unwrap()), 51);
    assert_eq!(&b[20..27], b"Aclass\0");
    assert!(!dir.join("out/cli_decay/results.csv").exists());
}

#[test]
fn check_and_structure() {
    let dir = temp_dir("check");
    t2t(&dir, &["check", &decay()]).expect_code(0).stdout_has(&[
        "ok",
        "components        1",
        "equations         2",
        "unknowns          2",
        "states            1",
        "algebraic blocks",
        "events",
    ]);
    let r = t2t(&dir, &["check", &decay(), "--structure"]);
    r.expect_code(0)
        .stdout_has(&["states            1", "block", "d.y"]);
    assert!(!dir.join("out").exists(), "check writes nothing");
}

#[test]
fn graph_prints_dot() {
    let dir = temp_dir("graph");
    let r = t2t(&dir, &["graph", &decay()]);
    r.expect_code(0);
    assert!(
        r.stdout.trim_start().starts_with("digraph") || r.stdout.trim_start().starts_with("graph")
    );
    assert!(r.stdout.trim_end().ends_with('}'));
    assert!(r.stdout.contains("\"d\""), "{}", r.stdout);
}

#[test]
fn list_and_info() {
    let dir = temp_dir("list");
    let r = t2t(&dir, &["list"]);
    r.expect_code(0)
        .stdout_has(&["electrical:", "Resistor", "Capacitor"]);
    // Every listed type has an info page.
    let types: Vec<String> = r
        .stdout
        .lines()
        .filter(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .collect();
    assert!(types.len() >= 5, "{types:?}");
    for ty in &types {
        t2t(&dir, &["info", ty])
            .expect_code(0)
            .stdout_has(&[ty.as_str()]);
    }
    t2t(&dir, &["info", "Resistor"])
        .expect_code(0)
        .stdout_has(&[
            "Resistor (electrical)",
            "ports:",
            "parameters:",
            "Ohm",
            "> 0",
            "equations:",
        ]);
}

#[test]
fn props_and_atmos_print_key_values() {
    let dir = temp_dir("props");
    let r = t2t(&dir, &["props", "Air", "T=300", "p=101325"]);
    r.expect_code(0);
    let get = |out: &str, key: &str| -> f64 {
        out.lines()
            .find_map(|l| l.strip_prefix(&format!("{key}=")))
            .unwrap_or_else(|| panic!("no {key}= in {out}"))
            .parse()
            .unwrap()
    };
    assert!((get(&r.stdout, "rho") - 101325.0 / (287.05 * 300.0)).abs() < 2e-3);
    assert!(r.stdout.lines().all(|l| l.contains('=')), "{}", r.stdout);
    let r = t2t(&dir, &["atmos", "0"]);
    r.expect_code(0);
    assert!((get(&r.stdout, "T") - 288.15).abs() < 1e-9);
    assert!((get(&r.stdout, "p") - 101325.0).abs() < 1e-6);
    let r = t2t(
        &dir,
        &[
            "atmos",
            "11000",
            "--geometric",
            "--mach",
            "0.8",
            "--dt",
            "10",
        ],
    );
    r.expect_code(0).stdout_has(&["TAS=", "q=", "Tt=", "pt="]);
}

#[test]
fn output_to_a_closed_pipe_is_not_an_error() {
    use std::io::Read;
    use std::process::{Command, Stdio};
    let mut child = Command::new(t2t_bin())
        .arg("list")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // close the read end at once
    let status = child.wait().unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(!err.contains("panicked"), "{err}");
    assert!(status.code() == Some(0), "{status:?}: {err}");
}

#[cfg(unix)]
#[test]
fn ctrl_c_keeps_results_and_exits_130() {
    use std::process::{Command, Stdio};
    let dir = temp_dir("ctrlc");
    let child = Command::new(t2t_bin())
        .current_dir(&dir)
        .args([
            "run",
            &decay(),
            "--stop-time",
            "5e3",
            "--max-step",
            "1e-6",
            "--output-interval",
            "1e-3",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted at t = "), "{stderr}");
    let csv = dir.join("out/cli_decay/results.csv");
    let (_, rows) = read_csv(Path::new(&csv));
    assert!(
        rows.len() > 10,
        "rows computed before Ctrl-C are kept: {}",
        rows.len()
    );
    let end = last(&rows);
    assert!(end[0] < 5e3);
}

#[test]
fn free_parameters_are_trimmed() {
    // Trim the hot valve area so the steady mixing plenum sits at 400 K (equal hot and cold flows).
    let dir = temp_dir("free");
    let m = model("tests/ok/trim_mixing_valve.ron");
    let m = m.to_str().unwrap();
    t2t(
        &dir,
        &["run", m, "--free", "hot.A", "--vars", "hot.A,*.a.m_flow"],
    )
    .expect_code(0);
    let (header, rows) = read_csv(&dir.join("out/trim_mixing_valve/results.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (a, hot, cold) = (col("hot.A"), col("hot.a.m_flow"), col("cold.a.m_flow"));
    let r0 = &rows[0];
    assert!(r0[a] > 0.0 && r0[a] != 2e-5, "trimmed area {}", r0[a]);
    assert!((r0[hot] - r0[cold]).abs() < 1e-6 * r0[cold].abs(), "{r0:?}");
    // Without the free parameter the initial conditions are over-specified: solver failure.
    t2t(&dir, &["run", m])
        .expect_code(3)
        .stderr_has(&["over-specified"]);
    // Malformed path: usage error.
    t2t(&dir, &["run", m, "--free", "hot A"]).expect_code(2);
}
