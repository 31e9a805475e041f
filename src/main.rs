//! `skidpad`: bifurcation analysis of a single-track car and the figures of Catino, Santini &
//! di Bernardo (CDC 2003). A thin client of the skidpad library crates.
//!
//! Exit codes: 0 success, 2 usage or validation error, 1 runtime failure.

mod bench;
mod commands;
mod figures;
mod figures_cl;
mod map;
mod portrait;
mod simulate;
mod sweep;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Command-line interface.
#[derive(Debug, Parser)]
#[command(
    name = "skidpad",
    version,
    about = "Nonlinear vehicle dynamics: bifurcation analysis of a single-track car"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Continue the car's equilibria in one parameter (MATCONT-style table of special points).
    Continue(commands::ContinueArgs),
    /// Simulate a manoeuvre, open loop or with MCS active steering.
    Simulate(simulate::SimulateArgs),
    /// Time the standard problems (warm-up, repeats, median and minimum, RHS statistics).
    Bench(bench::BenchArgs),
    /// Parallel, resumable, shardable sweeps of manoeuvres over a grid or Monte Carlo samples.
    Sweep(sweep::SweepArgs),
    /// Phase portrait in (beta, r): equilibria, separatrices, basin of attraction.
    Portrait(portrait::PortraitArgs),
    /// Stability boundary: fold curves in (delta, speed) or (delta, mu).
    Map(map::MapArgs),
    /// Draw the Magic Formula tyre characteristics (paper Fig. 4).
    Tire {
        /// Output folder.
        #[arg(long, default_value = "out/tire")]
        out: PathBuf,
    },
    /// Reproduce the paper's figures and write a report.
    Paper {
        /// Output folder.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
    },
}

/// An error with the exit code it maps to.
#[derive(Debug)]
pub struct CliError {
    /// 2 for usage/validation, 1 for runtime failures.
    pub code: u8,
    /// Message (with context).
    pub error: anyhow::Error,
}

impl CliError {
    /// A usage or validation error (exit code 2).
    pub fn usage(e: impl Into<anyhow::Error>) -> Self {
        Self {
            code: 2,
            error: e.into(),
        }
    }
    /// A runtime failure (exit code 1).
    pub fn runtime(e: impl Into<anyhow::Error>) -> Self {
        Self {
            code: 1,
            error: e.into(),
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Continue(args) => commands::run_continue(&args),
        Command::Simulate(args) => simulate::run_simulate(&args),
        Command::Map(args) => map::run_map(&args),
        Command::Portrait(args) => portrait::run_portrait(&args),
        Command::Sweep(args) => sweep::run_sweep(&args),
        Command::Bench(args) => bench::run_bench(&args),
        Command::Tire { out } => commands::run_tire(&out),
        Command::Paper { out } => commands::run_paper(&out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {:#}", e.error);
            ExitCode::from(e.code)
        }
    }
}
