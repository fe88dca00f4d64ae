//! `t2t-bench library`: the thermo-fluid library network benchmark (issue 7).
//!
//! Loads, compiles and simulates `models/bench/pao_fuel_network.ron` (a PAO avionics loop, a
//! JP8 fuel heat sink with burn-off and hot return, and oil coolers: ten 3-node
//! `HeatExchangerLiquidLiquid` instances) for 2 h of simulated time, several times, and prints
//! the median timings as one `RESULT bench=library ...` line (see `docs/performance.md`).

use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of the `library` subcommand.
#[derive(clap::Args, Debug)]
pub struct LibraryArgs {
    /// Model file (default: models/bench/pao_fuel_network.ron of the workspace).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Repetitions (the median of compile, solve and total time is reported).
    #[arg(long, default_value_t = 7)]
    pub reps: usize,
    /// Simulated time in s (default: the model's experiment, 7200 s).
    #[arg(long)]
    pub stop_time: Option<f64>,
    /// Relative tolerance (default: the model's experiment, 1e-6).
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance (default: the model's experiment, 1e-6).
    #[arg(long)]
    pub atol: Option<f64>,
    /// Wall-time target of one load + compile + simulate, in s.
    #[arg(long, default_value_t = 0.2)]
    pub target_s: f64,
}

/// Default model path (relative to this crate's manifest, so it works from any directory).
fn default_model() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/bench/pao_fuel_network.ron")
}

/// One timed load + compile + simulate.
struct Rep {
    compile_s: f64,
    solve_s: f64,
    total_s: f64,
    stats: t2t::SimStats,
    summary: t2t::Summary,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn once(path: &Path, args: &LibraryArgs) -> Result<Rep, String> {
    let t0 = Instant::now();
    let model = t2t::load(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let compiled = t2t::compile(&model, &t2t::CompileOptions::default())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let compile_s = t0.elapsed().as_secs_f64();
    let mut opts = t2t::SimOptions::from_experiment(&compiled.experiment());
    if let Some(t) = args.stop_time {
        opts.stop_time = t;
    }
    if let Some(r) = args.rtol {
        opts.rtol = r;
    }
    if let Some(a) = args.atol {
        opts.atol = a;
    }
    let t1 = Instant::now();
    let out = t2t::simulate(&compiled, &opts, &mut |_t| true);
    let solve_s = t1.elapsed().as_secs_f64();
    let total_s = t0.elapsed().as_secs_f64();
    if let Some(e) = out.error {
        return Err(format!("simulation failed: {e}"));
    }
    if out.interrupted {
        return Err("simulation interrupted".into());
    }
    let t_end = out.results.time.last().copied().unwrap_or(f64::NAN);
    if (t_end - opts.stop_time).abs() > 1e-9 * opts.stop_time {
        return Err(format!(
            "simulation ended at t = {t_end}, not {}",
            opts.stop_time
        ));
    }
    Ok(Rep {
        compile_s,
        solve_s,
        total_s,
        stats: out.stats,
        summary: compiled.summary(),
    })
}

/// Runs the benchmark and prints per-repetition lines and the median `RESULT` line.
pub fn run(args: &LibraryArgs) -> Result<(), String> {
    let path = args.model.clone().unwrap_or_else(default_model);
    let name = path
        .file_stem()
        .map_or_else(|| "model".into(), |s| s.to_string_lossy().into_owned());
    let model = t2t::load(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let n_hx = model
        .netlist()
        .root_file()
        .components
        .iter()
        .filter(|c| {
            matches!(&c.kind, Some(t2t_netlist::ComponentKind::Type(t))
                if t.value.starts_with("HeatExchanger"))
        })
        .count();
    let reps = args.reps.max(1);
    let mut runs = Vec::with_capacity(reps);
    for i in 0..reps {
        let r = once(&path, args)?;
        println!(
            "rep {i}: compile_s={:.4} solve_s={:.4} total_s={:.4} steps={} res={} jac={} events={}",
            r.compile_s,
            r.solve_s,
            r.total_s,
            r.stats.steps,
            r.stats.res_evals,
            r.stats.jac_evals,
            r.stats.events
        );
        runs.push(r);
    }
    let compile_s = median(runs.iter().map(|r| r.compile_s).collect());
    let solve_s = median(runs.iter().map(|r| r.solve_s).collect());
    let total_s = median(runs.iter().map(|r| r.total_s).collect());
    let r = &runs[0];
    let s = &r.summary;
    println!(
        "RESULT bench=library model={name} n_hx={n_hx} equations={} unknowns={} solver_unknowns={} \
         states={} steps={} res={} jac={} compile_s={compile_s:.4} solve_s={solve_s:.4} \
         total_s={total_s:.4}",
        s.equations,
        s.unknowns,
        s.solver_unknowns,
        s.states,
        r.stats.steps,
        r.stats.res_evals,
        r.stats.jac_evals,
    );
    println!(
        "target: total {total_s:.4} s (median of {reps}) {} {} s",
        if total_s < args.target_s {
            "MEETS the target <"
        } else {
            "MISSES the target <"
        },
        args.target_s
    );
    Ok(())
}
