//! `skidpad map`: stability boundaries as fold curves in two parameters.

use crate::cli::{note, out, parse_pair, prepare_out_dir, print_json, CarArgs, CliError};
use crate::usage;
use clap::Args;
use serde_json::json;
use skidpad_analysis::{fold_curves, hopf_curves, stability_region};
use skidpad_cont::FoldCurve;
use skidpad_output::{
    closed_loop_map_figure, json, region_map_figure, text, write_closed_loop_scan, write_curves,
    write_region,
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
    /// Lower ends of the windows, one per parameter (default: minus the actuator's angle limit
    /// for delta, 5 m/s or half the car's speed for speed, 0.2 for mu).
    #[arg(long, allow_hyphen_values = true)]
    pub min: Option<String>,
    /// Upper ends of the windows, one per parameter (default: the angle limit, 60 m/s or twice
    /// the car's speed, 1.5).
    #[arg(long, allow_hyphen_values = true)]
    pub max: Option<String>,
    /// The fixed one of speed and friction (the other is mapped).
    #[command(flatten)]
    pub op: crate::cli::OperatingPoint,
    /// Values of the second parameter on which the stability region (open loop, default 41) or
    /// the closed-loop scan (--controller mcs, default 12) is computed (2..=400).
    #[arg(long)]
    pub grid: Option<usize>,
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
fn windows(a: &MapArgs, delta_half: f64, s0: (f64, f64)) -> Result<(Window2, Window2), CliError> {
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

/// The default window of the second parameter (the library's, shared with the explorer).
fn car_window(car: &Car, second: Param) -> (f64, f64) {
    skidpad_analysis::map_window(car, second)
}

/// `skidpad map`.
pub fn run_map(a: &MapArgs) -> Result<(), CliError> {
    let second = second_param(&a.params)?;
    match a.controller {
        Controller::Mcs => return run_closed_loop_map(a, second),
        Controller::Pi | Controller::Lqr => {
            return Err(usage!(
                "--controller {}: closed-loop maps are built for MCS (the PI and LQR loops are compared by simulation: `skidpad simulate --controller {}`)",
                a.controller.as_str(),
                a.controller.as_str()
            ))
        }
        Controller::None => {}
    }
    let (mut car, _) = a.car.load()?;
    match second {
        Param::Speed if a.op.speed.is_some() => {
            return Err(usage!(
            "--speed with --params delta,speed: speed is mapped; set its window with --min/--max"
        ))
        }
        Param::Mu if a.op.mu.is_some() => {
            return Err(usage!(
                "--mu with --params delta,mu: mu is mapped; set its window with --min/--max"
            ))
        }
        _ => {}
    }
    a.op.apply(&mut car)?;
    let grid = a.grid.unwrap_or(41);
    if !(2..=400).contains(&grid) {
        return Err(usage!("--grid {grid}: expected 2..=400 values"));
    }
    // δ: the road-wheel angles the actuator can reach (0.5 rad unless the car file says).
    let half = car.actuator.max_angle;
    let (lo, hi) = windows(a, half, car_window(&car, second))?;
    if !(lo.0 < 0.0 && hi.0 > 0.0) {
        return Err(usage!(
            "--min/--max delta {}..{}: expected a window around delta = 0 (the map starts from straight-ahead driving)",
            lo.0,
            hi.0
        ));
    }
    if second != Param::Delta && lo.1 <= 0.0 {
        return Err(usage!(
            "--min {}: expected a positive lower end for {}",
            lo.1,
            second.as_str()
        ));
    }
    let defaults = a.min.is_none() && a.max.is_none();
    let widened = second == Param::Speed && (lo.1 < 5.0 || hi.1 > 60.0);
    note(&format!(
        "skidpad map: delta {}..{} rad{}, {} {}..{}{}",
        lo.0,
        hi.0,
        if defaults {
            " (the actuator's angle limit)"
        } else {
            ""
        },
        second.as_str(),
        lo.1,
        hi.1,
        match (defaults, second, widened) {
            (false, _, _) => "",
            (true, Param::Speed, true) =>
                " m/s (5..60 m/s widened to hold half and twice the car's speed)",
            (true, Param::Speed, false) => " m/s (the default)",
            (true, _, _) => " (the default)",
        }
    ));
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let (dwin, swin) = ((lo.0, hi.0), (lo.1, hi.1));
    let region = stability_region(&car, a.model, second, swin, dwin, grid)
        .map_err(CliError::from_diagram)?;
    // Fold and Hopf curves start from the special points of the diagram at the car's own speed
    // and friction; when that diagram has none (straight ahead unstable there, say), from the
    // first grid value whose region edge is one.
    let start_car = |kind: &str| -> Option<Car> {
        region
            .rows
            .iter()
            .find(|r| {
                [&r.lower, &r.upper]
                    .into_iter()
                    .flatten()
                    .any(|e| e.kind() == kind)
            })
            .map(|r| {
                let mut c = car;
                match second {
                    Param::Speed => c.vehicle.speed = r.value,
                    _ => c.mu *= r.value,
                }
                c
            })
    };
    let mut curves = compute(&car, a.model, second, dwin, swin)?;
    if curves.is_empty() {
        if let Some(c) = start_car("LP") {
            curves = compute(&c, a.model, second, dwin, swin)?;
        }
    }
    let mut hopfs =
        hopf_curves(&car, a.model, second, swin, dwin).map_err(CliError::from_diagram)?;
    if hopfs.is_empty() {
        if let Some(c) = start_car("H") {
            hopfs = hopf_curves(&c, a.model, second, swin, dwin).map_err(CliError::from_diagram)?;
        }
    }
    if a.json {
        print_json(&json!({
            "params": ["delta", second.as_str()],
            "curves": curves.iter().map(json::fold_curve).collect::<Vec<_>>(),
            "hopf_curves": hopfs.iter().map(json::hopf_curve).collect::<Vec<_>>(),
            "region": json::region(&region),
        }))?;
    } else {
        if curves.is_empty() {
            out(&format!(
                "no fold curves: the branch from delta = 0 at the car's {} has no limit point (LP) in the delta window\n",
                match second {
                    Param::Speed => "speed",
                    _ => "friction",
                }
            ))?;
        } else {
            out(&text::fold_curves(&curves))?;
        }
        if !hopfs.is_empty() {
            out(&text::hopf_curves(&hopfs))?;
        }
        out(&text::region(&region))?;
    }
    for c in &curves {
        note(&format!("skidpad map: {}", c.branch.stop_summary()));
    }
    if let Some(dir) = &a.out {
        let stem = format!("map_{}", second.as_str());
        write_curves(dir, &stem, &curves).map_err(CliError::runtime)?;
        write_region(&dir.join(format!("{stem}_region.csv")), &region)
            .map_err(CliError::runtime)?;
        let fig = region_map_figure(
            &format!(
                "Stability map in (δ, {}), {}, {}",
                symbol(second),
                a.car.short_title(),
                match second {
                    Param::Speed => format!("μ = {}", skidpad_core::validate::short(car.mu)),
                    _ => format!(
                        "V = {} m/s",
                        skidpad_core::validate::short(car.vehicle.speed)
                    ),
                }
            ),
            &region,
            &curves,
            &hopfs,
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
    let (mut car, _) = a.car.load()?;
    a.op.apply(&mut car)?;
    let (lo, hi) = windows(a, 0.1, second.default_window())?;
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
    let grid = a.grid.unwrap_or(12);
    if !(2..=400).contains(&grid) {
        return Err(usage!("--grid {grid}: expected 2..=400 values"));
    }
    let rows =
        closed_loop_fold_scan(&base, second, (lo.1, hi.1), w, grid).map_err(CliError::runtime)?;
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
