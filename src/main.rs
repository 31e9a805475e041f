//! `skidpad`: bifurcation analysis of a single-track car and the figures of Catino, Santini &
//! di Bernardo (CDC 2003). A thin client of the skidpad library crates.
//!
//! Exit codes: 0 success, 2 usage or validation error, 1 runtime failure.

mod cli;
mod cmd {
    //! One module per subcommand; each imports only `cli` and the library crates.
    pub mod bench;
    pub mod continue_;
    pub mod map;
    pub mod paper;
    pub mod portrait;
    pub mod simulate;
    pub mod sweep;
}

use clap::{Parser, Subcommand};
use cmd::{bench, continue_, map, paper, portrait, simulate, sweep};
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
    Continue(continue_::ContinueArgs),
    /// Simulate a manoeuvre, open loop or with MCS active steering.
    Simulate(cli::SimulateArgs),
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
        Command::Continue(args) => continue_::run_continue(&args),
        Command::Simulate(args) => simulate::run_simulate(&args),
        Command::Map(args) => map::run_map(&args),
        Command::Portrait(args) => portrait::run_portrait(&args),
        Command::Sweep(args) => sweep::run_sweep(&args),
        Command::Bench(args) => bench::run_bench(&args),
        Command::Tire { out } => paper::run_tire(&out),
        Command::Paper { out } => paper::run_paper(&out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {:#}", e.error);
            ExitCode::from(e.code)
        }
    }
}
