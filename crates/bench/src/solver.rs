//! `t2t-bench solver`: t2t-solve against SUNDIALS IDA (dense for small problems, KLU for sparse).
//!
//! Both solvers get the same problem definitions (t2t_solve::problems and crates/bench/ida/driver.c),
//! tolerances, initial values and analytic Jacobians. The C driver is compiled with gcc at run
//! time; `libsundials-dev` is installed with apt-get if its headers are missing.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;
use t2t_solve::problems::{
    akzo_nobel, brusselator1d, heat1d, hires, robertson, transistor_amplifier, Setup,
};
use t2t_solve::{DaeProblem, Integrator, Options, Outcome, Stats, Tolerance};

/// Options of the `solver` subcommand.
#[derive(clap::Args, Debug)]
pub struct SolverArgs {
    /// Only the small problems and N <= 1000 (fast smoke run).
    #[arg(long)]
    pub quick: bool,
    /// Repetitions for timing small problems (minimum time is reported).
    #[arg(long, default_value_t = 20)]
    pub reps: usize,
    /// Also print a markdown table of the results (for docs/performance.md).
    #[arg(long)]
    pub markdown: bool,
}

/// One benchmark case.
#[derive(Clone, Copy, Debug)]
struct Case {
    name: &'static str,
    grid: usize,
    rtol: f64,
}

impl Case {
    /// Absolute tolerance scale used by both solvers.
    fn atol(&self) -> f64 {
        match self.name {
            "robertson" => self.rtol * 1e-6,
            "transamp" => self.rtol,
            "bruss" => self.rtol * 1e-2,
            _ => self.rtol * 1e-4,
        }
    }

    fn options(&self, n: usize) -> Options {
        let a = self.atol();
        let mut o = Options::with_tolerances(self.rtol, a);
        if self.name == "robertson" {
            let mut v = vec![a; n];
            v[1] = a * 1e-4;
            o.atol = Tolerance::Vector(v);
        }
        o.max_steps = 1_000_000;
        o
    }
}

/// Measured run of one solver.
struct Run {
    n: usize,
    y: Vec<f64>,
    steps: usize,
    res: usize,
    jac: usize,
    setup_s: f64,
    solve_s: f64,
}

fn run_t2t<P: DaeProblem + Clone>(
    setup: &Setup<P>,
    case: &Case,
    reps: usize,
) -> Result<Run, String> {
    let mut best_setup = f64::INFINITY;
    let mut best_solve = f64::INFINITY;
    let mut y = Vec::new();
    let mut stats = Stats::default();
    let n = setup.y0.len();
    for _ in 0..reps.max(1) {
        let problem = setup.problem.clone();
        let t0 = Instant::now();
        let mut sim = Integrator::new(problem, setup.t0, &setup.y0, &setup.yp0, case.options(n))
            .map_err(|e| format!("t2t setup: {e}"))?;
        let t1 = Instant::now();
        match sim
            .advance(setup.t_end)
            .map_err(|e| format!("t2t {}: {e}", case.name))?
        {
            Outcome::Reached(_) => {}
            o => return Err(format!("unexpected outcome {o:?}")),
        }
        let t2 = Instant::now();
        best_setup = best_setup.min((t1 - t0).as_secs_f64());
        best_solve = best_solve.min((t2 - t1).as_secs_f64());
        y = sim.solution().1.to_vec();
        stats = sim.stats().clone();
    }
    Ok(Run {
        n,
        y,
        steps: stats.steps,
        res: stats.residual_evals,
        jac: stats.jacobian_evals,
        setup_s: best_setup,
        solve_s: best_solve,
    })
}

fn driver_source() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("ida")
        .join("driver.c")
}

/// Installs SUNDIALS if needed and compiles the C driver; returns the executable path.
fn build_driver() -> Result<PathBuf, String> {
    if !Path::new("/usr/include/ida/ida.h").exists()
        || !Path::new("/usr/include/sunlinsol/sunlinsol_klu.h").exists()
    {
        eprintln!("SUNDIALS headers missing: apt-get install -y libsundials-dev");
        let _ = Command::new("apt-get").arg("update").status();
        let st = Command::new("apt-get")
            .args([
                "install",
                "-y",
                "--no-install-recommends",
                "libsundials-dev",
            ])
            .status()
            .map_err(|e| format!("apt-get: {e}"))?;
        if !st.success() {
            return Err("apt-get install libsundials-dev failed".into());
        }
    }
    let out = std::env::temp_dir().join(format!("t2t-bench-ida-driver-{}", std::process::id()));
    let mut cmd = Command::new("gcc");
    cmd.arg("-O2")
        .arg("-o")
        .arg(&out)
        .arg(driver_source())
        .arg("-I/usr/include/suitesparse");
    for lib in [
        "sundials_ida",
        "sundials_sunlinsolklu",
        "sundials_sunlinsoldense",
        "sundials_sunmatrixsparse",
        "sundials_sunmatrixdense",
        "sundials_nvecserial",
        "klu",
        "m",
    ] {
        cmd.arg(format!("-l{lib}"));
    }
    let o = cmd.output().map_err(|e| format!("gcc: {e}"))?;
    if !o.status.success() {
        return Err(format!(
            "gcc failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ));
    }
    Ok(out)
}

fn run_ida(
    driver: &Path,
    name: &str,
    grid: usize,
    rtol: f64,
    atol: f64,
    reps: usize,
) -> Result<Run, String> {
    let o = Command::new(driver)
        .args([
            name,
            &grid.to_string(),
            &format!("{rtol:e}"),
            &format!("{atol:e}"),
            &reps.max(1).to_string(),
        ])
        .output()
        .map_err(|e| format!("running IDA driver: {e}"))?;
    if !o.status.success() {
        return Err(format!(
            "IDA driver failed on {name}: {}",
            String::from_utf8_lossy(&o.stderr)
        ));
    }
    let text = String::from_utf8_lossy(&o.stdout);
    let mut y = Vec::new();
    let mut stats: Option<Vec<f64>> = None;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("STATS ") {
            stats = Some(
                rest.split_whitespace()
                    .filter_map(|v| v.parse().ok())
                    .collect(),
            );
        } else if let Some(rest) = line.strip_prefix("Y ") {
            y.push(
                rest.trim()
                    .parse::<f64>()
                    .map_err(|e| format!("bad driver output {line}: {e}"))?,
            );
        }
    }
    let s = stats.ok_or("driver printed no STATS line")?;
    if s.len() < 6 {
        return Err("short STATS line".into());
    }
    Ok(Run {
        n: y.len(),
        y,
        steps: s[0] as usize,
        res: s[1] as usize,
        jac: s[2] as usize,
        setup_s: s[4],
        solve_s: s[5],
    })
}

/// Error measure per problem: max abs (Robertson, Brusselator), max abs / max |ref| (heat),
/// max componentwise relative (HIRES, transistor amplifier, Akzo Nobel).
fn error(name: &str, y: &[f64], r: &[f64]) -> f64 {
    let abs = y
        .iter()
        .zip(r)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    match name {
        "robertson" | "bruss" => abs,
        "heat" => abs / r.iter().map(|v| v.abs()).fold(0.0, f64::max),
        _ => y
            .iter()
            .zip(r)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max),
    }
}

fn print_run(solver: &str, case: &Case, run: &Run, err: f64) {
    println!(
        "RESULT solver={solver} problem={} n={} rtol={:e} steps={} res={} jac={} err={:.3e} setup_s={:.6} solve_s={:.6}",
        case.name, run.n, case.rtol, run.steps, run.res, run.jac, err, run.setup_s, run.solve_s
    );
}

/// Runs the whole comparison and prints RESULT/SUMMARY lines.
pub fn run(args: &SolverArgs) -> Result<(), String> {
    let driver = build_driver()?;
    let mut cases = Vec::new();
    for rtol in [1e-4, 1e-6, 1e-8] {
        cases.push(Case {
            name: "robertson",
            grid: 0,
            rtol,
        });
        cases.push(Case {
            name: "hires",
            grid: 0,
            rtol,
        });
        cases.push(Case {
            name: "akzo",
            grid: 0,
            rtol,
        });
    }
    cases.push(Case {
        name: "transamp",
        grid: 0,
        rtol: 1e-6,
    });
    let grids: &[usize] = if args.quick {
        &[100, 1000]
    } else {
        &[100, 1000, 10_000]
    };
    for &g in grids {
        cases.push(Case {
            name: "heat",
            grid: g,
            rtol: 1e-6,
        });
    }
    for &g in grids {
        cases.push(Case {
            name: "bruss",
            grid: g,
            rtol: 1e-6,
        });
    }
    let mut bruss_solve = Vec::new();
    let mut table = Vec::new();
    for case in &cases {
        let reps = if case.grid >= 10_000 {
            3
        } else if case.grid >= 1000 {
            (args.reps / 4).max(3)
        } else {
            args.reps
        };
        let t2t = match case.name {
            "robertson" => run_t2t(&robertson::setup(), case, reps)?,
            "hires" => run_t2t(&hires::setup(), case, reps)?,
            "akzo" => run_t2t(&akzo_nobel::setup(), case, reps)?,
            "transamp" => run_t2t(&transistor_amplifier::setup(), case, reps)?,
            "heat" => run_t2t(&heat1d::setup(case.grid), case, reps)?,
            "bruss" => run_t2t(&brusselator1d::setup(case.grid), case, reps)?,
            _ => unreachable!(),
        };
        let ida = run_ida(&driver, case.name, case.grid, case.rtol, case.atol(), reps)?;
        if ida.n != t2t.n {
            return Err(format!(
                "{}: IDA driver returned {} values, t2t {}",
                case.name, ida.n, t2t.n
            ));
        }
        let reference: Vec<f64> = match case.name {
            "robertson" => robertson::REFERENCE_1E11.to_vec(),
            "hires" => hires::REFERENCE.to_vec(),
            "akzo" => akzo_nobel::REFERENCE.to_vec(),
            "transamp" => transistor_amplifier::REFERENCE.to_vec(),
            "heat" => heat1d::Heat1d::new(case.grid).exact(0.1),
            // IDA + KLU at rtol 1e-12 / atol 1e-14 (see docs/performance.md).
            "bruss" => run_ida(&driver, "bruss", case.grid, 1e-12, 1e-14, 1)?.y,
            _ => unreachable!(),
        };
        print_run("t2t", case, &t2t, error(case.name, &t2t.y, &reference));
        print_run("ida", case, &ida, error(case.name, &ida.y, &reference));
        println!(
            "SUMMARY problem={} n={} rtol={:e} time_ratio={:.3} step_ratio={:.3} setup_over_solve_t2t={:.4}",
            case.name,
            t2t.n,
            case.rtol,
            t2t.solve_s / ida.solve_s,
            t2t.steps as f64 / ida.steps as f64,
            t2t.setup_s / t2t.solve_s
        );
        if case.name == "bruss" {
            bruss_solve.push((case.grid, t2t.solve_s, ida.solve_s));
        }
        table.push(format!(
            "| {} | {} | {:e} | {} / {} | {} / {} | {} / {} | {:.2e} / {:.2e} | {:.3} / {:.3} | {:.2} | {:.2} | {:.3} |",
            case.name,
            t2t.n,
            case.rtol,
            t2t.steps,
            ida.steps,
            t2t.res,
            ida.res,
            t2t.jac,
            ida.jac,
            error(case.name, &t2t.y, &reference),
            error(case.name, &ida.y, &reference),
            t2t.solve_s * 1e3,
            ida.solve_s * 1e3,
            t2t.steps as f64 / ida.steps as f64,
            t2t.solve_s / ida.solve_s,
            t2t.setup_s / t2t.solve_s,
        ));
    }
    for w in bruss_solve.windows(2) {
        println!(
            "SCALING problem=bruss N={}->{} t2t_ratio={:.2} ida_ratio={:.2}",
            w[0].0,
            w[1].0,
            w[1].1 / w[0].1,
            w[1].2 / w[0].2
        );
    }
    if args.markdown {
        println!();
        println!("| problem | n | rtol | steps t2t / IDA | res | jac | err t2t / IDA | solve ms t2t / IDA | step ratio | time ratio | t2t setup/solve |");
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        for row in &table {
            println!("{row}");
        }
    }
    let _ = std::fs::remove_file(&driver);
    Ok(())
}
