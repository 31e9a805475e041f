//! ISO 4138 steady-state circular driving, from the equilibrium branch in `δ` (no simulation):
//! the lateral acceleration `a_y = V r` of each steady turn, the steering-angle gradient
//! `dδ/da_y`, the understeer gradient `K = dδ/da_y − l/V²`, the sideslip gradient `dβ/da_y`, and
//! the characteristic (`K > 0`: `V_ch = √(l/K)`) or critical (`K < 0`: `V_cr = √(−l/K)`) speed
//! at `a_y → 0`. Gradients are exact: the branch's tangent `dx/dδ = −F_x⁻¹ F_δ` at each point
//! with the AD Jacobian. At `a_y → 0` the model is the linear single-track model, so
//! `K₀ = (m/l)(a_r/C_f − a_f/C_r)` with the axles' cornering stiffnesses; at a fold in `δ` the
//! tangent has no `δ` component, so the steering-angle gradient vanishes there.
//!
//! Angles are the road-wheel angle `δ` (ISO 4138 states the steering-wheel angle; divide by the
//! steering ratio). Units: `K` in rad/(m/s²) and deg/g (`g = 9.81 m/s²`).

use crate::diagram::{diagram, DiagramError, DiagramSpec};
use skidpad_cont::Branch;
use skidpad_core::linalg::Lu;
use skidpad_core::Evaluator;
use skidpad_vehicle::{Car, ModelKind, Param, VehicleModel, GRAVITY};

/// One steady turn of the branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyTurn {
    /// Road-wheel steering angle \[rad\].
    pub delta: f64,
    /// Sideslip angle \[rad\].
    pub beta: f64,
    /// Yaw rate \[rad/s\].
    pub r: f64,
    /// Lateral acceleration `V r` \[m/s²\].
    pub a_y: f64,
    /// `dδ/da_y` [rad/(m/s²)] (0 at a fold in `δ`).
    pub steer_gradient: f64,
    /// Understeer gradient `K = dδ/da_y − l/V²` [rad/(m/s²)].
    pub understeer: f64,
    /// `dβ/da_y` [rad/(m/s²)].
    pub sideslip_gradient: f64,
    /// Stable steady turn.
    pub stable: bool,
}

/// The ISO 4138 quantities of a car at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Iso4138 {
    /// Speed \[m/s\].
    pub speed: f64,
    /// Wheelbase \[m\].
    pub wheelbase: f64,
    /// Understeer gradient at straight-ahead driving (`δ = 0`, where `a_y = 0` for a symmetric
    /// car) [rad/(m/s²)], from the branch's tangent there.
    pub k0: f64,
    /// The linear single-track formula `(m/l)(a_r/C_f − a_f/C_r)` [rad/(m/s²)].
    pub k0_linear: f64,
    /// `√(l/K₀)` when `K₀ > 0` (understeer) \[m/s\].
    pub characteristic_speed: Option<f64>,
    /// `√(−l/K₀)` when `K₀ < 0` (oversteer) \[m/s\].
    pub critical_speed: Option<f64>,
    /// The stable steady turns from straight ahead towards positive `δ`, in order of `a_y`.
    pub turns: Vec<SteadyTurn>,
    /// Largest lateral acceleration of a stable steady turn connected to straight ahead \[m/s²\].
    pub max_a_y: f64,
    /// Whether the stable turns end at a special point (a fold, ...); `false` when the steer
    /// sweep's window ended first.
    pub ends_at_special_point: bool,
    /// The branch it came from (with its statistics).
    pub branch: Branch,
}

impl Iso4138 {
    /// `K` in deg/g.
    pub fn deg_per_g(k: f64) -> f64 {
        k.to_degrees() * GRAVITY
    }
}

/// ISO 4138 quantities of `car` at its speed (model `model`), from its branch in `δ` over
/// `delta_window`.
pub fn iso4138(
    car: &Car,
    model: ModelKind,
    delta_window: (f64, f64),
) -> Result<Iso4138, DiagramError> {
    let spec = DiagramSpec::new(*car, model, Param::Delta).with_window(delta_window);
    let branch = diagram(&spec)?;
    let m = VehicleModel::new(*car, model);
    let params = m.default_params(0.0);
    let v = car.vehicle.speed;
    let l = car.vehicle.wheelbase();
    let mut ev = Evaluator::new(&m, &params, Param::Delta.index());
    let mut tangent = |z: &[f64]| -> Option<(f64, f64)> {
        let (mut f, mut jac) = (vec![0.0; 2], vec![0.0; 6]);
        ev.f_jac(z, &mut f, &mut jac);
        // dx/dδ = −F_x⁻¹ F_δ.
        let a = vec![jac[0], jac[1], jac[3], jac[4]];
        let mut rhs = vec![-jac[2], -jac[5]];
        Lu::new(a, 2)
            .solve_in_place(&mut rhs)
            .then_some((rhs[0], rhs[1]))
    };
    let start = branch
        .points
        .iter()
        .position(|p| p.arclength == 0.0)
        .unwrap_or(0);
    // At straight-ahead driving, δ = 0 (x = 0 for a symmetric car; a `.tir` tyre's offsets
    // move it slightly).
    let p0 = &branch.points[start];
    if !p0.stable {
        return Err(DiagramError::StraightUnstable { speed: v });
    }
    let (_, dr0) = tangent(&[p0.state[0], p0.state[1], p0.param]).ok_or(
        DiagramError::Continuation(skidpad_cont::ContError::StartTangent),
    )?;
    let k0 = 1.0 / (v * dr0) - l / (v * v);
    let (lf, lr) = car.vehicle.static_axle_loads();
    let cf = car.tyres.front.linear_slope(car.mu, lf);
    let cr = car.tyres.rear.linear_slope(car.mu, lr);
    let veh = &car.vehicle;
    let k0_linear = veh.mass / l * (veh.a_r / cf - veh.a_f / cr);
    let mut turns = Vec::new();
    for p in branch.points[start..].iter() {
        if !p.stable && p.label.is_none() {
            break;
        }
        let z = [p.state[0], p.state[1], p.param];
        // Along the branch: d(a_y)/dδ = V dr/dδ. At a fold dr/dδ is infinite: the tangent
        // (τ_x, τ_δ) gives dδ/da_y = τ_δ/(V τ_r) = 0 there.
        let (steer, side) = match tangent(&z) {
            Some((db, dr)) if dr.is_finite() && dr != 0.0 => (1.0 / (v * dr), db / (v * dr)),
            _ => {
                let sp = branch.special_points.iter().find(|s| s.param == p.param);
                match sp {
                    Some(s) => (
                        s.tangent[2] / (v * s.tangent[1]),
                        s.tangent[0] / (v * s.tangent[1]),
                    ),
                    None => continue,
                }
            }
        };
        turns.push(SteadyTurn {
            delta: p.param,
            beta: p.state[0],
            r: p.state[1],
            a_y: v * p.state[1],
            steer_gradient: steer,
            understeer: steer - l / (v * v),
            sideslip_gradient: side,
            stable: p.stable,
        });
        if p.label.is_some() {
            break;
        }
    }
    let max_a_y = turns.iter().map(|t| t.a_y).fold(0.0, f64::max);
    let ends_at_special_point = turns
        .last()
        .map(|t| branch.special_points.iter().any(|s| s.param == t.delta))
        .unwrap_or(false);
    Ok(Iso4138 {
        speed: v,
        wheelbase: l,
        k0,
        k0_linear,
        characteristic_speed: (k0 > 0.0).then(|| (l / k0).sqrt()),
        critical_speed: (k0 < 0.0).then(|| (-l / k0).sqrt()),
        turns,
        max_a_y,
        ends_at_special_point,
        branch,
    })
}

/// The steering-angle gradient `dδ/da_y` at every located fold (LP) of `b`, from the fold's
/// tangent: 0 up to round-off (the identity ISO 4138's steer gradient meets at a fold in `δ`).
pub fn steer_gradient_at_folds(b: &Branch) -> Vec<f64> {
    let v = b.params[Param::Speed.index()];
    b.special(skidpad_cont::Label::Lp)
        .map(|s| s.tangent[2] / (v * s.tangent[1]))
        .collect()
}
