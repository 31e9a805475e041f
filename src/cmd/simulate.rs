//! `skidpad simulate`.

use crate::cli::{
    ensure_c_e, note, out, prepare_out_dir, print_json, spec_from, CliError, SimulateArgs,
};
use skidpad_core::validate::short;
use skidpad_output::{json, run_figure, text, write_run};
use skidpad_report::render;
use skidpad_steer::{run, RunStatus};

/// `skidpad simulate`.
pub fn run_simulate(a: &SimulateArgs) -> Result<(), CliError> {
    let mut spec = spec_from(a)?;
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let tuned = ensure_c_e(&mut spec)?;
    let r = run(&spec).map_err(CliError::usage)?;
    if a.json {
        print_json(&json::run(&spec, &r, tuned.as_ref()))?;
    } else {
        out(&text::run_summary(&r))?;
    }
    match &r.status {
        RunStatus::Completed => note(&format!(
            "skidpad simulate: completed at t = {}, |beta| within the sideslip limit",
            r.t_final
        )),
        RunStatus::LostControl { t } => note(&format!(
            "skidpad simulate: lost control (|beta| passed the sideslip limit of {} rad) at t = {t:.6} s; the run completed",
            short(spec.sideslip_limit)
        )),
        RunStatus::Spun { t } => note(&format!(
            "skidpad simulate: the car spun (|beta| reached pi/2) at t = {t:.6} s"
        )),
        RunStatus::Failed { t, reason } => note(&format!(
            "skidpad simulate: failed at t = {} s: {reason}",
            short(*t)
        )),
    }
    if let Some(dir) = &a.out {
        write_run(dir, "simulation", &r).map_err(CliError::runtime)?;
        let car = a.car.title();
        let label = match (spec.mcs(), spec.baseline()) {
            (Some(m), _) => format!(
                "MCS, {} plant, {} reference, {} actuator",
                m.plant.as_str(),
                m.reference.as_str(),
                spec.car.actuator.model.as_str()
            ),
            (None, Some(_)) => format!(
                "{}, real plant, {} actuator",
                spec.controller().as_str().to_uppercase(),
                spec.car.actuator.model.as_str()
            ),
            (None, None) => format!("no controller, {} plant", spec.plant().as_str()),
        };
        let fig = run_figure(
            &format!(
                "{car}, steering {}, V = {} m/s",
                a.steer,
                short(spec.car.vehicle.speed)
            ),
            &[(&r, label)],
            spec.has_controller(),
        );
        render(&fig, &dir.join("simulation")).map_err(CliError::runtime)?;
    }
    // A spin is a result (exit 0); a numerical failure is a runtime failure (exit 1), reported
    // after the partial result has been printed and written.
    if let RunStatus::Failed { t, reason } = &r.status {
        return Err(CliError::runtime(anyhow::anyhow!(
            "the simulation failed at t = {} s: {reason}",
            short(*t)
        )));
    }
    Ok(())
}
