//! The JSON documents of skidpad's results, as the command line prints them (`--json`) and
//! the other clients read them. [`check_finite`] guards every document: JSON has no NaN, and
//! serde_json would write one as `null`.

use crate::named;
use serde_json::{json, Map, Value};
use skidpad_analysis::Portrait;
use skidpad_cont::{Branch, FoldCurve, FoldLabel};
use skidpad_steer::steady::ClosedLoopSlice;
use skidpad_steer::{optimise, CarRun, RunStatus, SimSpec};
use skidpad_study::bench::BenchReport;
use skidpad_vehicle::{ModelKind, Param};

/// A `null` (a non-finite number) at a path of a document.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("refusing to print JSON: a non-finite value at {0}")]
pub struct NonFinite(pub String);

/// The object fields of skidpad's JSON documents that are optional: `null` there means "does
/// not exist for this result" (no spin, no controller, no normal form, ...). A `null` anywhere
/// else is a NaN or an infinity that serde_json turned into `null`.
pub const OPTIONAL_FIELDS: &[&str] = &[
    "stable_index",
    "spin_time",
    "lost_control_at",
    "failure",
    "rms_tracking",
    "weights",
    "c_e",
    "c_e_tuning",
    "baseline",
    "yaw_limit",
    "a_y_bound",
    "riccati_residual",
    "actuator",
    "anti_windup",
    "label",
    "normal_form",
    "frequency",
    "forward",
    "backward",
    "rhs_evals",
    "bare_rhs_s",
    "overhead_ratio",
    "chained_rhs_s",
    "chained_ratio",
    "load_average",
    "second_tangent",
    "unstable_before",
    "unstable_after",
    "lower",
    "upper",
    "switched_at",
    "yaw_rate_peak_time",
    "a",
    "ratio_1_0",
    "ratio_1_75",
    "lateral_displacement",
    "characteristic_speed",
    "critical_speed",
    // `fixed` of `continue --json`: the free parameter's entry is null.
    "delta",
    "speed",
    "mu",
];

/// Checks that `doc` holds no `null` but in an [`OPTIONAL_FIELDS`] field.
pub fn check_finite(doc: &Value) -> Result<(), NonFinite> {
    fn walk(v: &Value, path: &str) -> Result<(), NonFinite> {
        match v {
            Value::Array(a) => a.iter().enumerate().try_for_each(|(i, x)| {
                if x.is_null() {
                    Err(NonFinite(format!("{path}[{i}]")))
                } else {
                    walk(x, &format!("{path}[{i}]"))
                }
            }),
            Value::Object(m) => m.iter().try_for_each(|(k, x)| {
                if x.is_null() && !OPTIONAL_FIELDS.contains(&k.as_str()) {
                    Err(NonFinite(format!("{path}.{k}")))
                } else {
                    walk(x, &format!("{path}.{k}"))
                }
            }),
            _ => Ok(()),
        }
    }
    walk(doc, "$")
}

/// The special points of a branch as `skidpad continue --json` lists them (label, param, state
/// by name, eigenvalues, normal form, frequency, residual, index, status, second tangent, the
/// stability on either side and what the label means).
pub fn special_points(b: &Branch) -> Vec<Value> {
    b.special_points
        .iter()
        .map(|s| {
            let (before, after) = b.sides(s);
            json!({
                "label": s.label.as_str(),
                "param": s.param,
                "state": named(&b.state_names, &s.state),
                "eigenvalues": s.eigenvalues.iter().map(|e| e.pair()).collect::<Vec<_>>(),
                "normal_form": s.normal_form,
                "frequency": s.frequency,
                "residual": s.residual,
                "index": s.index,
                "status": s.status,
                "second_tangent": s.second_tangent,
                "unstable_before": before.map(|p| p.unstable_dim()),
                "unstable_after": after.map(|p| p.unstable_dim()),
                "meaning": crate::text::meaning(s),
            })
        })
        .collect()
}

/// The JSON document of `skidpad continue --json`.
pub fn branch(b: &Branch, car: &str, model: ModelKind) -> Value {
    let pts: Vec<Value> = b
        .points
        .iter()
        .map(|p| {
            json!({
                "param": p.param,
                "state": named(&b.state_names, &p.state),
                "stable": p.stable,
                "eigenvalues": p.eigenvalues.iter().map(|e| e.pair()).collect::<Vec<_>>(),
                "arclength": p.arclength,
                "label": p.label.map(|l| l.as_str()),
            })
        })
        .collect();
    let sps = special_points(b);
    json!({
        "car": car,
        "model": model.as_str(),
        "param_name": b.param_name,
        "state_names": b.state_names,
        "points": pts,
        "special_points": sps,
        "stop_reason": b.stop_summary(),
        "stop_reasons": { "forward": b.stop_forward, "backward": b.stop_backward },
        "stats": b.stats,
    })
}

/// The document of `skidpad simulate --json`: status, final state, metrics, weights, the
/// series and the solver statistics.
pub fn run(spec: &SimSpec, r: &CarRun, tuned: Option<&optimise::Tuned>) -> Value {
    let mut fs = Map::new();
    for (k, v) in &r.final_state {
        fs.insert(k.clone(), json!(v));
    }
    let s = &r.series;
    let mut series = json!({
        "t": s.t, "beta": s.beta, "r": s.r, "delta": s.delta, "delta_f": s.delta_f, "X": s.x, "Y": s.y,
    });
    let m = series.as_object_mut().expect("object");
    if spec.mcs().is_some() {
        m.insert("k1".into(), json!(s.k1));
        m.insert("k2".into(), json!(s.k2));
        m.insert("k_r".into(), json!(s.k_r));
    }
    if spec.has_controller() {
        m.insert("beta_ref".into(), json!(s.beta_ref));
        m.insert("r_ref".into(), json!(s.r_ref));
    }
    let spin_time = match r.status {
        RunStatus::Spun { t } => Some(t),
        _ => None,
    };
    let reason = match &r.status {
        RunStatus::Failed { reason, .. } => Some(reason.to_string()),
        _ => None,
    };
    json!({
        "status": r.status.as_str(),
        "spin_time": spin_time,
        "lost_control_at": r.lost_control_at,
        "sideslip_limit": spec.sideslip_limit,
        "failure": reason,
        "t_final": r.t_final,
        "final_state": fs,
        "peak_delta_f": r.peak_delta_f,
        "peak_delta_f_rate": r.peak_delta_f_rate,
        "saturated_time": r.saturated_time,
        // The limits only where they act.
        "actuator": spec.has_controller().then(|| if spec.car.actuator.limited() {
            json!({
                "model": "limited",
                "max_angle": spec.car.actuator.max_angle,
                "max_rate": spec.car.actuator.max_rate,
                "time_constant": spec.car.actuator.time_constant,
            })
        } else {
            json!({"model": "ideal"})
        }),
        "anti_windup": match (spec.mcs(), spec.baseline()) {
            _ if !spec.car.actuator.limited() => None,
            (Some(m), _) => Some(m.anti_windup.as_str()),
            (None, Some(b)) => Some(b.anti_windup.as_str()),
            (None, None) => None,
        },
        "rms_tracking": r.rms_tracking.map(|t| json!({"beta": t.beta, "r": t.r})),
        "controller": spec.controller().as_str(),
        "weights": spec.mcs().map(|m| json!({"alpha": m.weights.alpha, "beta_w": m.weights.beta_w, "sigma": m.weights.sigma})),
        "c_e": r.c_e,
        "baseline": spec.baseline().zip(r.baseline.as_ref()).map(|(cfg, d)| {
            let mut o = match cfg.law {
                skidpad_steer::baseline::Law::Pi(g) => json!({"law": "pi", "kp": g.kp, "ki": g.ki}),
                skidpad_steer::baseline::Law::Lqr(w) => json!({"law": "lqr", "q": w.q, "r": w.r}),
            };
            let m = o.as_object_mut().expect("object");
            m.insert("gains".into(), json!({"k_beta": d.k[0], "k_r": d.k[1], "k_zeta": d.k[2]}));
            m.insert("yaw_limit".into(), json!(cfg.yaw_limit));
            m.insert("a_y_bound".into(), json!(d.a_y_bound));
            m.insert("riccati_residual".into(), json!(d.riccati_residual));
            m.insert("closed_loop_abscissa".into(), json!(d.closed_loop_abscissa));
            o
        }),
        "c_e_tuning": tuned.map(|t| json!({"cost": t.cost, "iterations": t.iterations, "evaluations": t.evaluations})),
        "series": series,
        "stats": r.stats,
    })
}

/// One fold curve of `skidpad map --json`.
pub fn fold_curve(c: &FoldCurve) -> Value {
    let obj = named;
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
            "label": match s.label { FoldLabel::Cp => "CP", FoldLabel::Bt => "BT" },
            "params": obj(&pnames, &s.params),
            "state": obj(&c.state_names, &s.state),
            "eigenvalues": s.eigenvalues.iter().map(|e| e.pair()).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "stop_reason": c.branch.stop_summary(),
        "stats": c.branch.stats,
    })
}

/// A Hopf curve: `(δ, second)` and the state and frequency at each point.
pub fn hopf_curve(c: &skidpad_cont::HopfCurve) -> Value {
    let pnames = [c.param_names[0].clone(), c.param_names[1].clone()];
    json!({
        "points": c.points.iter().map(|p| json!({
            "params": named(&pnames, &p.params),
            "state": p.state,
            "omega": p.omega,
        })).collect::<Vec<_>>(),
        "stop_reason": c.branch.stop_summary(),
        "stats": c.branch.stats,
    })
}

/// The stability region's grid: per value of the second parameter, whether straight-ahead
/// driving is stable and each edge (`delta`, `kind`), with the engine's statistics.
pub fn region(r: &skidpad_analysis::StabilityRegion) -> Value {
    let edge = |e: &Option<skidpad_analysis::Edge>| {
        e.as_ref()
            .map(|e| json!({ "delta": e.delta(), "kind": e.kind() }))
    };
    json!({
        "second": r.second.as_str(),
        "delta_window": [r.delta_window.0, r.delta_window.1],
        "bounded_by": r.boundary_labels().iter().map(|l| l.as_str()).collect::<Vec<_>>(),
        "empty": r.is_empty(),
        "rows": r.rows.iter().map(|row| json!({
            "value": row.value,
            "straight_ahead_stable": row.straight_stable,
            "lower": edge(&row.lower),
            "upper": edge(&row.upper),
            "stats": row.stats,
        })).collect::<Vec<_>>(),
    })
}

/// The document of `skidpad portrait --json` (car portrait at steering `delta`).
pub fn portrait(pt: &Portrait, delta: f64) -> Value {
    let w = pt.window;
    json!({
        "delta": delta,
        "window": {"beta": [w[0].0, w[0].1], "r": [w[1].0, w[1].1]},
        "equilibria": pt.equilibria.iter().map(|e| json!({"state": {"beta": e.state[0], "r": e.state[1]}, "type": e.kind, "eigenvalues": e.eigenvalues.iter().map(|x| x.pair()).collect::<Vec<_>>()})).collect::<Vec<_>>(),
        "separatrices": pt.separatrices.iter().map(|s| json!({"saddle": s.saddle, "manifold": if s.stable { "stable" } else { "unstable" }, "points": s.points.len(), "end": {"beta": s.points.last().map(|q| q[0]), "r": s.points.last().map(|q| q[1])}})).collect::<Vec<_>>(),
        "basin": {"grid": pt.basin.grid, "fraction": pt.basin.fraction, "area": pt.basin.area},
    })
}

/// The whole portrait for a client that draws it (the explorer): [`portrait`]'s document with
/// every separatrix's points (`beta`, `r` arrays) and the basin's cells as a string of `0`/`1`,
/// row-major with β fastest, row 0 at the lowest `r`.
pub fn portrait_data(pt: &Portrait, delta: f64) -> Value {
    let mut doc = portrait(pt, delta);
    let seps: Vec<Value> = pt
        .separatrices
        .iter()
        .map(|s| {
            json!({
                "saddle": s.saddle,
                "manifold": if s.stable { "stable" } else { "unstable" },
                "beta": s.points.iter().map(|q| q[0]).collect::<Vec<_>>(),
                "r": s.points.iter().map(|q| q[1]).collect::<Vec<_>>(),
            })
        })
        .collect();
    let cells: String = pt
        .basin
        .cells
        .iter()
        .map(|&c| if c { '1' } else { '0' })
        .collect();
    let m = doc.as_object_mut().expect("object");
    m.insert("separatrices".into(), Value::Array(seps));
    m.insert(
        "basin".into(),
        json!({"grid": pt.basin.grid, "fraction": pt.basin.fraction, "area": pt.basin.area, "cells": cells}),
    );
    m.insert("stable_index".into(), json!(pt.stable_index));
    doc
}

/// The document of `skidpad test iso4138 --json`.
pub fn iso4138(r: &skidpad_analysis::Iso4138, name: &str) -> Value {
    json!({
        "car": name,
        "units": "SI: angles rad, rates rad/s, a_y m/s², gradients rad/(m/s²); K also in deg/g",
        "speed": r.speed,
        "wheelbase": r.wheelbase,
        "ends_at_special_point": r.ends_at_special_point,
        "understeer_gradient": {"rad_per_m_s2": r.k0, "deg_per_g": skidpad_analysis::Iso4138::deg_per_g(r.k0), "linear_formula_rad_per_m_s2": r.k0_linear},
        "characteristic_speed": r.characteristic_speed,
        "critical_speed": r.critical_speed,
        "max_a_y": r.max_a_y,
        "turns": r.turns.iter().map(|t| json!({
            "a_y": t.a_y, "delta": t.delta, "beta": t.beta, "r": t.r,
            "steer_gradient": t.steer_gradient, "understeer_gradient": t.understeer,
            "sideslip_gradient": t.sideslip_gradient,
        })).collect::<Vec<_>>(),
        "stats": r.branch.stats,
    })
}

/// The document of `skidpad test iso7401 --json`.
#[allow(clippy::too_many_arguments)]
pub fn iso7401(
    car: &str,
    speed: f64,
    amplitude: f64,
    amplitude_from: &str,
    controller: skidpad_steer::Controller,
    ramp: f64,
    metrics: &skidpad_steer::iso7401::StepMetrics,
    run: &skidpad_steer::CarRun,
) -> Value {
    json!({
        "car": car,
        "speed": speed,
        "amplitude": amplitude,
        "amplitude_from": amplitude_from,
        "controller": controller.as_str(),
        "ramp": ramp,
        "metrics": metrics,
        "stats": run.stats,
    })
}

/// The document of `skidpad test sine-dwell --json`.
pub fn sine_with_dwell(
    car: &str,
    controller: skidpad_steer::Controller,
    steering_ratio: f64,
    t: &skidpad_steer::swd::SineWithDwell,
) -> Value {
    json!({
        "car": car,
        "units": "handwheel angles (a, amplitude) rad, yaw rate rad/s, lateral displacement m, ratios 1 = 100 %",
        "speed": skidpad_steer::swd::SPEED,
        "controller": controller.as_str(),
        "steering_ratio": steering_ratio,
        "benchmark": t.benchmark,
        "runs": t.runs,
        "pass": !t.runs.is_empty() && t.runs.iter().all(|r| r.pass),
    })
}

/// The document of `skidpad bench --json`.
pub fn bench(report: &BenchReport) -> Value {
    let probs: Vec<_> = report
        .problems
        .iter()
        .map(|p| {
            json!({
                "name": p.name, "median_s": p.timing.median, "min_s": p.timing.min,
                "median_c": p.timing.median / p.c_s, "c_s": p.c_s,
                "repeats": p.timing.repeats, "rhs_evals": p.rhs_evals, "bare_rhs_s": p.bare_rhs_s,
                "overhead_ratio": p.overhead_ratio(), "chained_rhs_s": p.chained_rhs_s,
                "chained_ratio": p.chained_ratio(), "note": p.note,
            })
        })
        .collect();
    json!({
        "c_s": report.c,
        "load_average": report.load,
        "problems": probs,
        "sweep": {
            "runs": report.sweep_runs,
            "timings": report.sweep.iter().map(|t| json!({
                "threads": t.threads, "wall_s": t.wall_s, "wall_c": t.wall_c,
                "repeats_s": t.repeats_s, "repeats_c_s": t.repeats_c,
            })).collect::<Vec<_>>(),
        },
    })
}

/// The document of `skidpad map --controller mcs --json`: the closed loop's steady states per
/// value of the second parameter.
pub fn closed_loop_scan(rows: &[ClosedLoopSlice], second: Param) -> Value {
    let name = second.as_str();
    json!({
        "params": ["delta", name],
        "controller": "mcs",
        "closed_loop": rows.iter().map(|s| json!({
            "params": {name: s.value},
            "limit_points": s.limit_points().iter().map(|d| json!({"delta": d, name: s.value})).collect::<Vec<_>>(),
            "delta_range": [s.delta_range().0, s.delta_range().1],
            "stop_reason": s.curve.stop_summary(),
        })).collect::<Vec<_>>(),
    })
}

/// The document of `skidpad cycles --json`: the equilibrium branch (as `skidpad continue`'s
/// `points` and `special_points`) and every cycle branch with its Hopf origin, its points
/// (period, extrema, multipliers, stability), special points, stop reason and statistics.
pub fn cycles(
    equilibria: &Branch,
    branches: &[skidpad_cont::CycleBranch],
    failed: &[(f64, String)],
    car: &str,
    param_names: &[String],
) -> Value {
    let eq_points: Vec<Value> = equilibria
        .points
        .iter()
        .map(|p| {
            json!({
                "param": p.param,
                "state": named(&equilibria.state_names, &p.state),
                "stable": p.stable,
                "label": p.label.map(|l| l.as_str()),
            })
        })
        .collect();
    let cyc: Vec<Value> = branches
        .iter()
        .map(|b| {
            let pts: Vec<Value> = b
                .points
                .iter()
                .map(|p| {
                    json!({
                        "param": p.param,
                        "period": p.period,
                        "l2_norm": p.l2_norm,
                        "min": named(&b.state_names, &p.min),
                        "max": named(&b.state_names, &p.max),
                        "multipliers": p.multipliers.iter().map(|m| m.pair()).collect::<Vec<_>>(),
                        "max_multiplier": crate::largest_multiplier(p),
                        "trivial_error": p.trivial_error,
                        "multipliers_trusted": p.multipliers_trusted,
                        "stable": p.stable,
                        "label": p.label.map(|l| l.as_str()),
                    })
                })
                .collect();
            let sps: Vec<Value> = b
                .special_points
                .iter()
                .map(|s| {
                    json!({
                        "label": s.label.as_str(),
                        "index": s.index,
                        "param": s.param,
                        "period": s.period,
                        "multipliers": s.multipliers.iter().map(|m| m.pair()).collect::<Vec<_>>(),
                        "test_value": s.test_value,
                        "status": s.status,
                        "iterations": s.iterations,
                    })
                })
                .collect();
            json!({
                "hopf": b.hopf,
                "points": pts,
                "special_points": sps,
                "stop_reason": b.stop.describe(&b.param_name),
                "stop": b.stop,
                "stats": b.stats,
            })
        })
        .collect();
    json!({
        "car": car,
        "param_name": equilibria.param_name,
        "state_names": equilibria.state_names,
        "params": named(param_names, &equilibria.params),
        "equilibria": {
            "points": eq_points,
            "special_points": special_points(equilibria),
            "stop_reason": equilibria.stop_summary(),
            "stats": equilibria.stats,
        },
        "cycles": cyc,
        "failed": failed.iter().map(|(p, e)| json!({"param": p, "error": e})).collect::<Vec<_>>(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nan_in_an_object_field_is_refused_an_absent_option_is_not() {
        let ok = json!({"spin_time": null, "peak_delta_f": 0.5});
        assert!(check_finite(&ok).is_ok());
        let nan = json!({"spin_time": null, "peak_delta_f": f64::NAN});
        assert_eq!(
            check_finite(&nan).unwrap_err().to_string(),
            "refusing to print JSON: a non-finite value at $.peak_delta_f"
        );
        assert!(check_finite(&json!({"series": {"t": [0.0, f64::INFINITY]}})).is_err());
    }
}
