//! # skidpad-steer — active steering
//!
//! Steering programs ([`Steering`]), the car as a simulated system with its ground-plane path
//! ([`closed_loop::CarSystem`]), the MCS active-steering loops of Catino, Santini & di Bernardo
//! (CDC 2003, Sections 4–5), and [`run`], which simulates one manoeuvre and reports what a
//! reader checks: spun or not and when, final state, peak applied steering, tracking error.
//!
//! ```
//! use skidpad_steer::{run, Plant, Reference, RunStatus, SimSpec, Steering};
//! use skidpad_vehicle::Road;
//!
//! // The paper's low-friction car, a 0.03 rad step steer, MCS on the real plant.
//! let spec = SimSpec::new(Road::Low, Steering::Step { amplitude: 0.03, at: 0.0 })
//!     .controlled(Plant::Real, Reference::Linear);
//! let r = run(&spec).unwrap();
//! assert_eq!(r.status, RunStatus::Completed);
//! assert!(r.final_r() > 0.1);
//! ```

pub mod baseline;
pub mod closed_loop;
pub mod iso7401;
pub mod optimise;
pub mod options;
pub mod steady;
pub mod steering;
pub mod swd;

use closed_loop::{layout, linear_canonical_reference, linear_single_track_reference, CarSystem};
use serde::{Deserialize, Serialize};
use skidpad_cont::ContError;
use skidpad_mcs::{McsDesign, McsError, McsWeights};
use skidpad_sim::{simulate_into, Event, Input, SimError, SimOptions, SimStats, Sink, Status};
use skidpad_vehicle::{Car, Road};
pub use steering::{Steering, SteeringError, SteeringSpec};

skidpad_core::named_enum! {
    /// Which plant is simulated.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum Plant: "plant" {
        /// The phase-canonical model (10)–(11) (`J = m a_f a_r`, linear front tyre).
        Canonical = "canonical",
        /// The real plant (1)–(3); with MCS, the controller designed on (10) sees `(α_r, α_r')`.
        Real = "real",
        /// The real plant with MCS applied directly in `(β, r)`, `C_e` tuned numerically
        /// (Fig. 11). Only with MCS.
        Untransformed = "untransformed",
    }
}

skidpad_core::named_enum! {
    /// Controller.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum Controller: "controller" {
        /// The driver's steering goes straight to the wheels.
        None = "none",
        /// MCS active steering.
        Mcs = "mcs",
        /// Yaw-rate tracking: the driver's angle as feedforward plus PI feedback
        /// ([`baseline`]).
        Pi = "pi",
        /// LQR with integral action designed on the linear model ([`baseline`]).
        Lqr = "lqr",
    }
}

skidpad_core::named_enum! {
    /// MCS reference model.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum Reference: "reference" {
        /// (i) the linearised canonical model (10) of the plant car (linear `F_r`).
        Linear = "linear",
        /// (ii) the nonlinear single-track model (1)–(3) on the high-friction road.
        Nonlinear = "nonlinear",
    }
}

skidpad_core::named_enum! {
    /// How MCS adaptation handles actuator saturation (see [`closed_loop`]).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum AntiWindup: "anti-windup" {
        /// Freeze the integral gains while a limit acts and adaptation pushes into it.
        Conditional = "conditional",
        /// Integrate regardless (windup).
        None = "none",
    }
}

/// Default MCS weights: `α = 10⁵`, `β_w = 6·10³`, no leakage. The paper gives none; these
/// were chosen from a scan of `α ∈ {3·10⁴, 10⁵, 3·10⁵}`, `β_w ∈ {10³ … 10⁴}` on the real plant
/// at δ = 0.02, 0.03, 0.04 rad: none of these spins; larger `α` tracks better but gives larger
/// `δ_f` spikes, larger `β_w` damps the spike but stiffens the loop (more integration steps).
/// This pair keeps the `δ_f` peaks at the size of the paper's Figs. 8–10 (≈ 0.04–0.09 rad).
pub const DEFAULT_WEIGHTS: McsWeights = McsWeights {
    alpha: 1.0e5,
    beta_w: 6.0e3,
    sigma: 0.0,
};

skidpad_core::named_enum! {
    /// The plant model of an open-loop run.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum OpenPlant: "open-loop plant" {
        /// The phase-canonical model (10)–(11).
        Canonical = "canonical",
        /// The real plant (1)–(3).
        Real = "real",
    }
}

impl From<OpenPlant> for Plant {
    fn from(p: OpenPlant) -> Plant {
        match p {
            OpenPlant::Canonical => Plant::Canonical,
            OpenPlant::Real => Plant::Real,
        }
    }
}

/// Everything MCS active steering needs besides the car.
#[derive(Debug, Clone, PartialEq)]
pub struct McsConfig {
    /// The plant and the coordinates the controller works in: the canonical plant, the real
    /// plant seen through the canonical map, or the real plant in `(β, r)` (Fig. 11).
    pub plant: Plant,
    /// The reference model.
    pub reference: Reference,
    /// Adaptation weights.
    pub weights: McsWeights,
    /// `C_e` override (the untransformed plant needs one; see [`optimise`]).
    pub c_e: Option<Vec<f64>>,
    /// Car for the nonlinear reference (the paper's car on the high-friction road).
    pub ref_car: Car,
    /// The car the controller is designed on (reference model, `P`, `C_e` at its speed, and the
    /// measurement map); `None` = the plant car. Set it to study a fixed controller on
    /// perturbed cars.
    pub design_car: Option<Car>,
    /// Integral anti-windup against actuator saturation.
    pub anti_windup: AntiWindup,
}

impl McsConfig {
    /// MCS on `plant` with `reference`, the default weights, `C_e = [0 1] P`, the paper's
    /// high-friction car as the nonlinear reference.
    pub fn new(plant: Plant, reference: Reference) -> Self {
        Self {
            plant,
            reference,
            weights: DEFAULT_WEIGHTS,
            c_e: None,
            ref_car: Car::paper(Road::High),
            design_car: None,
            anti_windup: AntiWindup::Conditional,
        }
    }
}

/// How the steering reaches the wheels: straight from the driver, or through MCS. MCS owns its
/// whole configuration, so a spec cannot hold MCS settings without MCS.
#[derive(Debug, Clone, PartialEq)]
pub enum Control {
    /// No controller: the driver's steering goes to the wheels of this plant model.
    Open(OpenPlant),
    /// MCS active steering (boxed: it holds two cars).
    Mcs(Box<McsConfig>),
    /// A baseline controller (PI or LQR) on the real plant ([`baseline`]).
    Baseline(Box<baseline::BaselineConfig>),
}

/// One manoeuvre.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSpec {
    /// The plant car.
    pub car: Car,
    /// The driver's steering.
    pub steering: Steering,
    /// Open loop or MCS.
    pub control: Control,
    /// End time \[s\].
    pub t_end: f64,
    /// Integrator options (`output` sets the sampling).
    pub options: SimOptions,
    /// Loss of control: `|β|` beyond this \[rad\] ([`DEFAULT_SIDESLIP_LIMIT`]).
    pub sideslip_limit: f64,
}

/// The default sideslip limit of loss of control, 10° = 0.1745 rad: the order of body sideslip
/// at which an ordinary driver stops controlling a car on a dry road, the range electronic
/// stability controls keep the car within (on low friction the controllable range is smaller,
/// so 10° is generous there). It is a criterion, not a singularity: `spun` keeps meaning
/// `|β| = π/2`, where the model ends.
pub const DEFAULT_SIDESLIP_LIMIT: f64 = 10.0 * std::f64::consts::PI / 180.0;

impl SimSpec {
    /// The paper's car on `road`, uncontrolled, real plant, 4 s, sampled every 0.01 s.
    pub fn new(road: Road, steering: Steering) -> Self {
        Self {
            car: Car::paper(road),
            steering,
            control: Control::Open(OpenPlant::Real),
            t_end: 4.0,
            options: SimOptions::default(),
            sideslip_limit: DEFAULT_SIDESLIP_LIMIT,
        }
    }

    /// `car` with `control` and the default run settings, without steering yet (a step of 0):
    /// the base of the standard tests and comparisons, which set their own steering.
    pub fn base(car: Car, control: Control) -> Self {
        let mut s = Self::new(
            Road::Low,
            Steering::Step {
                amplitude: 0.0,
                at: 0.0,
            },
        );
        s.car = car;
        s.control = control;
        s
    }

    /// With MCS on `plant` with `reference` and the defaults of [`McsConfig::new`].
    pub fn controlled(mut self, plant: Plant, reference: Reference) -> Self {
        self.control = Control::Mcs(Box::new(McsConfig::new(plant, reference)));
        self
    }

    /// Which controller.
    pub fn controller(&self) -> Controller {
        match &self.control {
            Control::Open(_) => Controller::None,
            Control::Mcs(_) => Controller::Mcs,
            Control::Baseline(b) => match b.law {
                baseline::Law::Pi(_) => Controller::Pi,
                baseline::Law::Lqr(_) => Controller::Lqr,
            },
        }
    }

    /// With the baseline controller `cfg` (on the real plant).
    pub fn with_baseline(mut self, cfg: baseline::BaselineConfig) -> Self {
        self.control = Control::Baseline(Box::new(cfg));
        self
    }

    /// The baseline controller's configuration, if one is used.
    pub fn baseline(&self) -> Option<&baseline::BaselineConfig> {
        match &self.control {
            Control::Baseline(b) => Some(b),
            _ => None,
        }
    }

    /// Whether a controller (MCS or a baseline) acts through the steering actuator.
    pub fn has_controller(&self) -> bool {
        !matches!(self.control, Control::Open(_))
    }

    /// The car the controller is designed on, if set (`None`: the plant car, or no controller).
    pub fn design_car(&self) -> Option<&Car> {
        match &self.control {
            Control::Open(_) => None,
            Control::Mcs(m) => m.design_car.as_ref(),
            Control::Baseline(b) => b.design_car.as_ref(),
        }
    }

    /// Sets the car the controller is designed on (no effect without a controller).
    pub fn set_design_car(&mut self, car: Car) {
        match &mut self.control {
            Control::Open(_) => {}
            Control::Mcs(m) => m.design_car = Some(car),
            Control::Baseline(b) => b.design_car = Some(car),
        }
    }

    /// Sets the integral anti-windup of the controller (no effect without a controller).
    pub fn set_anti_windup(&mut self, a: AntiWindup) {
        match &mut self.control {
            Control::Open(_) => {}
            Control::Mcs(m) => m.anti_windup = a,
            Control::Baseline(b) => b.anti_windup = a,
        }
    }

    /// The plant model (and, with MCS, its coordinates).
    pub fn plant(&self) -> Plant {
        match &self.control {
            Control::Open(p) => (*p).into(),
            Control::Mcs(m) => m.plant,
            Control::Baseline(_) => Plant::Real,
        }
    }

    /// The MCS configuration, if controlled.
    pub fn mcs(&self) -> Option<&McsConfig> {
        match &self.control {
            Control::Mcs(m) => Some(m),
            _ => None,
        }
    }

    /// The MCS configuration to change, if controlled.
    pub fn mcs_mut(&mut self) -> Option<&mut McsConfig> {
        match &mut self.control {
            Control::Mcs(m) => Some(m),
            _ => None,
        }
    }
}

/// Errors of [`run`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SteerError {
    /// Invalid MCS design or weights.
    #[error(transparent)]
    Mcs(#[from] McsError),
    /// Invalid integrator options.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Invalid car.
    #[error(transparent)]
    Vehicle(#[from] skidpad_vehicle::VehicleError),
    /// The sideslip limit is not a finite positive angle.
    #[error("sideslip_limit = {value}: expected {expected}")]
    SideslipLimit {
        /// Value given.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// Closed-loop steady states were asked for without MCS.
    #[error("closed-loop steady states need the MCS controller")]
    SteadyNeedsMcs,
    /// Closed-loop steady states were asked for with the nonlinear reference.
    #[error("closed-loop steady states are computed for the linear reference")]
    SteadyNeedsLinearReference,
    /// The reference model's `A_m` is singular, so it has no unique equilibrium.
    #[error("the reference model's A_m is singular")]
    SingularReference,
    /// The continuation of the closed-loop steady states failed at its start.
    #[error("closed-loop steady-state continuation: {0}")]
    Continuation(#[from] ContError),
    /// The closed loop's eigenvalues could not be computed.
    #[error("closed-loop eigenvalues could not be computed")]
    Eigenvalues,
    /// The baseline controller cannot be designed.
    #[error(transparent)]
    Baseline(#[from] baseline::BaselineError),
    /// A run a test depends on failed numerically.
    #[error("{what} failed at t = {t} s: {reason}")]
    RunFailed {
        /// Which run.
        what: &'static str,
        /// Time reached \[s\].
        t: f64,
        /// The integrator's reason.
        reason: String,
    },
}

impl SteerError {
    /// Whether the error is the input's (a controller that cannot be designed for the car, an
    /// invalid car or integrator option, a sideslip limit out of range) rather than a
    /// computation's: Python's `InvalidInputError` against `NumericalError`, the explorer's 422
    /// against 500.
    pub fn is_invalid_input(&self) -> bool {
        matches!(
            self,
            SteerError::Baseline(_)
                | SteerError::Mcs(_)
                | SteerError::Vehicle(_)
                | SteerError::Sim(_)
                | SteerError::SideslipLimit { .. }
        )
    }
}

/// RMS tracking errors of a run with a controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tracking {
    /// RMS of `β − β_m` \[rad\].
    pub beta: f64,
    /// RMS of `r − r_m` [rad/s].
    pub r: f64,
}

/// Outcome of a manoeuvre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum RunStatus {
    /// Reached `t_end` with `|β|` within the sideslip limit throughout.
    Completed,
    /// Reached `t_end`, but `|β|` passed the sideslip limit (first at `t`): the driver lost
    /// control, though the model did not spin.
    LostControl {
        /// First time `|β|` passed the limit.
        t: f64,
    },
    /// `|β|` reached π/2 (the car spun; the model is singular there).
    Spun {
        /// Time of the spin.
        t: f64,
    },
    /// Numerical failure.
    Failed {
        /// Time reached.
        t: f64,
        /// Cause.
        reason: skidpad_sim::Failure,
    },
}

impl RunStatus {
    /// `completed`, `lost_control`, `spun` or `failed`.
    pub fn as_str(&self) -> &'static str {
        match self {
            RunStatus::Completed => "completed",
            RunStatus::LostControl { .. } => "lost_control",
            RunStatus::Spun { .. } => "spun",
            RunStatus::Failed { .. } => "failed",
        }
    }
}

/// Sampled time series of a manoeuvre.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Sideslip `β` \[rad\].
    pub beta: Vec<f64>,
    /// Yaw rate `r` [rad/s].
    pub r: Vec<f64>,
    /// Driver's steering `δ` \[rad\].
    pub delta: Vec<f64>,
    /// Applied steering `δ_f` \[rad\].
    pub delta_f: Vec<f64>,
    /// Lateral acceleration `a_y = V(β' + r) = (F_f + F_r)/m` [m/s²] of the single-track car
    /// at the sample's `(β, r, δ_f)` (exact kinematics, the car's tyres).
    pub a_y: Vec<f64>,
    /// Ground-plane position X \[m\].
    #[serde(rename = "X")]
    pub x: Vec<f64>,
    /// Ground-plane position Y \[m\].
    #[serde(rename = "Y")]
    pub y: Vec<f64>,
    /// Reference `β_m` (with a controller).
    pub beta_ref: Vec<f64>,
    /// Reference `r_m` (with a controller).
    pub r_ref: Vec<f64>,
    /// Effective gain `K₁` (with MCS).
    pub k1: Vec<f64>,
    /// Effective gain `K₂` (with MCS).
    pub k2: Vec<f64>,
    /// Effective gain `K_R` (with MCS).
    pub k_r: Vec<f64>,
}

/// Result of [`run`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CarRun {
    /// Outcome.
    pub status: RunStatus,
    /// Last time reached.
    pub t_final: f64,
    /// Final plant state by name (`beta`, `r` always, plus the model's own states).
    pub final_state: Vec<(String, f64)>,
    /// Time series.
    pub series: Series,
    /// Largest `|δ_f|` \[rad\] (over the samples and the final point).
    pub peak_delta_f: f64,
    /// Largest `|δ_f'|` [rad/s]: exact at the samples with a limited actuator; with an ideal
    /// actuator or none, the largest difference quotient between samples (a lower bound; a
    /// step steer is a jump).
    pub peak_delta_f_rate: f64,
    /// Time an actuator limit acted \[s\] (sum of sample intervals starting saturated; 0
    /// without a limited actuator).
    pub saturated_time: f64,
    /// First time `|β|` passed the sideslip limit, if it did.
    pub lost_control_at: Option<f64>,
    /// RMS of `β − β_m` and `r − r_m` over the run (with a controller).
    pub rms_tracking: Option<Tracking>,
    /// The `C_e` used (with MCS).
    pub c_e: Option<Vec<f64>>,
    /// The designed baseline controller: gains, target bound (with PI or LQR).
    pub baseline: Option<baseline::BaselineDesign>,
    /// Final tracking error `x_m − x` in the controller's coordinates (with a controller).
    pub final_tracking_error: Option<[f64; 2]>,
    /// The simulated system's whole final state, in its own state order.
    pub final_y: Vec<f64>,
    /// Integrator statistics.
    pub stats: SimStats,
}

impl CarRun {
    /// Final sideslip `β` \[rad\].
    pub fn final_beta(&self) -> f64 {
        self.final_state[0].1
    }

    /// Final yaw rate `r` [rad/s].
    pub fn final_r(&self) -> f64 {
        self.final_state[1].1
    }

    /// The spin time, if the car spun.
    pub fn spin_time(&self) -> Option<f64> {
        match self.status {
            RunStatus::Spun { t } => Some(t),
            _ => None,
        }
    }
}

struct SteerInput<'a> {
    steering: &'a Steering,
    v: f64,
}

impl Input for SteerInput<'_> {
    fn params(&self, t: f64, p: &mut [f64]) {
        p[0] = self.steering.value(t);
        p[1] = self.v;
        p[2] = 1.0;
    }
    fn breakpoints(&self) -> Vec<f64> {
        self.steering.breakpoints()
    }
}

struct Spin<'a> {
    sys: &'a CarSystem,
    v: f64,
}

impl Event for Spin<'_> {
    fn name(&self) -> &str {
        "spun"
    }
    fn value(&self, _t: f64, y: &[f64]) -> f64 {
        let (beta, _) = self.sys.beta_r(&y[layout::PLANT], self.v, 1.0);
        std::f64::consts::FRAC_PI_2 - beta.abs()
    }
}

struct LostControl<'a> {
    sys: &'a CarSystem,
    v: f64,
    limit: f64,
}

impl Event for LostControl<'_> {
    fn name(&self) -> &str {
        "lost_control"
    }
    fn value(&self, _t: f64, y: &[f64]) -> f64 {
        let (beta, _) = self.sys.beta_r(&y[layout::PLANT], self.v, 1.0);
        self.limit - beta.abs()
    }
    fn terminal(&self) -> bool {
        false
    }
}

/// Builds the MCS design of `mcs` for `car` (reference model, `P`, `C_e`).
///
/// The design uses `mcs.design_car` when set (a controller designed once on a nominal car and
/// run on others), else the plant car itself.
pub fn design_for(car: &Car, mcs: &McsConfig) -> Result<McsDesign, SteerError> {
    let car = mcs.design_car.as_ref().unwrap_or(car);
    let v = car.vehicle.speed;
    let reference = match (mcs.plant, mcs.reference) {
        (Plant::Untransformed, Reference::Linear) => linear_single_track_reference(car, v),
        (Plant::Untransformed, Reference::Nonlinear) => {
            linear_single_track_reference(&mcs.ref_car, v)
        }
        (_, Reference::Linear) => linear_canonical_reference(car, v),
        (_, Reference::Nonlinear) => linear_canonical_reference(&mcs.ref_car, v),
    };
    let mut design = McsDesign::new(reference, None, mcs.weights)?;
    if let Some(c) = &mcs.c_e {
        design = design.with_c_e(c.clone())?;
    }
    Ok(design)
}

/// Assembles the simulated system of a spec.
pub fn system_for(spec: &SimSpec) -> Result<CarSystem, SteerError> {
    spec.car.validate()?;
    Ok(match &spec.control {
        Control::Open(plant) => CarSystem::new(
            spec.car,
            (*plant).into(),
            Controller::None,
            Reference::Linear,
            Car::paper(Road::High),
            None,
        ),
        Control::Mcs(m) => {
            m.ref_car.validate()?;
            let sys = CarSystem::new(
                spec.car,
                m.plant,
                Controller::Mcs,
                m.reference,
                m.ref_car,
                Some(design_for(&spec.car, m)?),
            )
            .with_anti_windup(m.anti_windup);
            match m.design_car {
                Some(d) => sys.with_design_car(d),
                None => sys,
            }
        }
        Control::Baseline(b) => {
            if let Some(d) = &b.design_car {
                d.validate()?;
            }
            let design = baseline::design(&spec.car, b)?;
            CarSystem::with_baseline(spec.car, spec.controller(), design)
                .with_anti_windup(b.anti_windup)
        }
    })
}

/// Initial state: at rest on the straight (`β = r = 0`, canonical state 0), gains 0.
pub fn initial_state(sys: &CarSystem) -> Vec<f64> {
    vec![0.0; skidpad_core::System::n_states(sys)]
}

/// Simulates one manoeuvre.
pub fn run(spec: &SimSpec) -> Result<CarRun, SteerError> {
    run_with(spec, true)
}

/// [`run`] without the series (`series` left empty): the status, the metrics and the final
/// state, what a sweep records per run. The same integration and the same samples, so every
/// figure equals [`run`]'s to the bit; the per-sample forces and the series' vectors are not
/// computed.
pub fn run_summary(spec: &SimSpec) -> Result<CarRun, SteerError> {
    run_with(spec, false)
}

fn run_with(spec: &SimSpec, keep_series: bool) -> Result<CarRun, SteerError> {
    let sys = system_for(spec)?;
    let v = spec.car.vehicle.speed;
    let input = SteerInput {
        steering: &spec.steering,
        v,
    };
    skidpad_core::validate::finite_positive("sideslip_limit", spec.sideslip_limit).map_err(
        |e| SteerError::SideslipLimit {
            value: spec.sideslip_limit,
            expected: e.expected,
        },
    )?;
    let spin = Spin { sys: &sys, v };
    let lost = LostControl {
        sys: &sys,
        v,
        limit: spec.sideslip_limit,
    };
    let y0 = initial_state(&sys);
    let mut m = Metrics {
        sys: &sys,
        spec,
        v,
        keep_series,
        body: skidpad_vehicle::SingleTrack::new(spec.car, skidpad_vehicle::ModelKind::Full),
        s: Series::default(),
        peak: 0.0,
        peak_rate: 0.0,
        saturated_time: 0.0,
        last: None,
        e_b: 0.0,
        e_r: 0.0,
        cnt: 0,
        t_final: f64::NAN,
        y_final: Vec::new(),
    };
    let end = simulate_into(
        &sys,
        &input,
        &y0,
        0.0,
        spec.t_end,
        &spec.options,
        &[&spin, &lost],
        &mut m,
    )?;
    let lost_control_at = end
        .crossings
        .iter()
        .find(|(n, _)| n == "lost_control")
        .map(|(_, t)| *t);
    let status = match &end.status {
        Status::Completed => match lost_control_at {
            Some(t) => RunStatus::LostControl { t },
            None => RunStatus::Completed,
        },
        Status::Event { t, .. } => RunStatus::Spun { t: *t },
        Status::Failed { t, reason } => RunStatus::Failed {
            t: *t,
            reason: reason.clone(),
        },
    };
    let Metrics {
        s,
        peak,
        peak_rate,
        saturated_time,
        e_b,
        e_r,
        cnt,
        t_final,
        y_final: last,
        ..
    } = m;
    let (beta, r) = sys.beta_r(&last[layout::PLANT], v, 1.0);
    let mut final_state = vec![("beta".to_string(), beta), ("r".to_string(), r)];
    let names = skidpad_core::System::state_names(&sys);
    for (n, val) in names.iter().zip(&last) {
        if n != "beta" && n != "r" {
            final_state.push((n.clone(), *val));
        }
    }
    let rms_tracking = (cnt > 0).then(|| Tracking {
        beta: (e_b / cnt as f64).sqrt(),
        r: (e_r / cnt as f64).sqrt(),
    });
    let final_tracking_error = sys
        .outputs(&last, spec.steering.value(t_final), v, 1.0)
        .tracking_error;
    Ok(CarRun {
        status,
        t_final,
        final_state,
        series: s,
        peak_delta_f: peak,
        peak_delta_f_rate: peak_rate,
        saturated_time,
        lost_control_at,
        rms_tracking,
        c_e: sys.design().map(|d| d.c_e.clone()),
        baseline: sys.baseline().cloned(),
        final_tracking_error,
        final_y: last,
        stats: end.stats,
    })
}

/// The figures of a run, formed sample by sample as the integration makes them (no
/// trajectory is stored), and its series when asked for.
struct Metrics<'a> {
    sys: &'a CarSystem,
    spec: &'a SimSpec,
    v: f64,
    keep_series: bool,
    body: Option<skidpad_vehicle::SingleTrack>,
    s: Series,
    peak: f64,
    peak_rate: f64,
    saturated_time: f64,
    /// The last sample's time, `δ_f` and whether an actuator limit acted there.
    last: Option<(f64, f64, bool)>,
    e_b: f64,
    e_r: f64,
    cnt: usize,
    /// The last sample (the run's end).
    t_final: f64,
    y_final: Vec<f64>,
}

impl Sink for Metrics<'_> {
    fn sample(&mut self, t: f64, y: &[f64]) {
        let (sys, spec, v) = (self.sys, self.spec, self.v);
        let s = &mut self.s;
        let rho = spec.steering.value(t);
        let (beta, r) = sys.beta_r(&y[layout::PLANT], v, 1.0);
        let out = sys.outputs(y, rho, v, 1.0);
        let df = out.delta_f;
        if self.keep_series {
            s.t.push(t);
            s.beta.push(beta);
            s.r.push(r);
            s.delta.push(rho);
            s.delta_f.push(df);
            if let Some(st) = &self.body {
                let (ff, fr) = st.forces(beta, r, df, v, spec.car.mu);
                s.a_y.push((ff + fr) / spec.car.vehicle.mass);
            }
            s.x.push(y[layout::X]);
            s.y.push(y[layout::Y]);
        }
        self.peak = self.peak.max(df.abs());
        match out.rate {
            Some(rate) => self.peak_rate = self.peak_rate.max(rate.abs()),
            None => {
                if let Some((t0, d0, _)) = self.last.filter(|(t0, ..)| t > *t0) {
                    self.peak_rate = self.peak_rate.max(((df - d0) / (t - t0)).abs());
                }
            }
        }
        if let Some((t0, _, true)) = self.last {
            self.saturated_time += t - t0;
        }
        self.last = Some((t, df, out.saturation.any()));
        if let Some(g) = out.gains.filter(|_| self.keep_series) {
            s.k1.push(g[0]);
            s.k2.push(g[1]);
            s.k_r.push(g[2]);
        }
        if let Some((bm, rm)) = sys.reference_beta_r(y, v) {
            if self.keep_series {
                s.beta_ref.push(bm);
                s.r_ref.push(rm);
            }
            self.e_b += (beta - bm).powi(2);
            self.e_r += (r - rm).powi(2);
            self.cnt += 1;
        }
        self.t_final = t;
        self.y_final.clear();
        self.y_final.extend_from_slice(y);
    }
}
