//! The MAT v4 result file loads with `scipy.io.loadmat` and holds exactly what the CSV holds, in
//! the OpenModelica/Dymola layout (Aclass, name, description, dataInfo, data_1, data_2).

use std::process::Command;

use t2t_integration_tests::{model, t2t, temp_dir};

/// A python3 that can `import scipy`, installing scipy with pip if needed.
fn python_with_scipy() -> String {
    let py = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let has = |py: &str| {
        Command::new(py)
            .args(["-c", "import scipy.io"])
            .status()
            .is_ok_and(|s| s.success())
    };
    if !has(&py) {
        let _ = Command::new(&py)
            .args(["-m", "pip", "install", "--quiet", "scipy"])
            .status();
    }
    assert!(
        has(&py),
        "{py} with scipy is needed (python3 -m pip install scipy)"
    );
    py
}

const CHECK: &str = r#"
import csv, sys
import numpy as np
import scipy.io

mat_path, csv_path = sys.argv[1], sys.argv[2]
m = scipy.io.loadmat(mat_path, chars_as_strings=False)
for key in ["Aclass", "name", "description", "dataInfo", "data_1", "data_2"]:
    assert key in m, key

def strings(a):
    # One string per row of `a`.
    return ["".join(row).rstrip("\0").rstrip() for row in a]

aclass = strings(m["Aclass"])
assert aclass[0] == "Atrajectory" and aclass[1] == "1.1" and aclass[3] == "binTrans", aclass
names = strings(m["name"].T)       # binTrans: one name per column
descs = strings(m["description"].T)
info = m["dataInfo"]
assert info.dtype == np.int32, info.dtype
assert info.shape == (4, len(names)), info.shape
assert names[0] == "time" and list(info[:, 0]) == [0, 1, 0, -1], (names, info[:, 0])
data_2 = m["data_2"]
assert data_2.dtype == np.float64

with open(csv_path) as f:
    rows = list(csv.reader(f))
header, body = rows[0], rows[1:]
assert header == names, (header, names)
ref = np.array([[float(x) for x in r] for r in body])
assert data_2.shape == (len(names), len(body)), (data_2.shape, len(names), len(body))
for j, name in enumerate(names):
    assert info[0, j] == (0 if j == 0 else 2), (name, info[:, j])
    col = data_2[abs(int(info[1, j])) - 1, :]
    assert np.array_equal(col, ref[:, j]), name    # bit-exact: both are full precision
data_1 = m["data_1"]
assert data_1[0, 0] == ref[0, 0] and data_1[0, -1] == ref[-1, 0], data_1
print("units", ";".join(descs[1:]))
print("ok", len(names), len(body))
"#;

fn compare(model_file: &str, extra: &[&str]) -> String {
    let py = python_with_scipy();
    let dir = temp_dir("mat");
    let m = model(model_file);
    let mut csv_args = vec!["run", m.to_str().unwrap(), "--out", "csv"];
    csv_args.extend_from_slice(extra);
    t2t(&dir, &csv_args).expect_code(0);
    let mut mat_args = vec![
        "run",
        m.to_str().unwrap(),
        "--out",
        "mat",
        "--format",
        "mat",
    ];
    mat_args.extend_from_slice(extra);
    t2t(&dir, &mat_args).expect_code(0);
    let out = Command::new(py)
        .current_dir(&dir)
        .args(["-c", CHECK, "mat/results.mat", "csv/results.csv"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success() && stdout.contains("ok"),
        "scipy check failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn mat_equals_csv_decay() {
    let out = compare("tests/cli_decay.ron", &[]);
    assert!(out.contains("units [m];[m]"), "{out}");
    assert!(out.contains("ok 3 201"), "{out}");
}

#[test]
fn mat_equals_csv_rc_circuit() {
    // A library model with many variables and units.
    let out = compare("examples/rc_circuit.ron", &["--output-interval", "1e-4"]);
    assert!(out.contains("[V]"), "{out}");
}

#[test]
fn mat_of_a_failed_run_still_loads() {
    let py = python_with_scipy();
    let dir = temp_dir("mat-fail");
    let m = model("tests/cli_blowup.ron");
    t2t(&dir, &["run", m.to_str().unwrap(), "--out", "csv"]).expect_code(3);
    t2t(
        &dir,
        &[
            "run",
            m.to_str().unwrap(),
            "--out",
            "mat",
            "--format",
            "mat",
        ],
    )
    .expect_code(3);
    let out = Command::new(py)
        .current_dir(&dir)
        .args(["-c", CHECK, "mat/results.mat", "csv/results.csv"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
