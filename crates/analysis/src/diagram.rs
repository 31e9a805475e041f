//! Equilibrium branches of the car: the continuation engine applied to a vehicle model, started
//! from the straight-ahead equilibrium at `δ = 0`, and the stability map (fold curves) built
//! from its limit points.

use skidpad_cont::{
    continuation, fold_curve, Branch, ContError, ContinuationPar, Directions, FoldCurve, Label,
    Problem,
};
use skidpad_core::validate::{finite, finite_positive};
use skidpad_core::InvalidValue;
use skidpad_vehicle::{Car, ModelKind, Param, VehicleError, VehicleModel};

const DELTA: usize = Param::Delta.index();

/// What to continue.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagramSpec {
    /// The car.
    pub car: Car,
    /// Which model.
    pub model: ModelKind,
    /// Free parameter.
    pub free: Param,
    /// Window of the free parameter.
    pub window: (f64, f64),
    /// Fixed steering angle when `δ` is not free.
    pub delta: f64,
    /// Fixed speed when `V` is not free (the car's speed by default).
    pub speed: f64,
    /// Fixed friction scale when `μ` is not free (multiplies the car's own `mu`).
    pub mu: f64,
    /// Engine options (the window fields are overwritten by `window`).
    pub options: ContinuationPar,
    /// Where the branch starts (straight-ahead driving by default).
    pub start: Start,
}

/// Where a branch starts.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Start {
    /// The straight-ahead equilibrium `x = 0` at `δ = 0`, carried to the fixed `δ` when `δ` is
    /// not free (the paper's diagrams).
    #[default]
    StraightAhead,
    /// Any equilibrium: Newton's method from the state guess `state` with the free parameter at
    /// `at` (the other parameters fixed as the spec says).
    State {
        /// State guess `(β, r)`.
        state: Vec<f64>,
        /// The free parameter's start value.
        at: f64,
    },
    /// The end state of a simulation: the open-loop car is integrated for `time` seconds from
    /// `state` at the start parameters, and Newton's method starts from where it ends (a stable
    /// steady state the car settles into, whichever branch it lies on).
    Settle {
        /// Initial state `(β, r)` of the simulation.
        state: Vec<f64>,
        /// The free parameter's value (held during the simulation).
        at: f64,
        /// Simulated time \[s\].
        time: f64,
    },
}

impl DiagramSpec {
    /// A diagram in `free` over its default window with default options.
    pub fn new(car: Car, model: ModelKind, free: Param) -> Self {
        Self {
            car,
            model,
            free,
            window: free.default_window(),
            delta: 0.0,
            speed: car.vehicle.speed,
            mu: 1.0,
            options: step_defaults(free.default_window()),
            start: Start::StraightAhead,
        }
    }

    /// Sets the window and scales the default step sizes to it (see [`step_defaults`]).
    pub fn with_window(mut self, window: (f64, f64)) -> Self {
        self.window = window;
        let d = step_defaults(window);
        self.options.ds = d.ds;
        self.options.ds_max = d.ds_max;
        self
    }
}

/// Engine options with steps scaled to the window: the arclength mixes the parameter with the
/// states, so a window of 55 m/s needs longer steps than one of 0.2 rad. `ds_max` is 1/40 of
/// the width but at least 0.05, `ds` 1/200 of it but at most 1e-3. Non-finite or inverted
/// windows keep the engine defaults (and are rejected by its validation).
pub fn step_defaults(window: (f64, f64)) -> ContinuationPar {
    let d = ContinuationPar::default();
    let w = window.1 - window.0;
    if !(w.is_finite() && w > 0.0) {
        return d;
    }
    ContinuationPar {
        ds: (w / 200.0).min(d.ds),
        ds_max: (w / 40.0).max(d.ds_max),
        ..d
    }
}

/// Errors of [`diagram`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiagramError {
    /// Invalid input or engine failure at the start.
    #[error(transparent)]
    Continuation(#[from] ContError),
    /// The car is invalid.
    #[error(transparent)]
    Vehicle(#[from] VehicleError),
    /// A fixed parameter is out of range.
    #[error(transparent)]
    Param(#[from] InvalidValue),
    /// A stability map needs a second parameter other than `δ`.
    #[error("a stability map is drawn in delta and a second parameter: speed or mu, not {0}")]
    SecondParam(Param),
    /// A start state has the wrong length, or a value that is not finite.
    #[error("start state: expected {expected} finite values (beta, r), got {got:?}")]
    StartState {
        /// Values expected.
        expected: usize,
        /// What was given.
        got: Vec<f64>,
    },
    /// Newton's method from a given start state (or a settled one) found no equilibrium there.
    #[error("no equilibrium found from {from}: {reason}")]
    StartFrom {
        /// Which start.
        from: String,
        /// The engine's reason.
        reason: String,
    },
    /// Straight-ahead driving is unstable (an oversteering car above its critical speed): no
    /// stable steady turn to measure from.
    #[error("straight-ahead driving is unstable at V = {speed} m/s (above the critical speed of an oversteering car): there are no stable steady turns to measure")]
    StraightUnstable {
        /// The speed.
        speed: f64,
    },
    /// The settling simulation of [`Start::Settle`] did not complete.
    #[error("the settling simulation from the start state did not complete: {status}")]
    Settle {
        /// Its status.
        status: String,
    },
    /// Branch switching at a special point failed (or the point is not a BP/BT).
    #[error("special point {index} of the branch: {reason}")]
    Switch {
        /// 1-based index into the branch's special points.
        index: usize,
        /// Why.
        reason: String,
    },
    /// The branch from the origin does not reach the requested fixed steering angle.
    #[error("no equilibrium connected to the straight-ahead state exists at delta = {delta}: the branch from delta = 0 turns back at delta = {turn:.6} (a fold)")]
    Unreachable {
        /// Requested steering angle.
        delta: f64,
        /// Furthest steering angle reached.
        turn: f64,
    },
}

impl DiagramError {
    /// Whether the error is bad input (a value out of range, an invalid car, a start outside
    /// the window) rather than a numerical outcome (no equilibrium where one was looked for, a
    /// settling run that spun, an unreachable angle): the command line's exit code 2 against 1,
    /// Python's `InvalidInputError` against `NumericalError`.
    pub fn is_invalid_input(&self) -> bool {
        use skidpad_cont::ContError as C;
        !matches!(
            self,
            DiagramError::Continuation(C::StartNotConverged { .. } | C::StartTangent)
                | DiagramError::Unreachable { .. }
                | DiagramError::StartFrom { .. }
                | DiagramError::StraightUnstable { .. }
                | DiagramError::Settle { .. }
        )
    }
}

impl DiagramSpec {
    /// Checks the ranges a client may get wrong before anything is computed (what [`diagram`]
    /// checks itself besides): a finite window with `lo < hi`, inside `(0, 150]` m/s for speed
    /// and `(0, 10]` for friction; fixed speed and friction in those ranges; the start of the
    /// branch inside the window; at most 10⁶ points.
    pub fn validate(&self) -> Result<(), DiagramError> {
        let bad = |field: &str, value: f64, expected: &'static str| {
            Err(DiagramError::Param(InvalidValue::new(
                field, value, expected,
            )))
        };
        let (lo, hi) = self.window;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return bad(
                "window lower end",
                lo,
                "a finite window with lower end < upper end",
            );
        }
        let (cap, what) = match self.free {
            Param::Speed => (150.0, "a window of speed in (0, 150] m/s"),
            Param::Mu => (10.0, "a window of friction scale in (0, 10]"),
            Param::Delta => (f64::INFINITY, ""),
        };
        if self.free != Param::Delta && (lo <= 0.0 || hi > cap) {
            return bad("window", if lo <= 0.0 { lo } else { hi }, what);
        }
        if !(self.speed.is_finite() && self.speed > 0.0 && self.speed <= 150.0) {
            return bad("speed", self.speed, "a speed in (0, 150] m/s");
        }
        if !(self.mu.is_finite() && self.mu > 0.0 && self.mu <= 10.0) {
            return bad("mu", self.mu, "a friction scale in (0, 10]");
        }
        if self.options.max_points > 1_000_000 {
            return bad(
                "max_points",
                self.options.max_points as f64,
                "at most 10^6 points",
            );
        }
        let p0 = match &self.start {
            Start::StraightAhead => match self.free {
                Param::Delta => 0.0,
                Param::Speed => self.speed,
                Param::Mu => 1.0,
            },
            Start::State { at, .. } | Start::Settle { at, .. } => *at,
        };
        if !(p0 >= lo && p0 <= hi) {
            return bad(
                "start of the branch",
                p0,
                "a value inside the window (straight-ahead driving starts at delta = 0, the car's speed, mu = 1)",
            );
        }
        Ok(())
    }
}

/// Continues the equilibria of `spec`, starting from the straight-ahead equilibrium at
/// `δ = 0` (exactly `x = 0` for every model). When `δ` is not the free parameter and the fixed
/// `δ ≠ 0`, the start point is first carried from `δ = 0` to the fixed `δ` along the branch.
pub fn diagram(spec: &DiagramSpec) -> Result<Branch, DiagramError> {
    spec.car.validate()?;
    finite_positive("speed", spec.speed)?;
    finite_positive("mu", spec.mu)?;
    finite("delta", spec.delta)?;
    if spec.free != Param::Delta {
        // Speed and friction are positive: a window reaching 0 would walk out of the model.
        finite_positive(&format!("{} window lower end", spec.free), spec.window.0)?;
    }
    let model = VehicleModel::new(spec.car, spec.model);
    let mut params = vec![0.0, spec.speed, spec.mu];
    let par = ContinuationPar {
        p_min: spec.window.0,
        p_max: spec.window.1,
        ..spec.options.clone()
    };
    match &spec.start {
        Start::StraightAhead => {}
        Start::State { state, at } | Start::Settle { state, at, .. } => {
            if state.len() != 2 || state.iter().chain([at]).any(|v| !v.is_finite()) {
                return Err(DiagramError::StartState {
                    expected: 2,
                    got: state.clone(),
                });
            }
            params[DELTA] = spec.delta;
            params[spec.free.index()] = *at;
            let mut x0 = state.clone();
            let settled = if let Start::Settle { time, .. } = &spec.start {
                finite_positive("settle time", *time)?;
                x0 = settle(&model, &params, &x0, *time)?;
                true
            } else {
                false
            };
            return continuation(&Problem::new(model, params, spec.free.index()), &x0, &par)
                .map_err(|e| match e {
                    ContError::StartNotConverged { .. }
                    | ContError::StartOutsideDomain
                    | ContError::StartTangent => DiagramError::StartFrom {
                        from: if settled {
                            format!("the settled state ({}, {})", x0[0], x0[1])
                        } else {
                            "the start state".to_string()
                        },
                        reason: e.to_string(),
                    },
                    other => other.into(),
                });
        }
    }
    let mut x0 = vec![0.0, 0.0];
    if spec.free != Param::Delta && spec.delta != 0.0 {
        let par = ContinuationPar {
            p_min: spec.delta.min(0.0),
            p_max: spec.delta.max(0.0),
            directions: if spec.delta > 0.0 {
                Directions::Forward
            } else {
                Directions::Backward
            },
            detect_bp: false,
            detect_hopf: false,
            ..spec.options.clone()
        };
        let b = continuation(&Problem::new(model, params.clone(), DELTA), &x0, &par)?;
        // The run lands exactly on the window bound it reaches (a backward-only branch lists
        // its points from that end to the start).
        let Some(end) = b.points.iter().find(|p| p.param == spec.delta) else {
            // The branch folds first: report the located fold (or the furthest point).
            let turn = b
                .special(Label::Lp)
                .next()
                .map(|s| s.param)
                .unwrap_or_else(|| {
                    b.points.iter().map(|p| p.param).fold(0.0, |m: f64, p| {
                        if p.abs() > m.abs() {
                            p
                        } else {
                            m
                        }
                    })
                });
            return Err(DiagramError::Unreachable {
                delta: spec.delta,
                turn,
            });
        };
        x0 = end.state.clone();
    }
    params[DELTA] = spec.delta;
    if spec.free == Param::Delta {
        params[DELTA] = 0.0;
        x0 = vec![0.0, 0.0];
    }
    Ok(continuation(
        &Problem::new(model, params, spec.free.index()),
        &x0,
        &par,
    )?)
}

/// The open-loop car integrated for `time` seconds from `x0` at `params` (DOPRI5, the
/// integrator's default tolerances); its end state, or why the run did not complete.
fn settle(
    model: &VehicleModel,
    params: &[f64],
    x0: &[f64],
    time: f64,
) -> Result<Vec<f64>, DiagramError> {
    use skidpad_sim::{simulate, Constant, Output, SimOptions, Status};
    let opts = SimOptions {
        output: Output::End,
        ..Default::default()
    };
    let tr =
        simulate(model, &Constant(params.to_vec()), x0, 0.0, time, &opts, &[]).map_err(|e| {
            DiagramError::Settle {
                status: e.to_string(),
            }
        })?;
    match tr.status {
        Status::Completed => Ok(tr.final_state().to_vec()),
        other => Err(DiagramError::Settle {
            status: format!("{other:?}"),
        }),
    }
}

/// The second branch through the special point number `index` (1-based, in the order of
/// [`Branch::special_points`]) of `branch`, computed from `spec` (its car, model and options):
/// branch switching at a BP or at a BT where a branch crosses.
pub fn switch(spec: &DiagramSpec, branch: &Branch, index: usize) -> Result<Branch, DiagramError> {
    let sp = index
        .checked_sub(1)
        .and_then(|i| branch.special_points.get(i))
        .ok_or_else(|| DiagramError::Switch {
            index,
            reason: format!(
                "the branch has {} special points",
                branch.special_points.len()
            ),
        })?;
    if sp.second_tangent.is_none() {
        return Err(DiagramError::Switch {
            index,
            reason: format!(
                "the {} point at {} = {} has no second branch to switch to (only a confirmed BP, or a BT where a branch crosses, has one)",
                sp.label, branch.param_name, sp.param
            ),
        });
    }
    let model = VehicleModel::new(spec.car, spec.model);
    let par = ContinuationPar {
        p_min: spec.window.0,
        p_max: spec.window.1,
        ..spec.options.clone()
    };
    skidpad_cont::switch_branch(&model, branch, sp, &par, &mut skidpad_cont::NoObserver).map_err(
        |e| DiagramError::Switch {
            index,
            reason: e.to_string(),
        },
    )
}

/// What a two-parameter curve of a car starts from: the branch in `δ` at the car's own speed
/// and friction, the model, and the options over the second parameter's window.
fn two_parameter_start(
    car: &Car,
    model: ModelKind,
    second: Param,
    window: (f64, f64),
    delta_window: (f64, f64),
) -> Result<(Branch, VehicleModel, ContinuationPar), DiagramError> {
    two_parameter_start_at(car, model, second, window, delta_window, None)
}

fn two_parameter_start_at(
    car: &Car,
    model: ModelKind,
    second: Param,
    window: (f64, f64),
    delta_window: (f64, f64),
    start: Option<f64>,
) -> Result<(Branch, VehicleModel, ContinuationPar), DiagramError> {
    if second == Param::Delta {
        return Err(DiagramError::SecondParam(second));
    }
    let mut spec = DiagramSpec::new(*car, model, Param::Delta).with_window(delta_window);
    match (second, start) {
        (Param::Speed, Some(v)) => spec.speed = v,
        (Param::Mu, Some(m)) => spec.mu = m,
        _ => {}
    }
    let branch = diagram(&spec)?;
    let mut par = step_defaults(window);
    par.p_min = window.0;
    par.p_max = window.1;
    Ok((branch, VehicleModel::new(*car, model), par))
}

/// The default window of a map's second parameter for `car`: speed 5..60 m/s widened to hold
/// half and twice the car's speed (at most 150 m/s), friction 0.2..1.5.
pub fn map_window(car: &Car, second: Param) -> (f64, f64) {
    match second {
        Param::Speed => {
            let v = car.vehicle.speed;
            ((0.5 * v).min(5.0), (2.0 * v).clamp(60.0, 150.0))
        }
        _ => second.default_window(),
    }
}

/// The fold (limit-point) curves of a car in `δ` and a second parameter (`speed` or `mu`):
/// every LP of the one-parameter diagram in `δ` at the car's own speed and `μ = 1` is continued
/// as a fold curve (Moore–Spence system, AD Jacobians) over `window` of the second parameter,
/// with `δ` limited to `delta_window`. Between the two curves of the symmetric pair the car has a
/// stable steady state connected to straight-ahead driving; outside it has none.
pub fn fold_curves(
    car: &Car,
    model: ModelKind,
    second: Param,
    window: (f64, f64),
    delta_window: (f64, f64),
) -> Result<Vec<FoldCurve>, DiagramError> {
    fold_curves_at(car, model, second, window, delta_window, None)
}

/// [`fold_curves`] started from the diagram in `δ` at `start` of the second parameter instead
/// of the car's own speed or `μ = 1`: a car with no fold inside `delta_window` at its own value
/// (a fold beyond the actuator's reach at its speed) may have one elsewhere in the window.
pub fn fold_curves_from(
    car: &Car,
    model: ModelKind,
    second: Param,
    window: (f64, f64),
    delta_window: (f64, f64),
    start: f64,
) -> Result<Vec<FoldCurve>, DiagramError> {
    fold_curves_at(car, model, second, window, delta_window, Some(start))
}

fn fold_curves_at(
    car: &Car,
    model: ModelKind,
    second: Param,
    window: (f64, f64),
    delta_window: (f64, f64),
    start: Option<f64>,
) -> Result<Vec<FoldCurve>, DiagramError> {
    let (branch, system, par) =
        two_parameter_start_at(car, model, second, window, delta_window, start)?;
    let mut curves = Vec::new();
    for lp in branch.special(Label::Lp) {
        // An LP at an end of the branch has no neighbours to start the curve along.
        if lp.index == 0 || lp.index + 1 >= branch.points.len() {
            continue;
        }
        curves.push(fold_curve(
            &system,
            &branch,
            lp,
            second.index(),
            delta_window,
            &par,
        )?);
    }
    Ok(curves)
}

/// The Hopf curves of a car in `δ` and a second parameter: every H point of the one-parameter
/// diagram in `δ` at the car's own speed and `μ = 1` continued over `window` of the second
/// parameter (the extended Hopf system, AD Jacobians). Empty when the diagram has no H point —
/// the paper's cars and the compact example have none (the compact car's pair of eigenvalues
/// meets at zero, a BT, not on the imaginary axis).
pub fn hopf_curves(
    car: &Car,
    model: ModelKind,
    second: Param,
    window: (f64, f64),
    delta_window: (f64, f64),
) -> Result<Vec<skidpad_cont::HopfCurve>, DiagramError> {
    let (branch, system, par) = two_parameter_start(car, model, second, window, delta_window)?;
    branch
        .special(Label::Hopf)
        .map(|h| {
            skidpad_cont::hopf_curve(&system, &branch, h, second.index(), &par)
                .map_err(DiagramError::from)
        })
        .collect()
}
