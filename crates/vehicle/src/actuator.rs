//! The front-wheel steering actuator of an active-steering (steer-by-wire) car: a road-wheel
//! angle limit, a rate limit and a first-order servo lag.
//!
//! **Model.** A controller commands the road-wheel angle `u`; the actuator angle `δ_f` obeys
//!
//! ```text
//! δ_f' = clamp((clamp(u, ±max_angle) − δ_f) / time_constant, ±max_rate)
//! ```
//!
//! — a position servo of bandwidth `1/time_constant` whose target is held within the lock and
//! whose slew is limited. It adds one state to a controlled car.
//!
//! **Defaults** ([`Actuator::DEFAULT`]): `max_angle = 0.5 rad` (28.6°, inside a passenger car's
//! road-wheel lock of about 30–40°); `max_rate = 0.4 rad/s`, the steering-velocity limit of the
//! CommonRoad vehicle models' parameter sets (Althoff, Koschi & Manzinger, "CommonRoad: Vehicle
//! Models", `steering.v_max = 0.4 rad/s`); `time_constant = 0.02 s` (a servo bandwidth of
//! 50 rad/s ≈ 8 Hz, our choice, typical of electric steering actuators). [`Actuator::IDEAL`]
//! turns all limits off: `δ_f = u` exactly, no extra state.
//!
//! An uncontrolled car has no actuator: the driver's program is the road-wheel angle, applied
//! as given (the paper's idealised step steer).

use serde::{Deserialize, Serialize};
use skidpad_core::Scalar;

skidpad_core::named_enum! {
    /// Whether the actuator limits act.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum ActuatorModel: "actuator model" {
        /// No limits: the wheels take the commanded angle instantly (the paper's assumption).
        Ideal = "ideal",
        /// Angle limit, rate limit and servo lag.
        Limited = "limited",
    }
}

/// The steering actuator. See the [module docs](self) for the model and the defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Actuator {
    /// Ideal or limited.
    pub model: ActuatorModel,
    /// Largest road-wheel angle `|δ_f|` \[rad\].
    pub max_angle: f64,
    /// Largest rate `|δ_f'|` [rad/s].
    pub max_rate: f64,
    /// Servo time constant \[s\].
    pub time_constant: f64,
}

impl Default for Actuator {
    fn default() -> Self {
        Actuator::DEFAULT
    }
}

impl Actuator {
    /// The default limited actuator: 0.5 rad, 0.4 rad/s, 0.02 s.
    pub const DEFAULT: Actuator = Actuator {
        model: ActuatorModel::Limited,
        max_angle: 0.5,
        max_rate: 0.4,
        time_constant: 0.02,
    };

    /// No limits (the limit values are kept but do not act).
    pub const IDEAL: Actuator = Actuator {
        model: ActuatorModel::Ideal,
        ..Actuator::DEFAULT
    };

    /// Whether the limits act.
    pub fn limited(&self) -> bool {
        self.model == ActuatorModel::Limited
    }

    /// The fields by their car-file names.
    pub(crate) fn fields(&self) -> [(&'static str, f64); 3] {
        [
            ("max_angle", self.max_angle),
            ("max_rate", self.max_rate),
            ("time_constant", self.time_constant),
        ]
    }

    /// The actuator rate `δ_f'` for a command `u` at actuator angle `delta_f` (a limited
    /// actuator; generic so the closed loop keeps exact derivatives away from the kinks).
    pub fn rate<S: Scalar>(&self, u: S, delta_f: S) -> S {
        let target = clamp(u, self.max_angle);
        clamp((target - delta_f) / self.time_constant, self.max_rate)
    }

    /// The factor in `[0, 1]` conditional integration multiplies an adaptive integrator's
    /// rate by, for a command `u` at actuator angle `delta_f` when the integrator moves `u` in
    /// the direction of `push`: 0 while a limit acts and `push` points further into it, 1
    /// within the limits, and a linear ramp over the first 10 % beyond each limit so the
    /// closed loop's vector field stays continuous (at `u = 0` and at `target = δ_f`, where the
    /// directions flip, the limits are inactive).
    pub fn integration_factor(&self, u: f64, delta_f: f64, push: f64) -> f64 {
        let want = self.demand(u, delta_f);
        let depth = |excess: f64, limit: f64| (excess / (0.1 * limit)).clamp(0.0, 1.0);
        let angle = if push * u > 0.0 {
            depth(u.abs() - self.max_angle, self.max_angle)
        } else {
            0.0
        };
        let rate = if push * want > 0.0 {
            depth(want.abs() - self.max_rate, self.max_rate)
        } else {
            0.0
        };
        1.0 - angle.max(rate)
    }

    /// The road-wheel angle at actuator state `delta_f`: the state held within the lock (the
    /// mechanical stop).
    pub fn stop<S: Scalar>(&self, delta_f: S) -> S {
        clamp(delta_f, self.max_angle)
    }

    /// Which limits act for a command `u` at actuator angle `delta_f`.
    pub fn saturation(&self, u: f64, delta_f: f64) -> Saturation {
        Saturation {
            angle: u.abs() > self.max_angle,
            rate: self.demand(u, delta_f).abs() > self.max_rate,
        }
    }

    /// The rate the servo asks for before the rate limit: towards the command held in the lock.
    fn demand(&self, u: f64, delta_f: f64) -> f64 {
        (u.clamp(-self.max_angle, self.max_angle) - delta_f) / self.time_constant
    }
}

/// Which actuator limits act at an instant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Saturation {
    /// The command is beyond the angle limit.
    pub angle: bool,
    /// The servo asks for more than the rate limit.
    pub rate: bool,
}

impl Saturation {
    /// Either limit acts.
    pub fn any(&self) -> bool {
        self.angle || self.rate
    }
}

fn clamp<S: Scalar>(x: S, m: f64) -> S {
    if x.re() > m {
        S::from(m)
    } else if x.re() < -m {
        S::from(-m)
    } else {
        x
    }
}
