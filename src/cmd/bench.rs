//! `skidpad bench`: the standard problems, timed with warm-up and repeats.

use crate::cli::{print_json, CliError};
use crate::usage;
use clap::Args;
use serde_json::json;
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
    if a.sweep_runs == 0 {
        return Err(usage!("--sweep-runs 0: expected at least 1"));
    }
    let report = standard_problems(a.sweep_runs).map_err(CliError::runtime)?;
    if a.json {
        let probs: Vec<_> = report
            .problems
            .iter()
            .map(|p| {
                json!({
                    "name": p.name, "median_s": p.timing.median, "min_s": p.timing.min,
                    "repeats": p.timing.repeats, "rhs_evals": p.rhs_evals, "bare_rhs_s": p.bare_rhs_s,
                    "overhead_ratio": p.overhead_ratio(), "note": p.note,
                })
            })
            .collect();
        print_json(&json!({
            "problems": probs,
            "sweep": { "runs": report.sweep_runs, "timings": report.sweep },
        }))?;
        return Ok(());
    }
    println!(
        "{:<62} {:>12} {:>12} {:>8} {:>10} {:>12} {:>8}",
        "problem", "median", "min", "repeats", "RHS evals", "bare RHS", "ratio"
    );
    for p in &report.problems {
        let ratio = p
            .overhead_ratio()
            .map(|r| format!("{r:.2}"))
            .unwrap_or("—".into());
        println!(
            "{:<62} {:>9.1} µs {:>9.1} µs {:>8} {:>10} {:>12} {:>8} {}",
            p.name,
            p.timing.median * 1e6,
            p.timing.min * 1e6,
            p.timing.repeats,
            p.rhs_evals.map(|e| e.to_string()).unwrap_or_default(),
            p.bare_rhs_s
                .map(|r| format!("{:.1} ns", r * 1e9))
                .unwrap_or_default(),
            ratio,
            p.note
        );
    }
    for s in &report.sweep {
        println!(
            "sweep of {} MCS step steers (4 s each), {} thread(s): {:.3} s",
            report.sweep_runs, s.threads, s.wall_s
        );
    }
    if let [one, all] = report.sweep[..] {
        println!(
            "speed-up 1 → {} threads: {:.2}×",
            all.threads,
            one.wall_s / all.wall_s
        );
    }
    println!("(lfr_diagram counts a Jacobian as 3 RHS-equivalent dual sweeps in its ratio.)");
    Ok(())
}
