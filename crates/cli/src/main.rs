//! The `t2t` command line: `run`, `check`, `graph`, `list`, `info`, `props`, `atmos`.
//!
//! Every command returns a [`error::CliError`] on failure; `main` is the single place that
//! reports it and maps it to the exit code (0 ok, 1 model error, 2 usage error, 3 solver failure,
//! 130 interrupted). A panic anywhere is caught and reported as an internal error (exit 101)
//! instead of aborting mid-output. See `docs/cli.md`.

mod cli;
mod commands;
mod error;
mod plot;

use t2t as engine;

use std::process::ExitCode;
use std::sync::atomic::Ordering;

use clap::Parser;

use crate::cli::{Cli, Command};
use crate::error::{CliError, EXIT_INTERNAL, EXIT_INTERRUPTED};

fn install_ctrlc() {
    // First Ctrl-C: ask the solver to stop (results so far are written, exit 130).
    // Second Ctrl-C: leave at once.
    let r = ctrlc::set_handler(|| {
        if commands::INTERRUPTED.swap(true, Ordering::SeqCst) {
            std::process::exit(i32::from(EXIT_INTERRUPTED));
        }
    });
    if let Err(e) = r {
        eprintln!("warning: cannot install the Ctrl-C handler: {e}");
    }
}

fn main() -> ExitCode {
    // Usage errors exit here with clap's code 2 (help and version with 0).
    let cli = Cli::parse();
    // Large models compile faster when freed memory is reused (see the function).
    engine::tune_allocator();
    if matches!(cli.command, Command::Run(_)) {
        install_ctrlc();
    }
    let outcome = std::panic::catch_unwind(|| commands::dispatch(cli.command));
    match outcome {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => report(&e),
        Err(_) => {
            eprintln!("error: internal error in t2t (a bug: please report it with the model file)");
            ExitCode::from(EXIT_INTERNAL)
        }
    }
}

fn report(e: &CliError) -> ExitCode {
    eprintln!("{e}");
    ExitCode::from(e.exit_code())
}
