//! Shared helpers for the end-to-end tests under `tests/`.
//!
//! [`t2t_bin`] builds the `t2t` binary (package `t2t-cli`) once per test process, into the same
//! target directory and profile as the running test, and returns its path; [`t2t`] runs it and
//! captures exit code, stdout and stderr.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// The workspace root (the parent of this package's directory).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// A file under `models/`, e.g. `model("tests/cli_decay.ron")`.
pub fn model(rel: &str) -> PathBuf {
    workspace_root().join("models").join(rel)
}

/// `(target dir, profile dir name)` of the running test binary
/// (`<target>/<profile>/deps/<test>-<hash>`).
fn target_and_profile() -> (PathBuf, String) {
    let exe = std::env::current_exe().expect("current_exe");
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("test binary lives in <target>/<profile>/deps");
    let profile = profile_dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "debug".into());
    let target = profile_dir
        .parent()
        .expect("profile dir has a parent")
        .to_path_buf();
    (target, profile)
}

/// Path of the `t2t` binary, built once (per test process) with `cargo build -p t2t-cli` into the
/// running test's target directory and profile. Panics with cargo's output if the build fails.
pub fn t2t_bin() -> &'static Path {
    static BIN: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    // Build once; a failed build is reported by every test without building again.
    match BIN.get_or_init(build_t2t) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    }
}

fn build_t2t() -> Result<PathBuf, String> {
    let (target, profile) = target_and_profile();
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(workspace_root())
        .args(["build", "-p", "t2t-cli", "--bin", "t2t", "--quiet"])
        .env("CARGO_TARGET_DIR", &target);
    match profile.as_str() {
        "debug" => {}
        "release" => {
            cmd.arg("--release");
        }
        p => {
            cmd.args(["--profile", p]);
        }
    }
    let out = cmd
        .output()
        .map_err(|e| format!("cannot run cargo build -p t2t-cli: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "cargo build -p t2t-cli failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let bin = target
        .join(&profile)
        .join(format!("t2t{}", std::env::consts::EXE_SUFFIX));
    if !bin.exists() {
        return Err(format!("{} not found after the build", bin.display()));
    }
    Ok(bin)
}

/// The outcome of one `t2t` run.
#[derive(Debug)]
pub struct Run {
    /// Exit code (`-1` if killed by a signal).
    pub code: i32,
    /// Captured stdout.
    pub stdout: String,
    /// Captured stderr.
    pub stderr: String,
}

impl Run {
    /// Panics with the full output unless the exit code is `code`.
    pub fn expect_code(&self, code: i32) -> &Self {
        assert_eq!(
            self.code, code,
            "expected exit code {code}, got {}\n--- stdout\n{}\n--- stderr\n{}",
            self.code, self.stdout, self.stderr
        );
        self
    }

    /// Panics unless stderr contains every one of `parts`.
    pub fn stderr_has(&self, parts: &[&str]) -> &Self {
        for p in parts {
            assert!(
                self.stderr.contains(p),
                "stderr lacks {p:?}:\n{}",
                self.stderr
            );
        }
        self
    }

    /// Panics unless stdout contains every one of `parts`.
    pub fn stdout_has(&self, parts: &[&str]) -> &Self {
        for p in parts {
            assert!(
                self.stdout.contains(p),
                "stdout lacks {p:?}:\n{}",
                self.stdout
            );
        }
        self
    }
}

/// Runs `t2t args...` in directory `cwd` with no stdin and captures its output.
pub fn t2t<S: AsRef<std::ffi::OsStr>>(cwd: &Path, args: &[S]) -> Run {
    let out = Command::new(t2t_bin())
        .current_dir(cwd)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("run t2t");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// A fresh, empty directory for one test under the system temp dir (removed first if present).
pub fn temp_dir(name: &str) -> TempDir {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "t2t-test-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    TempDir(dir)
}

/// A scratch directory removed when dropped (a run writes result files of up to hundreds of MB,
/// and repeated test runs must not fill the disk). Set `T2T_KEEP_TEST_DIRS=1` to keep them for
/// inspection.
pub struct TempDir(PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for TempDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::env::var_os("T2T_KEEP_TEST_DIRS").is_none() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Reads a CSV result file into `(header, rows)`.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|c| {
                    c.parse()
                        .unwrap_or_else(|_| panic!("bad number {c:?} in {}", path.display()))
                })
                .collect()
        })
        .collect();
    (header, rows)
}
