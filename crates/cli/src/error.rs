//! Errors of the command line and their exit codes. `main` is the single place that prints them.

use std::fmt;
use std::path::{Path, PathBuf};

/// Exit code: model error (bad netlist, unbalanced or singular system, unknown type...).
pub const EXIT_MODEL: u8 = 1;
/// Exit code: usage error (clap uses 2 too).
pub const EXIT_USAGE: u8 = 2;
/// Exit code: the solver failed; results up to the failure were written.
pub const EXIT_SOLVER: u8 = 3;
/// Exit code: interrupted by Ctrl-C; results so far were written.
pub const EXIT_INTERRUPTED: u8 = 130;
/// Exit code: an internal error (a bug: a panic was caught).
pub const EXIT_INTERNAL: u8 = 101;

/// Everything that ends a command unsuccessfully.
#[derive(Debug)]
pub enum CliError {
    /// Model diagnostics, each already rendered (file:line:col, path, hint).
    Model(Vec<String>),
    /// A usage problem found after argument parsing (e.g. `t2t props` without `T=`).
    Usage(String),
    /// The solver failed; `written` lists the result files holding the data up to the failure.
    Solver {
        /// Where and why the solver failed.
        message: String,
        /// Last time reached.
        t_last: Option<f64>,
        /// Files written with the partial results.
        written: Vec<PathBuf>,
    },
    /// Interrupted by Ctrl-C after writing the partial results.
    Interrupted {
        /// Last time reached.
        t_last: Option<f64>,
        /// Files written.
        written: Vec<PathBuf>,
    },
    /// A file could not be written or read.
    Io {
        /// What was being done, e.g. "cannot write `out/rc/results.csv`".
        what: String,
        /// The cause.
        err: std::io::Error,
    },
    /// Any other failure, with its message (exit 1).
    Other(String),
}

impl CliError {
    /// An I/O error on `path` while doing `action` ("write", "create directory"...).
    pub fn io(action: &str, path: &Path, err: std::io::Error) -> Self {
        CliError::Io {
            what: format!("cannot {action} `{}`", path.display()),
            err,
        }
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Model(_) | CliError::Other(_) | CliError::Io { .. } => EXIT_MODEL,
            CliError::Usage(_) => EXIT_USAGE,
            CliError::Solver { .. } => EXIT_SOLVER,
            CliError::Interrupted { .. } => EXIT_INTERRUPTED,
        }
    }
}

fn written_list(written: &[PathBuf]) -> String {
    written
        .iter()
        .map(|p| format!("`{}`", p.display()))
        .collect::<Vec<_>>()
        .join(", ")
}

fn at(t: &Option<f64>) -> String {
    t.map_or_else(|| "before the first output".into(), |t| format!("t = {t}"))
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Model(diags) => {
                if diags.is_empty() {
                    return write!(f, "error: the model has errors");
                }
                for (i, d) in diags.iter().enumerate() {
                    if i > 0 {
                        writeln!(f)?;
                    }
                    let d = d.trim_end();
                    if d.starts_with("error") || d.starts_with("warning") {
                        write!(f, "{d}")?;
                    } else {
                        write!(f, "error: {d}")?;
                    }
                }
                let n = diags
                    .iter()
                    .filter(|d| !d.trim_start().starts_with("warning"))
                    .count()
                    .max(1);
                write!(
                    f,
                    "\n\nerror: the model has {n} error{}",
                    if n == 1 { "" } else { "s" }
                )
            }
            CliError::Usage(m) => write!(f, "error: {m}\n\nFor more information, try '--help'."),
            CliError::Solver {
                message,
                t_last,
                written,
            } => {
                write!(f, "error: solver failed: {}", message.trim_end())?;
                if !written.is_empty() {
                    write!(
                        f,
                        "\nnote: results up to {} written to {}",
                        at(t_last),
                        written_list(written)
                    )?;
                }
                Ok(())
            }
            CliError::Interrupted { t_last, written } => {
                write!(f, "interrupted at {}", at(t_last))?;
                if !written.is_empty() {
                    write!(
                        f,
                        "\nnote: results so far written to {}",
                        written_list(written)
                    )?;
                }
                Ok(())
            }
            CliError::Io { what, err } => write!(f, "error: {what}: {err}"),
            CliError::Other(m) => write!(f, "error: {m}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_messages() {
        let e = CliError::Model(vec![
            "error[E1]: bad\n --> a.ron:1:2".into(),
            "worse".into(),
        ]);
        assert_eq!(e.exit_code(), 1);
        let s = e.to_string();
        assert!(
            s.contains("error[E1]: bad") && s.contains("error: worse"),
            "{s}"
        );
        assert!(s.ends_with("the model has 2 errors"), "{s}");
        let e = CliError::Solver {
            message: "Newton failed at t = 0.99".into(),
            t_last: Some(0.98),
            written: vec!["out/x/results.csv".into()],
        };
        assert_eq!(e.exit_code(), 3);
        assert!(e.to_string().contains("t = 0.98"));
        assert_eq!(
            CliError::Interrupted {
                t_last: None,
                written: vec![]
            }
            .exit_code(),
            130
        );
        assert_eq!(CliError::Usage("x".into()).exit_code(), 2);
        let e = CliError::io(
            "write",
            Path::new("a/b"),
            std::io::ErrorKind::NotFound.into(),
        );
        assert!(e.to_string().starts_with("error: cannot write `a/b`"));
    }
}
