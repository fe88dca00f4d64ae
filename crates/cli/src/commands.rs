//! The subcommands. Each returns `Ok(())` or a [`CliError`] that `main` reports.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::cli::{
    props_state, AtmosArgs, CheckArgs, Command, Format, GraphArgs, InfoArgs, ModelArgs, PropsArgs,
    RunArgs,
};
use crate::engine;
use crate::engine::results::{format_f64, glob_match};
use crate::error::CliError;
use crate::plot;

/// Most result rows a run may ask for (stop time / output interval): a guard against a typo like
/// `--output-interval 1e-12` filling the memory.
pub const MAX_ROWS: f64 = 1e7;

/// Set by the Ctrl-C handler; the progress callback of `t2t run` reads it and stops the solver.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Runs one command.
pub fn dispatch(cmd: Command) -> Result<(), CliError> {
    match cmd {
        Command::Run(a) => run(&a, &INTERRUPTED),
        Command::Check(a) => check(&a),
        Command::Graph(a) => graph(&a),
        Command::List => list(),
        Command::Info(a) => info(&a),
        Command::Props(a) => props(&a),
        Command::Atmos(a) => atmos(&a),
    }
}

/// Writes to stdout; a closed pipe (`t2t graph m.ron | head`) ends the process quietly.
pub fn print(s: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(s.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(CliError::Other(format!("cannot write to stdout: {e}"))),
    }
}

fn warn(msg: &str) {
    eprintln!("warning: {msg}");
}

fn load_and_compile(m: &ModelArgs) -> Result<engine::Compiled, CliError> {
    let model = engine::load(&m.model).map_err(|f| CliError::Model(f.diagnostics))?;
    // `..Default::default()`: options the facade may add later keep their defaults.
    #[allow(clippy::needless_update)]
    let opts = engine::CompileOptions {
        set: m.set.clone(),
        free: m.free.clone(),
        ..Default::default()
    };
    engine::compile_owned(model, &opts).map_err(|f| CliError::Model(f.diagnostics))
}

/// `t2t check`.
pub fn check(a: &CheckArgs) -> Result<(), CliError> {
    let c = load_and_compile(&a.model)?;
    let s = c.summary();
    let mut out = String::new();
    let _ = writeln!(out, "{}: ok", a.model.model.display());
    let _ = writeln!(out, "  components        {}", s.components);
    let _ = writeln!(out, "  equations         {}", s.equations);
    let _ = writeln!(out, "  unknowns          {}", s.unknowns);
    let _ = writeln!(out, "  states            {}", s.states);
    let _ = writeln!(out, "  algebraic blocks  {}", s.algebraic_blocks);
    let _ = writeln!(out, "  events            {}", s.events);
    let _ = writeln!(
        out,
        "  eliminated        {} of {} flat equations (aliases and constants)",
        s.eliminated, s.flat_equations
    );
    if a.structure {
        out.push('\n');
        out.push_str(&c.structure_report());
        if !out.ends_with('\n') {
            out.push('\n');
        }
    }
    print(&out)
}

/// `t2t graph`.
pub fn graph(a: &GraphArgs) -> Result<(), CliError> {
    let c = load_and_compile(&a.model)?;
    let mut dot = c.graph_dot();
    if !dot.ends_with('\n') {
        dot.push('\n');
    }
    print(&dot)
}

/// Shows simulated time on a terminal for runs longer than a second.
struct Progress {
    start: Instant,
    stop_time: f64,
    enabled: bool,
    bar: Option<ProgressBar>,
    last: Instant,
    t_last: Option<f64>,
}

impl Progress {
    fn new(stop_time: f64) -> Self {
        let now = Instant::now();
        Self {
            start: now,
            stop_time,
            enabled: std::io::stdout().is_terminal() && std::io::stderr().is_terminal(),
            bar: None,
            last: now,
            t_last: None,
        }
    }

    fn update(&mut self, t: f64) {
        self.t_last = Some(t);
        if !self.enabled {
            return;
        }
        let now = Instant::now();
        if self.bar.is_none() {
            if now.duration_since(self.start) < Duration::from_secs(1) {
                return;
            }
            let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::stderr());
            if let Ok(style) = ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} t = {msg} s (eta {eta})",
            ) {
                bar.set_style(style);
            }
            self.bar = Some(bar);
        } else if now.duration_since(self.last) < Duration::from_millis(50) {
            return;
        }
        self.last = now;
        if let Some(bar) = &self.bar {
            let frac = (t / self.stop_time).clamp(0.0, 1.0);
            bar.set_position((frac * 1000.0) as u64);
            bar.set_message(format!("{t:.6} / {}", self.stop_time));
        }
    }

    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

/// A wall time for people: `850 us`, `12.3 ms`, `4.56 s`.
fn duration(s: f64) -> String {
    if !s.is_finite() || s < 0.0 {
        "-".into()
    } else if s < 1e-3 {
        format!("{:.0} us", s * 1e6)
    } else if s < 1.0 {
        format!("{:.1} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}

fn model_stem(model: &Path) -> String {
    model
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "model".into())
}

/// `t2t run`.
pub fn run(a: &RunArgs, interrupt: &AtomicBool) -> Result<(), CliError> {
    let model_path = &a.model.model;
    let c = load_and_compile(&a.model)?;
    // Flags override the model's experiment, which overrides the facade's defaults.
    let exp = c.experiment();
    let d = engine::SimOptions::default();
    let stop_time = a.stop_time.or(exp.stop_time).unwrap_or(d.stop_time);
    let rtol = a.rtol.or(exp.rtol).unwrap_or(d.rtol);
    let atol = a.atol.or(exp.atol).unwrap_or(d.atol);
    let output_interval = a.output_interval.or(exp.output_interval);
    if let Some(dt) = output_interval {
        let rows = stop_time / dt;
        if rows > MAX_ROWS {
            let msg = format!(
                "an output interval of {} s up to {} s gives {rows:.3e} result rows; at most {MAX_ROWS:e} are allowed (raise --output-interval)",
                format_f64(dt),
                format_f64(stop_time)
            );
            return Err(if a.output_interval.is_some() || a.stop_time.is_some() {
                CliError::Usage(msg)
            } else {
                CliError::Other(msg)
            });
        }
    }

    // Record what is written plus what is plotted.
    let mut record = a.vars.clone();
    if !record.is_empty() {
        for p in a.plot.iter().flatten() {
            if !record.contains(p) {
                record.push(p.clone());
            }
        }
    }

    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(model_stem(model_path)));
    std::fs::create_dir_all(&dir).map_err(|e| CliError::io("create directory", &dir, e))?;

    // `..d`: options the facade may add later keep their defaults.
    #[allow(clippy::needless_update)]
    let opts = engine::SimOptions {
        stop_time,
        rtol,
        atol,
        output_interval,
        vars: record,
        max_step: a.max_step.or(exp.max_step),
        ..d
    };
    let mut progress = Progress::new(stop_time);
    let outcome = engine::simulate(&c, &opts, &mut |t| {
        progress.update(t);
        !interrupt.load(Ordering::Relaxed)
    });
    progress.finish();
    let interrupted = outcome.interrupted || interrupt.load(Ordering::Relaxed);
    let all = outcome.results;
    let t_last = all.time.last().copied().or(progress.t_last);

    for p in &a.vars {
        if !all.names.iter().any(|n| glob_match(p, n)) {
            warn(&format!("--vars {p}: matches no variable of the model"));
        }
    }
    let selected;
    let results = if a.vars.is_empty() {
        &all
    } else {
        selected = all.select(&a.vars);
        &selected
    };

    let file = dir.join(match a.format {
        Format::Csv => "results.csv",
        Format::Mat => "results.mat",
    });
    match a.format {
        Format::Csv => results.write_csv(&file),
        Format::Mat => results.write_mat4(&file),
    }
    .map_err(|e| CliError::io("write", &file, e))?;
    let mut written = vec![file.clone()];

    let mut plot_errors = Vec::new();
    let title = model_stem(model_path);
    for (i, group) in a.plot.iter().enumerate() {
        let stem = plot::file_stem(group, i, a.plot.len());
        if group.len() > 1 {
            for p in group {
                if !all.names.iter().any(|n| glob_match(p, n)) {
                    warn(&format!("--plot {p}: matches no recorded variable"));
                }
            }
        }
        match plot::plot_group(&all, group, &dir, &stem, &title) {
            Ok(files) => written.extend(files),
            Err(e) => plot_errors.push(e),
        }
    }

    let s = c.summary();
    let st = &outcome.stats;
    let mut out = String::new();
    let _ = writeln!(out, "{}", model_path.display());
    let _ = writeln!(
        out,
        "  system     {} unknowns, {} states, {} equations, {} algebraic blocks, {} event indicators",
        s.unknowns, s.states, s.equations, s.algebraic_blocks, s.events
    );
    let reached = t_last.map_or_else(|| "-".to_string(), format_f64);
    let _ = writeln!(
        out,
        "  simulated  t = {reached} of {} s: {} steps, {} residual evals, {} Jacobians, {} events",
        format_f64(stop_time),
        st.steps,
        st.res_evals,
        st.jac_evals,
        st.events
    );
    let _ = writeln!(
        out,
        "  wall time  {} compile, {} simulate",
        duration(c.compile_s),
        duration(st.wall_s)
    );
    let _ = writeln!(
        out,
        "  results    {} ({} rows x {} variable{})",
        file.display(),
        results.len(),
        results.names.len(),
        if results.names.len() == 1 { "" } else { "s" }
    );
    if written.len() > 1 {
        let plots: Vec<String> = written[1..]
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        let _ = writeln!(out, "  plots      {}", plots.join(", "));
    }
    print(&out)?;

    if interrupted {
        for e in &plot_errors {
            warn(e);
        }
        return Err(CliError::Interrupted { t_last, written });
    }
    if let Some(message) = outcome.error {
        for e in &plot_errors {
            warn(e);
        }
        return Err(CliError::Solver {
            message,
            t_last,
            written,
        });
    }
    if !plot_errors.is_empty() {
        return Err(CliError::Other(plot_errors.join("\nerror: ")));
    }
    Ok(())
}

/// `t2t list`.
pub fn list() -> Result<(), CliError> {
    let reg = engine::registry();
    let mut by_cat: BTreeMap<String, Vec<(String, String)>> = BTreeMap::new();
    for c in reg.iter() {
        let d = c.decl();
        let cat = if d.category.is_empty() {
            "other".to_string()
        } else {
            d.category.clone()
        };
        by_cat
            .entry(cat)
            .or_default()
            .push((d.name.clone(), d.summary().to_string()));
    }
    let width = by_cat
        .values()
        .flatten()
        .map(|(n, _)| n.len())
        .max()
        .unwrap_or(0);
    let mut out = String::new();
    if by_cat.is_empty() {
        out.push_str("no component types are registered\n");
    }
    for (cat, items) in &by_cat {
        if !out.is_empty() {
            out.push('\n');
        }
        let _ = writeln!(out, "{cat}:");
        for (name, summary) in items {
            let _ = writeln!(out, "  {name:width$}  {summary}");
        }
    }
    print(&out)
}

fn table(out: &mut String, rows: &[Vec<String>]) {
    let ncol = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..ncol)
        .map(|j| {
            rows.iter()
                .map(|r| r.get(j).map_or(0, |c| c.chars().count()))
                .max()
                .unwrap_or(0)
        })
        .collect();
    for r in rows {
        let mut line = String::from(" ");
        for (j, c) in r.iter().enumerate() {
            line.push(' ');
            line.push_str(c);
            if j + 1 < r.len() {
                let pad = widths[j] - c.chars().count();
                line.extend(std::iter::repeat_n(' ', pad + 1));
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
}

/// The text `t2t info` prints for a declaration.
pub fn info_text(d: &t2t_domain::ComponentDecl) -> String {
    use t2t_domain::{MediumSpec, ParamDefault};
    let mut out = String::new();
    let cat = if d.category.is_empty() {
        String::new()
    } else {
        format!(" ({})", d.category)
    };
    let _ = writeln!(out, "{}{cat}", d.name);
    for l in d.doc.trim().lines() {
        let l = l.trim_end();
        if l.is_empty() {
            out.push('\n');
        } else {
            let _ = writeln!(out, "  {l}");
        }
    }
    if !d.ports.is_empty() {
        out.push_str("\nports:\n");
        let rows: Vec<Vec<String>> = d
            .ports
            .iter()
            .map(|p| {
                let medium = match &p.medium {
                    MediumSpec::None => String::new(),
                    MediumSpec::Fixed(m) => format!("medium {m}"),
                    MediumSpec::Param(m) => format!("medium from parameter `{m}`"),
                };
                vec![p.name.clone(), p.domain.to_string(), medium, p.doc.clone()]
            })
            .collect();
        table(&mut out, &rows);
    }
    if !d.params.is_empty() {
        out.push_str("\nparameters:\n");
        let mut rows = vec![vec![
            "name".to_string(),
            "unit".into(),
            "default".into(),
            "range".into(),
            "meaning".into(),
        ]];
        for p in &d.params {
            let default = match &p.default {
                ParamDefault::Required => "required".to_string(),
                ParamDefault::Number(v) => format_f64(*v),
                ParamDefault::Text(t) => format!("\"{t}\""),
                ParamDefault::List(v) => format!("{v:?}"),
                ParamDefault::Matrix(m) => {
                    format!("{}x{} matrix", m.len(), m.first().map_or(0, Vec::len))
                }
            };
            let range = match (p.min, p.max) {
                (None, None) => "-".to_string(),
                (Some(a), None) if a == f64::MIN_POSITIVE => "> 0".into(),
                (Some(a), None) => format!(">= {}", format_f64(a)),
                (None, Some(b)) => format!("<= {}", format_f64(b)),
                (Some(a), Some(b)) => format!("[{}, {}]", format_f64(a), format_f64(b)),
            };
            let unit = if p.unit.is_empty() {
                "-".into()
            } else {
                p.unit.clone()
            };
            rows.push(vec![p.name.clone(), unit, default, range, p.doc.clone()]);
        }
        table(&mut out, &rows);
    }
    if !d.variables.is_empty() {
        out.push_str("\nvariables:\n");
        let rows: Vec<Vec<String>> = d
            .variables
            .iter()
            .map(|v| {
                let unit = if v.unit.is_empty() {
                    "-".into()
                } else {
                    v.unit.clone()
                };
                vec![v.name.clone(), unit, v.doc.clone()]
            })
            .collect();
        table(&mut out, &rows);
    }
    if !d.equations.is_empty() {
        out.push_str("\nequations:\n");
        for e in &d.equations {
            let _ = writeln!(out, "  {e}");
        }
    }
    out
}

/// `t2t info`.
pub fn info(a: &InfoArgs) -> Result<(), CliError> {
    let reg = engine::registry();
    match reg.get(&a.type_name) {
        Some(c) => print(&info_text(c.decl())),
        None => {
            let mut msg = format!("unknown component type `{}`", a.type_name);
            match reg.suggest(&a.type_name).or_else(|| {
                // Case-insensitive exact match, e.g. `resistor`.
                reg.names().find(|n| n.eq_ignore_ascii_case(&a.type_name))
            }) {
                Some(s) => {
                    let _ = write!(msg, "\n  = help: did you mean `{s}`?");
                }
                None => msg.push_str("\n  = help: `t2t list` shows all component types"),
            }
            Err(CliError::Other(msg))
        }
    }
}

fn key_values(kv: &[(&str, f64)]) -> String {
    let mut out = String::new();
    for (k, v) in kv {
        let _ = writeln!(out, "{k}={}", format_f64(*v));
    }
    out
}

/// `t2t props`.
pub fn props(a: &PropsArgs) -> Result<(), CliError> {
    let (t, p, far) = props_state(&a.state).map_err(CliError::Usage)?;
    let kv = t2t_media::props_report(&a.medium, t, p, far)
        .map_err(|e| CliError::Other(e.to_string()))?;
    print(&key_values(&kv))
}

/// `t2t atmos`.
pub fn atmos(a: &AtmosArgs) -> Result<(), CliError> {
    let kv = t2t_media::atmos_report(a.altitude, a.geometric, a.mach, a.delta_t)
        .map_err(|e| CliError::Other(e.to_string()))?;
    print(&key_values(&kv))
}

#[cfg(test)]
mod tests {
    use super::*;
    use t2t_domain::{ComponentDecl, Domain, ParamDecl, PortDecl};

    #[test]
    fn info_shows_everything() {
        let d = ComponentDecl::new("Resistor", "electrical", "Ideal resistor.\nOhm's law.")
            .port(PortDecl::new("p", Domain::Electrical, "positive pin"))
            .param(ParamDecl::real("R", "Ohm", 1.0, "resistance").positive())
            .param(ParamDecl::required("T0", "K", "reference").range(Some(0.0), Some(1e3)))
            .var("v", "V", "voltage drop")
            .equations(&["v = R*i"]);
        let s = info_text(&d);
        for want in [
            "Resistor (electrical)",
            "Ohm's law.",
            "positive pin",
            "Ohm",
            "> 0",
            "required",
            "[0, 1000]",
            "voltage drop",
            "v = R*i",
        ] {
            assert!(s.contains(want), "missing {want:?} in\n{s}");
        }
    }

    #[test]
    fn props_and_atmos_print_key_values() {
        assert!(key_values(&[("T", 300.0), ("p", 1e5)]).starts_with("T=300\np=100000\n"));
    }

    #[test]
    fn durations() {
        assert_eq!(duration(0.000_85), "850 us");
        assert_eq!(duration(0.0123), "12.3 ms");
        assert_eq!(duration(4.561), "4.56 s");
        assert_eq!(duration(f64::NAN), "-");
    }

    #[test]
    fn stems() {
        assert_eq!(model_stem(Path::new("models/rc.ron")), "rc");
        assert_eq!(model_stem(Path::new("")), "model");
    }
}
