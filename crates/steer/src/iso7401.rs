//! ISO 7401 step steer (lateral transient response): from a run whose steering ramps to a
//! constant angle, the steady-state gains, the response times to 90 % of the steady yaw rate
//! and lateral acceleration, the yaw rate's peak response time and overshoot. The time origin
//! is the instant the steering input reaches 50 % of its final value. Times are interpolated
//! linearly between the run's samples (their accuracy is the sampling interval's).

use crate::{CarRun, RunStatus};
use serde::{Deserialize, Serialize};

/// The metrics of one step steer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepMetrics {
    /// Time origin: the steering input at 50 % of its final value \[s\].
    pub t0: f64,
    /// Final steering angle \[rad\].
    pub delta: f64,
    /// Steady-state yaw rate \[rad/s\] (the run's last sample).
    pub r_steady: f64,
    /// Steady-state lateral acceleration [m/s²].
    pub a_y_steady: f64,
    /// Yaw-rate gain `r/δ` [1/s].
    pub yaw_rate_gain: f64,
    /// Lateral-acceleration gain `a_y/δ` [m/s²/rad].
    pub a_y_gain: f64,
    /// Response time of the yaw rate: `t0` to 90 % of `r_steady` \[s\].
    pub yaw_rate_response_time: f64,
    /// Response time of the lateral acceleration \[s\].
    pub a_y_response_time: f64,
    /// Peak response time of the yaw rate: `t0` to its largest value \[s\]; `None` when the yaw
    /// rate rises monotonically to its steady value (no peak before the end of the run).
    pub yaw_rate_peak_time: Option<f64>,
    /// Yaw-rate overshoot `(r_peak − r_steady)/r_steady` \[-\] (0 without a peak).
    pub yaw_rate_overshoot: f64,
    /// How far from steady the run ended: `|r(end) − r(end − 1 s)| / |r_steady|`.
    pub settled_to: f64,
}

/// Why a run gives no step-steer metrics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The car did not hold the manoeuvre.
    #[error("the car did not complete the step steer: {0}")]
    NotCompleted(String),
    /// The steering input never reached 50 % of its final value, or is zero.
    #[error("the steering input has no step to measure from (final angle {0} rad)")]
    NoStep(f64),
    /// The yaw rate had not settled at the end of the run.
    #[error("the yaw rate had not settled by the end of the run (it still changed by {0:.1e} of its value over the last second): run longer")]
    NotSettled(f64),
}

/// Time at which `y` first reaches `level` (from below in magnitude), interpolated, from index
/// `from`.
fn first_crossing(t: &[f64], y: &[f64], level: f64, from: usize) -> Option<f64> {
    let s = level.signum();
    for i in from.max(1)..t.len() {
        let (a, b) = (s * y[i - 1], s * y[i]);
        let l = s * level;
        if a < l && b >= l {
            let f = (l - a) / (b - a);
            return Some(t[i - 1] + f * (t[i] - t[i - 1]));
        }
    }
    None
}

/// The ISO 7401 step-steer metrics of `run` (open loop or controlled; its steering ramps to a
/// constant angle).
pub fn step_metrics(run: &CarRun) -> Result<StepMetrics, StepError> {
    if !matches!(run.status, RunStatus::Completed) {
        return Err(StepError::NotCompleted(run.status.as_str().to_string()));
    }
    let s = &run.series;
    let n = s.t.len();
    let delta = *s.delta.last().unwrap_or(&0.0);
    if n < 3 || delta == 0.0 {
        return Err(StepError::NoStep(delta));
    }
    let t0 = first_crossing(&s.t, &s.delta, 0.5 * delta, 0).ok_or(StepError::NoStep(delta))?;
    let (r_ss, ay_ss) = (s.r[n - 1], s.a_y[n - 1]);
    let t_end = s.t[n - 1];
    let back = s.t.iter().position(|&t| t >= t_end - 1.0).unwrap_or(0);
    let settled_to = (s.r[n - 1] - s.r[back]).abs() / r_ss.abs().max(1e-300);
    if settled_to > 1e-3 {
        return Err(StepError::NotSettled(settled_to));
    }
    let start = s.t.iter().position(|&t| t >= t0).unwrap_or(0);
    let tr = first_crossing(&s.t, &s.r, 0.9 * r_ss, start).ok_or(StepError::NotSettled(1.0))?;
    let ta = first_crossing(&s.t, &s.a_y, 0.9 * ay_ss, start).ok_or(StepError::NotSettled(1.0))?;
    let (mut ipk, mut pk) = (start, s.r[start] * r_ss.signum());
    for i in start..n {
        let v = s.r[i] * r_ss.signum();
        if v > pk {
            pk = v;
            ipk = i;
        }
    }
    Ok(StepMetrics {
        t0,
        delta,
        r_steady: r_ss,
        a_y_steady: ay_ss,
        yaw_rate_gain: r_ss / delta,
        a_y_gain: ay_ss / delta,
        yaw_rate_response_time: tr - t0,
        a_y_response_time: ta - t0,
        // A peak is one that stands out of the settling (0.01 % above the steady value).
        yaw_rate_peak_time: (ipk + 1 < n && pk > r_ss.abs() * (1.0 + 1e-4)).then(|| s.t[ipk] - t0),
        yaw_rate_overshoot: if pk > r_ss.abs() * (1.0 + 1e-4) {
            (pk - r_ss.abs()) / r_ss.abs()
        } else {
            0.0
        },
        settled_to,
    })
}
