//! `skidpad simulate`.

use crate::commands::prepare_out_dir;
use crate::commands::CarArgs;
use crate::CliError;
use anyhow::anyhow;
use clap::Args;
use serde_json::{json, Map, Value};
use skidpad_mcs::McsWeights;
use skidpad_report::{render, write_csv, Figure, LineStyle, Panel, Series};
use skidpad_sim::{Method, Output};
use skidpad_steer::{
    optimise, run, CarRun, Controller, Plant, Reference, RunStatus, SimSpec, Steering,
    DEFAULT_WEIGHTS,
};
use std::path::{Path, PathBuf};

/// Arguments of `skidpad simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The car: built-in on a road, or from a file.
    #[command(flatten)]
    pub car: CarArgs,
    /// Driver's steering: step:A[@T], ramp:A,D[@T], sine:A,F[@T] or file:PATH.csv (rad, s, Hz).
    #[arg(long, allow_hyphen_values = true)]
    pub steer: String,
    /// Controller: none or mcs.
    #[arg(long, default_value = "none")]
    pub controller: Controller,
    /// MCS reference model: linear (the linearised canonical model) or nonlinear (HFR car).
    #[arg(long, default_value = "linear")]
    pub reference: Reference,
    /// Plant: canonical (Eq. 10), real (Eqs. 1-3) or untransformed (MCS in (beta, r), Fig. 11).
    #[arg(long, default_value = "real")]
    pub plant: Plant,
    /// End time [s].
    #[arg(long, default_value_t = 4.0, allow_hyphen_values = true)]
    pub t_end: f64,
    /// Relative tolerance.
    #[arg(long, default_value_t = 1e-8, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Absolute tolerance.
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    pub atol: f64,
    /// Integrator: dop853 or dopri5.
    #[arg(long, default_value = "dop853")]
    pub method: Method,
    /// Budget of integration steps (accepted + rejected); the run fails cleanly past it.
    #[arg(long, default_value_t = 200_000)]
    pub max_steps: u64,
    /// Sampling interval of the series [s].
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub dt: f64,
    /// MCS integral weight alpha.
    #[arg(long, default_value_t = DEFAULT_WEIGHTS.alpha, allow_hyphen_values = true)]
    pub alpha: f64,
    /// MCS proportional weight beta_w.
    #[arg(long, default_value_t = DEFAULT_WEIGHTS.beta_w, allow_hyphen_values = true)]
    pub beta_w: f64,
    /// MCS leakage sigma (sigma-modification; 0 = off).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub sigma: f64,
    /// Output weights C_e as `c1,c2` (default: [0 1] P; tuned by Nelder-Mead for the untransformed plant).
    #[arg(long, allow_hyphen_values = true)]
    pub c_e: Option<String>,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the series as CSV and the plots as SVG and PNG into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn parse_c_e(s: &str) -> Result<Vec<f64>, CliError> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if v.len() == 2 && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(CliError::usage(anyhow!(
            "--c-e `{s}`: expected two finite numbers `c1,c2`"
        ))),
    }
}

/// Builds the spec from the arguments.
pub fn spec_from(a: &SimulateArgs) -> Result<SimSpec, CliError> {
    let (car, _) = a.car.load()?;
    let steering =
        Steering::parse(&a.steer).map_err(|e| CliError::usage(anyhow!("--steer: {e}")))?;
    let pos = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(CliError::usage(anyhow!(
                "--{name} = {v}: expected a finite positive number"
            )))
        }
    };
    pos("t-end", a.t_end)?;
    pos("rtol", a.rtol)?;
    pos("atol", a.atol)?;
    pos("dt", a.dt)?;
    if a.t_end / a.dt > 1e7 {
        return Err(CliError::usage(anyhow!(
            "--dt {} over --t-end {} gives more than 10^7 samples",
            a.dt,
            a.t_end
        )));
    }
    if a.t_end > 3600.0 {
        return Err(CliError::usage(anyhow!(
            "--t-end {} s: expected at most 3600 s",
            a.t_end
        )));
    }
    let mut spec = SimSpec::new(a.car.road, steering);
    spec.car = car;
    spec.controller = a.controller;
    spec.plant = a.plant;
    spec.reference = a.reference;
    spec.weights = McsWeights {
        alpha: a.alpha,
        beta_w: a.beta_w,
        sigma: a.sigma,
    };
    spec.t_end = a.t_end;
    spec.options.rtol = a.rtol;
    spec.options.atol = a.atol;
    spec.options.method = a.method;
    spec.options.output = Output::Every(a.dt);
    if a.max_steps == 0 {
        return Err(CliError::usage(anyhow!(
            "--max-steps 0: expected at least 1"
        )));
    }
    spec.options.max_steps = a.max_steps;
    if let Some(c) = &a.c_e {
        spec.c_e = Some(parse_c_e(c)?);
    }
    Ok(spec)
}

/// Tunes `C_e` for an untransformed-plant spec without one (Fig. 11's procedure).
pub fn ensure_c_e(spec: &mut SimSpec) -> Result<Option<optimise::Tuned>, CliError> {
    if spec.controller != Controller::Mcs
        || spec.plant != Plant::Untransformed
        || spec.c_e.is_some()
    {
        return Ok(None);
    }
    let mut base = optimise::tuning_spec();
    base.car = spec.car;
    base.weights = spec.weights;
    base.reference = spec.reference;
    let (_, tuned) = optimise::tune_from_design(&base, 100)
        .map_err(|e| CliError::runtime(anyhow!("tuning C_e: {e}")))?;
    spec.c_e = Some(tuned.c_e.clone());
    Ok(Some(tuned))
}

fn run_json(spec: &SimSpec, r: &CarRun, tuned: Option<&optimise::Tuned>) -> Value {
    let mut fs = Map::new();
    for (k, v) in &r.final_state {
        fs.insert(k.clone(), json!(v));
    }
    let s = &r.series;
    let mut series = json!({
        "t": s.t, "beta": s.beta, "r": s.r, "delta": s.delta, "delta_f": s.delta_f, "X": s.x, "Y": s.y,
    });
    if spec.controller == Controller::Mcs {
        let m = series.as_object_mut().expect("object");
        m.insert("k1".into(), json!(s.k1));
        m.insert("k2".into(), json!(s.k2));
        m.insert("k_r".into(), json!(s.k_r));
        m.insert("beta_ref".into(), json!(s.beta_ref));
        m.insert("r_ref".into(), json!(s.r_ref));
    }
    let spin_time = match r.status {
        RunStatus::Spun { t } => Some(t),
        _ => None,
    };
    let reason = match &r.status {
        RunStatus::Failed { reason, .. } => Some(reason.clone()),
        _ => None,
    };
    json!({
        "status": r.status.as_str(),
        "spin_time": spin_time,
        "failure": reason,
        "t_final": r.t_final,
        "final_state": fs,
        "peak_delta_f": r.peak_delta_f,
        "rms_tracking": r.rms_tracking.map(|(b, rr)| json!({"beta": b, "r": rr})),
        "controller": match spec.controller { Controller::Mcs => "mcs", Controller::None => "none" },
        "weights": (spec.controller == Controller::Mcs).then(|| json!({"alpha": spec.weights.alpha, "beta_w": spec.weights.beta_w, "sigma": spec.weights.sigma})),
        "c_e": r.c_e,
        "c_e_tuning": tuned.map(|t| json!({"cost": t.cost, "iterations": t.iterations, "evaluations": t.evaluations})),
        "series": series,
        "stats": r.stats,
    })
}

/// `skidpad simulate`.
pub fn run_simulate(a: &SimulateArgs) -> Result<(), CliError> {
    let mut spec = spec_from(a)?;
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let tuned = ensure_c_e(&mut spec)?;
    let r = run(&spec).map_err(CliError::usage)?;
    if a.json {
        crate::commands::print_json(&run_json(&spec, &r, tuned.as_ref()))?;
    } else {
        print!("{}", summary(&r));
    }
    match &r.status {
        RunStatus::Completed => eprintln!("skidpad simulate: completed at t = {}", r.t_final),
        RunStatus::Spun { t } => {
            eprintln!("skidpad simulate: the car spun (|beta| reached pi/2) at t = {t:.6} s")
        }
        RunStatus::Failed { t, reason } => {
            eprintln!("skidpad simulate: failed at t = {t}: {reason}")
        }
    }
    if let Some(dir) = &a.out {
        write_run(dir, "simulation", &r).map_err(CliError::runtime)?;
        let fig = run_figure(
            "skidpad simulate",
            &[(&r, "run".to_string())],
            spec.controller == Controller::Mcs,
        );
        render(&fig, &dir.join("simulation")).map_err(CliError::runtime)?;
    }
    // A spin is a result (exit 0); a numerical failure is a runtime failure (exit 1), reported
    // after the partial result has been printed and written.
    if let RunStatus::Failed { t, reason } = &r.status {
        return Err(CliError::runtime(anyhow!(
            "the simulation failed at t = {t}: {reason}"
        )));
    }
    Ok(())
}

/// Human-readable summary.
pub fn summary(r: &CarRun) -> String {
    let mut s = format!("status: {}", r.status.as_str());
    if let RunStatus::Spun { t } = r.status {
        s += &format!(" at t = {t:.4} s");
    }
    if let RunStatus::Failed { t, reason } = &r.status {
        s += &format!(" at t = {t:.4} s ({reason})");
    }
    s += &format!("\nt_final = {:.4} s\n", r.t_final);
    for (k, v) in &r.final_state {
        s += &format!("  {k:<14} = {v:+.6e}\n");
    }
    s += &format!("peak |delta_f| = {:.6} rad\n", r.peak_delta_f);
    if let Some((b, rr)) = r.rms_tracking {
        s += &format!("RMS tracking error: beta {b:.3e} rad, r {rr:.3e} rad/s\n");
    }
    if let Some(c) = &r.c_e {
        s += &format!("C_e = [{:.6e}, {:.6e}]\n", c[0], c[1]);
    }
    s += &format!(
        "{} RHS evaluations, {} accepted and {} rejected steps, {:.3} ms\n",
        r.stats.rhs_evals,
        r.stats.accepted_steps,
        r.stats.rejected_steps,
        r.stats.wall_time_s * 1e3
    );
    s
}

/// Writes a run's series as CSV.
pub fn write_run(dir: &Path, stem: &str, r: &CarRun) -> anyhow::Result<PathBuf> {
    let s = &r.series;
    let controlled = !s.k1.is_empty();
    let mut header = vec!["t", "beta", "r", "delta", "delta_f", "X", "Y"];
    if controlled {
        header.extend(["beta_ref", "r_ref", "k1", "k2", "k_r"]);
    }
    let rows: Vec<Vec<f64>> = (0..s.t.len())
        .map(|i| {
            let mut v = vec![
                s.t[i],
                s.beta[i],
                s.r[i],
                s.delta[i],
                s.delta_f[i],
                s.x[i],
                s.y[i],
            ];
            if controlled {
                v.extend([s.beta_ref[i], s.r_ref[i], s.k1[i], s.k2[i], s.k_r[i]]);
            }
            v
        })
        .collect();
    let p = dir.join(format!("{stem}.csv"));
    write_csv(&p, &header, &rows)?;
    Ok(p)
}

/// β(t), r(t), δ_f(t) and the path of several runs.
pub fn run_figure(title: &str, runs: &[(&CarRun, String)], with_reference: bool) -> Figure {
    let mut panels = vec![
        Panel {
            title: "sideslip β(t)".into(),
            x_label: "time [s]".into(),
            y_label: "β [rad]".into(),
            ..Default::default()
        },
        Panel {
            title: "yaw rate r(t)".into(),
            x_label: "time [s]".into(),
            y_label: "r [rad/s]".into(),
            ..Default::default()
        },
        Panel {
            title: "applied steering δ_f(t)".into(),
            x_label: "time [s]".into(),
            y_label: "δ_f [rad]".into(),
            ..Default::default()
        },
        Panel {
            title: "path".into(),
            x_label: "X [m]".into(),
            y_label: "Y [m]".into(),
            ..Default::default()
        },
    ];
    for (i, (r, name)) in runs.iter().enumerate() {
        let s = &r.series;
        let zip =
            |a: &[f64], b: &[f64]| a.iter().copied().zip(b.iter().copied()).collect::<Vec<_>>();
        let mk = |pts, dashed: bool, label: Option<String>| Series {
            label,
            points: pts,
            style: if dashed {
                LineStyle::dashed(i)
            } else {
                LineStyle::solid(i)
            },
        };
        panels[0]
            .series
            .push(mk(zip(&s.t, &s.beta), false, Some(name.clone())));
        panels[1]
            .series
            .push(mk(zip(&s.t, &s.r), false, Some(name.clone())));
        panels[2]
            .series
            .push(mk(zip(&s.t, &s.delta_f), false, Some(name.clone())));
        panels[3]
            .series
            .push(mk(zip(&s.x, &s.y), false, Some(name.clone())));
        if with_reference && !s.beta_ref.is_empty() {
            panels[0].series.push(mk(
                zip(&s.t, &s.beta_ref),
                true,
                Some(format!("{name}: reference")),
            ));
            panels[1].series.push(mk(
                zip(&s.t, &s.r_ref),
                true,
                Some(format!("{name}: reference")),
            ));
        }
    }
    // β settles negative and r positive after a left step: the opposite corners are free.
    panels[0].legend = skidpad_report::Legend::UpperRight;
    panels[1].legend = skidpad_report::Legend::LowerRight;
    Figure {
        title: title.into(),
        panels,
        columns: 2,
        size: (1400, 1000),
    }
}
