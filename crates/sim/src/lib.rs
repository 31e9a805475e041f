//! # skidpad-sim — time simulation
//!
//! Adaptive explicit Runge–Kutta integration of any [`skidpad_core::System`] driven by a
//! time-varying parameter vector (the steering program): Dormand–Prince 5(4) and 8(5,3)
//! ([`Method`]), dense output, terminal events located to round-off on the dense output,
//! restarts at input discontinuities, a step budget and clean failure reporting (step-size
//! collapse, non-finite state) as a [`Status`], never a panic.

mod rk;
mod tableau;

use rk::{StepResult, Stepper};
use serde::{Deserialize, Serialize};
use skidpad_core::System;
use std::time::Instant;
pub use tableau::Method;

/// A time-varying parameter vector `p(t)`, with the times where it jumps.
pub trait Input {
    /// Writes `p(t)` into `p` (which holds the system's parameters).
    fn params(&self, t: f64, p: &mut [f64]);
    /// Times where `p` or its derivative jumps; the integrator restarts there.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }
}

/// Constant parameters.
#[derive(Debug, Clone)]
pub struct Constant(pub Vec<f64>);

impl Input for Constant {
    fn params(&self, _t: f64, p: &mut [f64]) {
        p.copy_from_slice(&self.0);
    }
}

/// A terminal event: integration stops where `value` crosses zero (either direction).
pub trait Event {
    /// Short name reported in the status (e.g. `spun`).
    fn name(&self) -> &str;
    /// The event function `g(t, y)`.
    fn value(&self, t: f64, y: &[f64]) -> f64;
}

/// What to record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Output {
    /// Every accepted step.
    Steps,
    /// On the grid `t0 + k dt` (dense output), plus the final point.
    Every(f64),
    /// Only the final point.
    End,
}

/// Integrator options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimOptions {
    /// Method.
    pub method: Method,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step.
    pub h_max: f64,
    /// Budget of attempted steps.
    pub max_steps: u64,
    /// What to record.
    pub output: Output,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            method: Method::Dop853,
            rtol: 1e-8,
            atol: 1e-10,
            h_max: f64::INFINITY,
            max_steps: 200_000,
            output: Output::Every(0.01),
        }
    }
}

/// Invalid simulation input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// An option is out of range.
    #[error("`{name}` = {value}: expected {expected}")]
    InvalidOption {
        /// Option name (`rtol`, `atol`, `dt`, `t_end`, ...).
        name: &'static str,
        /// Value given.
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
    /// The initial state has the wrong length or a non-finite entry.
    #[error("initial state: {0}")]
    InitialState(String),
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Status {
    /// Reached the end time.
    Completed,
    /// A terminal event fired.
    Event {
        /// The event's name.
        name: String,
        /// Its time, located on the dense output.
        t: f64,
    },
    /// Numerical failure.
    Failed {
        /// Time reached.
        t: f64,
        /// Cause.
        reason: String,
    },
}

/// Solver statistics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SimStats {
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Accepted steps.
    pub accepted_steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Wall time in seconds.
    pub wall_time_s: f64,
}

/// A simulated trajectory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Sample times.
    pub t: Vec<f64>,
    /// States at the sample times (row per sample).
    pub y: Vec<Vec<f64>>,
    /// How the run ended.
    pub status: Status,
    /// Work done.
    pub stats: SimStats,
}

impl Trajectory {
    /// The last recorded time.
    pub fn t_final(&self) -> f64 {
        *self.t.last().unwrap_or(&f64::NAN)
    }
    /// The last recorded state.
    pub fn final_state(&self) -> &[f64] {
        self.y.last().map(|v| v.as_slice()).unwrap_or(&[])
    }
}

fn check_pos(name: &'static str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::InvalidOption {
            name,
            value: v,
            expected: "a finite positive number",
        })
    }
}

/// Integrates `y' = F(y, p(t))` from `y0` at `t0` to `t_end`.
pub fn simulate<M: System, I: Input>(
    sys: &M,
    input: &I,
    y0: &[f64],
    t0: f64,
    t_end: f64,
    opts: &SimOptions,
    events: &[&dyn Event],
) -> Result<Trajectory, SimError> {
    let clock = Instant::now();
    check_pos("rtol", opts.rtol)?;
    check_pos("atol", opts.atol)?;
    if opts.rtol < 1e-15 {
        return Err(SimError::InvalidOption {
            name: "rtol",
            value: opts.rtol,
            expected: "at least 1e-15 (below round-off)",
        });
    }
    if opts.h_max.is_nan() || opts.h_max <= 0.0 {
        return Err(SimError::InvalidOption {
            name: "h_max",
            value: opts.h_max,
            expected: "a positive number",
        });
    }
    if let Output::Every(dt) = opts.output {
        check_pos("dt", dt)?;
    }
    if !t0.is_finite() || !t_end.is_finite() || t_end <= t0 {
        return Err(SimError::InvalidOption {
            name: "t_end",
            value: t_end,
            expected: "a finite end time after the start time",
        });
    }
    let n = sys.n_states();
    if y0.len() != n {
        return Err(SimError::InitialState(format!(
            "length {}, expected {n}",
            y0.len()
        )));
    }
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(SimError::InitialState("non-finite entry".into()));
    }
    let mut p = vec![0.0; sys.n_params()];
    let mut bps: Vec<f64> = input
        .breakpoints()
        .into_iter()
        .filter(|b| *b > t0 && *b < t_end)
        .collect();
    bps.sort_by(f64::total_cmp);
    bps.dedup();
    bps.push(t_end);

    let mut st = Stepper::new(opts.method, n, t0, y0, opts.rtol, opts.atol);
    let mut traj = Trajectory {
        t: Vec::new(),
        y: Vec::new(),
        status: Status::Completed,
        stats: SimStats::default(),
    };
    if opts.output != Output::End {
        traj.t.push(t0);
        traj.y.push(y0.to_vec());
    }
    let dt = match opts.output {
        Output::Every(dt) => dt,
        _ => f64::INFINITY,
    };
    let mut next_out_k: u64 = 1;
    let mut g_old: Vec<f64> = events.iter().map(|e| e.value(t0, y0)).collect();
    let mut seg_start = t0;
    let mut first = true;
    let mut buf = vec![0.0; n];
    'segments: for &seg_end in &bps {
        // Inside a segment the input is evaluated with t clamped to it, so a jump at the end is
        // seen only by the next segment.
        let left = if seg_end < t_end {
            seg_end - 1e-12 * (seg_end - seg_start).max(1e-300)
        } else {
            seg_end
        };
        let a = seg_start;
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| {
            input.params(t.clamp(a, left), &mut p);
            sys.rhs(y, &p, dy);
        };
        st.init_derivative(&mut f);
        if first {
            st.h = st.initial_step(&mut f, opts.h_max, 1.0);
            first = false;
        }
        while st.t < seg_end {
            if st.accepted + st.rejected >= opts.max_steps {
                traj.status = Status::Failed {
                    t: st.t,
                    reason: format!("step budget of {} steps used up", opts.max_steps),
                };
                break 'segments;
            }
            let remaining = seg_end - st.t;
            if st.h >= remaining || st.t + st.h >= seg_end - 1e-14 * seg_end.abs() {
                st.h = remaining;
            }
            let h_try = st.h;
            match st.step(&mut f, opts.h_max) {
                StepResult::Rejected => {
                    if st.h.abs() < 1e-14 * st.t.abs().max(1.0) {
                        traj.status = Status::Failed {
                            t: st.t,
                            reason: format!("step size collapsed to {:.3e}", st.h),
                        };
                        break 'segments;
                    }
                    continue;
                }
                StepResult::NonFinite => {
                    st.rejected += 1;
                    st.h = 0.25 * h_try;
                    if st.h.abs() < 1e-14 * st.t.abs().max(1.0) {
                        traj.status = Status::Failed {
                            t: st.t,
                            reason: "the state became non-finite".into(),
                        };
                        break 'segments;
                    }
                    continue;
                }
                StepResult::Accepted => {}
            }
            let t_new = st.t;
            if h_try == remaining {
                st.t = seg_end; // exact landing on the breakpoint
            }
            // Events.
            let mut fired: Option<(usize, f64)> = None;
            for (k, ev) in events.iter().enumerate() {
                let g = ev.value(st.t, &st.y);
                if g_old[k] != 0.0 && g.signum() != g_old[k].signum() {
                    st.ensure_dense(&mut f);
                    let te = locate(&st, *ev, g_old[k], g, &mut buf);
                    if fired.is_none_or(|(_, t)| te < t) {
                        fired = Some((k, te));
                    }
                }
                g_old[k] = g;
            }
            let t_stop = fired.map(|(_, t)| t).unwrap_or(t_new);
            // Samples on the grid.
            while dt.is_finite() {
                let to = t0 + next_out_k as f64 * dt;
                let slack = 1e-12 * to.abs().max(1.0);
                let within = if fired.is_some() {
                    to < t_stop
                } else {
                    to <= t_stop + slack
                };
                if !within || to > t_end + slack {
                    break;
                }
                let to = to.min(t_stop);
                st.ensure_dense(&mut f);
                st.interpolate(to, &mut buf);
                traj.t.push(to);
                traj.y.push(buf.clone());
                next_out_k += 1;
            }
            if opts.output == Output::Steps && fired.is_none() {
                traj.t.push(st.t);
                traj.y.push(st.y.clone());
            }
            if let Some((k, te)) = fired {
                st.interpolate(te, &mut buf);
                traj.t.push(te);
                traj.y.push(buf.clone());
                traj.status = Status::Event {
                    name: events[k].name().to_string(),
                    t: te,
                };
                break 'segments;
            }
            st.finish_step(&mut f, false);
        }
        seg_start = seg_end;
    }
    if traj.status == Status::Completed || matches!(traj.status, Status::Failed { .. }) {
        let t_last = traj.t.last().copied();
        if t_last != Some(st.t) {
            traj.t.push(st.t);
            traj.y.push(st.y.clone());
        }
    }
    traj.stats = SimStats {
        rhs_evals: st.rhs_evals,
        accepted_steps: st.accepted,
        rejected_steps: st.rejected,
        wall_time_s: clock.elapsed().as_secs_f64(),
    };
    Ok(traj)
}

/// The event time on the dense output of the last step, by the Illinois iteration of
/// [`skidpad_core::root`], to a few ulps.
fn locate(st: &Stepper, ev: &dyn Event, g_a: f64, g_b: f64, buf: &mut [f64]) -> f64 {
    let (ta, tb) = (st.t_old, st.t_old + st.h_old);
    let root = skidpad_core::root::illinois(
        |t| {
            st.interpolate(t, buf);
            Ok::<f64, std::convert::Infallible>(ev.value(t, buf))
        },
        (ta, tb),
        (g_a, g_b),
        |width, t| width <= 4.0 * f64::EPSILON * t.abs().max(1.0),
        200,
    );
    match root {
        Ok(skidpad_core::root::Root::Bracketed { lo, hi, .. }) => 0.5 * (lo + hi),
        Ok(r) => r.x(),
        Err(never) => match never {},
    }
}
