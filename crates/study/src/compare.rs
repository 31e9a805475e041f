//! Controllers side by side: open loop, MCS and the baselines ([`skidpad_steer::baseline`]) on
//! the same manoeuvres, each controller acting through the car's limited actuator (angle,
//! rate, lag) and designed on the car it drives.

use crate::standard::{iso7401, iso7401_amplitude, StandardError};
use rayon::prelude::*;
use skidpad_steer::baseline::BaselineConfig;
use skidpad_steer::iso7401::{StepError, StepMetrics};
use skidpad_steer::swd::{sine_with_dwell, SineWithDwell};
use skidpad_steer::{
    run, CarRun, Control, McsConfig, OpenPlant, Plant, Reference, RunStatus, SimSpec, Steering,
};
use skidpad_vehicle::{Car, Road};

/// The contenders: open loop, MCS (real plant, linear reference, default weights), PI and LQR
/// (default gains and friction bound), as `(name, control)`.
pub fn contenders() -> Vec<(&'static str, Control)> {
    vec![
        ("open loop", Control::Open(OpenPlant::Real)),
        (
            "MCS",
            Control::Mcs(Box::new(McsConfig::new(Plant::Real, Reference::Linear))),
        ),
        ("PI", Control::Baseline(Box::new(BaselineConfig::pi()))),
        ("LQR", Control::Baseline(Box::new(BaselineConfig::lqr()))),
    ]
}

/// The summary of one run of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The manoeuvre.
    pub manoeuvre: String,
    /// The controller's name.
    pub controller: &'static str,
    /// How the run ended.
    pub status: RunStatus,
    /// Largest `|β|` \[rad\].
    pub peak_beta: f64,
    /// Final yaw rate \[rad/s\].
    pub final_r: f64,
    /// The controller's final yaw-rate target \[rad/s\] (with a controller).
    pub final_r_target: Option<f64>,
    /// Largest `|δ_f|` \[rad\].
    pub peak_delta_f: f64,
    /// Largest `|δ_f'|` [rad/s].
    pub peak_delta_f_rate: f64,
    /// Time an actuator limit acted \[s\].
    pub saturated_time: f64,
    /// RHS evaluations of the run.
    pub rhs_evals: u64,
}

impl Outcome {
    fn of(manoeuvre: &str, controller: &'static str, r: &CarRun) -> Outcome {
        Outcome {
            manoeuvre: manoeuvre.to_string(),
            controller,
            status: r.status.clone(),
            peak_beta: r.series.beta.iter().fold(0.0_f64, |m, b| m.max(b.abs())),
            final_r: r.final_r(),
            final_r_target: r.series.r_ref.last().copied(),
            peak_delta_f: r.peak_delta_f,
            peak_delta_f_rate: r.peak_delta_f_rate,
            saturated_time: r.saturated_time,
            rhs_evals: r.stats.rhs_evals,
        }
    }
}

/// An ISO 7401 step of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct StepTest {
    /// Car label.
    pub car: String,
    /// The controller's name.
    pub controller: &'static str,
    /// Road-wheel angle of the step \[rad\] and the open-loop steady `a_y` it gives [m/s²].
    pub amplitude: (f64, f64),
    /// The run's summary.
    pub outcome: Outcome,
    /// Its metrics, or why there are none.
    pub metrics: Result<StepMetrics, StepError>,
}

/// A sine-with-dwell test of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct DwellTest {
    /// Car label.
    pub car: String,
    /// The controller's name.
    pub controller: &'static str,
    /// The test.
    pub test: SineWithDwell,
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The paper's step steers (7 s from rest), one outcome per controller.
    pub steps: Vec<Outcome>,
    /// ISO 7401 step steers on both paper cars.
    pub iso7401: Vec<StepTest>,
    /// Sine with dwell on both paper cars.
    pub swd: Vec<DwellTest>,
}

/// Length of the comparison's ISO 7401 runs \[s\]: long enough for MCS's adaptation to settle
/// (at 6 s its yaw rate still changed by 1–4 % over the last second, at 12 s by 0.2–0.5 %).
pub const ISO7401_T_END: f64 = 40.0;

/// The paper's step steers of the comparison: `(label, road, δ)`.
pub const STEPS: [(&str, Road, f64); 5] = [
    ("LFR step 0.02 rad", Road::Low, 0.02),
    ("LFR step 0.03 rad", Road::Low, 0.03),
    ("LFR step 0.04 rad", Road::Low, 0.04),
    ("LFR step 0.05 rad", Road::Low, 0.05),
    ("HFR step 0.04 rad", Road::High, 0.04),
];

fn base(car: Car, control: &Control) -> SimSpec {
    SimSpec::base(car, control.clone())
}

/// Runs the comparison on the paper's cars with their default (limited) actuator, in parallel.
pub fn compare() -> Result<Comparison, StandardError> {
    let who = contenders();
    let jobs: Vec<(usize, usize)> = (0..STEPS.len())
        .flat_map(|i| (0..who.len()).map(move |j| (i, j)))
        .collect();
    let steps = jobs
        .par_iter()
        .map(|&(i, j)| {
            let (label, road, d) = STEPS[i];
            let mut s = base(Car::paper(road), &who[j].1);
            s.steering = Steering::Step {
                amplitude: d,
                at: 0.0,
            };
            s.t_end = 7.0;
            Ok(Outcome::of(label, who[j].0, &run(&s)?))
        })
        .collect::<Result<Vec<_>, StandardError>>()?;
    let cars = [(Road::Low, "LFR"), (Road::High, "HFR")];
    let pairs: Vec<(usize, usize)> = (0..cars.len())
        .flat_map(|i| (0..who.len()).map(move |j| (i, j)))
        .collect();
    let amplitudes = cars
        .iter()
        .map(|(road, _)| iso7401_amplitude(&Car::paper(*road)))
        .collect::<Result<Vec<_>, _>>()?;
    let iso = pairs
        .par_iter()
        .map(|&(i, j)| {
            let (road, name) = cars[i];
            let car = Car::paper(road);
            let amp = amplitudes[i];
            let (r, m) = iso7401(&car, &base(car, &who[j].1), amp.delta, 0.1, ISO7401_T_END)?;
            Ok(StepTest {
                car: name.to_string(),
                controller: who[j].0,
                amplitude: (amp.delta, amp.a_y),
                outcome: Outcome::of(&format!("ISO 7401 {name}"), who[j].0, &r),
                metrics: m,
            })
        })
        .collect::<Result<Vec<_>, StandardError>>()?;
    let swd = pairs
        .par_iter()
        .map(|&(i, j)| {
            let (road, name) = cars[i];
            let car = Car::paper(road);
            Ok(DwellTest {
                car: name.to_string(),
                controller: who[j].0,
                test: sine_with_dwell(&car, &base(car, &who[j].1))?,
            })
        })
        .collect::<Result<Vec<_>, StandardError>>()?;
    Ok(Comparison {
        steps,
        iso7401: iso,
        swd,
    })
}
