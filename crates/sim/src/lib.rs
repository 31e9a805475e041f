//! # skidpad-sim — time simulation
//!
//! Adaptive explicit Runge–Kutta integration of any [`skidpad_core::System`] driven by a
//! time-varying parameter vector (the steering program): Dormand–Prince 5(4) and 8(5,3)
//! ([`Method`]), dense output, terminal events located to round-off on the dense output,
//! restarts at input discontinuities, a step budget and clean failure reporting (step-size
//! collapse, non-finite state) as a [`Status`], never a panic. [`Solver`] is the stepper itself
//! (one step at a time); [`simulate`] drives it.
//!
//! ```
//! use skidpad_core::{Scalar, System};
//! use skidpad_sim::{simulate, Constant, Output, SimOptions, Status};
//!
//! /// x' = −k x.
//! struct Decay;
//! impl System for Decay {
//!     fn n_states(&self) -> usize { 1 }
//!     fn n_params(&self) -> usize { 1 }
//!     fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) { f[0] = -(x[0] * p[0]); }
//! }
//! let opts = SimOptions { output: Output::End, ..Default::default() };
//! let tr = simulate(&Decay, &Constant(vec![2.0]), &[1.0], 0.0, 1.0, &opts, &[]).unwrap();
//! assert_eq!(tr.status, Status::Completed);
//! assert!((tr.final_state()[0] - (-2.0f64).exp()).abs() < 1e-9);
//! ```

mod rk;
mod solver;
mod tableau;

use serde::{Deserialize, Serialize};
use skidpad_core::System;
pub use solver::{Failure, NoStep, Solver, StepOutcome};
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
    /// Whether the run stops at the event (the default); a non-terminal event is recorded in
    /// [`Trajectory::crossings`] and the run goes on.
    fn terminal(&self) -> bool {
        true
    }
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
    InitialState(InitialStateError),
}

/// What is wrong with an initial state.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InitialStateError {
    /// Wrong length.
    #[error("length {got}, expected {expected}")]
    Length {
        /// Length given.
        got: usize,
        /// The system's number of states.
        expected: usize,
    },
    /// A NaN or infinite entry.
    #[error("non-finite entry")]
    NonFinite,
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
        reason: Failure,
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
    /// Sign changes of the non-terminal events, in time order: `(name, t)`.
    pub crossings: Vec<(String, f64)>,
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
    skidpad_core::validate::finite_positive(name, v)
        .map(|_| ())
        .map_err(|e| SimError::InvalidOption {
            name,
            value: v,
            expected: e.expected,
        })
}

/// Checks the options, the time span and the initial state.
fn validate<M: System>(
    sys: &M,
    y0: &[f64],
    t0: f64,
    t_end: f64,
    opts: &SimOptions,
) -> Result<(), SimError> {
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
        return Err(SimError::InitialState(InitialStateError::Length {
            got: y0.len(),
            expected: n,
        }));
    }
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(SimError::InitialState(InitialStateError::NonFinite));
    }
    Ok(())
}

/// Integrates `y' = F(y, p(t))` from `y0` at `t0` to `t_end`, recording what `opts.output`
/// asks for and stopping at the first terminal event: a driver of [`Solver`].
pub fn simulate<M: System, I: Input>(
    sys: &M,
    input: &I,
    y0: &[f64],
    t0: f64,
    t_end: f64,
    opts: &SimOptions,
    events: &[&dyn Event],
) -> Result<Trajectory, SimError> {
    let mut samples = Samples::default();
    let end = simulate_into(sys, input, y0, t0, t_end, opts, events, &mut samples)?;
    Ok(Trajectory {
        t: samples.t,
        y: samples.y,
        status: end.status,
        crossings: end.crossings,
        stats: end.stats,
    })
}

/// Where a driver puts a run's samples: [`simulate_into`] hands each one over as it is made
/// instead of storing it, so a caller that only needs figures of the run (peaks, sums, the
/// last state) keeps no trajectory.
pub trait Sink {
    /// The sample `y` at `t`; samples come in time order.
    fn sample(&mut self, t: f64, y: &[f64]);
}

/// The samples of a run, as [`simulate`] stores them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples {
    /// Sample times.
    pub t: Vec<f64>,
    /// States at the sample times (row per sample).
    pub y: Vec<Vec<f64>>,
}

impl Sink for Samples {
    fn sample(&mut self, t: f64, y: &[f64]) {
        self.t.push(t);
        self.y.push(y.to_vec());
    }
}

/// How a run of [`simulate_into`] ended: a [`Trajectory`] without its samples.
#[derive(Debug, Clone, PartialEq)]
pub struct RunEnd {
    /// How the run ended.
    pub status: Status,
    /// Sign changes of the non-terminal events, in time order: `(name, t)`.
    pub crossings: Vec<(String, f64)>,
    /// Work done (the wall time includes the sink's).
    pub stats: SimStats,
}

/// [`simulate`] with each sample handed to `sink` as it is made, in the same order and with
/// the same values as [`simulate`]'s `t` and `y` (which is this with a [`Samples`] sink).
#[allow(clippy::too_many_arguments)]
pub fn simulate_into<M: System, I: Input, K: Sink + ?Sized>(
    sys: &M,
    input: &I,
    y0: &[f64],
    t0: f64,
    t_end: f64,
    opts: &SimOptions,
    events: &[&dyn Event],
    sink: &mut K,
) -> Result<RunEnd, SimError> {
    let clock = Instant::now();
    let mut solver = Solver::new(sys, input, y0, t0, t_end, opts)?;
    let mut end = RunEnd {
        status: Status::Completed,
        crossings: Vec::new(),
        stats: SimStats::default(),
    };
    // The last sample's time (the run's end is recorded unless it was the last sample).
    let mut t_last: Option<f64> = None;
    if opts.output != Output::End {
        sink.sample(t0, y0);
        t_last = Some(t0);
    }
    let dt = match opts.output {
        Output::Every(dt) => dt,
        _ => f64::INFINITY,
    };
    let mut next_out_k: u64 = 1;
    let mut g_old: Vec<f64> = events.iter().map(|e| e.value(t0, y0)).collect();
    let mut buf = vec![0.0; sys.n_states()];
    let mut passed: Vec<(usize, f64)> = Vec::new();
    loop {
        let (t_old, t) = match solver.step() {
            Ok(StepOutcome::Accepted { t_old, t }) => (t_old, t),
            Ok(StepOutcome::Finished) => break,
            Err(reason) => {
                end.status = Status::Failed {
                    t: solver.t(),
                    reason,
                };
                break;
            }
        };
        // Events: the earliest sign change, located on the dense output.
        let mut fired: Option<(usize, f64)> = None;
        for (k, ev) in events.iter().enumerate() {
            let g = ev.value(t, solver.y());
            if g_old[k] != 0.0 && g.signum() != g_old[k].signum() {
                let te = locate(&mut solver, *ev, (t_old, t), (g_old[k], g), &mut buf);
                if !ev.terminal() {
                    passed.push((k, te));
                } else if fired.is_none_or(|(_, t)| te < t) {
                    fired = Some((k, te));
                }
            }
            g_old[k] = g;
        }
        let t_stop = fired.map(|(_, t)| t).unwrap_or(t);
        passed.sort_by(|a, b| a.1.total_cmp(&b.1));
        for (k, te) in passed.drain(..) {
            if te <= t_stop {
                end.crossings.push((events[k].name().to_string(), te));
            }
        }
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
            // A step was just accepted: its dense output exists.
            let _ = solver.interpolate(to, &mut buf);
            sink.sample(to, &buf);
            t_last = Some(to);
            next_out_k += 1;
        }
        if opts.output == Output::Steps && fired.is_none() {
            sink.sample(t, solver.y());
            t_last = Some(t);
        }
        if let Some((k, te)) = fired {
            let _ = solver.interpolate(te, &mut buf);
            sink.sample(te, &buf);
            end.status = Status::Event {
                name: events[k].name().to_string(),
                t: te,
            };
            break;
        }
    }
    let ended = end.status == Status::Completed || matches!(end.status, Status::Failed { .. });
    if ended && t_last != Some(solver.t()) {
        sink.sample(solver.t(), solver.y());
    }
    end.stats = SimStats {
        wall_time_s: clock.elapsed().as_secs_f64(),
        ..solver.stats()
    };
    Ok(end)
}

/// The event time on the dense output of the last step, by the Illinois iteration of
/// [`skidpad_core::root`], to a few ulps.
fn locate<M: System, I: Input>(
    solver: &mut Solver<'_, M, I>,
    ev: &dyn Event,
    (ta, tb): (f64, f64),
    (g_a, g_b): (f64, f64),
    buf: &mut [f64],
) -> f64 {
    let root = skidpad_core::root::illinois(
        |t| {
            let _ = solver.interpolate(t, buf);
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
