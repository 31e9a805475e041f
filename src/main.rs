//! `skidpad`: bifurcation analysis of a single-track car and the figures of Catino, Santini &
//! di Bernardo (CDC 2003). A thin client of the skidpad library crates.
//!
//! Exit codes: 0 success, 2 usage or validation error, 1 runtime failure, 141 when the reader
//! of the output went away.

mod cli;
mod cmd {
    //! One module per subcommand; each imports only `cli` and the library crates.
    pub mod bench;
    pub mod continue_;
    pub mod cycles;
    pub mod map;
    pub mod paper;
    pub mod portrait;
    pub mod serve;
    pub mod simulate;
    pub mod sweep;
    pub mod test;
    pub mod tire;
}

use clap::{Parser, Subcommand};
use cmd::{bench, continue_, cycles, map, paper, portrait, serve, simulate, sweep, test, tire};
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
    /// Limit cycles of the car with a path-following driver: equilibria in one parameter,
    /// the cycles born at their Hopf points (period, amplitude, Floquet multipliers, LPC/PD/NS),
    /// Hopf curves in two parameters.
    Cycles(cycles::CyclesArgs),
    /// Simulate a manoeuvre, open loop or with active steering (MCS, PI or LQR).
    Simulate(cli::SimulateArgs),
    /// Time the standard problems (warm-up, repeats, median and minimum, RHS statistics).
    Bench(bench::BenchArgs),
    /// Parallel, resumable, shardable sweeps of manoeuvres over a grid or Monte Carlo samples.
    Sweep(sweep::SweepArgs),
    /// Phase portrait in (beta, r): equilibria, separatrices, basin of attraction.
    Portrait(portrait::PortraitArgs),
    /// Stability boundary: fold curves in (delta, speed) or (delta, mu).
    Map(map::MapArgs),
    /// Tyre characteristics: a .tir file on a grid (--tir), a car's axles (--vehicle), or the
    /// paper's Fig. 4.
    Tire(tire::TireArgs),
    /// Standard vehicle tests: iso4138 (steady-state circular driving), iso7401 (step steer),
    /// sine-dwell (FMVSS 126 / UN R140).
    Test(test::TestArgs),
    /// The explorer: a local web app (sliders, diagram, maps, portrait, manoeuvres) and its
    /// JSON API.
    Serve(serve::ServeArgs),
    /// Reproduce the paper's figures and write a report.
    Paper {
        /// Output folder.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
    },
}

/// Anything that still panics becomes one line on stderr and exit 1, not a backtrace and 101.
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let what = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        cli::note(&format!(
            "error: internal error{at}: {what} (a bug in skidpad: please report the command)"
        ));
        std::process::exit(1);
    }));
}

/// The worker pool of every parallel computation (`paper`, `portrait`, studies), built here so
/// that a machine that cannot start the threads (a tight `ulimit -v`) gets one thread or a clear
/// error instead of a panic deep in a computation.
fn start_pool() -> Result<(), cli::CliError> {
    if rayon::ThreadPoolBuilder::new().build_global().is_ok() {
        return Ok(());
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global()
        .map_err(|e| cli::CliError::runtime(anyhow::anyhow!("cannot start a worker thread: {e}")))
}

fn main() -> ExitCode {
    install_panic_hook();
    if let Some(why) = skidpad_core::fmath::unsupported_processor() {
        cli::note(&format!("error: {why}"));
        return ExitCode::from(1);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            // `--help` into a closed pipe: nothing to do.
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    if let Err(e) = start_pool() {
        cli::note(&format!("error: {:#}", e.error));
        return ExitCode::from(e.code);
    }
    let result = match cli.command {
        Command::Continue(args) => continue_::run_continue(&args),
        Command::Cycles(args) => cycles::run_cycles(&args),
        Command::Simulate(args) => simulate::run_simulate(&args),
        Command::Map(args) => map::run_map(&args),
        Command::Portrait(args) => portrait::run_portrait(&args),
        Command::Sweep(args) => sweep::run_sweep(&args),
        Command::Bench(args) => bench::run_bench(&args),
        Command::Tire(args) => tire::run_tire(&args),
        Command::Test(args) => test::run_test(&args),
        Command::Serve(args) => serve::run_serve(&args),
        Command::Paper { out } => paper::run_paper(&out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if e.code != cli::CliError::BROKEN_PIPE {
                cli::note(&format!("error: {:#}", e.error));
            }
            ExitCode::from(e.code)
        }
    }
}
