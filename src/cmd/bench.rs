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
    /// Runs of the sweep problem [default: 10000]. Not with --scaling (its sizes are fixed).
    #[arg(long)]
    pub sweep_runs: Option<u64>,
    /// Instead of the standard problems, how the cost grows with the work: sweeps against runs
    /// and threads, the portrait against its grid, fold curves and the diagram against their
    /// points (15 s to a minute, by the machine).
    #[arg(long)]
    pub scaling: bool,
}

/// `skidpad bench`.
pub fn run_bench(a: &BenchArgs) -> Result<(), CliError> {
    if a.scaling && a.sweep_runs.is_some() {
        return Err(usage!(
            "--sweep-runs sets the standard problems' sweep; --scaling measures its own sizes (10^2 to 10^4 runs)"
        ));
    }
    let sweep_runs = a.sweep_runs.unwrap_or(10_000);
    if sweep_runs == 0 || sweep_runs > 10_000_000 {
        return Err(usage!("--sweep-runs {sweep_runs}: expected 1..=10^7"));
    }
    if a.scaling {
        let (rows, c, load) = skidpad_study::bench::scaling().map_err(CliError::runtime)?;
        return if a.json {
            print_json(&serde_json::json!({ "c_s": c, "load_average": load, "rows": rows }))
        } else {
            let l = load.map_or("unknown".to_string(), |l| {
                format!("{:.2} {:.2} {:.2}", l[0], l[1], l[2])
            });
            out(&format!(
                "load average before the run: {l}\n{}",
                text::scaling(&rows, c)
            ))
        };
    }
    let report = standard_problems(sweep_runs).map_err(CliError::runtime)?;
    if a.json {
        print_json(&json::bench(&report))
    } else {
        out(&text::bench(&report))?;
        Ok(())
    }
}
