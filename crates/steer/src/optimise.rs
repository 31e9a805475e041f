//! Numerical tuning of `C_e` for MCS on the untransformed plant (Fig. 11).
//!
//! Cost: the time integral over the δ = 0.02 rad step (4 s) of the squared tracking error,
//! `∫ (β − β_m)² / β_s² + (r − r_m)² / r_s² dt` with `β_s`, `r_s` the reference's steady
//! values (so both states weigh alike); a run that spins or fails costs 10⁶.
//!
//! Scaling `C_e` scales `y_e` and with it the whole adaptation, exactly like scaling `α` and
//! `β_w`; an unconstrained search therefore drifts to huge `C_e` (a stiff, high-gain loop: in a
//! first try it reached `C_e ≈ (−1157, 152)` and needed 10⁵ integration steps for 4 s). So the
//! norm of `C_e` is held at the norm of `[0 1] P` of the `(β, r)` reference, the adaptation
//! weights stay those of the canonical design, and only the direction
//! `C_e = ‖C_e‖ (cos θ, sin θ)` is tuned, by argmin's Nelder–Mead over `θ`.

use crate::{run, Plant, Reference, SimSpec, Steering};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use skidpad_vehicle::Road;

/// Why the tuning gave no `C_e`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TuneError {
    /// The start `C_e` is not a finite, non-zero pair.
    #[error("the start C_e must be two finite numbers, not both zero (got {0:?})")]
    Start(Vec<f64>),
    /// The design the start comes from failed.
    #[error("the MCS design to start from failed: {0}")]
    Design(#[from] crate::SteerError),
    /// The spec to tune has no MCS controller.
    #[error("C_e is tuned for MCS; the spec has no controller")]
    NotMcs,
    /// The optimiser failed.
    #[error("Nelder–Mead failed: {0}")]
    Optimiser(String),
}

/// Result of the tuning.
#[derive(Debug, Clone, PartialEq)]
pub struct Tuned {
    /// The optimum `C_e`.
    pub c_e: Vec<f64>,
    /// Its cost.
    pub cost: f64,
    /// Nelder–Mead iterations.
    pub iterations: u64,
    /// Cost-function evaluations (simulations).
    pub evaluations: u64,
}

struct Cost {
    base: SimSpec,
    norm: f64,
    count: std::cell::Cell<u64>,
}

impl Cost {
    fn c_e(&self, theta: f64) -> Vec<f64> {
        vec![self.norm * theta.cos(), self.norm * theta.sin()]
    }

    fn eval(&self, c: &[f64]) -> f64 {
        self.eval_run(c).0
    }

    /// The cost and the run it comes from (`None` when the spec was invalid).
    fn eval_run(&self, c: &[f64]) -> (f64, Option<crate::CarRun>) {
        self.count.set(self.count.get() + 1);
        let mut spec = self.base.clone();
        if let Some(m) = spec.mcs_mut() {
            m.c_e = Some(c.to_vec());
        }
        let Ok(res) = run(&spec) else {
            return (1e6, None);
        };
        (tracking_cost(&res), Some(res))
    }
}

/// The tuning cost of a run: `∫ ((β − β_m)/β_s)² + ((r − r_m)/r_s)² dt`, with `β_s`, `r_s` the
/// reference's final values; 10⁶ for a run that did not complete within the sideslip limit.
pub fn tracking_cost(res: &crate::CarRun) -> f64 {
    if res.status != crate::RunStatus::Completed {
        return 1e6;
    }
    let s = &res.series;
    let bs = s.beta_ref.last().copied().unwrap_or(1.0).abs().max(1e-6);
    let rs = s.r_ref.last().copied().unwrap_or(1.0).abs().max(1e-6);
    let mut j = 0.0;
    for k in 1..s.t.len() {
        let dt = s.t[k] - s.t[k - 1];
        let e = ((s.beta[k] - s.beta_ref[k]) / bs).powi(2) + ((s.r[k] - s.r_ref[k]) / rs).powi(2);
        j += e * dt;
    }
    if j.is_finite() {
        j
    } else {
        1e6
    }
}

/// One point of the cost landscape over the direction of `C_e` (see [`cost_landscape`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LandscapePoint {
    /// Direction `θ` \[rad\]: `C_e = ‖C_e‖ (cos θ, sin θ)`.
    pub theta: f64,
    /// The `C_e`.
    pub c_e: Vec<f64>,
    /// The tuning cost ([`tracking_cost`]).
    pub cost: f64,
    /// The run's largest `|δ_f|` \[rad\] (NaN when the spec was invalid).
    pub peak_delta_f: f64,
    /// The run's status (`None` when the spec was invalid).
    pub status: Option<crate::RunStatus>,
}

/// The tuning cost of `base` at `C_e = norm (cos θ, sin θ)` for each `θ` in `thetas`: the
/// landscape Nelder–Mead searches, to be drawn beside its optimum.
pub fn cost_landscape(base: &SimSpec, norm: f64, thetas: &[f64]) -> Vec<LandscapePoint> {
    let cost = Cost {
        base: base.clone(),
        norm,
        count: std::cell::Cell::new(0),
    };
    thetas
        .iter()
        .map(|&theta| {
            let c_e = cost.c_e(theta);
            let (j, res) = cost.eval_run(&c_e);
            LandscapePoint {
                theta,
                c_e,
                cost: j,
                peak_delta_f: res.as_ref().map_or(f64::NAN, |r| r.peak_delta_f),
                status: res.map(|r| r.status),
            }
        })
        .collect()
}

impl CostFunction for Cost {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> Result<Self::Output, argmin::core::Error> {
        Ok(self.eval(&self.c_e(p[0])))
    }
}

/// The base manoeuvre of the tuning: the paper's low-friction car with the paper's ideal
/// actuator, MCS on the untransformed plant with the linear reference, δ = 0.02 rad step, 4 s.
pub fn tuning_spec() -> SimSpec {
    let mut s = SimSpec::new(
        Road::Low,
        Steering::Step {
            amplitude: 0.02,
            at: 0.0,
        },
    )
    .controlled(Plant::Untransformed, Reference::Linear);
    s.car.actuator = skidpad_vehicle::Actuator::IDEAL;
    s
}

/// Tunes the direction of `C_e` for `base` (whose `c_e` is ignored), keeping the norm of
/// `start`, from the direction of `start`, with Nelder–Mead.
pub fn tune_c_e(base: &SimSpec, start: &[f64], max_iters: u64) -> Result<Tuned, TuneError> {
    let norm = start.iter().map(|c| c * c).sum::<f64>().sqrt();
    if start.len() != 2 || !(norm > 0.0 && norm.is_finite()) {
        return Err(TuneError::Start(start.to_vec()));
    }
    let theta0 = start[1].atan2(start[0]);
    let cost = Cost {
        base: base.clone(),
        norm,
        count: std::cell::Cell::new(0),
    };
    let solver = NelderMead::new(vec![vec![theta0], vec![theta0 + 0.3]])
        .with_sd_tolerance(1e-6)
        .map_err(|e| TuneError::Optimiser(e.to_string()))?;
    let res = Executor::new(cost, solver)
        .configure(|s| s.max_iters(max_iters))
        .run()
        .map_err(|e| TuneError::Optimiser(e.to_string()))?;
    let st = res.state();
    let best = st
        .get_best_param()
        .cloned()
        .ok_or_else(|| TuneError::Optimiser("no optimum found".into()))?;
    let evaluations = res
        .problem
        .problem
        .as_ref()
        .map(|c| c.count.get())
        .unwrap_or(0);
    let c = res
        .problem
        .problem
        .as_ref()
        .map(|c| c.c_e(best[0]))
        .ok_or_else(|| TuneError::Optimiser("the problem was not returned".into()))?;
    Ok(Tuned {
        c_e: c,
        cost: st.get_best_cost(),
        iterations: st.get_iter(),
        evaluations,
    })
}

/// Tunes `C_e` for `base` starting from the `[0 1] P` of its own design (the `(β, r)` reference
/// for the untransformed plant); returns the start and the result.
pub fn tune_from_design(base: &SimSpec, max_iters: u64) -> Result<(Vec<f64>, Tuned), TuneError> {
    let mcs = base.mcs().ok_or(TuneError::NotMcs)?;
    let start = crate::design_for(&base.car, mcs)?.c_e;
    let tuned = tune_c_e(base, &start, max_iters)?;
    Ok((start, tuned))
}

/// Whether `spec` needs a tuned `C_e`: MCS on the untransformed plant without one given.
pub fn needs_tuning(spec: &SimSpec) -> bool {
    spec.mcs()
        .is_some_and(|m| m.plant == Plant::Untransformed && m.c_e.is_none())
}

/// [`tune_if_needed`] with the tuned `C_e` set on `spec`'s MCS: what every client does before
/// it runs a spec (the command line, the Python package, the explorer).
pub fn ensure_c_e(spec: &mut SimSpec, max_iters: u64) -> Result<Option<Tuned>, TuneError> {
    let tuned = tune_if_needed(spec, max_iters)?;
    if let (Some(t), Some(m)) = (&tuned, spec.mcs_mut()) {
        m.c_e = Some(t.c_e.clone());
    }
    Ok(tuned)
}

/// Fig. 11's procedure for any spec that needs it (see [`needs_tuning`]): `C_e` tuned on
/// [`tuning_spec`] with `spec`'s car, weights and reference, from its own `[0 1] P`. `None` when
/// no tuning is needed.
pub fn tune_if_needed(spec: &SimSpec, max_iters: u64) -> Result<Option<Tuned>, TuneError> {
    if !needs_tuning(spec) {
        return Ok(None);
    }
    let (Some(m), mut base) = (spec.mcs(), tuning_spec()) else {
        return Ok(None);
    };
    base.car = spec.car;
    if let Some(b) = base.mcs_mut() {
        b.weights = m.weights;
        b.reference = m.reference;
    }
    Ok(Some(tune_from_design(&base, max_iters)?.1))
}
