//! Baseline active-steering controllers beside MCS: yaw-rate tracking with feedforward and PI
//! feedback, and LQR with integral action. Both are designed on the linear model of the car and
//! act through the same steering actuator (angle limit, rate limit, servo lag) as MCS.
//!
//! **Target.** Each controller makes the real car follow its own linear model driven by the
//! driver's steering `ρ`: the reference `x_m = (β_m, r_m)` obeys `x_m' = A x_m + B ρ`, where
//! `A`, `B` are the single-track model (1)–(3) of the design car (its own yaw inertia, mass,
//! axle positions, speed and friction) linearised at straight-ahead driving by dual numbers.
//! It is the target MCS tracks on the untransformed plant.
//!
//! **Friction bound.** A yaw-rate request the tyres cannot deliver makes a tracking controller
//! steer the car into a spin: with a target above the rear axle's limit it adds steering until
//! the rear saturates (measured on the low-friction paper car: every unbounded PI and LQR
//! design spins at δ ≥ 0.03 rad). Production yaw-rate controllers (ESC) therefore bound the
//! target by the friction limit, `|r_t| ≤ η a_max / V` (Rajamani, *Vehicle Dynamics and
//! Control*, 2nd ed., §8.5; van Zanten, ESP, SAE 2000-01-1633). Here `a_max` is the design
//! car's largest steady lateral acceleration, `μ min(F_f,max l/(m a_r), F_r,max l/(m a_f))`
//! (the axle peaks scaled by its μ; the controller does not know the road's friction), `V`
//! the current speed (measured by any car), and `η = 0.85` by default ([`DEFAULT_YAW_LIMIT`]); the
//! target is the reference scaled down as a whole, `x_t = s x_m` with
//! `s = min(1, r_max/|r_m|)`, so the sideslip target shrinks with it. The bound is an
//! option ([`BaselineConfig::yaw_limit`], `None` = unbounded). MCS as in the paper has no such
//! bound; the comparison table says so.
//!
//! **Laws.** With the errors `e = (β − β_t, r − r_t)` and the integral `ζ' = r − r_t`, both
//! command
//!
//! ```text
//! u = ρ − k_β e_β − k_r e_r − k_ζ ζ
//! ```
//!
//! — the driver's angle as feedforward (for the design car it is exactly the steering that
//! gives the reference, so the errors stay zero) plus feedback on the errors.
//! - **PI** on the yaw rate: `k_β = 0`, `k_r = K_p`, `k_ζ = K_i`.
//! - **LQR with integral action**: `(k_β, k_r, k_ζ) = R⁻¹BₐᵀX` from the Riccati equation
//!   ([`skidpad_core::riccati`]) of the error dynamics augmented with the integral,
//!   `Aₐ = [[A, 0], [(0 1), 0]]`, `Bₐ = [B; 0]`, cost `∫ eᵀ diag(q_β, q_r) e + q_ζ ζ² +
//!   R (u − ρ)² dt`. The defaults are Bryson's rule (1/max² of each quantity).
//!
//! **Anti-windup.** As for MCS ([`crate::closed_loop`]): with a limited actuator and
//! [`AntiWindup::Conditional`], the integral is frozen (phased in over the first 10 % past a
//! limit) while a limit acts and the integral pushes `u` further into it.
//!
//! **Gains.** The defaults were chosen on the paper's low-friction car at 20 m/s from step
//! steers of 0.02–0.05 rad with the limited actuator (see [`DEFAULT_PI`], [`DEFAULT_LQR`]); the
//! report of `skidpad paper` compares all controllers with them.

use crate::closed_loop::linearise;
use crate::AntiWindup;
use skidpad_core::riccati::{care, RiccatiError};
use skidpad_vehicle::Car;

/// PI yaw-rate gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiGains {
    /// Proportional gain `K_p` [rad of steering per rad/s of yaw-rate error] = \[s\].
    pub kp: f64,
    /// Integral gain `K_i` (rad of steering per rad of integrated yaw-rate error: dimensionless).
    pub ki: f64,
}

/// LQR weights on `(e_β, e_r, ζ)` and on the steering correction `u − ρ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrWeights {
    /// `q_β` \[1/rad²\], `q_r` [1/(rad/s)²], `q_ζ` \[1/rad²\].
    pub q: [f64; 3],
    /// `R` \[1/rad²\].
    pub r: f64,
}

/// Default PI gains: `K_p = 0.3 s`, `K_i = 3`.
///
/// Chosen from a scan of `K_p ∈ {0, 0.05, 0.1, 0.15, 0.3, 0.6}`, `K_i ∈ {0, 0.3, 1, 3, 10}` on
/// the real low-friction paper car at 20 m/s with the limited actuator and the default friction
/// bound, 7-s step steers of 0.02, 0.03, 0.04, 0.05 and 0.07 rad
/// (`cargo run --release -p skidpad-steer --example baseline_gains`): every pair with
/// `K_i ≥ 3` holds all five steps; this one has the smallest yaw-rate errors among those whose
/// peak steering stays within 0.072 rad. Without integral action (`K_i = 0`) or with
/// `K_i = 0.3` the car spins from 0.03 rad: the steady error leaves the rear axle saturated.
pub const DEFAULT_PI: PiGains = PiGains { kp: 0.3, ki: 3.0 };

/// Default LQR weights (Bryson's rule, 1/max²): `e_β` up to 0.02 rad (2500), `e_r` up to
/// 0.05 rad/s (400), `ζ` up to 0.02 rad (2500), steering correction up to 0.05 rad (400).
pub const DEFAULT_LQR: LqrWeights = LqrWeights {
    q: [2500.0, 400.0, 2500.0],
    r: 400.0,
};

/// Default friction bound of the yaw-rate target: `η = 0.85` of the design car's limit.
pub const DEFAULT_YAW_LIMIT: f64 = 0.85;

/// Which baseline law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// Yaw-rate feedforward + PI.
    Pi(PiGains),
    /// LQR with integral action.
    Lqr(LqrWeights),
}

/// Everything a baseline controller needs besides the car.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineConfig {
    /// The law and its gains or weights.
    pub law: Law,
    /// The car the controller is designed on (`None` = the plant car).
    pub design_car: Option<Car>,
    /// Integral anti-windup under actuator saturation.
    pub anti_windup: AntiWindup,
    /// Friction bound `η` of the yaw-rate target, as a fraction of the design car's steady
    /// limit `a_max / V` (`None` = unbounded). See the [module docs](self).
    pub yaw_limit: Option<f64>,
}

impl BaselineConfig {
    /// PI with the default gains.
    pub fn pi() -> Self {
        Self {
            law: Law::Pi(DEFAULT_PI),
            design_car: None,
            anti_windup: AntiWindup::Conditional,
            yaw_limit: Some(DEFAULT_YAW_LIMIT),
        }
    }

    /// LQR with the default weights.
    pub fn lqr() -> Self {
        Self {
            law: Law::Lqr(DEFAULT_LQR),
            design_car: None,
            anti_windup: AntiWindup::Conditional,
            yaw_limit: Some(DEFAULT_YAW_LIMIT),
        }
    }
}

/// A designed baseline controller.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BaselineDesign {
    /// The linear model `A` (row-major 2 × 2) in `(β, r)`.
    pub a: [f64; 4],
    /// Its input column `B`.
    pub b: [f64; 2],
    /// Feedback gains `(k_β, k_r, k_ζ)`.
    pub k: [f64; 3],
    /// With LQR, the relative residual of the Riccati equation.
    pub riccati_residual: Option<f64>,
    /// Largest real part of the design model's closed-loop eigenvalues (with the integral).
    pub closed_loop_abscissa: f64,
    /// The friction bound `η a_max` [m/s²] (`None`: unbounded); the yaw-rate target is
    /// bounded by it over the current speed, `r_max = η a_max / V`.
    pub a_y_bound: Option<f64>,
}

/// The largest steady lateral acceleration of `car` [m/s²]: `μ min(F_f,max l/(m a_r),
/// F_r,max l/(m a_f))` with the axle peaks of [`Car::peak_forces`].
pub fn lateral_limit(car: &Car) -> f64 {
    let (ff, fr) = car.peak_forces();
    let v = &car.vehicle;
    let l = v.wheelbase();
    car.mu * (ff * l / (v.mass * v.a_r)).min(fr * l / (v.mass * v.a_f))
}

/// Why a baseline controller cannot be designed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BaselineError {
    /// A gain or weight is not finite or is out of range.
    #[error("{field} = {value}: expected {expected}")]
    Gain {
        /// Field name.
        field: &'static str,
        /// Value given.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// The LQR design has no solution.
    #[error(transparent)]
    Riccati(#[from] RiccatiError),
    /// The design car's linear model is unstable at its speed (beyond its critical speed), so
    /// the reference it gives would grow without bound.
    #[error("the car's linear model at {speed} m/s is unstable (eigenvalue with real part {abscissa:.4} 1/s: beyond its critical speed), so it is no reference to track; PI and LQR need a car whose straight-ahead driving is stable")]
    UnstableReference {
        /// Design speed \[m/s\].
        speed: f64,
        /// Largest real part of the model's eigenvalues.
        abscissa: f64,
    },
    /// The designed loop is unstable on the design model itself.
    #[error("the {law} design is unstable on the car's linear model (largest real part {abscissa:.4} 1/s)")]
    Unstable {
        /// `pi` or `lqr`.
        law: &'static str,
        /// Largest real part of the closed-loop eigenvalues.
        abscissa: f64,
    },
}

fn check(field: &'static str, value: f64, positive: bool) -> Result<(), BaselineError> {
    let ok = value.is_finite() && if positive { value > 0.0 } else { value >= 0.0 };
    if ok {
        Ok(())
    } else {
        Err(BaselineError::Gain {
            field,
            value,
            expected: if positive {
                "a finite positive number"
            } else {
                "a finite number ≥ 0"
            },
        })
    }
}

/// Designs the controller of `cfg` for `car` (or `cfg.design_car`).
pub fn design(car: &Car, cfg: &BaselineConfig) -> Result<BaselineDesign, BaselineError> {
    let car = cfg.design_car.as_ref().unwrap_or(car);
    let a_y_bound = match cfg.yaw_limit {
        Some(eta) => {
            check("yaw_limit", eta, true)?;
            Some(eta * lateral_limit(car))
        }
        None => None,
    };
    let (a, b) = linearise(car);
    let open = skidpad_core::linalg::eigenvalues(&a, 2)
        .map(|e| e.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max))
        .unwrap_or(f64::INFINITY);
    if open.is_nan() || open >= 0.0 {
        return Err(BaselineError::UnstableReference {
            speed: car.vehicle.speed,
            abscissa: open,
        });
    }
    // The augmented design model [e_β, e_r, ζ].
    let aa = [a[0], a[1], 0.0, a[2], a[3], 0.0, 0.0, 1.0, 0.0];
    let ba = [b[0], b[1], 0.0];
    let (k, residual) = match cfg.law {
        Law::Pi(g) => {
            check("kp", g.kp, false)?;
            check("ki", g.ki, false)?;
            ([0.0, g.kp, g.ki], None)
        }
        Law::Lqr(w) => {
            check("q_beta", w.q[0], false)?;
            check("q_r", w.q[1], false)?;
            // The integral must be weighted, or its zero eigenvalue is undetectable in the
            // cost and the Riccati equation has no stabilising solution.
            check("q_zeta", w.q[2], true)?;
            check("r", w.r, true)?;
            let q = [w.q[0], 0.0, 0.0, 0.0, w.q[1], 0.0, 0.0, 0.0, w.q[2]];
            let s = care(&aa, &ba, &q, &[w.r], 3, 1)?;
            ([s.k[0], s.k[1], s.k[2]], Some(s.residual))
        }
    };
    let mut acl = aa;
    for i in 0..3 {
        for j in 0..3 {
            acl[i * 3 + j] -= ba[i] * k[j];
        }
    }
    // Without integral feedback (PI with K_i = 0) the integral state is a harmless zero
    // eigenvalue: only the error block counts.
    let dim = if k[2] == 0.0 { 2 } else { 3 };
    let block: Vec<f64> = (0..dim)
        .flat_map(|i| (0..dim).map(move |j| (i, j)))
        .map(|(i, j)| acl[i * 3 + j])
        .collect();
    let abscissa = skidpad_core::linalg::eigenvalues(&block, dim)
        .map(|e| e.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max))
        .unwrap_or(f64::INFINITY);
    if abscissa >= 0.0 {
        return Err(BaselineError::Unstable {
            law: match cfg.law {
                Law::Pi(_) => "pi",
                Law::Lqr(_) => "lqr",
            },
            abscissa,
        });
    }
    Ok(BaselineDesign {
        a,
        b,
        k,
        riccati_residual: residual,
        closed_loop_abscissa: abscissa,
        a_y_bound,
    })
}
