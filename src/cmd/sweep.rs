//! `skidpad sweep`.

use crate::cli::{note, spec_from, CliError, SimulateArgs};
use crate::usage;
use clap::Args;
use skidpad_study::sweep::{check_design, sweep_to_file, Design, Shard, SweepError};
use std::path::PathBuf;

/// Arguments of `skidpad sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The manoeuvre (as for `simulate`; its --json and --out are not used here).
    #[command(flatten)]
    pub sim: SimulateArgs,
    /// Grid `name=lo:hi:n,...` or, with --samples, ranges `name=lo:hi,...`; names: delta, speed,
    /// mu, mass, yaw_inertia, a_f, a_r, alpha, beta_w.
    #[arg(long)]
    pub vary: String,
    /// Number of Monte Carlo samples (uniform in the ranges of --vary).
    #[arg(long)]
    pub samples: Option<u64>,
    /// Seed of the Monte Carlo draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only the runs with index % n == i.
    #[arg(long, default_value = "0/1")]
    pub shard: String,
    /// Complete an interrupted sweep in --csv instead of starting over.
    #[arg(long)]
    pub resume: bool,
    /// The CSV file the rows are streamed to.
    #[arg(long)]
    pub csv: PathBuf,
    /// Sampling interval [s] on which each run's peak δ_f and RMS tracking error are evaluated.
    #[arg(long, default_value_t = 0.05)]
    pub metrics_dt: f64,
    /// Worker threads (default: every core).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `skidpad sweep`.
pub fn run_sweep(a: &SweepArgs) -> Result<(), CliError> {
    let base = spec_from(&a.sim)?;
    let mut base = base;
    // Each run keeps its metric samples in memory: at most 10^5 of them.
    if !(a.metrics_dt.is_finite() && a.metrics_dt > 0.0) || base.t_end / a.metrics_dt > 1e5 {
        return Err(usage!(
            "--metrics-dt {}: expected a positive interval giving at most 10^5 samples over --t-end {}",
            a.metrics_dt,
            base.t_end
        ));
    }
    base.options.output = skidpad_sim::Output::Every(a.metrics_dt);
    if a.samples == Some(0) {
        return Err(usage!("--samples 0: expected at least 1"));
    }
    let design = Design::parse(&a.vary, a.samples, a.seed).map_err(|e| usage!("--vary: {e}"))?;
    check_design(&base, &design).map_err(|e| usage!("--vary: {e}"))?;
    let shard = Shard::parse(&a.shard).map_err(CliError::usage)?;
    if let Some(dir) = a.csv.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(usage!(
                "--csv `{}`: the folder `{}` does not exist",
                a.csv.display(),
                dir.display()
            ));
        }
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if let Some(t) = a.threads.filter(|&t| t == 0 || t > 4 * cores) {
        return Err(usage!(
            "--threads {t}: expected 1..={} (four per core of this machine)",
            4 * cores
        ));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::runtime(anyhow::anyhow!("thread pool: {e}")))?;
    let mine = (0..design.len())
        .filter(|i| i % shard.count == shard.index)
        .count() as u64;
    let bar = indicatif::ProgressBar::new(mine);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} runs ({per_sec}, eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let t0 = std::time::Instant::now();
    let n = pool
        .install(|| sweep_to_file(&base, &design, shard, &a.csv, a.resume, &|k| bar.inc(k)))
        .map_err(|e| match e {
            // Before any run: the file named is not one this sweep can write or continue.
            SweepError::Open { .. }
            | SweepError::ResumeRead { .. }
            | SweepError::ResumeHeader { .. }
            | SweepError::ResumeRow { .. } => CliError::usage(e),
            _ => CliError::runtime(e),
        })?;
    bar.finish_and_clear();
    note(&format!(
        "skidpad sweep: {n} runs written to {} in {:.3} s on {} threads",
        a.csv.display(),
        t0.elapsed().as_secs_f64(),
        pool.current_num_threads()
    ));
    Ok(())
}
