//! Command-line syntax (clap derive) and value parsers.
//!
//! Everything here is pure: parsing never touches files, so it is unit-tested with
//! `Cli::try_parse_from`. Usage errors (unknown flag, bad `--set` syntax, a non-positive tolerance)
//! are clap errors and exit with code 2.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// t2t: acausal equation-based modeling and simulation.
///
/// Exit codes: 0 success, 1 model error, 2 usage error, 3 solver failure (results up to the
/// failure are written), 130 interrupted (results so far are written).
#[derive(Debug, Parser)]
#[command(name = "t2t", version, propagate_version = true)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Compile and simulate a model, write results (CSV or MAT) and optional plots.
    Run(RunArgs),
    /// Compile a model without simulating it and print its structure summary.
    Check(CheckArgs),
    /// Print the model's component connection graph in Graphviz DOT.
    Graph(GraphArgs),
    /// List the component types, grouped by category.
    List,
    /// Show a component type: ports, parameters (units, defaults, ranges), variables, docs.
    Info(InfoArgs),
    /// Evaluate medium properties: `t2t props Air T=300 p=101325`.
    Props(PropsArgs),
    /// U.S. Standard Atmosphere 1976 at an altitude: `t2t atmos 11000 --mach 0.8`.
    Atmos(AtmosArgs),
}

/// Result file format of `t2t run`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// `results.csv`: header `time,<names>`, one row per output time, full precision.
    #[default]
    Csv,
    /// `results.mat`: MATLAB v4 in the OpenModelica/Dymola result layout.
    Mat,
}

/// Options shared by commands that compile a model.
#[derive(Debug, Args, Clone, Default)]
pub struct ModelArgs {
    /// The RON model file.
    #[arg(value_name = "MODEL.ron")]
    pub model: PathBuf,
    /// Override a parameter by netlist path, e.g. `--set R1.R=2000` or a model parameter
    /// `--set R=2000`. Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = parse_set)]
    pub set: Vec<(String, f64)>,
    /// Trim a component parameter (e.g. `--free hot.A`): it becomes an unknown constant that the
    /// initial system determines so the model's initial equations / steady state hold.
    /// Repeatable or comma-separated.
    #[arg(long = "free", value_name = "PATH", value_delimiter = ',', num_args = 1,
          value_parser = parse_path)]
    pub free: Vec<String>,
}

/// `t2t run`.
#[derive(Debug, Args, Clone, Default)]
pub struct RunArgs {
    /// Model and parameter overrides.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Stop time in s (default: the model's experiment, else 1).
    #[arg(long, value_name = "S", value_parser = parse_positive)]
    pub stop_time: Option<f64>,
    /// Relative tolerance (default: the model's experiment, else 1e-6).
    #[arg(long, value_name = "R", value_parser = parse_positive)]
    pub rtol: Option<f64>,
    /// Absolute tolerance (default: the model's experiment, else 1e-8).
    #[arg(long, value_name = "A", value_parser = parse_positive)]
    pub atol: Option<f64>,
    /// Output interval in s (default: the model's experiment, else stop time / 500).
    #[arg(long, value_name = "DT", value_parser = parse_positive)]
    pub output_interval: Option<f64>,
    /// Largest solver step in s (default: the model's experiment, else unlimited).
    #[arg(long, value_name = "H", value_parser = parse_positive)]
    pub max_step: Option<f64>,
    /// Output directory (default: `out/<model stem>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Variables to record, as glob patterns (`C1.*`, `*.T`); repeatable or comma-separated.
    /// Default: all.
    #[arg(long, value_name = "PATTERN", value_delimiter = ',', num_args = 1)]
    pub vars: Vec<String>,
    /// Result file format.
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub format: Format,
    /// Plot the variables matching these patterns against time (PNG and SVG). Each `--plot` is
    /// one figure; patterns within it are comma-separated, e.g. `--plot 'C1.v,R1.i' --plot '*.T'`.
    #[arg(long, value_name = "PATTERN[,PATTERN...]", value_parser = parse_plot_group)]
    pub plot: Vec<Vec<String>>,
}

/// `t2t check`.
#[derive(Debug, Args, Clone, Default)]
pub struct CheckArgs {
    /// Model and parameter overrides.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Also print the block (BLT) structure report.
    #[arg(long)]
    pub structure: bool,
}

/// `t2t graph`.
#[derive(Debug, Args, Clone, Default)]
pub struct GraphArgs {
    /// Model and parameter overrides.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// `t2t info`.
#[derive(Debug, Args, Clone, Default)]
pub struct InfoArgs {
    /// Component type name, e.g. `Resistor`.
    #[arg(value_name = "TYPE")]
    pub type_name: String,
}

/// `t2t props`.
#[derive(Debug, Args, Clone, Default)]
pub struct PropsArgs {
    /// Medium name, e.g. `Air`.
    #[arg(value_name = "MEDIUM")]
    pub medium: String,
    /// State: `T=<K>` (required), `p=<Pa>`, `far=<fuel-air ratio>`.
    #[arg(value_name = "KEY=VALUE", required = true, value_parser = parse_key_value)]
    pub state: Vec<(String, f64)>,
}

/// `t2t atmos`.
#[derive(Debug, Args, Clone, Default)]
pub struct AtmosArgs {
    /// Altitude in m (geopotential unless `--geometric`).
    #[arg(value_name = "ALTITUDE_M", allow_negative_numbers = true, value_parser = parse_finite)]
    pub altitude: f64,
    /// Treat the altitude as geometric instead of geopotential.
    #[arg(long)]
    pub geometric: bool,
    /// Flight Mach number: adds airspeed, dynamic pressure, total temperature and pressure.
    #[arg(long, value_name = "M", value_parser = parse_finite)]
    pub mach: Option<f64>,
    /// Temperature offset from the standard day in K (ISA+dT).
    #[arg(long = "dt", value_name = "K", default_value_t = 0.0, allow_negative_numbers = true,
          value_parser = parse_finite)]
    pub delta_t: f64,
}

/// The props state assignments as `(T, p, far)`; a usage error text if `T` is missing or a key is
/// unknown or repeated.
pub fn props_state(state: &[(String, f64)]) -> Result<(f64, Option<f64>, Option<f64>), String> {
    let (mut t, mut p, mut far) = (None, None, None);
    for (k, v) in state {
        let slot = match k.as_str() {
            "T" => &mut t,
            "p" => &mut p,
            "far" => &mut far,
            _ => {
                return Err(format!(
                    "unknown state key `{k}`: expected `T=<K>`, `p=<Pa>` or `far=<x>`"
                ))
            }
        };
        if slot.replace(*v).is_some() {
            return Err(format!("`{k}` given twice"));
        }
    }
    let t = t.ok_or("the temperature is required: `T=<K>`")?;
    Ok((t, p, far))
}

/// Parses a finite number.
pub fn parse_finite(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("`{s}` is not a finite number"))
    }
}

/// Parses a finite number greater than zero.
pub fn parse_positive(s: &str) -> Result<f64, String> {
    let v = parse_finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be greater than 0, got {s}"))
    }
}

/// Parses `KEY=VALUE` with a finite number as value.
pub fn parse_key_value(s: &str) -> Result<(String, f64), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("expected KEY=VALUE, got `{s}`"))?;
    let k = k.trim();
    if k.is_empty() {
        return Err(format!("missing name before `=` in `{s}`"));
    }
    let v = parse_finite(v).map_err(|e| format!("{e} (in `{s}`)"))?;
    Ok((k.to_string(), v))
}

/// Whether `path` is a dotted netlist path of identifiers (indices like `node[2]` allowed).
pub fn is_param_path(path: &str) -> bool {
    path.split('.').all(|seg| {
        let name = seg.split('[').next().unwrap_or("");
        let mut chars = name.chars();
        matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
            && seg[name.len()..].split_terminator(']').all(|ix| {
                ix.strip_prefix('[')
                    .is_some_and(|n| n.parse::<usize>().is_ok())
            })
    })
}

/// Parses a `--free PATH` parameter path.
pub fn parse_path(s: &str) -> Result<String, String> {
    let p = s.trim();
    if is_param_path(p) {
        Ok(p.to_string())
    } else {
        Err(format!(
            "`{p}` is not a parameter path (expected e.g. `valve.A`)"
        ))
    }
}

/// Parses a `--set PATH=VALUE` override: PATH is a dotted netlist path of identifiers (indices
/// like `node[2]` allowed), VALUE a finite number.
pub fn parse_set(s: &str) -> Result<(String, f64), String> {
    let (path, v) = parse_key_value(s).map_err(|e| e.replace("KEY=VALUE", "PATH=VALUE"))?;
    if !is_param_path(&path) {
        return Err(format!(
            "`{path}` is not a parameter path (expected e.g. `R1.R` or `R`)"
        ));
    }
    Ok((path, v))
}

/// Parses one `--plot` group: comma-separated, non-empty patterns.
pub fn parse_plot_group(s: &str) -> Result<Vec<String>, String> {
    let pats: Vec<String> = s
        .split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(String::from)
        .collect();
    if pats.is_empty() {
        Err("expected at least one variable pattern".into())
    } else {
        Ok(pats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("t2t").chain(args.iter().copied()))
    }

    #[test]
    fn clap_definition_is_valid() {
        Cli::command().debug_assert();
    }

    #[test]
    fn run_flags() {
        let cli = parse(&[
            "run",
            "m.ron",
            "--stop-time",
            "2",
            "--rtol=1e-4",
            "--atol",
            "1e-7",
            "--output-interval",
            "0.01",
            "--out",
            "o",
            "--vars",
            "C1.*,*.T",
            "--vars",
            "R1.i",
            "--set",
            "R1.R=2e3",
            "--set",
            "tau=1",
            "--format",
            "mat",
            "--free",
            "hot.A,cold.A",
            "--plot",
            "C1.v, R1.i",
            "--plot",
            "*.T",
        ])
        .unwrap();
        let Command::Run(r) = cli.command else {
            panic!()
        };
        assert_eq!(r.model.model, PathBuf::from("m.ron"));
        assert_eq!(r.stop_time, Some(2.0));
        assert_eq!(r.rtol, Some(1e-4));
        assert_eq!(r.atol, Some(1e-7));
        assert_eq!(r.output_interval, Some(0.01));
        assert_eq!(r.out, Some(PathBuf::from("o")));
        assert_eq!(r.vars, vec!["C1.*", "*.T", "R1.i"]);
        assert_eq!(
            r.model.set,
            vec![("R1.R".to_string(), 2000.0), ("tau".to_string(), 1.0)]
        );
        assert_eq!(r.format, Format::Mat);
        assert_eq!(r.model.free, vec!["hot.A", "cold.A"]);
        assert_eq!(r.plot, vec![vec!["C1.v", "R1.i"], vec!["*.T"]]);
    }

    #[test]
    fn run_defaults() {
        let Command::Run(r) = parse(&["run", "m.ron"]).unwrap().command else {
            panic!()
        };
        assert_eq!(r.format, Format::Csv);
        assert!(r.vars.is_empty() && r.plot.is_empty() && r.model.set.is_empty());
        assert_eq!(r.stop_time, None);
    }

    #[test]
    fn usage_errors_exit_2() {
        for bad in [
            &["run"][..],
            &["run", "m.ron", "--set", "R1.R"],
            &["run", "m.ron", "--set", "R1.R=abc"],
            &["run", "m.ron", "--set", "=1"],
            &["run", "m.ron", "--set", "1R=1"],
            &["run", "m.ron", "--set", "R1..R=1"],
            &["run", "m.ron", "--stop-time", "-1"],
            &["run", "m.ron", "--rtol", "0"],
            &["run", "m.ron", "--atol", "nan"],
            &["run", "m.ron", "--format", "xlsx"],
            &["run", "m.ron", "--plot", ","],
            &["run", "m.ron", "--free", "a b"],
            &["run", "m.ron", "--bogus"],
            &["info"],
            &["props", "Air"],
            &["props", "Air", "T"],
            &["atmos", "high"],
            &["frobnicate"],
        ] {
            let e = parse(bad).expect_err(&format!("{bad:?} should fail"));
            assert_eq!(e.exit_code(), 2, "{bad:?}: {e}");
        }
    }

    #[test]
    fn set_paths() {
        assert_eq!(parse_set("R=2").unwrap(), ("R".into(), 2.0));
        assert_eq!(
            parse_set("hx.node[2].T = 300").unwrap(),
            ("hx.node[2].T".into(), 300.0)
        );
        assert!(parse_set("hx.node[x].T=1").is_err());
        assert!(parse_set("a.b=inf").is_err());
        assert!(parse_set("a b=1").is_err());
    }

    #[test]
    fn atmos_and_props() {
        let Command::Atmos(a) = parse(&[
            "atmos",
            "-100",
            "--geometric",
            "--mach",
            "0.8",
            "--dt",
            "-10",
        ])
        .unwrap()
        .command
        else {
            panic!()
        };
        assert_eq!(
            (a.altitude, a.geometric, a.mach, a.delta_t),
            (-100.0, true, Some(0.8), -10.0)
        );
        let Command::Props(p) = parse(&["props", "Air", "T=300", "p=1e5"]).unwrap().command else {
            panic!()
        };
        assert_eq!(props_state(&p.state).unwrap(), (300.0, Some(1e5), None));
        assert!(props_state(&[("p".into(), 1.0)]).is_err());
        assert!(props_state(&[("T".into(), 1.0), ("x".into(), 1.0)]).is_err());
        assert!(props_state(&[("T".into(), 1.0), ("T".into(), 1.0)]).is_err());
    }
}
