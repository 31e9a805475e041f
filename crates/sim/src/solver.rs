//! The public stepper: one accepted step at a time, dense output within it, a stop time.
//!
//! [`Solver`] owns the integration of `y' = F(y, p(t))`: it restarts at the input's
//! breakpoints (so a steering step is never smeared over a step of the integrator), lands
//! exactly on them and on the stop time, retries rejected steps, and keeps the step budget.
//! [`crate::simulate`] is a small driver on top (sampling, events); a user can drive it just as
//! well — for a co-simulation, a custom event, or a stop decided from outside.

use crate::rk::{StepResult, Stepper};
use crate::{Input, SimError, SimOptions, SimStats};
use skidpad_core::System;

/// Why the solver cannot go on.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, thiserror::Error)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Failure {
    /// The budget of attempted steps is used up.
    #[error("step budget of {max_steps} steps used up")]
    StepBudget {
        /// The budget.
        max_steps: u64,
    },
    /// The step size fell to round-off after rejections.
    #[error("step size collapsed to {h:.3e}")]
    StepSizeCollapsed {
        /// The last step size tried.
        h: f64,
    },
    /// The state became NaN or infinite however small the step.
    #[error("the state became non-finite")]
    NonFinite,
}

/// [`Solver::interpolate`] without a step just accepted to interpolate in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("no accepted step to interpolate in: call Solver::step first")]
pub struct NoStep;

/// The result of [`Solver::step`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// A step was accepted; the solution now stands at `t`.
    Accepted {
        /// Start of the step.
        t_old: f64,
        /// End of the step.
        t: f64,
    },
    /// The stop time is reached: nothing more to do.
    Finished,
}

/// The right-hand side of the current segment as a closure: inside a segment the input is
/// evaluated with `t` clamped to it, so a jump at its end is seen only by the next one. A macro
/// rather than a method so that the closure stays a concrete type (inlined into the stages) and
/// borrows only the fields it needs.
macro_rules! segment_rhs {
    ($s:ident) => {{
        let (a, end, stop) = ($s.seg_start, $s.ends[$s.seg], $s.stop);
        // Never below the segment's start: breakpoints as close as 1e-320 make the shift
        // larger than the segment.
        let left = if end < stop {
            (end - 1e-12 * (end - a).max(1e-300)).max(a)
        } else {
            end
        };
        let (sys, input, p) = ($s.sys, $s.input, &mut $s.p);
        move |t: f64, y: &[f64], dy: &mut [f64]| {
            input.params(t.clamp(a, left), p);
            sys.rhs(y, p, dy);
        }
    }};
}

/// An adaptive explicit Runge–Kutta solver for one system and input (see the module docs).
pub struct Solver<'a, M: System, I: Input> {
    sys: &'a M,
    input: &'a I,
    st: Stepper,
    p: Vec<f64>,
    opts: SimOptions,
    /// Segment ends: the breakpoints after the start, then the stop time.
    ends: Vec<f64>,
    seg: usize,
    seg_start: f64,
    /// `finish_step` of the last accepted step is due (deferred so that its dense output can
    /// still be built from the step's stages).
    pending: bool,
    stop: f64,
}

impl<'a, M: System, I: Input> Solver<'a, M, I> {
    /// A solver at `(t0, y0)` that integrates up to `t_end` (see [`Solver::set_stop_time`]).
    pub fn new(
        sys: &'a M,
        input: &'a I,
        y0: &[f64],
        t0: f64,
        t_end: f64,
        opts: &SimOptions,
    ) -> Result<Self, SimError> {
        crate::validate(sys, y0, t0, t_end, opts)?;
        let mut s = Self {
            sys,
            input,
            st: Stepper::new(opts.method, sys.n_states(), t0, y0, opts.rtol, opts.atol),
            p: vec![0.0; sys.n_params()],
            opts: opts.clone(),
            ends: Vec::new(),
            seg: 0,
            seg_start: t0,
            pending: false,
            stop: t_end,
        };
        s.plan(t_end);
        let mut f = segment_rhs!(s);
        s.st.init_derivative(&mut f);
        s.st.h = s.st.initial_step(&mut f, opts.h_max, 1.0);
        Ok(s)
    }

    /// Breakpoints of the input after the current time and before `stop`, then `stop`.
    fn plan(&mut self, stop: f64) {
        let t = self.st.t;
        let mut ends: Vec<f64> = self
            .input
            .breakpoints()
            .into_iter()
            .filter(|b| *b > t && *b < stop)
            .collect();
        ends.sort_by(f64::total_cmp);
        ends.dedup();
        ends.push(stop);
        self.ends = ends;
        self.seg = 0;
    }

    /// Moves the stop time (it must lie after the current time). The integration lands on it
    /// exactly.
    pub fn set_stop_time(&mut self, t: f64) -> Result<(), SimError> {
        if !(t.is_finite() && t > self.st.t) {
            return Err(SimError::InvalidOption {
                name: "stop_time",
                value: t,
                expected: "a finite time after the current one",
            });
        }
        self.finish_pending();
        self.stop = t;
        self.seg_start = self.st.t;
        self.plan(t);
        // Restart: the input may jump here.
        let mut f = segment_rhs!(self);
        self.st.init_derivative(&mut f);
        Ok(())
    }

    fn finish_pending(&mut self) {
        if self.pending {
            let mut f = segment_rhs!(self);
            self.st.finish_step(&mut f, false);
            self.pending = false;
        }
    }

    /// Takes one accepted step (retrying rejected ones), or reports that the stop time is
    /// reached, or why it cannot go on.
    pub fn step(&mut self) -> Result<StepOutcome, Failure> {
        self.finish_pending();
        while self.st.t >= self.ends[self.seg] {
            if self.seg + 1 == self.ends.len() {
                return Ok(StepOutcome::Finished);
            }
            // A breakpoint: restart on the next segment.
            self.seg_start = self.ends[self.seg];
            self.seg += 1;
            let mut f = segment_rhs!(self);
            self.st.init_derivative(&mut f);
        }
        let end = self.ends[self.seg];
        let (h_max, max_steps) = (self.opts.h_max, self.opts.max_steps);
        loop {
            let st = &self.st;
            if st.accepted + st.rejected >= max_steps {
                return Err(Failure::StepBudget { max_steps });
            }
            let remaining = end - st.t;
            let land = st.h >= remaining || st.t + st.h >= end - 1e-14 * end.abs();
            if land {
                self.st.h = remaining;
            }
            let h_try = self.st.h;
            let t_old = self.st.t;
            let mut f = segment_rhs!(self);
            match self.st.step(&mut f, h_max) {
                StepResult::Rejected => {
                    let st = &self.st;
                    if st.h.abs() < 1e-14 * st.t.abs().max(1.0) {
                        return Err(Failure::StepSizeCollapsed { h: st.h });
                    }
                }
                StepResult::NonFinite => {
                    let st = &mut self.st;
                    st.rejected += 1;
                    st.h = 0.25 * h_try;
                    if st.h.abs() < 1e-14 * st.t.abs().max(1.0) {
                        return Err(Failure::NonFinite);
                    }
                }
                StepResult::Accepted => {
                    if h_try == remaining {
                        self.st.t = end; // exact landing on the breakpoint
                    }
                    self.pending = true;
                    return Ok(StepOutcome::Accepted {
                        t_old,
                        t: self.st.t,
                    });
                }
            }
        }
    }

    /// The solution at `t` within the step [`Solver::step`] just accepted, from its dense
    /// output (7th order for DOP853, 4th for DOPRI5). There is none before the first step, after
    /// `Finished` or a failure, and after [`Solver::set_stop_time`]: [`NoStep`].
    pub fn interpolate(&mut self, t: f64, out: &mut [f64]) -> Result<(), NoStep> {
        if !self.pending {
            return Err(NoStep);
        }
        let mut f = segment_rhs!(self);
        self.st.ensure_dense(&mut f);
        self.st.interpolate(t, out);
        Ok(())
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.st.t
    }

    /// Current state.
    pub fn y(&self) -> &[f64] {
        &self.st.y
    }

    /// The stop time.
    pub fn stop_time(&self) -> f64 {
        self.stop
    }

    /// Work so far (wall time not included: drivers time themselves).
    pub fn stats(&self) -> SimStats {
        SimStats {
            rhs_evals: self.st.rhs_evals,
            accepted_steps: self.st.accepted,
            rejected_steps: self.st.rejected,
            wall_time_s: 0.0,
        }
    }
}
