//! `t2t-bench`: benchmarks that run peers side by side and report ratios.
//!
//! Subcommands:
//! - `solver`: the DAE solver (`t2t-solve`) against SUNDIALS IDA on the same problems,
//!   tolerances and Jacobians (see `docs/performance.md`).
//! - `compile`: compile time and peak memory of generated models with 1e3..1e5 nodes
//!   (see `docs/performance.md`).
//! - `flat`: the flat model of a generated model or RON file as text, to check that a change to
//!   instantiation leaves it byte-identical (`--time`: instantiation alone).
//! - `library`: load + compile + 2 h simulation of a 10-exchanger PAO/fuel thermo-fluid network
//!   (see `docs/performance.md`).

mod compile;
mod flat;
mod library;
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
    /// Compile time and peak memory of large generated models (thermal chains and grids, gas
    /// plenum chains).
    Compile(compile::CompileArgs),
    /// The flat model of generated models or RON files, as text (or `--time` instantiation).
    Flat(flat::FlatArgs),
    /// Thermo-fluid library network: 10-exchanger PAO/fuel TMS, 2 h simulated.
    Library(library::LibraryArgs),
}

fn main() {
    let cli = Cli::parse();
    // As the `t2t` command line does: what the compile benchmark measures is what users run.
    t2t::tune_allocator();
    let result = match cli.command {
        Command::Solver(args) => solver::run(&args),
        Command::Compile(args) => compile::run(&args),
        Command::Flat(args) => flat::run(&args),
        Command::Library(args) => library::run(&args),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
