//! `skidpad simulate`.

use crate::cli::{ensure_c_e, prepare_out_dir, print_json, spec_from, CliError, SimulateArgs};
use serde_json::{json, Map, Value};
use skidpad_figures::{run_figure, write_run};
use skidpad_report::render;
use skidpad_steer::{optimise, run, CarRun, Controller, RunStatus, SimSpec};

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
        "rms_tracking": r.rms_tracking.map(|t| json!({"beta": t.beta, "r": t.r})),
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
        print_json(&run_json(&spec, &r, tuned.as_ref()))?;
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
        return Err(CliError::runtime(anyhow::anyhow!(
            "the simulation failed at t = {t}: {reason}"
        )));
    }
    Ok(())
}

/// Human-readable summary.
fn summary(r: &CarRun) -> String {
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
    if let Some(t) = r.rms_tracking {
        s += &format!(
            "RMS tracking error: beta {:.3e} rad, r {:.3e} rad/s\n",
            t.beta, t.r
        );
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
