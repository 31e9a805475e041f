//! Robustness of MCS with fixed weights: seeded Monte Carlo cars around a nominal one, each
//! given the same step steer, with and without the controller.

use crate::sweep::{run_one, Design, Row, RowStatus, SweepParam};
use rayon::prelude::*;
use skidpad_sim::Output;
use skidpad_steer::{Plant, Reference, SimSpec, Steering};
use skidpad_vehicle::{Car, Road};

/// The study's outcome: one row per car, for each loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Robustness {
    /// The sampled cars.
    pub design: Design,
    /// Step amplitude \[rad\].
    pub delta: f64,
    /// Run length \[s\].
    pub t_end: f64,
    /// Open-loop runs.
    pub open: Vec<Row>,
    /// Runs with MCS (real plant, linear reference, default weights) and the paper's ideal
    /// actuator.
    pub mcs: Vec<Row>,
    /// The same with the nominal car's limited actuator.
    pub mcs_limited: Vec<Row>,
    /// PI yaw-rate control (default gains and friction bound, designed on the nominal car)
    /// with the limited actuator.
    pub pi_limited: Vec<Row>,
    /// LQR with integral action (default weights and friction bound, designed on the nominal
    /// car) with the limited actuator.
    pub lqr_limited: Vec<Row>,
}

/// Counts of one loop of the study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSummary {
    /// Runs.
    pub runs: usize,
    /// Runs that spun.
    pub spun: usize,
    /// Runs that completed but passed the sideslip limit.
    pub lost_control: usize,
    /// Runs that failed or were invalid.
    pub failed: usize,
    /// Median spin time of the runs that spun \[s\] (the upper median).
    pub median_spin_time: Option<f64>,
}

impl LoopSummary {
    /// The counts of `rows`.
    pub fn of(rows: &[Row]) -> LoopSummary {
        let mut spun: Vec<f64> = rows.iter().filter_map(|r| r.spin_time).collect();
        spun.sort_by(f64::total_cmp);
        LoopSummary {
            runs: rows.len(),
            spun: spun.len(),
            lost_control: rows
                .iter()
                .filter(|r| r.status == RowStatus::LostControl)
                .count(),
            failed: rows
                .iter()
                .filter(|r| matches!(r.status, RowStatus::Failed | RowStatus::Invalid))
                .count(),
            median_spin_time: spun.get(spun.len() / 2).copied(),
        }
    }
}

/// `samples` seeded Monte Carlo cars around `nominal` (mass and yaw inertia ±20 %, friction
/// scale 0.7–1.3, speed 10–40 m/s), each given a `δ = 0.03` rad step for 6 s from rest, open
/// loop and with MCS (real plant, linear reference, default weights, designed once on the
/// nominal car: reference model, `P`, `C_e` and measurement map at its speed), with the ideal
/// and with the nominal car's limited actuator, and with the PI and LQR baselines (designed on
/// the nominal car, limited actuator), in parallel. Metrics on a 0.05 s grid.
pub fn robustness(nominal: &Car, samples: u64, seed: u64) -> Robustness {
    let (delta, t_end) = (0.03, 6.0);
    let design = Design::MonteCarlo {
        ranges: vec![
            (
                SweepParam::Mass,
                0.8 * nominal.vehicle.mass,
                1.2 * nominal.vehicle.mass,
            ),
            (
                SweepParam::YawInertia,
                0.8 * nominal.vehicle.yaw_inertia,
                1.2 * nominal.vehicle.yaw_inertia,
            ),
            (SweepParam::Mu, 0.7, 1.3),
            (SweepParam::Speed, 10.0, 40.0),
        ],
        samples,
        seed,
    };
    let mut open = SimSpec::new(
        Road::Low,
        Steering::Step {
            amplitude: delta,
            at: 0.0,
        },
    );
    open.car = *nominal;
    open.t_end = t_end;
    open.options.output = Output::Every(0.05);
    let mut mcs_limited = open.clone().controlled(Plant::Real, Reference::Linear);
    if let Some(m) = mcs_limited.mcs_mut() {
        m.design_car = Some(*nominal);
    }
    let mut mcs = mcs_limited.clone();
    mcs.car.actuator = skidpad_vehicle::Actuator::IDEAL;
    let baseline = |cfg: skidpad_steer::baseline::BaselineConfig| {
        let mut s = open.clone().with_baseline(cfg);
        s.set_design_car(*nominal);
        s
    };
    let pi = baseline(skidpad_steer::baseline::BaselineConfig::pi());
    let lqr = baseline(skidpad_steer::baseline::BaselineConfig::lqr());
    let rows = |base: &SimSpec| -> Vec<Row> {
        (0..samples)
            .into_par_iter()
            .map(|i| run_one(base, &design, i))
            .collect()
    };
    Robustness {
        open: rows(&open),
        mcs: rows(&mcs),
        mcs_limited: rows(&mcs_limited),
        pi_limited: rows(&pi),
        lqr_limited: rows(&lqr),
        design: design.clone(),
        delta,
        t_end,
    }
}
