//! `skidpad map`: stability boundaries as fold curves in two parameters.

use crate::commands::CarArgs;
use crate::commands::{prepare_out_dir, print_json};
use crate::CliError;
use anyhow::anyhow;
use clap::Args;
use serde_json::{json, Map, Value};
use skidpad_cont::FoldCurve;
use skidpad_report::{render, write_csv, Figure, LineStyle, Marker, Panel, Series};
use skidpad_steer::Controller;
use skidpad_vehicle::{fold_curves, Car, FreeParam, ModelKind};
use std::path::{Path, PathBuf};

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
    crate::commands::parse_pair(s, what, "two finite numbers, one per parameter")
}

/// `(δ, second parameter)` values of a window end.
type Window2 = (f64, f64);

/// The `(δ, second)` windows from `--min`/`--max`, defaulting to `±delta_half` and the second
/// parameter's default window; each must be non-empty.
fn windows(
    a: &MapArgs,
    second: FreeParam,
    delta_half: f64,
) -> Result<(Window2, Window2), CliError> {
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
        return Err(CliError::usage(anyhow!(
            "--min {lo:?} / --max {hi:?}: each window needs min < max"
        )));
    }
    Ok((lo, hi))
}

/// Parses `--params`.
fn second_param(s: &str) -> Result<FreeParam, CliError> {
    match s {
        "delta,speed" => Ok(FreeParam::Speed),
        "delta,mu" => Ok(FreeParam::Mu),
        _ => Err(CliError::usage(anyhow!(
            "--params `{s}`: expected delta,speed or delta,mu"
        ))),
    }
}

/// Runs the fold-curve computation for the arguments.
pub fn compute(
    car: &Car,
    model: ModelKind,
    second: FreeParam,
    dwin: (f64, f64),
    swin: (f64, f64),
) -> Result<Vec<FoldCurve>, CliError> {
    fold_curves(car, model, second, swin, dwin).map_err(|e| match e {
        skidpad_vehicle::DiagramError::Continuation(_) => CliError::runtime(e),
        _ => CliError::usage(e),
    })
}

fn curve_json(c: &FoldCurve) -> Value {
    let obj = |names: &[String], x: &[f64]| {
        let mut m = Map::new();
        for (n, v) in names.iter().zip(x) {
            m.insert(n.clone(), json!(v));
        }
        Value::Object(m)
    };
    let pnames = [c.param_names[0].clone(), c.param_names[1].clone()];
    json!({
        "points": c.points.iter().map(|p| json!({
            "params": obj(&pnames, &p.params),
            "state": obj(&c.state_names, &p.state),
            "eigenvalues": p.eigenvalues.iter().map(|e| e.pair()).collect::<Vec<_>>(),
            "normal_form": p.normal_form.is_finite().then_some(p.normal_form),
            "bt_test": p.bt_test,
        })).collect::<Vec<_>>(),
        "special_points": c.special_points.iter().map(|s| json!({
            "label": match s.label { skidpad_cont::FoldLabel::Cp => "CP", skidpad_cont::FoldLabel::Bt => "BT" },
            "params": obj(&pnames, &s.params),
            "state": obj(&c.state_names, &s.state),
            "eigenvalues": s.eigenvalues.iter().map(|e| e.pair()).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "stop_reason": c.branch.stop_summary(),
        "stats": c.branch.stats,
    })
}

/// The map figure: δ at the fold against the second parameter.
pub fn map_figure(title: &str, curves: &[(&[FoldCurve], String)], second: FreeParam) -> Figure {
    let unit = match second {
        FreeParam::Speed => "V [m/s]",
        FreeParam::Mu => "friction scale μ [-]",
        FreeParam::Delta => "δ [rad]",
    };
    let mut panel = Panel {
        title: "fold curves: a stable steady state exists between each ± pair".into(),
        x_label: unit.into(),
        y_label: "δ at the fold [rad]".into(),
        ..Default::default()
    };
    for (ci, (cs, name)) in curves.iter().enumerate() {
        for (k, c) in cs.iter().enumerate() {
            panel.series.push(Series {
                label: (k == 0).then(|| name.clone()),
                points: c
                    .points
                    .iter()
                    .map(|p| (p.params[1], p.params[0]))
                    .collect(),
                style: LineStyle::solid(ci),
            });
            for s in &c.special_points {
                panel.markers.push(Marker {
                    at: (s.params[1], s.params[0]),
                    text: format!(" {:?}", s.label).to_uppercase(),
                    color: ci,
                });
            }
        }
    }
    Figure {
        title: title.into(),
        panels: vec![panel],
        columns: 1,
        size: (1000, 700),
    }
}

/// Writes the curves as CSV files `stem_1.csv`, `stem_2.csv`, ….
pub fn write_curves(dir: &Path, stem: &str, curves: &[FoldCurve]) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for (i, c) in curves.iter().enumerate() {
        let header = [
            c.param_names[0].as_str(),
            c.param_names[1].as_str(),
            "beta",
            "r",
            "eig1_re",
            "eig2_re",
            "bt_test",
        ];
        let rows: Vec<Vec<f64>> = c
            .points
            .iter()
            .map(|p| {
                vec![
                    p.params[0],
                    p.params[1],
                    p.state[0],
                    p.state[1],
                    p.eigenvalues[0].re,
                    p.eigenvalues.get(1).map(|e| e.re).unwrap_or(0.0),
                    p.bt_test,
                ]
            })
            .collect();
        let path = dir.join(format!("{stem}_{}.csv", i + 1));
        write_csv(&path, &header, &rows)?;
        files.push(path);
    }
    Ok(files)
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
            "params": ["delta", second.name()],
            "curves": curves.iter().map(curve_json).collect::<Vec<_>>(),
        }))?;
    } else {
        for (i, c) in curves.iter().enumerate() {
            println!(
                "fold curve {} in ({}, {}): {} points; {}",
                i + 1,
                c.param_names[0],
                c.param_names[1],
                c.points.len(),
                c.branch.stop_summary()
            );
            for s in &c.special_points {
                println!(
                    "  {:?} at {} = {:.9}, {} = {:.9}",
                    s.label, c.param_names[0], s.params[0], c.param_names[1], s.params[1]
                );
            }
            let st = &c.branch.stats;
            println!(
                "  {} Newton iterations, {} Jacobians, {} RHS evaluations, {:.3} ms",
                st.newton_iterations,
                st.evals.jacobian_evals,
                st.evals.rhs_evals,
                st.wall_time_s * 1e3
            );
        }
    }
    for c in &curves {
        eprintln!("skidpad map: {}", c.branch.stop_summary());
    }
    if let Some(dir) = &a.out {
        let stem = format!("map_{}", second.name());
        write_curves(dir, &stem, &curves).map_err(CliError::runtime)?;
        let fig = map_figure(
            &format!("Stability boundary in (δ, {})", second.name()),
            &[(&curves, "open loop".into())],
            second,
        );
        render(&fig, &dir.join(stem)).map_err(CliError::runtime)?;
    }
    Ok(())
}

/// The closed-loop counterpart: the MCS loop's steady states (the reduced system of Fig. 7,
/// linear reference, real plant, the controller designed at each value of the second
/// parameter) are continued in δ over the window at 12 values of the second parameter; a fold
/// there would be a closed-loop stability boundary. Reports, per value, the folds found and the δ
/// range the steady-state curve covers.
fn run_closed_loop_map(a: &MapArgs, second: FreeParam) -> Result<(), CliError> {
    use skidpad_steer::{steady::steady_curve, Plant, Reference, SimSpec, Steering};
    let (car, _) = a.car.load()?;
    let (lo, hi) = windows(a, second, 0.1)?;
    let w = lo.0.abs().max(hi.0.abs());
    let mut rows = Vec::new();
    for k in 0..12 {
        let v = lo.1 + (hi.1 - lo.1) * k as f64 / 11.0;
        let mut c = car;
        match second {
            FreeParam::Speed => c.vehicle.speed = v,
            FreeParam::Mu => c.mu = v,
            FreeParam::Delta => {}
        }
        let mut spec = SimSpec::new(
            a.car.road,
            Steering::Step {
                amplitude: 0.0,
                at: 0.0,
            },
        )
        .controlled(Plant::Real, Reference::Linear);
        spec.car = c;
        let curve = steady_curve(&spec, w).map_err(CliError::runtime)?;
        let lps: Vec<f64> = curve
            .special(skidpad_cont::Label::Lp)
            .map(|s| s.param)
            .collect();
        let (dmin, dmax) = curve
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.param), b.max(p.param))
            });
        rows.push((v, lps, dmin, dmax, curve.stop_summary()));
    }
    if a.json {
        print_json(&json!({
            "params": ["delta", second.name()],
            "controller": "mcs",
            "closed_loop": rows.iter().map(|(v, lps, d0, d1, stop)| json!({
                "params": {second.name(): v},
                "limit_points": lps.iter().map(|d| json!({"delta": d, second.name(): v})).collect::<Vec<_>>(),
                "delta_range": [d0, d1],
                "stop_reason": stop,
            })).collect::<Vec<_>>(),
        }))?;
    } else {
        println!("MCS closed loop (real plant, linear reference): steady states continued in delta over [-{w}, {w}] (existence and folds; their stability at the converged gains is what Fig. 7 of `skidpad paper` checks)");
        for (v, lps, d0, d1, _) in &rows {
            println!(
                "  {} = {v:.4}: {} limit points; steady states for delta in [{d0:+.4}, {d1:+.4}]",
                second.name(),
                lps.len()
            );
        }
    }
    Ok(())
}
