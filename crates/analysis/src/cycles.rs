//! Limit cycles by simulation: the period and extrema of the orbit a trajectory settles on,
//! measured on the integrator's dense output — the independent check of a cycle found by
//! continuation ([`skidpad_cont::cycles_from_hopf`]).

use serde::{Deserialize, Serialize};
use skidpad_core::root::illinois;
use skidpad_core::System;
use skidpad_sim::{Constant, Failure, Method, SimError, SimOptions, SimStats, Solver, StepOutcome};
use std::time::Instant;

/// How to measure a cycle by simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleSimSpec {
    /// Time integrated before measuring (to let the trajectory settle on the cycle).
    pub settle: f64,
    /// The state whose upward crossings of `level` define the Poincaré section.
    pub section: usize,
    /// The section's level.
    pub level: f64,
    /// The measurement ends when two successive periods agree to this relative tolerance.
    pub period_tol: f64,
    /// Longest time integrated (settling included).
    pub t_max: f64,
    /// Relative tolerance of the integrator (DOP853).
    pub rtol: f64,
    /// Absolute tolerance of the integrator.
    pub atol: f64,
}

impl Default for CycleSimSpec {
    fn default() -> Self {
        Self {
            settle: 0.0,
            section: 0,
            level: 0.0,
            period_tol: 1e-10,
            t_max: 1e4,
            rtol: 1e-12,
            atol: 1e-14,
        }
    }
}

/// The cycle a trajectory settled on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulatedCycle {
    /// Time between the last two upward crossings of the section.
    pub period: f64,
    /// Change of the period over the last revolution (absolute).
    pub period_change: f64,
    /// Minimum of each state over the last revolution.
    pub min: Vec<f64>,
    /// Maximum of each state over the last revolution.
    pub max: Vec<f64>,
    /// The state at the last crossing.
    pub at_section: Vec<f64>,
    /// The time of the last crossing.
    pub t_section: f64,
    /// Revolutions measured.
    pub revolutions: usize,
    /// Integrator work (wall time included).
    pub stats: SimStats,
}

/// Why no cycle was measured.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CycleSimError {
    /// The specification or the initial state is invalid.
    #[error(transparent)]
    Invalid(#[from] SimError),
    /// A specification field is out of range.
    #[error("cycle simulation `{name}` = {value}: expected {expected}")]
    InvalidOption {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
    /// The integration failed.
    #[error("the integration failed at t = {t}: {failure}")]
    Failed {
        /// When.
        t: f64,
        /// Why.
        failure: Failure,
    },
    /// The trajectory did not settle on a cycle by `t_max`.
    #[error("no periodic orbit measured by t = {t_max}: {crossings} crossings of the section after settling, last period change {change:.3e}")]
    NotPeriodic {
        /// The time limit.
        t_max: f64,
        /// Upward crossings seen after settling.
        crossings: usize,
        /// The last relative change of the period (infinite with fewer than three crossings).
        change: f64,
    },
}

/// Integrates `sys` at fixed `params` from `x0` and measures the cycle it settles on: the period
/// between upward crossings of `x[section] = level` (located on the dense output), and every
/// state's extrema over the last revolution (at the zeros of `x_i'`, located the same way).
pub fn simulate_cycle<M: System>(
    sys: &M,
    params: &[f64],
    x0: &[f64],
    spec: &CycleSimSpec,
) -> Result<SimulatedCycle, CycleSimError> {
    let start = Instant::now();
    let n = sys.n_states();
    if spec.section >= n {
        return Err(CycleSimError::InvalidOption {
            name: "section",
            value: spec.section as f64,
            expected: "a state index",
        });
    }
    for (name, v) in [
        ("period_tol", spec.period_tol),
        ("t_max", spec.t_max),
        ("rtol", spec.rtol),
        ("atol", spec.atol),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CycleSimError::InvalidOption {
                name,
                value: v,
                expected: "a finite positive number",
            });
        }
    }
    if !(spec.settle.is_finite() && spec.settle >= 0.0 && spec.settle < spec.t_max) {
        return Err(CycleSimError::InvalidOption {
            name: "settle",
            value: spec.settle,
            expected: "a time in [0, t_max)",
        });
    }
    if !spec.level.is_finite() {
        return Err(CycleSimError::InvalidOption {
            name: "level",
            value: spec.level,
            expected: "a finite number",
        });
    }
    let input = Constant(params.to_vec());
    let opts = SimOptions {
        method: Method::Dop853,
        rtol: spec.rtol,
        atol: spec.atol,
        max_steps: u64::MAX,
        ..Default::default()
    };
    let mut solver = Solver::new(sys, &input, x0, 0.0, spec.t_max, &opts)?;
    let a = spec.section;
    let mut y_old = x0.to_vec();
    let mut f_old = vec![0.0; n];
    let mut f_new = vec![0.0; n];
    sys.rhs(x0, params, &mut f_old);
    let mut buf = vec![0.0; n];
    let mut crossings: Vec<(f64, Vec<f64>)> = Vec::new();
    let (mut lo, mut hi) = (vec![f64::INFINITY; n], vec![f64::NEG_INFINITY; n]);
    let mut change = f64::INFINITY;
    loop {
        let (t_old, t) = match solver.step() {
            Ok(StepOutcome::Accepted { t_old, t }) => (t_old, t),
            Ok(StepOutcome::Finished) => {
                return Err(CycleSimError::NotPeriodic {
                    t_max: spec.t_max,
                    crossings: crossings.len(),
                    change,
                })
            }
            Err(failure) => {
                return Err(CycleSimError::Failed {
                    t: solver.t(),
                    failure,
                })
            }
        };
        let y = solver.y().to_vec();
        sys.rhs(&y, params, &mut f_new);
        if t_old >= spec.settle {
            // extrema of each state inside the step: zeros of x_i'
            for i in 0..n {
                if f_old[i] * f_new[i] < 0.0 {
                    let mut dx = |s: f64| -> Result<f64, ()> {
                        solver.interpolate(s, &mut buf).map_err(|_| ())?;
                        let mut d = vec![0.0; n];
                        sys.rhs(&buf, params, &mut d);
                        Ok(d[i])
                    };
                    if let Ok(root) = illinois(
                        &mut dx,
                        (t_old, t),
                        (f_old[i], f_new[i]),
                        |w, x| w <= 1e-15 * x.abs().max(1.0),
                        60,
                    ) {
                        if solver.interpolate(root.x(), &mut buf).is_ok() {
                            lo[i] = lo[i].min(buf[i]);
                            hi[i] = hi[i].max(buf[i]);
                        }
                    }
                }
                lo[i] = lo[i].min(y[i]);
                hi[i] = hi[i].max(y[i]);
            }
            let (ga, gb) = (y_old[a] - spec.level, y[a] - spec.level);
            if ga < 0.0 && gb >= 0.0 {
                let mut g = |s: f64| -> Result<f64, ()> {
                    solver.interpolate(s, &mut buf).map_err(|_| ())?;
                    Ok(buf[a] - spec.level)
                };
                let root = illinois(
                    &mut g,
                    (t_old, t),
                    (ga, gb),
                    |w, x| w <= 1e-15 * x.abs().max(1.0),
                    60,
                )
                .map_err(|_| CycleSimError::Failed {
                    t,
                    failure: Failure::NonFinite,
                })?;
                let tc = root.x();
                solver.interpolate(tc, &mut buf).ok();
                crossings.push((tc, buf.clone()));
                // a revolution ends here: keep its extrema, start the next one's
                let last_lo = std::mem::replace(&mut lo, y.clone());
                let last_hi = std::mem::replace(&mut hi, y.clone());
                let k = crossings.len();
                if k >= 3 {
                    let t1 = crossings[k - 1].0 - crossings[k - 2].0;
                    let t0 = crossings[k - 2].0 - crossings[k - 3].0;
                    change = (t1 - t0).abs();
                    if change <= spec.period_tol * t1 {
                        let mut stats = solver.stats();
                        stats.wall_time_s = start.elapsed().as_secs_f64();
                        return Ok(SimulatedCycle {
                            period: t1,
                            period_change: change,
                            min: last_lo,
                            max: last_hi,
                            at_section: crossings[k - 1].1.clone(),
                            t_section: crossings[k - 1].0,
                            revolutions: k - 1,
                            stats,
                        });
                    }
                }
            }
        }
        y_old = y;
        std::mem::swap(&mut f_old, &mut f_new);
    }
}

/// The driver-in-the-loop car's equilibria in one parameter and the cycles born at their Hopf
/// points (see [`driver_cycles`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DriverStudy {
    /// The car.
    pub car: skidpad_vehicle::Car,
    /// The driver.
    pub driver: skidpad_vehicle::Driver,
    /// Path curvature `κ` \[1/m\]: 0 for the straight line.
    pub curvature: f64,
    /// The continuation parameter.
    pub param: skidpad_vehicle::DriverParam,
    /// Its window; the branch of equilibria starts at the car's (or driver's) own value, which
    /// must lie inside.
    pub window: (f64, f64),
    /// Options of the cycle branches (their parameter window is `window`).
    pub cycles: skidpad_cont::CycleOptions,
    /// A cycle branch stops when its period exceeds this many times the Hopf period `2π/ω`
    /// (an orbit approaching a homoclinic one).
    pub period_factor: f64,
}

impl DriverStudy {
    /// The study of `car` with its own driver (or [`skidpad_vehicle::Driver::DEFAULT`]) on a
    /// straight line, in `param` over `window`, with 30 mesh intervals of degree 4.
    pub fn new(
        car: skidpad_vehicle::Car,
        param: skidpad_vehicle::DriverParam,
        window: (f64, f64),
    ) -> Self {
        Self {
            car,
            driver: car.driver.unwrap_or_default(),
            curvature: 0.0,
            param,
            window,
            cycles: skidpad_cont::CycleOptions {
                ntst: 30,
                ncol: 4,
                ds: 1e-3,
                ds_max: 0.5,
                max_points: 400,
                ..Default::default()
            },
            period_factor: 10.0,
        }
    }

    /// The system and its parameter vector at the start.
    pub fn system(&self) -> (skidpad_vehicle::DriverCar, Vec<f64>) {
        let sys = skidpad_vehicle::DriverCar::new(self.car, self.driver.pade_order);
        let params = sys.params(&self.driver, self.curvature);
        (sys, params)
    }
}

/// The result of [`driver_cycles`].
#[derive(Debug, Clone, PartialEq)]
pub struct DriverCycles {
    /// The branch of equilibria (straight running or the steady turn on the circle).
    pub equilibria: skidpad_cont::Branch,
    /// One cycle branch per Hopf point of `equilibria`, in order.
    pub cycles: Vec<skidpad_cont::CycleBranch>,
    /// Hopf points whose cycle branch did not start: `(parameter, reason)`.
    pub failed: Vec<(f64, String)>,
}

/// Errors of [`driver_cycles`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DriverStudyError {
    /// An input is out of range (the field is named).
    #[error(transparent)]
    Invalid(#[from] skidpad_core::validate::InvalidValue),
    /// The car is invalid.
    #[error(transparent)]
    Car(#[from] skidpad_vehicle::VehicleError),
    /// The continuation could not start.
    #[error(transparent)]
    Continuation(#[from] skidpad_cont::ContError),
    /// No steady state on the path at the start value.
    #[error("no steady state of the car and driver on the path at {param} = {value}: {reason}")]
    NoEquilibrium {
        /// The continuation parameter.
        param: String,
        /// Its start value.
        value: f64,
        /// Newton's failure.
        reason: String,
    },
}

impl DriverStudyError {
    /// Whether the error is the caller's input (a field out of range, an invalid car or
    /// option) rather than a numerical outcome (no steady state, a failed start).
    pub fn is_invalid_input(&self) -> bool {
        match self {
            DriverStudyError::Invalid(_) | DriverStudyError::Car(_) => true,
            DriverStudyError::Continuation(c) => matches!(
                c,
                skidpad_cont::ContError::InvalidOption { .. }
                    | skidpad_cont::ContError::StartOutsideWindow { .. }
                    | skidpad_cont::ContError::Dimension { .. }
                    | skidpad_cont::ContError::NonFinite { .. }
            ),
            DriverStudyError::NoEquilibrium { .. } => false,
        }
    }
}

/// The equilibrium of the driver-in-the-loop car at the start: straight running (all zero) on
/// a straight line; on a circle the steady turn, followed from straight running by
/// continuation in the curvature (a Newton guess from the kinematic turn fails for cars that
/// understeer strongly, and the homotopy also says when the circle cannot be driven).
fn driver_equilibrium(
    study: &DriverStudy,
    sys: &skidpad_vehicle::DriverCar,
    params: &[f64],
) -> Result<Vec<f64>, DriverStudyError> {
    use skidpad_vehicle::DriverParam as P;
    let n = sys.n_states();
    let kappa = params[P::Curvature.index()];
    if kappa == 0.0 {
        return Ok(vec![0.0; n]);
    }
    let mut p0 = params.to_vec();
    p0[P::Curvature.index()] = 0.0;
    let problem = skidpad_cont::Problem::new(*sys, p0, P::Curvature.index());
    let par = skidpad_cont::ContinuationPar {
        p_min: kappa.min(0.0),
        p_max: kappa.max(0.0),
        ds: 1e-4,
        ds_max: 0.05,
        max_points: 5000,
        directions: if kappa > 0.0 {
            skidpad_cont::Directions::Forward
        } else {
            skidpad_cont::Directions::Backward
        },
        detect_bp: false,
        detect_hopf: false,
        ..Default::default()
    };
    let fail = |reason: String| DriverStudyError::NoEquilibrium {
        param: study.param.to_string(),
        value: params[study.param.index()],
        reason,
    };
    let b = skidpad_cont::continuation(&problem, &vec![0.0; n], &par)
        .map_err(|e| fail(e.to_string()))?;
    let fold = b.special(skidpad_cont::Label::Lp).next().map(|lp| lp.param);
    let end = b
        .points
        .iter()
        .find(|p| p.param == kappa)
        .filter(|_| fold.is_none())
        .ok_or_else(|| match fold {
            Some(k) => fail(format!(
                "at {} m/s the steady turn reaches its limit (a fold, the most lateral acceleration this car and driver hold) at a radius of {} m; a {} m circle is tighter: choose a larger radius or a lower speed",
                skidpad_core::validate::short(params[P::Speed.index()]),
                skidpad_core::validate::short(1.0 / k.abs()),
                skidpad_core::validate::short(1.0 / kappa.abs())
            )),
            None => fail(format!(
                "the steady turn from straight running does not reach the circle (curvature {}): {}",
                kappa,
                b.stop_summary()
            )),
        })?;
    Ok(end.state.clone())
}

/// Checks the study's inputs, naming the field.
fn check_study(study: &DriverStudy) -> Result<(), DriverStudyError> {
    use skidpad_core::validate::{window, InvalidValue};
    study.car.validate()?;
    study.driver.validate()?;
    if !skidpad_vehicle::DriverParam::Curvature.accepts(study.curvature) {
        return Err(InvalidValue::new(
            "curvature",
            study.curvature,
            skidpad_vehicle::DriverParam::Curvature.range_text(),
        )
        .into());
    }
    window("window", study.window)?;
    for v in [study.window.0, study.window.1] {
        if !study.param.accepts(v) {
            return Err(InvalidValue::new("window", v, study.param.range_text()).into());
        }
    }
    if study.param == skidpad_vehicle::DriverParam::Delay && study.driver.pade_order == 0 {
        return Err(InvalidValue::new(
            "pade_order",
            0.0,
            "a Padé order above 0 when the delay is a parameter (it acts only through its states)",
        )
        .into());
    }
    if !(study.period_factor.is_finite() && study.period_factor > 1.0) {
        return Err(
            InvalidValue::new("period_factor", study.period_factor, "a number above 1").into(),
        );
    }
    let (_, params) = study.system();
    let p0 = params[study.param.index()];
    if p0 < study.window.0 || p0 > study.window.1 {
        return Err(InvalidValue::new(
            "window",
            p0,
            "a window holding the start value of the parameter",
        )
        .into());
    }
    Ok(())
}

/// The equilibria of the driver-in-the-loop car in `study.param` over `study.window` (from
/// the start value both ways), with Hopf points located and their first Lyapunov
/// coefficients, and the branch of limit cycles born at each Hopf point, with Floquet
/// multipliers and the bifurcations of cycles.
pub fn driver_cycles(study: &DriverStudy) -> Result<DriverCycles, DriverStudyError> {
    check_study(study)?;
    study.cycles.validate()?;
    let (sys, params) = study.system();
    let x0 = driver_equilibrium(study, &sys, &params)?;
    let problem = skidpad_cont::Problem::new(sys, params, study.param.index());
    let mut par = crate::diagram::step_defaults(study.window);
    par.p_min = study.window.0;
    par.p_max = study.window.1;
    // the arclength runs in the states too (a lateral offset in metres moves fast with the
    // curvature): a floor on the step keeps the point budget enough for any window
    par.ds_max = ((study.window.1 - study.window.0) / 200.0).max(0.05);
    par.ds = par.ds.min(par.ds_max);
    par.max_points = 5000;
    let equilibria = skidpad_cont::continuation(&problem, &x0, &par)?;
    let mut cycles: Vec<skidpad_cont::CycleBranch> = Vec::new();
    let mut failed = Vec::new();
    let width = study.window.1 - study.window.0;
    for h in equilibria.special(skidpad_cont::Label::Hopf) {
        // a branch that ended at this Hopf point (it joins two) is already this one's
        let joined = cycles.iter().any(|b| match b.stop {
            skidpad_cont::CycleStop::Collapsed { param } => (param - h.param).abs() < 0.01 * width,
            _ => false,
        });
        if joined {
            continue;
        }
        let mut opts = study.cycles.clone();
        opts.p_min = study.window.0;
        opts.p_max = study.window.1;
        if let Some(w) = h.frequency {
            opts.period_max = opts
                .period_max
                .min(study.period_factor * 2.0 * std::f64::consts::PI / w);
        }
        match skidpad_cont::cycles_from_hopf(&problem, &equilibria, h, &opts) {
            Ok(b) => cycles.push(b),
            Err(e) => failed.push((h.param, e.to_string())),
        }
    }
    Ok(DriverCycles {
        equilibria,
        cycles,
        failed,
    })
}

/// The Hopf curves of the driver-in-the-loop car in `study.param` and `second` over
/// `second_window` (and `study.window` for the first): every Hopf point of the one-parameter
/// branch continued in two parameters (e.g. the critical speed against the driver's delay).
pub fn driver_hopf_curves(
    study: &DriverStudy,
    equilibria: &skidpad_cont::Branch,
    second: skidpad_vehicle::DriverParam,
    second_window: (f64, f64),
) -> Result<Vec<skidpad_cont::HopfCurve>, DriverStudyError> {
    check_study(study)?;
    skidpad_core::validate::window("second window", second_window)?;
    for v in [second_window.0, second_window.1] {
        if !second.accepts(v) {
            return Err(skidpad_core::validate::InvalidValue::new(
                "second window",
                v,
                second.range_text(),
            )
            .into());
        }
    }
    if second == skidpad_vehicle::DriverParam::Delay && study.driver.pade_order == 0 {
        return Err(skidpad_core::validate::InvalidValue::new(
            "pade_order",
            0.0,
            "a Padé order above 0 when the delay is a parameter (it acts only through its states)",
        )
        .into());
    }
    if second == study.param {
        return Err(skidpad_core::validate::InvalidValue::new(
            "second",
            second.index() as f64,
            "a second parameter other than the first",
        )
        .into());
    }
    let (sys, _) = study.system();
    let mut par = crate::diagram::step_defaults(second_window);
    par.p_min = second_window.0;
    par.p_max = second_window.1;
    // the arclength runs in (x, p_a, p_b): the carried parameter (a speed in m/s, say) may move
    // much faster than the second one, so the step is not limited by p_b's window alone
    par.ds_max = ((second_window.1 - second_window.0) / 40.0).max(0.25);
    par.ds = par.ds.min(par.ds_max);
    equilibria
        .special(skidpad_cont::Label::Hopf)
        .map(|h| {
            let start = skidpad_cont::HopfStart::at(equilibria, h, second.index())?;
            skidpad_cont::hopf_curve_within(&sys, &start, study.window, &par)
                .map_err(DriverStudyError::from)
        })
        .collect()
}
