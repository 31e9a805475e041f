//! Closed-loop steady states (Fig. 7).
//!
//! With MCS the closed-loop equilibria are not isolated: at a steady state `y_e = 0`, so the
//! integral gains stop, and every gain vector on the plane `K_I·x + K_R,I·ρ = δ_f` holds the
//! same plant state — a two-dimensional manifold of equilibria with two zero eigenvalues.
//! We therefore separate the two questions:
//!
//! 1. **Where are the steady states?** The physical steady state does not depend on where on
//!    the manifold the gains sit. It solves the reduced system in `z = (β, r, δ_f)`:
//!    `F_plant(β, r; δ_f) = 0` and `C_e (x_m*(ρ) − x(β, r)) = 0`, with `x_m*(ρ) = −A_m⁻¹ B_m ρ`
//!    the reference equilibrium and `x(β, r)` the measured canonical state. This is an
//!    ordinary one-parameter problem, continued in `ρ` by the engine: isolated points, and an
//!    LP of it would be a fold of the closed loop.
//! 2. **Are they stable?** Stability depends on the gains, so it is judged at the gains the
//!    loop itself converges to: a long simulation from rest gives the converged state and
//!    gains; the closed-loop Jacobian there (plant, reference and gain states; the path states
//!    `ψ, X, Y` do not feed back) has two zero eigenvalues along the gain manifold, and the
//!    others decide stability. The simulated steady state must also lie on the curve of 1.

use crate::closed_loop::{layout, CarSystem};
use crate::{run, Plant, Reference, RunStatus, SimSpec, SteerError, Steering};
use skidpad_cont::{continuation, Branch, ContinuationPar, Label, Problem};
use skidpad_core::linalg::{eigenvalues, Eigenvalue, Lu};
use skidpad_core::{Evaluator, Scalar, System};
use skidpad_vehicle::Param;

/// The reduced steady-state system of a closed loop with the linear reference.
#[derive(Debug, Clone)]
pub struct SteadyState {
    sys: CarSystem,
    /// `x_m* = g ρ` (reference equilibrium per unit input).
    gain: [f64; 2],
}

impl SteadyState {
    /// For an MCS car system with the linear reference.
    pub fn new(sys: CarSystem) -> Result<Self, SteerError> {
        let d = sys.design().ok_or(SteerError::SteadyNeedsMcs)?;
        if sys.reference() != Reference::Linear {
            return Err(SteerError::SteadyNeedsLinearReference);
        }
        let r = &d.reference;
        let lu = Lu::new(r.a_m.clone(), 2);
        let g = lu.solve(&r.b_m).ok_or(SteerError::SingularReference)?;
        Ok(Self {
            sys,
            gain: [-g[0], -g[1]],
        })
    }
}

impl System for SteadyState {
    fn n_states(&self) -> usize {
        3
    }
    fn n_params(&self) -> usize {
        3
    }
    fn state_names(&self) -> Vec<String> {
        match self.sys.plant() {
            Plant::Canonical => vec!["alpha_r".into(), "alpha_r_dot".into(), "delta_f".into()],
            _ => vec!["beta".into(), "r".into(), "delta_f".into()],
        }
    }
    fn param_names(&self) -> Vec<String> {
        vec!["delta".into(), "speed".into(), "mu".into()]
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        // Plant equilibrium at δ_f.
        self.sys.plant_rhs(&x[..2], x[2], p[1], p[2], &mut f[..2]);
        let d = self.sys.design().expect("checked in SteadyState::new");
        let meas = self.sys.measured(&x[..2], p[1], p[2]);
        let rho = p[0];
        f[2] =
            (rho * self.gain[0] - meas[0]) * d.c_e[0] + (rho * self.gain[1] - meas[1]) * d.c_e[1];
    }
}

/// One simulated closed-loop steady state with its stability.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedSteadyState {
    /// Driver's steering.
    pub delta: f64,
    /// Converged `β`.
    pub beta: f64,
    /// Converged `r`.
    pub r: f64,
    /// Converged `δ_f`.
    pub delta_f: f64,
    /// `‖F‖` of the closed loop (without path states) at the end: how converged it is
    /// (infinite when the run spun or failed).
    pub residual: f64,
    /// Eigenvalues of the closed loop (plant, reference, gains) at the converged gains.
    pub eigenvalues: Vec<Eigenvalue>,
    /// Number of eigenvalues with `|λ| < 1e-6` (the gain manifold's).
    pub zero_eigenvalues: usize,
    /// All other eigenvalues have negative real part.
    pub stable: bool,
    /// Distance of `(β, r)` from the continued curve (linear interpolation in δ).
    pub curve_distance: f64,
    /// How the run from rest ended (a run that spun or failed has no steady state).
    pub status: RunStatus,
    /// Largest `|δ_f|` on the way from rest \[rad\].
    pub peak_delta_f: f64,
    /// Time an actuator limit acted on the way \[s\] (0 with an ideal actuator).
    pub saturated_time: f64,
}

impl SimulatedSteadyState {
    /// Settled (`residual < 1e-5`), stable at the converged gains, and `|β|` within the
    /// sideslip limit throughout: what a figure may draw as "simulated, stable".
    pub fn held(&self) -> bool {
        self.residual < 1e-5 && self.stable && self.status == RunStatus::Completed
    }

    /// The largest real part of the eigenvalues off the gain manifold (`|λ| ≥ 1e-6`).
    pub fn max_transverse_re(&self) -> f64 {
        self.eigenvalues
            .iter()
            .filter(|e| e.re.hypot(e.im) >= 1e-6)
            .map(|e| e.re)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The closed-loop steady-state curve of `spec` (MCS, linear reference) over `[−w, w]`.
pub fn steady_curve(spec: &SimSpec, w: f64) -> Result<Branch, SteerError> {
    let sys = crate::system_for(spec)?;
    let ss = SteadyState::new(sys)?;
    let v = spec.car.vehicle.speed;
    let par = ContinuationPar {
        p_min: -w,
        p_max: w,
        ds: 1e-3,
        ds_max: 0.02,
        detect_hopf: false,
        ..Default::default()
    };
    continuation(
        &Problem::new(ss, vec![0.0, v, 1.0], 0),
        &[0.0, 0.0, 0.0],
        &par,
    )
    .map_err(SteerError::from)
}

/// Simulates the loop of `spec` at steering `delta` for `t_end` seconds and analyses the
/// converged steady state against `curve`. A run that spins or fails gives a result with its
/// status, an infinite residual and no eigenvalues.
pub fn simulated_steady_state(
    spec: &SimSpec,
    delta: f64,
    t_end: f64,
    curve: &Branch,
) -> Result<SimulatedSteadyState, SteerError> {
    let mut s = spec.clone();
    s.steering = Steering::Step {
        amplitude: delta,
        at: 0.0,
    };
    s.t_end = t_end;
    // Sampled, so the peak steering and the time saturated on the way are measured.
    s.options.output = skidpad_sim::Output::Every(0.01);
    let res = run(&s)?;
    if !matches!(
        res.status,
        RunStatus::Completed | RunStatus::LostControl { .. }
    ) {
        // Spun or failed on the way: no steady state to analyse.
        return Ok(SimulatedSteadyState {
            delta,
            beta: res.final_beta(),
            r: res.final_r(),
            delta_f: res.series.delta_f.last().copied().unwrap_or(f64::NAN),
            residual: f64::INFINITY,
            eigenvalues: Vec::new(),
            zero_eigenvalues: 0,
            stable: false,
            curve_distance: f64::INFINITY,
            status: res.status,
            peak_delta_f: res.peak_delta_f,
            saturated_time: res.saturated_time,
        });
    }
    let sys = crate::system_for(&s)?;
    let v = s.car.vehicle.speed;
    let y = res.final_y.clone();
    let mut ev = Evaluator::new(&sys, &[delta, v, 1.0], 0);
    let n = y.len();
    let mut z = y.clone();
    z.push(delta);
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * (n + 1)];
    ev.f_jac(&z, &mut f, &mut jac);
    let keep: Vec<usize> = (0..n).filter(|i| !layout::PATH.contains(i)).collect();
    let m = keep.len();
    let mut a = vec![0.0; m * m];
    for (i, &ki) in keep.iter().enumerate() {
        for (j, &kj) in keep.iter().enumerate() {
            a[i * m + j] = jac[ki * (n + 1) + kj];
        }
    }
    let residual = keep.iter().map(|&i| f[i] * f[i]).sum::<f64>().sqrt();
    let eig = eigenvalues(&a, m).ok_or(SteerError::Eigenvalues)?;
    let zero = eig.iter().filter(|e| e.re.hypot(e.im) < 1e-6).count();
    let stable = eig
        .iter()
        .filter(|e| e.re.hypot(e.im) >= 1e-6)
        .all(|e| e.re < 0.0);
    let (beta, r) = sys.beta_r(&y[layout::PLANT], v, 1.0);
    let delta_f = sys.outputs(&y, delta, v, 1.0).delta_f;
    // distance to the curve: nearest of its points at this δ
    let mut dist = f64::INFINITY;
    for (i, s) in skidpad_core::interp::crossings(&curve.points, |p| p.param, delta) {
        let (p0, p1) = (&curve.points[i], &curve.points[i + 1]);
        let (cb, cr) = if sys.plant() == Plant::Canonical {
            let c0 = skidpad_vehicle::Canonical { car: *sys.car() };
            let b0 = c0.to_single_track(p0.state[0], p0.state[1], v, 1.0);
            let b1 = c0.to_single_track(p1.state[0], p1.state[1], v, 1.0);
            (b0.0 + s * (b1.0 - b0.0), b0.1 + s * (b1.1 - b0.1))
        } else {
            (
                p0.state[0] + s * (p1.state[0] - p0.state[0]),
                p0.state[1] + s * (p1.state[1] - p0.state[1]),
            )
        };
        dist = dist.min(((cb - beta).powi(2) + (cr - r).powi(2)).sqrt());
    }
    Ok(SimulatedSteadyState {
        delta,
        beta,
        r,
        delta_f,
        residual,
        zero_eigenvalues: zero,
        stable,
        eigenvalues: eig,
        curve_distance: dist,
        status: res.status,
        peak_delta_f: res.peak_delta_f,
        saturated_time: res.saturated_time,
    })
}

/// The closed loop's steady states at one value of a second parameter (see
/// [`closed_loop_fold_scan`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopSlice {
    /// Value of the second parameter.
    pub value: f64,
    /// The steady-state curve in `δ` there.
    pub curve: Branch,
}

impl ClosedLoopSlice {
    /// `δ` of every limit point of the steady-state curve (a closed-loop fold).
    pub fn limit_points(&self) -> Vec<f64> {
        self.curve.special(Label::Lp).map(|s| s.param).collect()
    }

    /// The `δ` range the curve covers, `(min, max)`.
    pub fn delta_range(&self) -> (f64, f64) {
        self.curve
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.param), b.max(p.param))
            })
    }
}

/// The closed-loop counterpart of a stability map: the MCS loop of `base` (its car with the
/// second parameter `second` set, the controller designed there) has its steady states
/// continued in `δ` over `[−w, w]` at `count` equally spaced values of `second` in `window`; a
/// limit point would be a closed-loop stability boundary.
pub fn closed_loop_fold_scan(
    base: &SimSpec,
    second: Param,
    window: (f64, f64),
    w: f64,
    count: usize,
) -> Result<Vec<ClosedLoopSlice>, SteerError> {
    let mut out = Vec::with_capacity(count);
    for k in 0..count {
        let value = if count > 1 {
            window.0 + (window.1 - window.0) * k as f64 / (count - 1) as f64
        } else {
            window.0
        };
        let mut spec = base.clone();
        match second {
            Param::Speed => spec.car.vehicle.speed = value,
            Param::Mu => spec.car.mu = value,
            Param::Delta => {}
        }
        out.push(ClosedLoopSlice {
            value,
            curve: steady_curve(&spec, w)?,
        });
    }
    Ok(out)
}
