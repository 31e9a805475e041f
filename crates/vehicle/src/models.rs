//! The four models of the same car, each written once, generic over the scalar type.
//!
//! | kind | equations | states |
//! |---|---|---|
//! | [`ModelKind::Full`] | (1)–(3): exact slip kinematics, Magic Formula on both axles | `beta`, `r` |
//! | [`ModelKind::LinearSlip`] | (1), (2), (6): linearised slip angles | `beta`, `r` |
//! | [`ModelKind::LinearFront`] | (1), (2b), (6), (8): also a linear front tyre `F_f = C_f* α_f` | `beta`, `r` |
//! | [`ModelKind::Canonical`] | (10)–(11): phase-canonical form, `J = m a_f a_r` | `alpha_r`, `alpha_r_dot` |
//!
//! Parameters of every model, in order: `delta` (front steering angle \[rad\]), `speed` (`V`
//! [m/s]) and `mu` (friction scale multiplying both axles' `D`).

use crate::params::Car;
use num_dual::Dual;
use serde::{Deserialize, Serialize};
use skidpad_core::{fmath, Scalar, System};

skidpad_core::named_enum! {
    /// A parameter of the car models; the declaration order is the order of the parameter
    /// vector `p` every model takes.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum Param: "parameter" {
        /// Front steering angle `δ` \[rad\] (the driver's, or the applied `δ_f` in model (d)).
        Delta = "delta",
        /// Speed `V` [m/s].
        Speed = "speed",
        /// Friction scale `μ`, multiplying the car's own.
        Mu = "mu",
    }
}

impl Param {
    /// Index in the parameter vector.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Default window of a diagram in this parameter: `δ ∈ [−0.1, 0.1]`, `V ∈ [5, 60]`,
    /// `μ ∈ [0.2, 1.5]`.
    pub fn default_window(self) -> (f64, f64) {
        match self {
            Param::Delta => (-0.1, 0.1),
            Param::Speed => (5.0, 60.0),
            Param::Mu => (0.2, 1.5),
        }
    }

    /// Axis label with unit (`δ \[rad\]`, `V [m/s]`, `μ [-]`).
    pub fn axis_label(self) -> &'static str {
        match self {
            Param::Delta => "δ [rad]",
            Param::Speed => "V [m/s]",
            Param::Mu => "μ [-]",
        }
    }

    /// The names of the parameter vector, in order.
    pub fn names() -> Vec<String> {
        Param::NAMES.iter().map(|s| s.to_string()).collect()
    }
}

const DELTA: usize = Param::Delta.index();
const SPEED: usize = Param::Speed.index();
const MU: usize = Param::Mu.index();

skidpad_core::named_enum! {
    /// Which of the paper's models.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "kebab-case")]
    pub enum ModelKind: "model" {
        /// (a) the real plant: exact kinematics (3), Magic Formula tyres.
        Full = "full",
        /// (b) linearised slip angles (6).
        LinearSlip = "linear-slip",
        /// (c) linearised slip angles and a linear front tyre (8).
        LinearFront = "linear-front",
        /// (d) the phase-canonical form (10)–(11) in `(α_r, α_r')`.
        Canonical = "canonical",
    }
}

impl ModelKind {
    /// A short description for legends.
    pub fn description(self) -> &'static str {
        match self {
            ModelKind::Full => "(a) real plant, Eqs. (1)-(3)",
            ModelKind::LinearSlip => "(b) linearised slip, Eq. (6)",
            ModelKind::LinearFront => "(c) linear slip + linear front tyre, Eqs. (6),(8)",
            ModelKind::Canonical => "(d) phase-canonical form, Eqs. (10)-(11)",
        }
    }
}

/// Slip-angle kinematics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Slip {
    /// Eq. (3).
    Exact,
    /// Eq. (6).
    Linear,
}

/// Front tyre law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FrontTyre {
    /// Magic Formula, Eq. (2).
    MagicFormula,
    /// Linear, `F_f = C_f* α_f`, Eq. (8).
    Linear,
}

/// The single-track model (1) in `(β, r)` with a choice of kinematics and front tyre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingleTrack {
    /// The car.
    pub car: Car,
    /// Slip kinematics.
    pub slip: Slip,
    /// Front tyre law.
    pub front: FrontTyre,
    /// Keep the `cos β` factor of the yaw equation (the paper's Eq. (1)); `false` drops it
    /// (the small-angle form behind the canonical model).
    pub yaw_cos_beta: bool,
}

impl SingleTrack {
    /// Model (a), (b) or (c) of the paper; `None` for the canonical kind.
    pub fn new(car: Car, kind: ModelKind) -> Option<Self> {
        let (slip, front) = match kind {
            ModelKind::Full => (Slip::Exact, FrontTyre::MagicFormula),
            ModelKind::LinearSlip => (Slip::Linear, FrontTyre::MagicFormula),
            ModelKind::LinearFront => (Slip::Linear, FrontTyre::Linear),
            ModelKind::Canonical => return None,
        };
        Some(Self {
            car,
            slip,
            front,
            yaw_cos_beta: true,
        })
    }

    /// Slip angles `(α_f, α_r)` at state `(β, r)`, steering `delta`, speed `v`.
    pub fn slip_angles<S: Scalar>(&self, beta: S, r: S, delta: S, v: S) -> (S, S) {
        let (af, ar, _) = self.slip_angles_cos(beta, r, delta, v);
        (af, ar)
    }

    /// Slip angles and `cos β` (computed once for the kinematics and the yaw equation).
    #[inline(always)]
    fn slip_angles_cos<S: Scalar>(&self, beta: S, r: S, delta: S, v: S) -> (S, S, S) {
        let veh = &self.car.vehicle;
        match self.slip {
            Slip::Exact => {
                // atan(tan β ± a r/(V cos β)) = atan((sin β ± a r/V)/cos β): one division per
                // slip angle (inside the ratio's reduction) instead of three on the chain.
                let (sb, cb) = fmath::sin_cos(beta);
                let rv = r * (S::one() / v);
                (
                    delta - fmath::atan_ratio(sb + rv * veh.a_f, cb),
                    -fmath::atan_ratio(sb - rv * veh.a_r, cb),
                    cb,
                )
            }
            Slip::Linear => {
                let cb = if self.yaw_cos_beta {
                    fmath::cos(beta)
                } else {
                    S::one()
                };
                let rv = r * (S::one() / v);
                (delta - beta - rv * veh.a_f, -beta + rv * veh.a_r, cb)
            }
        }
    }

    /// Axle forces `(F_f, F_r)` at state `(β, r)`.
    pub fn forces<S: Scalar>(&self, beta: S, r: S, delta: S, v: S, mu: S) -> (S, S) {
        let (af, ar, _) = self.slip_angles_cos(beta, r, delta, v);
        self.forces_at(af, ar, mu)
    }

    #[inline(always)]
    fn forces_at<S: Scalar>(&self, af: S, ar: S, mu: S) -> (S, S) {
        let t = &self.car.tyres;
        let (lf, lr) = self.car.vehicle.static_axle_loads();
        let ff = match self.front {
            FrontTyre::MagicFormula => t.front.force(af, mu, lf),
            FrontTyre::Linear => af * t.front.linear_slope(mu, lf),
        };
        (ff, t.rear.force(ar, mu, lr))
    }
}

impl System for SingleTrack {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        3
    }
    fn state_names(&self) -> Vec<String> {
        vec!["beta".into(), "r".into()]
    }
    fn param_names(&self) -> Vec<String> {
        Param::names()
    }
    #[inline(always)]
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let veh = &self.car.vehicle;
        let (beta, r) = (x[0], x[1]);
        let (delta, v, mu) = (p[DELTA], p[SPEED], p[MU] * self.car.mu);
        let (af, ar, cb) = self.slip_angles_cos(beta, r, delta, v);
        let (ff, fr) = self.forces_at(af, ar, mu);
        // The divisions by parameters are reciprocals formed beside the chain of the state
        // (slip angle → tyre forces → rates), which then waits only for products.
        f[0] = (ff + fr) * (S::one() / (v * veh.mass)) - r;
        let yaw = (ff * veh.a_f - fr * veh.a_r) * (1.0 / veh.yaw_inertia);
        f[1] = if self.yaw_cos_beta { yaw * cb } else { yaw };
    }
    /// The exact kinematics are singular at `|β| = π/2` (the car moves sideways) and every
    /// model needs `V > 0`.
    fn in_domain(&self, x: &[f64], p: &[f64]) -> bool {
        x[0].abs() < 0.5 * std::f64::consts::PI - 1e-6
            && p[SPEED] > 0.0
            && x.iter().all(|v| v.is_finite())
    }
}

/// The phase-canonical model (10)–(11) in `x1 = α_r`, `x2 = α_r'`, with the input `u = δ_f`
/// as parameter `delta`. It assumes `J = m a_f a_r`: the car's `yaw_inertia` is not used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Canonical {
    /// The car (its `yaw_inertia` is replaced by `m a_f a_r`).
    pub car: Car,
}

impl Canonical {
    /// Coefficients `(a1, a2, b, c)` of `x2' = a1 x1 + a2 x2 + b u + f(x)` with
    /// `f(x) = −c F_r(x1) − (l x2/(m a_f V)) F_r'(x1)`, at speed `v` and friction `mu`.
    pub fn coefficients(&self, v: f64, mu: f64) -> (f64, f64, f64, f64) {
        let veh = &self.car.vehicle;
        let cf = self
            .car
            .tyres
            .front
            .linear_slope(mu * self.car.mu, veh.static_axle_loads().0);
        let l = veh.wheelbase();
        let j = veh.ideal_yaw_inertia();
        let m = veh.mass;
        let a1 = cf / (m * veh.a_r);
        let a2 = -l * cf / (m * veh.a_r * v);
        let c = (l * l * cf + m * veh.a_r * v * v) / (j * m * v * v);
        (a1, a2, a1, c)
    }

    /// Maps a single-track state `(β, r)` to `(α_r, α_r')` as model (c) with `J = m a_f a_r`
    /// defines it: `α_r = −β + a_r r/V`, `α_r' = r − l F_r(α_r)/(m a_f V)`.
    #[inline(always)]
    pub fn from_single_track<S: Scalar>(&self, beta: S, r: S, v: S, mu: S) -> (S, S) {
        let veh = &self.car.vehicle;
        // Divisions by parameters only (beside the state's chain), as in `SingleTrack::rhs`.
        let ar = -beta + r * (S::from(veh.a_r) / v);
        let fr = self
            .car
            .tyres
            .rear
            .force(ar, mu * self.car.mu, veh.static_axle_loads().1);
        (
            ar,
            r - fr * (S::from(veh.wheelbase()) / (v * veh.mass * veh.a_f)),
        )
    }

    /// Inverse map: `r = α_r' + l F_r(α_r)/(m a_f V)`, `β = a_r r/V − α_r`.
    pub fn to_single_track<S: Scalar>(&self, x1: S, x2: S, v: S, mu: S) -> (S, S) {
        let veh = &self.car.vehicle;
        let fr = self
            .car
            .tyres
            .rear
            .force(x1, mu * self.car.mu, veh.static_axle_loads().1);
        let r = x2 + fr * veh.wheelbase() / (v * veh.mass * veh.a_f);
        (r * veh.a_r / v - x1, r)
    }
}

impl System for Canonical {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        3
    }
    fn state_names(&self) -> Vec<String> {
        vec!["alpha_r".into(), "alpha_r_dot".into()]
    }
    fn param_names(&self) -> Vec<String> {
        Param::names()
    }
    #[inline]
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let veh = &self.car.vehicle;
        let (x1, x2) = (x[0], x[1]);
        let (u, v, mu) = (p[DELTA], p[SPEED], p[MU] * self.car.mu);
        let m = veh.mass;
        let l = veh.wheelbase();
        let j = veh.ideal_yaw_inertia();
        let (lf, lr) = veh.static_axle_loads();
        let cf = self.car.tyres.front.linear_slope(mu, lf);
        // F_r and its slope F_r' by a nested dual number: exact for any outer scalar type.
        let fr_d = self
            .car
            .tyres
            .rear
            .force(Dual::new(x1, S::one()), Dual::from_re(mu), lr);
        let (fr, dfr) = (fr_d.re, fr_d.eps);
        let a1 = cf / (m * veh.a_r);
        let a2 = -(cf * l) / (v * m * veh.a_r);
        let c = (cf * l * l + v * v * m * veh.a_r) / (v * v * j * m);
        f[0] = x2;
        f[1] = a1 * (x1 + u) + a2 * x2 - c * fr - x2 * dfr * l / (v * m * veh.a_f);
    }
    fn in_domain(&self, x: &[f64], p: &[f64]) -> bool {
        p[SPEED] > 0.0 && x.iter().all(|v| v.is_finite())
    }
}

/// Any of the four models, chosen at run time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VehicleModel {
    /// Models (a)–(c).
    SingleTrack(SingleTrack),
    /// Model (d).
    Canonical(Canonical),
}

impl VehicleModel {
    /// The model of `kind` for `car`.
    pub fn new(car: Car, kind: ModelKind) -> Self {
        match SingleTrack::new(car, kind) {
            Some(s) => VehicleModel::SingleTrack(s),
            None => VehicleModel::Canonical(Canonical { car }),
        }
    }

    /// The car.
    pub fn car(&self) -> &Car {
        match self {
            VehicleModel::SingleTrack(s) => &s.car,
            VehicleModel::Canonical(c) => &c.car,
        }
    }

    /// Parameter vector `[delta, speed, mu]` with the car's speed and `μ = 1` (the car's own
    /// friction scale is applied inside the model).
    pub fn default_params(&self, delta: f64) -> Vec<f64> {
        vec![delta, self.car().vehicle.speed, 1.0]
    }
}

impl System for VehicleModel {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        3
    }
    fn state_names(&self) -> Vec<String> {
        match self {
            VehicleModel::SingleTrack(s) => s.state_names(),
            VehicleModel::Canonical(c) => c.state_names(),
        }
    }
    fn param_names(&self) -> Vec<String> {
        Param::names()
    }
    #[inline(always)]
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        match self {
            VehicleModel::SingleTrack(s) => s.rhs(x, p, f),
            VehicleModel::Canonical(c) => c.rhs(x, p, f),
        }
    }
    fn in_domain(&self, x: &[f64], p: &[f64]) -> bool {
        match self {
            VehicleModel::SingleTrack(s) => s.in_domain(x, p),
            VehicleModel::Canonical(c) => c.in_domain(x, p),
        }
    }
}
