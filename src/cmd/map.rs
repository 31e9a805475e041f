//! `skidpad map`: stability boundaries as fold curves in two parameters.

use crate::cli::{note, out, parse_pair, prepare_out_dir, print_json, CarArgs, CliError};
use crate::usage;
use clap::Args;
use serde_json::json;
use skidpad_analysis::fold_curves;
use skidpad_cont::FoldCurve;
use skidpad_output::{
    closed_loop_map_figure, json, map_figure, text, write_closed_loop_scan, write_curves,
};
use skidpad_report::render;
use skidpad_steer::steady::closed_loop_fold_scan;
use skidpad_steer::{Controller, Plant, Reference, SimSpec, Steering};
use skidpad_vehicle::{Car, ModelKind, Param};
use std::path::PathBuf;

/// Arguments of `skidpad map`.
#[derive(Debug, Args)]
pub struct MapArgs {
    /// The car: built-in on a road, or from a file.
    #[command(flatten)]
    pub car: CarArgs,
    /// Model: full, linear-slip, linear-front or canonical.
    #[arg(long, default_value = "full")]
    pub model: ModelKind,
    /// The two parameters: delta,speed or delta,mu.
    #[arg(long, default_value = "delta,speed")]
    pub params: String,
    /// Lower ends of the windows, one per parameter (default -0.5 for delta, 5 for speed, 0.2 for mu).
    #[arg(long, allow_hyphen_values = true)]
    pub min: Option<String>,
    /// Upper ends of the windows, one per parameter (default 0.5, 60, 1.5).
    #[arg(long, allow_hyphen_values = true)]
    pub max: Option<String>,
    /// Controller: none (open-loop fold curves) or mcs (closed-loop steady states scanned for
    /// folds at 12 values of the second parameter).
    #[arg(long, default_value = "none")]
    pub controller: Controller,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the curves as CSV and the map as SVG and PNG into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn pair(s: &str, what: &str) -> Result<(f64, f64), CliError> {
    parse_pair(s, what, "two finite numbers, one per parameter")
}

/// `(δ, second parameter)` values of a window end.
type Window2 = (f64, f64);

/// The `(δ, second)` windows from `--min`/`--max`, defaulting to `±delta_half` and the second
/// parameter's default window; each must be non-empty.
fn windows(a: &MapArgs, second: Param, delta_half: f64) -> Result<(Window2, Window2), CliError> {
    let s0 = second.default_window();
    let get = |opt: &Option<String>, what: &str, default: (f64, f64)| {
        opt.as_deref()
            .map(|s| pair(s, what))
            .transpose()
            .map(|v| v.unwrap_or(default))
    };
    let lo = get(&a.min, "min", (-delta_half, s0.0))?;
    let hi = get(&a.max, "max", (delta_half, s0.1))?;
    if lo.0 >= hi.0 || lo.1 >= hi.1 {
        return Err(usage!(
            "--min {lo:?} / --max {hi:?}: each window needs min < max"
        ));
    }
    Ok((lo, hi))
}

/// The symbol of a second map parameter, for titles.
fn symbol(p: Param) -> &'static str {
    match p {
        Param::Speed => "V",
        Param::Mu => "μ",
        Param::Delta => "δ",
    }
}

/// Parses `--params`.
fn second_param(s: &str) -> Result<Param, CliError> {
    match s {
        "delta,speed" => Ok(Param::Speed),
        "delta,mu" => Ok(Param::Mu),
        _ => Err(usage!("--params `{s}`: expected delta,speed or delta,mu")),
    }
}

/// Runs the fold-curve computation for the arguments.
fn compute(
    car: &Car,
    model: ModelKind,
    second: Param,
    dwin: (f64, f64),
    swin: (f64, f64),
) -> Result<Vec<FoldCurve>, CliError> {
    fold_curves(car, model, second, swin, dwin).map_err(CliError::from_diagram)
}

/// `skidpad map`.
pub fn run_map(a: &MapArgs) -> Result<(), CliError> {
    let second = second_param(&a.params)?;
    if a.controller == Controller::Mcs {
        return run_closed_loop_map(a, second);
    }
    let (car, _) = a.car.load()?;
    let (lo, hi) = windows(a, second, 0.5)?;
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let curves = compute(&car, a.model, second, (lo.0, hi.0), (lo.1, hi.1))?;
    if a.json {
        print_json(&json!({
            "params": ["delta", second.as_str()],
            "curves": curves.iter().map(json::fold_curve).collect::<Vec<_>>(),
        }))?;
    } else {
        out(&text::fold_curves(&curves))?;
    }
    for c in &curves {
        note(&format!("skidpad map: {}", c.branch.stop_summary()));
    }
    if let Some(dir) = &a.out {
        let stem = format!("map_{}", second.as_str());
        write_curves(dir, &stem, &curves).map_err(CliError::runtime)?;
        let fig = map_figure(
            &format!(
                "Stability boundary in (δ, {}), {}",
                symbol(second),
                a.car.load()?.1
            ),
            &[(&curves, "open loop".into())],
            second,
        );
        render(&fig, &dir.join(stem)).map_err(CliError::runtime)?;
    }
    Ok(())
}

/// The closed-loop counterpart: the MCS loop's steady states (the reduced system of Fig. 7,
/// linear reference, real plant, the controller designed at each value of the second
/// parameter) continued in δ at 12 values of the second parameter; a fold there would be a
/// closed-loop stability boundary.
fn run_closed_loop_map(a: &MapArgs, second: Param) -> Result<(), CliError> {
    if a.model != ModelKind::Full {
        return Err(usage!(
            "--model {} with --controller mcs: the closed-loop scan runs MCS on the real plant (model full); drop --model",
            a.model.as_str()
        ));
    }
    let (car, _) = a.car.load()?;
    let (lo, hi) = windows(a, second, 0.1)?;
    let w = lo.0.abs().max(hi.0.abs());
    let mut base = SimSpec::new(
        a.car.road,
        Steering::Step {
            amplitude: 0.0,
            at: 0.0,
        },
    )
    .controlled(Plant::Real, Reference::Linear);
    base.car = car;
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let rows =
        closed_loop_fold_scan(&base, second, (lo.1, hi.1), w, 12).map_err(CliError::runtime)?;
    if a.json {
        print_json(&json::closed_loop_scan(&rows, second))?;
    } else {
        out(&text::closed_loop_scan(&rows, second, w))?;
    }
    if let Some(dir) = &a.out {
        let stem = format!("map_{}_mcs", second.as_str());
        write_closed_loop_scan(&dir.join(format!("{stem}.csv")), &rows, second)
            .map_err(CliError::runtime)?;
        // The open loop's fold curves on the same window, for comparison.
        let open = compute(&car, ModelKind::Full, second, (lo.0, hi.0), (lo.1, hi.1))?;
        let fig = closed_loop_map_figure(
            &format!(
                "MCS closed loop vs open loop in (δ, {}), {}",
                symbol(second),
                a.car.title()
            ),
            &rows,
            &open,
            second,
        );
        render(&fig, &dir.join(stem)).map_err(CliError::runtime)?;
    }
    Ok(())
}
