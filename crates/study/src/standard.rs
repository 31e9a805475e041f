//! The standard manoeuvres as whole tests of one car, open loop or with a controller: the ISO
//! 7401 step steer at the steering angle of a steady turn at `a_y = 4 m/s²` (from ISO 4138's
//! branch), and the sine with dwell ([`skidpad_steer::swd`]).

use skidpad_analysis::{iso4138, DiagramError};
use skidpad_steer::iso7401::{step_metrics, StepError, StepMetrics};
use skidpad_steer::{run, CarRun, SimSpec, SteerError, Steering};
use skidpad_vehicle::{Car, ModelKind};

/// ISO 7401's level of lateral acceleration [m/s²].
pub const ISO7401_A_Y: f64 = 4.0;

/// The steering angle of an ISO 7401 step and where it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepAmplitude {
    /// Road-wheel angle \[rad\].
    pub delta: f64,
    /// The steady lateral acceleration it gives in open loop [m/s²].
    pub a_y: f64,
    /// The largest stable steady `a_y` of the car [m/s²].
    pub max_a_y: f64,
}

impl StepAmplitude {
    /// Whether the amplitude is ISO 7401's (a steady turn at 4 m/s²), not half the car's limit.
    pub fn at_iso_level(&self) -> bool {
        self.a_y == ISO7401_A_Y
    }

    /// Where the amplitude came from, in words (the tests' `amplitude_from`).
    pub fn describe(&self) -> String {
        if self.at_iso_level() {
            "the steady turn at a_y = 4 m/s² (ISO 7401's level)".to_string()
        } else {
            format!(
                "the steady turn at a_y = {:.3} m/s²: half the largest stable a_y, since the car cannot reach 4 m/s² in a stable steady turn (largest {:.3} m/s²)",
                self.a_y, self.max_a_y
            )
        }
    }
}

/// Errors of the standard tests.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StandardError {
    /// The steady-state branch could not be computed.
    #[error(transparent)]
    Diagram(#[from] DiagramError),
    /// The car has no stable steady turn at the level.
    #[error("no stable steady turn reaches a_y = {0} m/s²")]
    NoTurn(f64),
    /// The simulation could not be set up.
    #[error(transparent)]
    Steer(#[from] SteerError),
    /// The run gives no step metrics.
    #[error(transparent)]
    Step(#[from] StepError),
}

/// The open-loop steering angle of the steady turn at `a_y = 4 m/s²` (ISO 7401's level), or at
/// half the largest stable `a_y` when the car cannot reach 4 m/s² in a stable steady turn,
/// interpolated on the ISO 4138 branch of `car`.
pub fn iso7401_amplitude(car: &Car) -> Result<StepAmplitude, StandardError> {
    let s = iso4138(car, ModelKind::Full, (-0.5, 0.5))?;
    let target = if s.max_a_y > ISO7401_A_Y {
        ISO7401_A_Y
    } else {
        0.5 * s.max_a_y
    };
    let delta = s
        .turns
        .windows(2)
        .find(|w| w[0].a_y <= target && w[1].a_y >= target)
        .map(|w| {
            let f = (target - w[0].a_y) / (w[1].a_y - w[0].a_y);
            w[0].delta + f * (w[1].delta - w[0].delta)
        })
        .ok_or(StandardError::NoTurn(target))?;
    Ok(StepAmplitude {
        delta,
        a_y: target,
        max_a_y: s.max_a_y,
    })
}

/// One ISO 7401 step steer with the control of `base` on `car`: the steering ramps to
/// `amplitude` over `ramp` seconds from t = 0.5 s, the run lasts `t_end`, sampled every
/// millisecond; the run and its metrics.
pub fn iso7401(
    car: &Car,
    base: &SimSpec,
    amplitude: f64,
    ramp: f64,
    t_end: f64,
) -> Result<(CarRun, Result<StepMetrics, StepError>), StandardError> {
    let mut spec = base.clone();
    spec.car = *car;
    spec.steering = Steering::Ramp {
        amplitude,
        duration: ramp,
        at: 0.5,
    };
    spec.t_end = t_end;
    spec.options.output = skidpad_sim::Output::Every(0.001);
    let r = run(&spec)?;
    let m = step_metrics(&r);
    Ok((r, m))
}
