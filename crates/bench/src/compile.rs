//! `t2t-bench compile`: compile time and peak memory of large generated models.
//!
//! Models (N = number of thermal nodes or plenum-orifice pairs):
//! - `thermal_chain`: a `FixedTemperature` boundary, then N x (`ThermalConductor` -> `ThermalMass`).
//! - `thermal_grid`: N `ThermalMass` nodes on a 2-D grid (`ceil(sqrt N)` columns, the last row
//!   partial), a `ThermalConductor` between every pair of horizontal and vertical neighbours,
//!   node (0, 0) tied to a `FixedTemperature` boundary through one more conductor.
//! - `gas_chain`: `GasBoundaryPT` -> N x (`GasOrifice` -> `GasPlenum`) -> `GasOrifice` ->
//!   `GasBoundaryPT` (adiabatic plenums, heat ports unconnected).
//!
//! Every model and size runs in a fresh child process (the bench binary re-invoked with the
//! hidden `--child` option) so that the peak resident memory (`VmHWM`) is per model. The child
//! goes through the real front end as the command line does: generate the RON text,
//! [`t2t::load_string`] (the model keeps the text as its source), [`t2t::compile_owned`] (the
//! netlist is freed once the flat model is built). `t2t::compile_owned` reports its wall time and `CompiledModel::stats.timings` the alias, structure
//! and codegen stages; instantiation (netlist to flat model) is the rest of the compile time.
//! `load_compile_s` (netlist text to compiled model: `load` plus the compile) is what the
//! targets and the SUMMARY line judge; `total_s` adds the bench's own generation of the RON
//! text. `cpu_s` is the CPU time of all threads of the child over the whole run; `minflt` its
//! minor page faults from the netlist text on (each a first touch of a 4 KiB page).
//! With `--split` the child calls [`t2t_compile::instantiate`] and [`t2t_compile::compile_flat`]
//! itself and times instantiation directly (same work, no facade).

use std::fmt::Write as _;
use std::io::Read as _;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Options of the `compile` subcommand.
#[derive(clap::Args, Debug)]
pub struct CompileArgs {
    /// Model sizes N (comma separated).
    #[arg(long, value_delimiter = ',', default_values_t = [1_000usize, 10_000, 100_000])]
    pub sizes: Vec<usize>,
    /// Models to run (comma separated): thermal_chain, thermal_grid, gas_chain.
    #[arg(long, value_delimiter = ',', default_values_t = MODELS.iter().map(|s| s.to_string()))]
    pub models: Vec<String>,
    /// Time-out of one child run in seconds (the run is killed and reported as timed out).
    #[arg(long, default_value_t = 900)]
    pub timeout: u64,
    /// Time instantiation directly (t2t_compile::instantiate + compile_flat) instead of through
    /// t2t::compile.
    #[arg(long)]
    pub split: bool,
    /// Run one model in this process and print its RESULT line (used by the parent run, and for
    /// profiling one size under valgrind).
    #[arg(long, hide = true)]
    pub child: Option<String>,
    /// Size of the `--child` run.
    #[arg(long, hide = true, default_value_t = 1000)]
    pub n: usize,
}

/// Names of the generated models.
pub const MODELS: [&str; 3] = ["thermal_chain", "thermal_grid", "gas_chain"];

/// Targets of the benchmark (issue 2 and issue 4).
const TARGET_TOTAL_S: f64 = 5.0;
const TARGET_PEAK_MIB: f64 = 2048.0;
const TARGET_RATIO: f64 = 15.0;

/// Runs the benchmark: every model and size in a child process, then a summary per model.
///
/// # Errors
/// An unknown model name, or a child that could not be started.
pub fn run(args: &CompileArgs) -> Result<(), String> {
    if let Some(model) = &args.child {
        return child(model, args.n, args.split);
    }
    for m in &args.models {
        if !MODELS.contains(&m.as_str()) {
            return Err(format!(
                "unknown model `{m}` (known: {})",
                MODELS.join(", ")
            ));
        }
    }
    let exe = std::env::current_exe().map_err(|e| format!("current_exe: {e}"))?;
    let mut summaries = Vec::new();
    for m in &args.models {
        let mut runs: Vec<(usize, Option<Measured>)> = Vec::new();
        for &n in &args.sizes {
            let mut cmd = Command::new(&exe);
            cmd.args(["compile", "--child", m, "--n", &n.to_string()]);
            if args.split {
                cmd.arg("--split");
            }
            let out = run_child(cmd, Duration::from_secs(args.timeout))?;
            match out {
                ChildOutcome::Done(text) => {
                    let line = text
                        .lines()
                        .find(|l| l.starts_with("RESULT "))
                        .map(str::to_string);
                    match line {
                        Some(l) => {
                            println!("{l}");
                            runs.push((n, Measured::parse(&l)));
                        }
                        None => {
                            println!(
                                "RESULT bench=compile model={m} n={n} status=failed output={:?}",
                                text.trim()
                            );
                            runs.push((n, None));
                        }
                    }
                }
                ChildOutcome::TimedOut => {
                    println!(
                        "RESULT bench=compile model={m} n={n} status=timeout timeout_s={}",
                        args.timeout
                    );
                    runs.push((n, None));
                }
            }
        }
        summaries.push(summary(m, &runs));
    }
    for s in summaries {
        println!("{s}");
    }
    Ok(())
}

/// Numbers of one child run, read back from its RESULT line.
struct Measured {
    /// Netlist text to compiled model (`load_compile_s`): what the targets are about. The
    /// bench's own generation of the RON text is not part of compiling it.
    total_s: f64,
    cpu_s: f64,
    peak_mib: f64,
}

impl Measured {
    fn parse(line: &str) -> Option<Self> {
        let field = |key: &str| {
            line.split_whitespace()
                .find_map(|kv| kv.strip_prefix(key)?.strip_prefix('=')?.parse::<f64>().ok())
        };
        Some(Self {
            total_s: field("load_compile_s").or_else(|| field("total_s"))?,
            cpu_s: field("cpu_s").unwrap_or(f64::NAN),
            peak_mib: field("peak_mib")?,
        })
    }
}

/// The SUMMARY line of one model: largest-size time, peak memory and t(1e5)/t(1e4) against the
/// targets.
fn summary(model: &str, runs: &[(usize, Option<Measured>)]) -> String {
    let get = |n: usize| runs.iter().find(|r| r.0 == n).and_then(|r| r.1.as_ref());
    let mut s = format!("SUMMARY bench=compile model={model}");
    let (t4, t5) = (get(10_000), get(100_000));
    match (t4, t5) {
        (Some(a), Some(b)) => {
            let ratio = b.total_s / a.total_s;
            let _ = write!(
                s,
                " t1e4_s={:.3} t1e5_s={:.3} ratio_1e5_1e4={ratio:.2} cpu_ratio_1e5_1e4={:.2} \
                 peak_mib_1e5={:.0}",
                a.total_s,
                b.total_s,
                b.cpu_s / a.cpu_s,
                b.peak_mib
            );
            let ok =
                b.total_s < TARGET_TOTAL_S && b.peak_mib < TARGET_PEAK_MIB && ratio <= TARGET_RATIO;
            let _ = write!(
                s,
                " targets(t1e5<{TARGET_TOTAL_S}s,peak<{TARGET_PEAK_MIB:.0}MiB,ratio<={TARGET_RATIO})={}",
                if ok { "met" } else { "MISSED" }
            );
        }
        _ => {
            // Fall back to the two largest sizes that finished.
            let done: Vec<(usize, &Measured)> = runs
                .iter()
                .filter_map(|(n, m)| m.as_ref().map(|m| (*n, m)))
                .collect();
            if let [.., (n1, a), (n2, b)] = done.as_slice() {
                let _ = write!(
                    s,
                    " ratio_{n2}_{n1}={:.2} (1e4 or 1e5 missing)",
                    b.total_s / a.total_s
                );
            } else {
                s.push_str(" (not enough finished sizes for a ratio)");
            }
        }
    }
    s
}

enum ChildOutcome {
    Done(String),
    TimedOut,
}

/// Runs a child to completion or time-out, returning its stdout (stderr is appended on failure).
fn run_child(mut cmd: Command, timeout: Duration) -> Result<ChildOutcome, String> {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("spawn child: {e}"))?;
    // Drain the pipes on threads so a chatty child never blocks.
    let mut so = child.stdout.take().ok_or("no child stdout")?;
    let mut se = child.stderr.take().ok_or("no child stderr")?;
    let ho = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = so.read_to_string(&mut s);
        s
    });
    let he = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = se.read_to_string(&mut s);
        s
    });
    let t0 = Instant::now();
    loop {
        match child.try_wait().map_err(|e| format!("wait child: {e}"))? {
            Some(status) => {
                let mut out = ho.join().unwrap_or_default();
                let err = he.join().unwrap_or_default();
                if !status.success() {
                    out.push_str(&format!("\nexit status {status}\n{err}"));
                }
                return Ok(ChildOutcome::Done(out));
            }
            None if t0.elapsed() > timeout => {
                let _ = child.kill();
                let _ = child.wait();
                return Ok(ChildOutcome::TimedOut);
            }
            None => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

/// Generates the RON text of a model with `n` nodes.
///
/// # Errors
/// An unknown model name.
pub fn generate(model: &str, n: usize) -> Result<String, String> {
    let mut s = String::with_capacity(n * 160 + 256);
    let _ = writeln!(
        s,
        "Model(\n    doc: \"{model} with {n} nodes (t2t-bench)\","
    );
    s.push_str("    components: {\n");
    let mut conns: Vec<String> = Vec::new();
    match model {
        "thermal_chain" => {
            s.push_str("        \"B\": (type: \"FixedTemperature\", params: { \"T\": 300.0 }),\n");
            for i in 0..n {
                mass(&mut s, &format!("M{i}"), i);
                let _ = writeln!(
                    s,
                    "        \"K{i}\": (type: \"ThermalConductor\", params: {{ \"G\": {:.1} }}),",
                    10.0 + (i % 5) as f64
                );
                let left = if i == 0 {
                    "B.port".to_string()
                } else {
                    format!("M{}.port", i - 1)
                };
                conns.push(format!("[\"{left}\", \"K{i}.a\"]"));
                conns.push(format!("[\"K{i}.b\", \"M{i}.port\"]"));
            }
        }
        "thermal_grid" => {
            let cols = (n as f64).sqrt().ceil().max(1.0) as usize;
            s.push_str("        \"B\": (type: \"FixedTemperature\", params: { \"T\": 300.0 }),\n");
            s.push_str("        \"KB\": (type: \"ThermalConductor\", params: { \"G\": 10.0 }),\n");
            conns.push("[\"B.port\", \"KB.a\"]".into());
            conns.push("[\"KB.b\", \"M0.port\"]".into());
            let mut k = 0usize;
            let mut link = |s: &mut String, conns: &mut Vec<String>, a: usize, b: usize| {
                let _ = writeln!(
                    s,
                    "        \"K{k}\": (type: \"ThermalConductor\", params: {{ \"G\": {:.1} }}),",
                    10.0 + (k % 5) as f64
                );
                conns.push(format!("[\"M{a}.port\", \"K{k}.a\"]"));
                conns.push(format!("[\"K{k}.b\", \"M{b}.port\"]"));
                k += 1;
            };
            for i in 0..n {
                mass(&mut s, &format!("M{i}"), i);
                let c = i % cols;
                if c + 1 < cols && i + 1 < n {
                    link(&mut s, &mut conns, i, i + 1);
                }
                if i + cols < n {
                    link(&mut s, &mut conns, i, i + cols);
                }
            }
        }
        "gas_chain" => {
            s.push_str(
                "        \"src\": (type: \"GasBoundaryPT\", params: { \"p\": 2e5, \"T\": 300.0 }),\n",
            );
            s.push_str(
                "        \"sink\": (type: \"GasBoundaryPT\", params: { \"p\": 1e5, \"T\": 300.0 }),\n",
            );
            for i in 0..=n {
                let _ = writeln!(
                    s,
                    "        \"O{i}\": (type: \"GasOrifice\", params: {{ \"A\": 1e-4, \"Cd\": 0.8 }}),"
                );
                let left = if i == 0 {
                    "src.port".to_string()
                } else {
                    format!("P{}.outlet", i - 1)
                };
                conns.push(format!("[\"{left}\", \"O{i}.a\"]"));
                if i < n {
                    let p = 2e5 - 1e5 * (i as f64 + 0.5) / (n as f64 + 1.0);
                    let _ = writeln!(
                        s,
                        "        \"P{i}\": (type: \"GasPlenum\", params: {{ \"V\": 0.01, \"p_start\": {p:.1}, \"T_start\": 300.0 }}, start: {{ \"p\": {p:.1}, \"T\": 300.0 }}, fixed: [\"p\", \"T\"]),"
                    );
                    conns.push(format!("[\"O{i}.b\", \"P{i}.inlet\"]"));
                } else {
                    conns.push(format!("[\"O{i}.b\", \"sink.port\"]"));
                }
            }
        }
        _ => return Err(format!("unknown model `{model}`")),
    }
    s.push_str("    },\n    connections: [\n");
    for c in &conns {
        let _ = writeln!(s, "        {c},");
    }
    s.push_str("    ],\n)\n");
    Ok(s)
}

/// One `ThermalMass` with a fixed start temperature.
fn mass(s: &mut String, name: &str, i: usize) {
    let _ = writeln!(
        s,
        "        \"{name}\": (type: \"ThermalMass\", params: {{ \"C\": {:.1} }}, start: {{ \"T\": {:.1} }}, fixed: [\"T\"]),",
        1000.0 + (i % 7) as f64 * 100.0,
        350.0 + (i % 11) as f64
    );
}

/// Peak resident set size of this process in MiB (`VmHWM` of /proc/self/status).
pub(crate) fn peak_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// CPU time of this process in seconds, all threads (user + system time from /proc/self/stat,
/// in USER_HZ = 100 ticks per second as the Linux ABI fixes it). Unlike wall time it does not grow
/// when other processes share the cores; unlike the main thread's schedstat it also counts the
/// compiler's worker threads.
pub(crate) fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // Fields after the parenthesized command name; utime and stime are fields 14 and 15.
            let rest = &s[s.rfind(')')? + 1..];
            let mut f = rest.split_whitespace().skip(11);
            let utime = f.next()?.parse::<f64>().ok()?;
            let stime = f.next()?.parse::<f64>().ok()?;
            Some((utime + stime) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

/// Minor page faults of this process so far (field 10 of `/proc/self/stat`): on the VMs these
/// benchmarks run on, first-touch faults are a large part of a large compile's time.
pub(crate) fn minor_faults() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 1..];
    rest.split_whitespace().nth(7)?.parse().ok()
}

/// One model and size in this process: prints its RESULT line.
fn child(model: &str, n: usize, split: bool) -> Result<(), String> {
    let t_all = Instant::now();
    let cpu0 = cpu_s();
    let t = Instant::now();
    let text = generate(model, n)?;
    let ron_mib = text.len() as f64 / (1024.0 * 1024.0);
    let generate_s = t.elapsed().as_secs_f64();
    // From the netlist text in memory on, like `load_compile_s`.
    let faults0 = minor_faults();
    let t = Instant::now();
    // As a command-line run: the model owns its text, and the netlist is freed once the flat
    // model is built (`t2t::compile_owned`).
    let loaded = t2t::load_string(&format!("{model}_{n}.ron"), text).map_err(|f| f.to_string())?;
    let load_s = t.elapsed().as_secs_f64();
    let (stats, compile_s, instantiate_s) = if split {
        let t = Instant::now();
        let (flat, diags, _index, _info) =
            t2t_compile::instantiate(loaded.netlist(), t2t::registry(), &[]);
        drop(loaded);
        let instantiate_s = t.elapsed().as_secs_f64();
        let flat = flat.ok_or_else(|| {
            diags
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("\n")
        })?;
        let compiled = t2t_compile::compile_flat(flat).map_err(|e| {
            e.iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("\n")
        })?;
        let compile_s = t.elapsed().as_secs_f64();
        let stats = compiled.stats.clone();
        // Leave the drop out of the measurement, as in the facade run.
        std::mem::forget(compiled);
        (stats, compile_s, instantiate_s)
    } else {
        let compiled = t2t::compile_owned(loaded, &t2t::CompileOptions::default())
            .map_err(|f| f.to_string())?;
        let stats = compiled.model().stats.clone();
        let stages: f64 = stats.timings.iter().map(|(_, s)| s).sum();
        let compile_s = compiled.compile_s;
        std::mem::forget(compiled);
        (stats, compile_s, (compile_s - stages).max(0.0))
    };
    let total_s = t_all.elapsed().as_secs_f64();
    let cpu_total_s = cpu_s() - cpu0;
    let mut line = format!(
        "RESULT bench=compile model={model} n={n} equations={} unknowns={} states={} \
         total_s={total_s:.3} load_compile_s={:.3} generate_s={generate_s:.3} load_s={load_s:.3} \
         instantiate_s={instantiate_s:.3}",
        stats.equations,
        stats.unknowns,
        stats.states,
        load_s + compile_s
    );
    for (stage, s) in &stats.timings {
        let _ = write!(line, " {stage}_s={s:.3}");
    }
    for (stage, k) in &stats.arena_nodes {
        let _ = write!(line, " nodes_{stage}={k}");
    }
    let faults = match (faults0, minor_faults()) {
        (Some(a), Some(b)) => (b - a).to_string(),
        _ => "NaN".into(),
    };
    let _ = write!(
        line,
        " compile_s={compile_s:.3} cpu_s={cpu_total_s:.3} minflt={faults} peak_mib={:.0} ron_mib={:.1} components={} flat_equations={} \
         solver_unknowns={} jacobian_nnz={}",
        peak_mib(),
        ron_mib,
        stats.components,
        stats.flat_equations,
        stats.solver_unknowns,
        stats.jacobian_nnz
    );
    println!("{line}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every generated model loads and compiles with the expected number of states.
    #[test]
    fn generated_models_compile() {
        for (model, states) in [("thermal_chain", 7), ("thermal_grid", 7), ("gas_chain", 21)] {
            let text = generate(model, 7).unwrap();
            let m = t2t::load_str("bench.ron", &text).unwrap_or_else(|f| panic!("{model}: {f}"));
            let c = t2t::compile(&m, &t2t::CompileOptions::default())
                .unwrap_or_else(|f| panic!("{model}: {f}"));
            assert_eq!(c.model().stats.states, states, "{model}");
        }
    }

    #[test]
    fn result_line_parses() {
        let m =
            Measured::parse("RESULT bench=compile n=3 total_s=1.5 cpu_s=1.25 peak_mib=20").unwrap();
        assert_eq!((m.total_s, m.cpu_s, m.peak_mib), (1.5, 1.25, 20.0));
        let m = Measured::parse(
            "RESULT bench=compile n=3 total_s=1.5 load_compile_s=1.25 cpu_s=1 peak_mib=20",
        )
        .unwrap();
        assert_eq!(m.total_s, 1.25, "the targets judge load + compile");
    }
}
