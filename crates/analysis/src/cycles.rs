//! Limit cycles by simulation: the period and extrema of the orbit a trajectory settles on,
//! measured on the integrator's dense output — the independent check of a cycle found by
//! continuation ([`skidpad_cont::cycles_from_hopf`]).

use serde::{Deserialize, Serialize};
use skidpad_core::root::illinois;
use skidpad_core::System;
use skidpad_sim::{Constant, Failure, Method, SimError, SimOptions, SimStats, Solver, StepOutcome};
use std::time::Instant;

/// How to measure a cycle by simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleSimSpec {
    /// Time integrated before measuring (to let the trajectory settle on the cycle).
    pub settle: f64,
    /// The state whose upward crossings of `level` define the Poincaré section.
    pub section: usize,
    /// The section's level.
    pub level: f64,
    /// The measurement ends when two successive periods agree to this relative tolerance.
    pub period_tol: f64,
    /// Longest time integrated (settling included).
    pub t_max: f64,
    /// Relative tolerance of the integrator (DOP853).
    pub rtol: f64,
    /// Absolute tolerance of the integrator.
    pub atol: f64,
}

impl Default for CycleSimSpec {
    fn default() -> Self {
        Self {
            settle: 0.0,
            section: 0,
            level: 0.0,
            period_tol: 1e-10,
            t_max: 1e4,
            rtol: 1e-12,
            atol: 1e-14,
        }
    }
}

/// The cycle a trajectory settled on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulatedCycle {
    /// Time between the last two upward crossings of the section.
    pub period: f64,
    /// Change of the period over the last revolution (absolute).
    pub period_change: f64,
    /// Minimum of each state over the last revolution.
    pub min: Vec<f64>,
    /// Maximum of each state over the last revolution.
    pub max: Vec<f64>,
    /// The state at the last crossing.
    pub at_section: Vec<f64>,
    /// The time of the last crossing.
    pub t_section: f64,
    /// Revolutions measured.
    pub revolutions: usize,
    /// Integrator work (wall time included).
    pub stats: SimStats,
}

/// Why no cycle was measured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CycleSimError {
    /// The specification or the initial state is invalid.
    #[error(transparent)]
    Invalid(#[from] SimError),
    /// A specification field is out of range.
    #[error("cycle simulation `{name}` = {value}: expected {expected}")]
    InvalidOption {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
    /// The integration failed.
    #[error("the integration failed at t = {t}: {failure}")]
    Failed {
        /// When.
        t: f64,
        /// Why.
        failure: Failure,
    },
    /// The trajectory did not settle on a cycle by `t_max`.
    #[error("no periodic orbit measured by t = {t_max}: {crossings} crossings of the section after settling, last period change {change:.3e}")]
    NotPeriodic {
        /// The time limit.
        t_max: f64,
        /// Upward crossings seen after settling.
        crossings: usize,
        /// The last relative change of the period (infinite with fewer than three crossings).
        change: f64,
    },
}

/// Integrates `sys` at fixed `params` from `x0` and measures the cycle it settles on: the period
/// between upward crossings of `x[section] = level` (located on the dense output), and every
/// state's extrema over the last revolution (at the zeros of `x_i'`, located the same way).
pub fn simulate_cycle<M: System>(
    sys: &M,
    params: &[f64],
    x0: &[f64],
    spec: &CycleSimSpec,
) -> Result<SimulatedCycle, CycleSimError> {
    let start = Instant::now();
    let n = sys.n_states();
    if spec.section >= n {
        return Err(CycleSimError::InvalidOption {
            name: "section",
            value: spec.section as f64,
            expected: "a state index",
        });
    }
    for (name, v) in [
        ("period_tol", spec.period_tol),
        ("t_max", spec.t_max),
        ("rtol", spec.rtol),
        ("atol", spec.atol),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CycleSimError::InvalidOption {
                name,
                value: v,
                expected: "a finite positive number",
            });
        }
    }
    if !(spec.settle.is_finite() && spec.settle >= 0.0 && spec.settle < spec.t_max) {
        return Err(CycleSimError::InvalidOption {
            name: "settle",
            value: spec.settle,
            expected: "a time in [0, t_max)",
        });
    }
    if !spec.level.is_finite() {
        return Err(CycleSimError::InvalidOption {
            name: "level",
            value: spec.level,
            expected: "a finite number",
        });
    }
    let input = Constant(params.to_vec());
    let opts = SimOptions {
        method: Method::Dop853,
        rtol: spec.rtol,
        atol: spec.atol,
        max_steps: u64::MAX,
        ..Default::default()
    };
    let mut solver = Solver::new(sys, &input, x0, 0.0, spec.t_max, &opts)?;
    let a = spec.section;
    let mut y_old = x0.to_vec();
    let mut f_old = vec![0.0; n];
    let mut f_new = vec![0.0; n];
    sys.rhs(x0, params, &mut f_old);
    let mut buf = vec![0.0; n];
    let mut crossings: Vec<(f64, Vec<f64>)> = Vec::new();
    let (mut lo, mut hi) = (vec![f64::INFINITY; n], vec![f64::NEG_INFINITY; n]);
    let mut change = f64::INFINITY;
    loop {
        let (t_old, t) = match solver.step() {
            Ok(StepOutcome::Accepted { t_old, t }) => (t_old, t),
            Ok(StepOutcome::Finished) => {
                return Err(CycleSimError::NotPeriodic {
                    t_max: spec.t_max,
                    crossings: crossings.len(),
                    change,
                })
            }
            Err(failure) => {
                return Err(CycleSimError::Failed {
                    t: solver.t(),
                    failure,
                })
            }
        };
        let y = solver.y().to_vec();
        sys.rhs(&y, params, &mut f_new);
        if t_old >= spec.settle {
            // extrema of each state inside the step: zeros of x_i'
            for i in 0..n {
                if f_old[i] * f_new[i] < 0.0 {
                    let mut dx = |s: f64| -> Result<f64, ()> {
                        solver.interpolate(s, &mut buf).map_err(|_| ())?;
                        let mut d = vec![0.0; n];
                        sys.rhs(&buf, params, &mut d);
                        Ok(d[i])
                    };
                    if let Ok(root) = illinois(
                        &mut dx,
                        (t_old, t),
                        (f_old[i], f_new[i]),
                        |w, x| w <= 1e-15 * x.abs().max(1.0),
                        60,
                    ) {
                        if solver.interpolate(root.x(), &mut buf).is_ok() {
                            lo[i] = lo[i].min(buf[i]);
                            hi[i] = hi[i].max(buf[i]);
                        }
                    }
                }
                lo[i] = lo[i].min(y[i]);
                hi[i] = hi[i].max(y[i]);
            }
            let (ga, gb) = (y_old[a] - spec.level, y[a] - spec.level);
            if ga < 0.0 && gb >= 0.0 {
                let mut g = |s: f64| -> Result<f64, ()> {
                    solver.interpolate(s, &mut buf).map_err(|_| ())?;
                    Ok(buf[a] - spec.level)
                };
                let root = illinois(
                    &mut g,
                    (t_old, t),
                    (ga, gb),
                    |w, x| w <= 1e-15 * x.abs().max(1.0),
                    60,
                )
                .map_err(|_| CycleSimError::Failed {
                    t,
                    failure: Failure::NonFinite,
                })?;
                let tc = root.x();
                solver.interpolate(tc, &mut buf).ok();
                crossings.push((tc, buf.clone()));
                // a revolution ends here: keep its extrema, start the next one's
                let last_lo = std::mem::replace(&mut lo, y.clone());
                let last_hi = std::mem::replace(&mut hi, y.clone());
                let k = crossings.len();
                if k >= 3 {
                    let t1 = crossings[k - 1].0 - crossings[k - 2].0;
                    let t0 = crossings[k - 2].0 - crossings[k - 3].0;
                    change = (t1 - t0).abs();
                    if change <= spec.period_tol * t1 {
                        let mut stats = solver.stats();
                        stats.wall_time_s = start.elapsed().as_secs_f64();
                        return Ok(SimulatedCycle {
                            period: t1,
                            period_change: change,
                            min: last_lo,
                            max: last_hi,
                            at_section: crossings[k - 1].1.clone(),
                            t_section: crossings[k - 1].0,
                            revolutions: k - 1,
                            stats,
                        });
                    }
                }
            }
        }
        y_old = y;
        std::mem::swap(&mut f_old, &mut f_new);
    }
}
