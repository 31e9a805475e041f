//! `skidpad bench`: the standard problems, timed with warm-up and repeats.

use crate::cli::{out, print_json, CliError};
use crate::usage;
use clap::Args;
use skidpad_output::{json, text};
use skidpad_study::bench::standard_problems;

/// Arguments of `skidpad bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Runs of the sweep problem.
    #[arg(long, default_value_t = 10_000)]
    pub sweep_runs: u64,
}

/// `skidpad bench`.
pub fn run_bench(a: &BenchArgs) -> Result<(), CliError> {
    if a.sweep_runs == 0 || a.sweep_runs > 10_000_000 {
        return Err(usage!("--sweep-runs {}: expected 1..=10^7", a.sweep_runs));
    }
    let report = standard_problems(a.sweep_runs).map_err(CliError::runtime)?;
    if a.json {
        print_json(&json::bench(&report))
    } else {
        out(&text::bench(&report))?;
        Ok(())
    }
}
