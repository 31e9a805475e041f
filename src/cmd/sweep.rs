//! `skidpad sweep`.

use crate::cli::{note, out, print_json, spec_from, CliError, SimulateArgs};
use crate::usage;
use clap::Args;
use skidpad_analysis::fold_curves;
use skidpad_report::{render, Figure, Key, LineStyle, Marker, MarkerShape, Panel, SINGLE_COLUMN};
use skidpad_study::sweep::{
    check_design, summary, sweep_to_file, Design, RowStatus, Shard, SweepError, SweepParam,
};
use skidpad_vehicle::{ModelKind, Param};
use std::path::PathBuf;

/// Arguments of `skidpad sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The manoeuvre (as for `simulate`); --json prints a summary (counts by status) as JSON,
    /// --out writes the status over the first two varied parameters as a figure (with the
    /// open-loop fold curve when they are delta and speed or mu).
    #[command(flatten)]
    pub sim: SimulateArgs,
    /// With a controller: design it once on the base car (nominal) or on each run's car
    /// (per-car, the default).
    #[arg(long)]
    pub design: Option<DesignMode>,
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

skidpad_core::named_enum! {
    /// Where a sweep's controller is designed.
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum DesignMode: "design" {
        /// Once, on the base car: a fixed controller on perturbed cars.
        Nominal = "nominal",
        /// On each run's own car.
        PerCar = "per-car",
    }
}

/// `skidpad sweep`.
pub fn run_sweep(a: &SweepArgs) -> Result<(), CliError> {
    if a.sim.dt.is_some() {
        return Err(usage!(
            "--dt sets the sampling of a simulated series; a sweep samples each run's metrics every --metrics-dt"
        ));
    }
    let mut base = spec_from(&a.sim)?;
    let car = base.car;
    match a.design {
        Some(_) if !base.has_controller() => {
            return Err(usage!(
                "--design chooses where the controller is designed: it needs --controller mcs, pi or lqr"
            ))
        }
        Some(DesignMode::Nominal) => {
            base.set_design_car(car);
            // One design for every run: if it cannot be made, no run can; say so once.
            if let Err(e) = skidpad_steer::system_for(&base) {
                return Err(CliError::usage(anyhow::anyhow!(
                    "--design nominal: the controller cannot be designed on the base car: {e}"
                )));
            }
        }
        _ => {}
    }
    if let Some(dir) = &a.sim.out {
        crate::cli::prepare_out_dir(dir)?;
    }
    // MCS on the untransformed plant needs a tuned C_e: tuned once on the base car (as
    // `simulate` does), then used by every run.
    if let Some(t) = crate::cli::ensure_c_e(&mut base)? {
        note(&format!(
            "skidpad sweep: C_e tuned on the base car: [{}, {}] (cost {}), used by every run",
            skidpad_core::validate::short(t.c_e[0]),
            skidpad_core::validate::short(t.c_e[1]),
            skidpad_core::validate::short(t.cost)
        ));
    }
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
            | SweepError::ResumeRow { .. }
            | SweepError::ResumeSettings { .. } => CliError::usage(e),
            _ => CliError::runtime(e),
        })?;
    bar.finish_and_clear();
    let elapsed = t0.elapsed().as_secs_f64();
    note(&format!(
        "skidpad sweep: {n} runs written to {} in {elapsed:.3} s on {} threads",
        a.csv.display(),
        pool.current_num_threads()
    ));
    let sum = summary(&a.csv, &design).map_err(CliError::runtime)?;
    if a.sim.json {
        let counts: serde_json::Map<String, serde_json::Value> = sum
            .counts
            .iter()
            .map(|(s, k)| (s.as_str().to_string(), serde_json::json!(k)))
            .collect();
        print_json(&serde_json::json!({
            "csv": a.csv.display().to_string(),
            "runs_in_file": sum.runs,
            "runs_this_call": n,
            "counts": counts,
            "wall_time_s": elapsed,
            "threads": pool.current_num_threads(),
        }))?;
    } else {
        let mut t = format!("{} runs in {}:\n", sum.runs, a.csv.display());
        for (s, k) in &sum.counts {
            t += &format!("  {:<13} {k}\n", s.as_str());
        }
        out(&t)?;
    }
    if let Some(dir) = &a.sim.out {
        let fig = sweep_figure(&base, &design, &sum)?;
        render(&fig, &dir.join("sweep")).map_err(CliError::runtime)?;
    }
    Ok(())
}

/// The status of each run over the first two varied parameters (the second on x), with the
/// open-loop fold curve of the base car when they are δ and speed or μ.
fn sweep_figure(
    base: &skidpad_steer::SimSpec,
    design: &Design,
    sum: &skidpad_study::sweep::Summary,
) -> Result<Figure, CliError> {
    let params = design.params();
    let (ix, iy) = if params.len() >= 2 { (1, 0) } else { (0, 0) };
    let name = |i: usize| match params[i] {
        SweepParam::Delta => "δ [rad]",
        SweepParam::Speed => "V [m/s]",
        SweepParam::Mu => "friction scale μ [-]",
        SweepParam::Mass => "m [kg]",
        SweepParam::YawInertia => "J [kg m²]",
        SweepParam::AF => "a_f [m]",
        SweepParam::AR => "a_r [m]",
        SweepParam::Alpha => "MCS α [-]",
        SweepParam::BetaW => "MCS β_w [-]",
    };
    let mut panel = Panel {
        x_label: name(ix).into(),
        y_label: if params.len() >= 2 {
            name(iy).into()
        } else {
            "run".into()
        },
        ..Default::default()
    };
    let style = |s: RowStatus| match s {
        RowStatus::Completed => (MarkerShape::Filled, 0),
        RowStatus::LostControl => (MarkerShape::Open, 4),
        RowStatus::Spun => (MarkerShape::Cross, 1),
        RowStatus::Failed => (MarkerShape::Square, 6),
        RowStatus::Invalid => (MarkerShape::Square, 3),
    };
    for (k, (v, s)) in sum.points.iter().enumerate() {
        let at = if params.len() >= 2 {
            (v[ix], v[iy])
        } else {
            (v[0], k as f64)
        };
        let (shape, color) = style(*s);
        panel.markers.push(Marker::new(at, "", color).shape(shape));
    }
    let mut key: Vec<Key> = sum
        .counts
        .iter()
        .filter(|(_, k)| *k > 0)
        .map(|(s, k)| {
            let (shape, color) = style(*s);
            Key::marker(
                format!("{} ({k})", s.as_str().replace('_', " ")),
                shape,
                color,
            )
        })
        .collect();
    let second = match (params.first(), params.get(1)) {
        (Some(SweepParam::Delta), Some(SweepParam::Speed)) => Some(Param::Speed),
        (Some(SweepParam::Delta), Some(SweepParam::Mu)) => Some(Param::Mu),
        _ => None,
    };
    if let Some(second) = second {
        let xs: Vec<f64> = sum.points.iter().map(|(v, _)| v[1]).collect();
        let ys: Vec<f64> = sum.points.iter().map(|(v, _)| v[0]).collect();
        let lo = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (x0, x1) = (lo(&xs), hi(&xs));
        let d = ys.iter().fold(0.0_f64, |a, b| a.max(b.abs())).max(1e-3);
        if x1 > x0 {
            let curves = fold_curves(
                &base.car,
                ModelKind::Full,
                second,
                (x0, x1),
                (-1.2 * d, 1.2 * d),
            )
            .map_err(CliError::from_diagram)?;
            for c in &curves {
                panel
                    .series
                    .push(skidpad_output::fold_curve_series(c, LineStyle::solid(6)));
            }
            if !curves.is_empty() {
                key.push(Key::line("open-loop fold curve (LP)", LineStyle::solid(6)));
            }
            panel.x_range = Some((x0 - 0.03 * (x1 - x0), x1 + 0.03 * (x1 - x0)));
            panel.y_range = Some((lo(&ys) - 0.05 * d, hi(&ys) + 0.05 * d));
        }
    }
    Ok(Figure {
        title: format!(
            "Sweep: {} runs of {} s, {}",
            sum.runs,
            skidpad_core::validate::short(base.t_end),
            match base.controller() {
                skidpad_steer::Controller::None => "no controller",
                skidpad_steer::Controller::Mcs => "MCS",
                skidpad_steer::Controller::Pi => "PI",
                skidpad_steer::Controller::Lqr => "LQR",
            }
        ),
        panels: vec![panel],
        columns: 1,
        size: (SINGLE_COLUMN, 500),
        key,
    })
}
