//! `skidpad portrait`.

use crate::cli::{note, out, parse_pair, prepare_out_dir, print_json, CarArgs, CliError};
use crate::usage;
use clap::Args;
use skidpad_analysis::{car_portrait_with_progress, PortraitSpec};
use skidpad_output::{json, portrait_figure, text, write_separatrices};
use skidpad_report::render;
use skidpad_steer::Controller;
use skidpad_vehicle::{ModelKind, VehicleModel};
use std::path::PathBuf;

/// Arguments of `skidpad portrait`.
#[derive(Debug, Args)]
pub struct PortraitArgs {
    /// The car: built-in on a road, or from a file.
    #[command(flatten)]
    pub car: CarArgs,
    /// Its speed and friction.
    #[command(flatten)]
    pub op: crate::cli::OperatingPoint,
    /// Road-wheel steering angle [rad] (`2deg` for degrees).
    #[arg(long, default_value = "0.01", allow_hyphen_values = true, value_parser = crate::cli::parse_angle)]
    pub delta: f64,
    /// β window `lo,hi` [rad].
    #[arg(long, default_value = "-0.3,0.3", allow_hyphen_values = true)]
    pub beta: String,
    /// r window `lo,hi` [rad/s].
    #[arg(long, default_value = "-0.6,0.6", allow_hyphen_values = true)]
    pub r: String,
    /// Basin grid cells per axis (at most 400: 160 000 simulations).
    #[arg(long, default_value_t = 80, allow_hyphen_values = true)]
    pub grid: usize,
    /// Integration time for basin cells and separatrices [s].
    #[arg(long, default_value_t = 20.0)]
    pub t_end: f64,
    /// Controller: only none (the MCS loop has 7 dynamic states: no phase plane).
    #[arg(long, default_value = "none")]
    pub controller: Controller,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the portrait as SVG and PNG and its data as CSV into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn window(s: &str, what: &str) -> Result<(f64, f64), CliError> {
    let (lo, hi) = parse_pair(s, what, "`lo,hi` with lo < hi")?;
    if lo < hi {
        Ok((lo, hi))
    } else {
        Err(usage!("--{what} `{s}`: expected `lo,hi` with lo < hi"))
    }
}

/// `skidpad portrait`.
pub fn run_portrait(a: &PortraitArgs) -> Result<(), CliError> {
    match a.controller {
        Controller::Mcs => return Err(usage!("--controller mcs: the MCS closed loop has 7 dynamic states (plant, reference, gains), so it has no (β, r) phase plane; closed-loop portraits are not built")),
        Controller::Pi | Controller::Lqr => return Err(usage!("--controller {}: the closed loop has 5 dynamic states (plant, reference, integral), so it has no (β, r) phase plane; closed-loop portraits are not built", a.controller.as_str())),
        Controller::None => {}
    }
    let (mut car, _) = a.car.load()?;
    a.op.apply(&mut car)?;
    let name = if car.mu == 1.0 {
        a.car.short_title()
    } else {
        format!(
            "{}, μ = {}",
            a.car.short_title(),
            skidpad_core::validate::short(car.mu)
        )
    };
    let w = [window(&a.beta, "beta")?, window(&a.r, "r")?];
    if !a.delta.is_finite() {
        return Err(usage!("--delta {}: expected a finite angle", a.delta));
    }
    if a.grid == 0 || a.grid > 400 {
        return Err(usage!("--grid {}: expected 1..=400", a.grid));
    }
    for (name, (lo, hi)) in [("beta", w[0]), ("r", w[1])] {
        if !((hi - lo).is_finite() && lo.abs().max(hi.abs()) <= 1e3) {
            return Err(usage!(
                "--{name} {lo:e},{hi:e}: expected a window within ±1000 (the car spins at |β| = π/2)"
            ));
        }
    }
    if !(a.t_end > 0.0 && a.t_end <= 3600.0) {
        return Err(usage!(
            "--t-end {}: expected a positive time up to 3600 s",
            a.t_end
        ));
    }
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let spec = PortraitSpec {
        window: w,
        grid: a.grid,
        t_end: a.t_end,
    };
    // The basin is grid² simulations: a progress bar on stderr (drawn only on a terminal).
    let bar = indicatif::ProgressBar::new((a.grid * a.grid) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} basin cells (eta {eta})",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let pt = car_portrait_with_progress(&car, a.delta, &spec, &|k| bar.inc(k));
    bar.finish_and_clear();
    if a.json {
        print_json(&json::portrait(&pt, a.delta))?;
    } else {
        out(&text::portrait(&pt))?;
    }
    if pt.separatrices.is_empty() && a.out.is_some() {
        note("skidpad portrait: portrait_separatrices.csv holds only its header (no saddle in the window)");
    }
    if let Some(dir) = &a.out {
        write_separatrices(&pt, &dir.join("portrait_separatrices.csv"))
            .map_err(CliError::runtime)?;
        let model = VehicleModel::new(car, ModelKind::Full);
        render(
            &portrait_figure(&pt, &model, a.delta, &name),
            &dir.join("portrait"),
        )
        .map_err(CliError::runtime)?;
    }
    Ok(())
}
