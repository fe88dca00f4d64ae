//! `t2t-bench`: benchmarks that run peers side by side and report ratios.
//!
//! Subcommands:
//! - `solver`: the DAE solver (`t2t-solve`) against SUNDIALS IDA on the same problems,
//!   tolerances and Jacobians (see `docs/performance.md`).

mod solver;

use clap::{Parser, Subcommand};

/// Command line of `t2t-bench`.
#[derive(Parser, Debug)]
#[command(name = "t2t-bench", about = "t2t benchmarks against peer tools")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Benchmark suites.
#[derive(Subcommand, Debug)]
enum Command {
    /// DAE solver vs SUNDIALS IDA (builds a C driver of IDA with gcc).
    Solver(solver::SolverArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Solver(args) => solver::run(&args),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
