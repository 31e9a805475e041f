//! The car as a simulated system: plant (canonical or single-track), ground-plane path, and
//! optionally the MCS controller with its reference model and adaptive gains.
//!
//! State layout: `[plant₁, plant₂, ψ, X, Y]`, followed with MCS by
//! `[ref₁, ref₂, K_I,1, K_I,2, K_R,I]`, with a baseline controller ([`crate::baseline`]) by
//! `[β_m, r_m, ζ]`, and with a controller and a limited actuator by its angle `δ_f`.
//! Parameters: `[ρ, V, μ]` with `ρ` the driver's steering angle.
//!
//! **Actuator and anti-windup.** With a limited [`Actuator`] the MCS output `u` is a command:
//! the wheels follow it through the actuator's angle limit, rate limit and lag, and the plant
//! sees the actuator angle. The adaptive law integrates `K_I' = α y_e x`, `K_R,I' = α y_e ρ`,
//! which move `u` at the rate `α y_e (|x|² + ρ²)`, i.e. in the direction of `sign(y_e)`. While a
//! limit acts the plant cannot receive more, so the integrals would wind up. With
//! [`AntiWindup::Conditional`] (the default) they are frozen while a limit acts *and* the update
//! would push further into it: the angle limit with `sign(y_e) = sign(u)`, the rate limit with
//! `sign(y_e) = sign(target − δ_f)` — conditional integration, the standard remedy for integral
//! windup (Åström & Hägglund, *Advanced PID Control*, 2006, §3.5). The freeze is phased in
//! over the first 10 % beyond a limit ([`Actuator::integration_factor`]) so that the vector
//! field stays continuous: a hard switch makes the loop slide along the switching surface and
//! the integrator chatter (measured: the step budget used up at t = 0.09 s on a 0.03 rad
//! step). The proportional part
//! `β_w y_e` is not an integrator and stays. [`AntiWindup::None`] integrates regardless; the
//! choice is measured in `docs/verification.md`.
//!
//! **Measured canonical state of the real plant.** The MCS law designed on (10) needs
//! `x = (α_r, α_r')` from the measured `β`, `r`. `α_r = −β + a_r r/V` (Eq. (6)); for `α_r'` we
//! use the design model's own map `α_r' = r − l F_r(α_r)/(m a_f V)`, which is the exact
//! derivative for the plant (10) was derived from (`J = m a_f a_r`, where the front force
//! cancels). The exact derivative of the real plant would contain
//! `F_f(δ_f)·(a_f a_r/(J V) − 1/(m V))` and so depend on the control `δ_f` itself — an
//! algebraic loop. The map above avoids it; the neglected term is part of the unknown plant
//! dynamics that MCS adapts to (it vanishes when `J = m a_f a_r`).
//!
//! **Nonlinear reference.** Reference (ii) is the single-track model (1)–(3) on the
//! high-friction road driven by `ρ`; its canonical state is `α_r,m = −β_m + a_r r_m/V` and the
//! exact derivative `α_r,m' = −β_m' + a_r r_m'/V` (known, since its input `ρ` is).
//! `C_e` comes from `P` of the high-friction canonical model linearised at the origin.

use crate::baseline::BaselineDesign;
use crate::{AntiWindup, Controller, Plant, Reference};
use skidpad_core::{fmath, Scalar, System};
use skidpad_mcs::{McsDesign, ReferenceModel};
use skidpad_vehicle::{Actuator, Canonical, Car, ModelKind, Saturation, SingleTrack};

/// The linear reference model (10) linearised at the origin (`F_r ≈ C_r* α_r`) for `car`
/// at speed `v`: `A_m = [[0, 1], [a1 − c C_r, a2 − l C_r/(m a_f V)]]`, `B_m = [0, b]`.
pub fn linear_canonical_reference(car: &Car, v: f64) -> ReferenceModel {
    let can = Canonical { car: *car };
    let (a1, a2, b, c) = can.coefficients(v, 1.0);
    let veh = &car.vehicle;
    let cr = car.rear_stiffness();
    let a21 = a1 - c * cr;
    let a22 = a2 - veh.wheelbase() * cr / (veh.mass * veh.a_f * v);
    ReferenceModel {
        n: 2,
        a_m: vec![0.0, 1.0, a21, a22],
        b_m: vec![0.0, b],
    }
}

/// The single-track model (1)–(3) of `car` with `J = m a_f a_r`, linearised at the origin, in
/// `(β, r)`: the untransformed twin of [`linear_canonical_reference`] (same behaviour, other
/// coordinates). Exact derivatives by dual numbers.
pub fn linear_single_track_reference(car: &Car, v: f64) -> ReferenceModel {
    let mut c = *car;
    c.vehicle.yaw_inertia = c.vehicle.ideal_yaw_inertia();
    c.vehicle.speed = v;
    let (a, b) = linearise(&c);
    ReferenceModel {
        n: 2,
        a_m: a.to_vec(),
        b_m: b.to_vec(),
    }
}

/// The single-track model (1)–(3) of `car` (its own yaw inertia, speed and friction)
/// linearised at straight-ahead driving: `(A, B)` of `(β, r)' = A (β, r) + B δ_f`, `A`
/// row-major. Exact derivatives by dual numbers.
pub fn linearise(car: &Car) -> ([f64; 4], [f64; 2]) {
    let st = SingleTrack::new(*car, ModelKind::Full).expect("full model");
    let v = car.vehicle.speed;
    let mut a_m = [0.0; 4];
    let mut b_m = [0.0; 2];
    for dir in 0..3 {
        let e = |k: usize| num_dual::Dual64::new(0.0, if k == dir { 1.0 } else { 0.0 });
        let x = [e(0), e(1)];
        let p = [e(2), num_dual::Dual64::from(v), num_dual::Dual64::from(1.0)];
        let mut f = [num_dual::Dual64::from(0.0); 2];
        st.rhs(&x, &p, &mut f);
        for i in 0..2 {
            if dir < 2 {
                a_m[i * 2 + dir] = f[i].eps;
            } else {
                b_m[i] = f[i].eps;
            }
        }
    }
    (a_m, b_m)
}

/// Where each state of a [`CarSystem`] sits in its state vector.
pub mod layout {
    /// The plant's two states (`β, r`, or `α_r, α_r'` for the canonical plant).
    pub const PLANT: std::ops::Range<usize> = 0..2;
    /// Heading `ψ` \[rad\].
    pub const PSI: usize = 2;
    /// Ground-plane position `X` \[m\].
    pub const X: usize = 3;
    /// Ground-plane position `Y` \[m\].
    pub const Y: usize = 4;
    /// The path states `ψ, X, Y` (they do not feed back into the dynamics).
    pub const PATH: std::ops::Range<usize> = 2..5;
    /// With MCS: the reference model's two states.
    pub const REFERENCE: std::ops::Range<usize> = 5..7;
    /// With MCS: the integral gains `K_I` on the two plant states.
    pub const GAINS: std::ops::Range<usize> = 7..9;
    /// With MCS: the integral gain `K_R,I` on the driver's input.
    pub const GAIN_R: usize = 9;
    /// Number of states without MCS.
    pub const OPEN_LOOP: usize = 5;
    /// Number of states with MCS and an ideal actuator.
    pub const CLOSED_LOOP: usize = 10;
    /// With MCS and a limited actuator: the actuator's angle `δ_f`.
    pub const ACTUATOR: usize = 10;
    /// Number of states with MCS and a limited actuator.
    pub const CLOSED_LOOP_ACTUATED: usize = 11;
    /// With a baseline controller: the integral `ζ` of the yaw-rate error.
    pub const INTEGRAL: usize = 7;
    /// Number of states with a baseline controller and an ideal actuator.
    pub const BASELINE: usize = 8;
    /// With a baseline controller and a limited actuator: the actuator's angle `δ_f`.
    pub const BASELINE_ACTUATOR: usize = 8;
    /// Number of states with a baseline controller and a limited actuator.
    pub const BASELINE_ACTUATED: usize = 9;
}

/// The simulated car (open or closed loop). Build it with [`crate::system_for`].
#[derive(Debug, Clone)]
pub struct CarSystem {
    car: Car,
    plant: Plant,
    controller: Controller,
    reference: Reference,
    ref_car: Car,
    design: Option<McsDesign>,
    baseline: Option<BaselineDesign>,
    full: SingleTrack,
    can: Canonical,
    ref_full: SingleTrack,
    /// The controller's model of the plant (its measurement map): the plant car unless set by
    /// [`CarSystem::with_design_car`].
    design_can: Canonical,
    /// The limited actuator, with a controller (`None` = ideal, `δ_f = u`).
    actuator: Option<Actuator>,
    anti_windup: AntiWindup,
}

/// What [`CarSystem::outputs`] returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    /// Applied steering `δ_f` (the actuator's angle when it is limited).
    pub delta_f: f64,
    /// The controller's command `u` (= `δ_f` with an ideal actuator or without a controller).
    pub command: f64,
    /// Its rate `δ_f'` [rad/s] with a limited actuator (`None` otherwise).
    pub rate: Option<f64>,
    /// Which actuator limits act.
    pub saturation: Saturation,
    /// Effective gains `(K₁, K₂, K_R)` (with MCS).
    pub gains: Option<[f64; 3]>,
    /// Tracking error `x_m − x` in the controller's coordinates (with MCS).
    pub tracking_error: Option<[f64; 2]>,
}

impl CarSystem {
    /// The plant car.
    pub fn car(&self) -> &Car {
        &self.car
    }

    /// The plant model.
    pub fn plant(&self) -> Plant {
        self.plant
    }

    /// The reference kind (with MCS).
    pub fn reference(&self) -> Reference {
        self.reference
    }

    /// The MCS design (with MCS).
    pub fn design(&self) -> Option<&McsDesign> {
        self.design.as_ref()
    }

    /// Assembles a car system. `design` must be given with MCS.
    pub(crate) fn new(
        car: Car,
        plant: Plant,
        controller: Controller,
        reference: Reference,
        ref_car: Car,
        design: Option<McsDesign>,
    ) -> Self {
        Self {
            full: SingleTrack::new(car, ModelKind::Full).expect("full model"),
            can: Canonical { car },
            ref_full: SingleTrack::new(ref_car, ModelKind::Full).expect("full model"),
            design_can: Canonical { car },
            car,
            plant,
            controller,
            reference,
            ref_car,
            actuator: (controller != Controller::None && car.actuator.limited())
                .then_some(car.actuator),
            anti_windup: AntiWindup::Conditional,
            design,
            baseline: None,
        }
    }

    /// A car system with a baseline controller on the real plant.
    pub(crate) fn with_baseline(car: Car, controller: Controller, d: BaselineDesign) -> Self {
        let mut s = Self::new(car, Plant::Real, controller, Reference::Linear, car, None);
        s.baseline = Some(d);
        s
    }

    /// The baseline controller's design (with PI or LQR).
    pub fn baseline(&self) -> Option<&BaselineDesign> {
        self.baseline.as_ref()
    }

    /// The index of the actuator's angle in the state (with a limited actuator).
    fn actuator_index(&self) -> usize {
        if self.baseline.is_some() {
            layout::BASELINE_ACTUATOR
        } else {
            layout::ACTUATOR
        }
    }

    /// The baseline's target `x_t = s x_m`, `s = min(1, r_max/|r_m|)` with the friction bound
    /// `r_max = a_bound / V` at the current speed.
    fn baseline_target<S: Scalar>(d: &BaselineDesign, xr: &[S], v: S) -> [S; 2] {
        let Some(a) = d.a_y_bound else {
            return [xr[0], xr[1]];
        };
        let r_max = S::from(a) / v;
        if xr[1].re().abs() > r_max.re() {
            let s = r_max / xr[1].abs();
            [xr[0] * s, xr[1] * s]
        } else {
            [xr[0], xr[1]]
        }
    }

    /// The baseline law at a state: the command `u`, the integral's rate `ζ'` and the
    /// direction `−k_ζ ζ'` in which the integral moves `u`; and the reference's rates.
    fn baseline_law<S: Scalar>(
        &self,
        d: &BaselineDesign,
        x: &[S],
        rho: S,
        v: S,
    ) -> (S, S, S, [S; 2]) {
        let xr = &x[layout::REFERENCE];
        let t = Self::baseline_target(d, xr, v);
        let (eb, er) = (x[0] - t[0], x[1] - t[1]);
        let u = rho - eb * d.k[0] - er * d.k[1] - x[layout::INTEGRAL] * d.k[2];
        let dref = [
            xr[0] * d.a[0] + xr[1] * d.a[1] + rho * d.b[0],
            xr[0] * d.a[2] + xr[1] * d.a[3] + rho * d.b[1],
        ];
        (u, er, -er * d.k[2], dref)
    }

    /// Sets how the adaptation handles actuator saturation.
    pub fn with_anti_windup(mut self, a: AntiWindup) -> Self {
        self.anti_windup = a;
        self
    }

    /// The limited actuator in the loop (`None` without a controller or with an ideal actuator).
    pub fn actuator(&self) -> Option<&Actuator> {
        self.actuator.as_ref()
    }

    /// Uses `design` as the controller's model of the car (for the measured canonical state),
    /// as a fixed controller designed on a nominal car sees a perturbed one.
    pub fn with_design_car(mut self, design: Car) -> Self {
        self.design_can = Canonical { car: design };
        self
    }

    /// Whether the MCS block is present.
    pub fn controlled(&self) -> bool {
        self.controller == Controller::Mcs
    }

    /// Physical `(β, r)` of the plant.
    pub fn beta_r<S: Scalar>(&self, x: &[S], v: S, mu: S) -> (S, S) {
        match self.plant {
            Plant::Canonical => self.can.to_single_track(x[0], x[1], v, mu),
            Plant::Real | Plant::Untransformed => (x[0], x[1]),
        }
    }

    /// The controller's measurement of the plant state.
    #[inline(always)]
    pub fn measured<S: Scalar>(&self, x: &[S], v: S, mu: S) -> [S; 2] {
        match self.plant {
            Plant::Canonical | Plant::Untransformed => [x[0], x[1]],
            Plant::Real => {
                let (a, ad) = self.design_can.from_single_track(x[0], x[1], v, mu);
                [a, ad]
            }
        }
    }

    /// Reference state in the controller's coordinates and the reference's own rates.
    #[inline(always)]
    fn reference_eval<S: Scalar>(&self, xr: &[S], rho: S, v: S) -> ([S; 2], [S; 2]) {
        let design = self.design.as_ref().expect("MCS design");
        match self.reference {
            Reference::Linear => {
                let mut d = [S::from(0.0); 2];
                design.reference.rhs(xr, rho, &mut d);
                ([xr[0], xr[1]], d)
            }
            Reference::Nonlinear => {
                let mut d = [S::from(0.0); 2];
                self.ref_full.rhs(&xr[..2], &[rho, v, S::from(1.0)], &mut d);
                let xm = match self.plant {
                    Plant::Untransformed => [xr[0], xr[1]],
                    _ => {
                        let ar = self.ref_car.vehicle.a_r;
                        [-xr[0] + xr[1] * ar / v, -d[0] + d[1] * ar / v]
                    }
                };
                (xm, d)
            }
        }
    }

    /// Applied steering `δ_f`, the MCS output error `y_e` and the gain rates at a state.
    pub fn control<S: Scalar>(&self, x: &[S], rho: S, v: S, mu: S, dk: &mut [S; 3]) -> (S, S) {
        self.control_with_reference(x, rho, v, mu, dk).0
    }

    /// [`CarSystem::control`] plus the reference model's own rates, both from one evaluation of
    /// the measurement and of the reference.
    #[inline(always)]
    fn control_with_reference<S: Scalar>(
        &self,
        x: &[S],
        rho: S,
        v: S,
        mu: S,
        dk: &mut [S; 3],
    ) -> ((S, S), [S; 2]) {
        if !self.controlled() {
            return ((rho, S::from(0.0)), [S::from(0.0); 2]);
        }
        let design = self.design.as_ref().expect("MCS design");
        let meas = self.measured(&x[..2], v, mu);
        let (xm, d) = self.reference_eval(&x[layout::REFERENCE], rho, v);
        (
            design.law(&meas, &xm, rho, &x[layout::GAINS], x[layout::GAIN_R], dk),
            d,
        )
    }

    /// What a run records at a sample: the applied steering, and with MCS the effective gains
    /// `(K₁, K₂, K_R)` (integral part plus the proportional `β_w y_e` part) and the tracking error
    /// `x_m − x` in the controller's coordinates — from one evaluation of the law.
    pub fn outputs(&self, x: &[f64], rho: f64, v: f64, mu: f64) -> Outputs {
        if let Some(b) = &self.baseline {
            let (u, ..) = self.baseline_law(b, x, rho, v);
            let (delta_f, rate, saturation) = match &self.actuator {
                Some(a) => {
                    let d = a.stop(x[layout::BASELINE_ACTUATOR]);
                    (d, Some(a.rate(u, d)), a.saturation(u, d))
                }
                None => (u, None, Saturation::default()),
            };
            let t = Self::baseline_target(b, &x[layout::REFERENCE], v);
            return Outputs {
                delta_f,
                command: u,
                rate,
                saturation,
                gains: None,
                tracking_error: Some([t[0] - x[0], t[1] - x[1]]),
            };
        }
        let Some(design) = self.design.as_ref().filter(|_| self.controlled()) else {
            return Outputs {
                delta_f: rho,
                command: rho,
                rate: None,
                saturation: Saturation::default(),
                gains: None,
                tracking_error: None,
            };
        };
        let meas = self.measured(&x[..2], v, mu);
        let (xm, _) = self.reference_eval(&x[layout::REFERENCE], rho, v);
        let mut dk = [0.0; 3];
        let (k, kr) = (&x[layout::GAINS], x[layout::GAIN_R]);
        let (u, ye) = design.law(&meas, &xm, rho, k, kr, &mut dk);
        let bw = design.weights.beta_w;
        let (delta_f, rate, saturation) = match &self.actuator {
            Some(a) => {
                let d = a.stop(x[layout::ACTUATOR]);
                (d, Some(a.rate(u, d)), a.saturation(u, d))
            }
            None => (u, None, Saturation::default()),
        };
        Outputs {
            delta_f,
            command: u,
            rate,
            saturation,
            gains: Some([
                k[0] + bw * ye * meas[0],
                k[1] + bw * ye * meas[1],
                kr + bw * ye * rho,
            ]),
            tracking_error: Some([xm[0] - meas[0], xm[1] - meas[1]]),
        }
    }

    /// The plant's own rates `(x₁', x₂')` at the applied steering `delta_f`.
    #[inline(always)]
    pub fn plant_rhs<S: Scalar>(&self, x: &[S], delta_f: S, v: S, mu: S, f: &mut [S]) {
        let pp = [delta_f, v, mu];
        match self.plant {
            Plant::Canonical => self.can.rhs(&x[..2], &pp, &mut f[..2]),
            Plant::Real | Plant::Untransformed => self.full.rhs(&x[..2], &pp, &mut f[..2]),
        }
    }

    /// The reference's physical `(β_m, r_m)` (for tracking errors): for the linear canonical
    /// reference through the inverse map with the linear rear tyre.
    pub fn reference_beta_r(&self, x: &[f64], v: f64) -> Option<(f64, f64)> {
        if let Some(b) = &self.baseline {
            let t = Self::baseline_target(b, &x[layout::REFERENCE], v);
            return Some((t[0], t[1]));
        }
        if !self.controlled() {
            return None;
        }
        let xr = &x[layout::REFERENCE];
        match (self.reference, self.plant) {
            (Reference::Nonlinear, _) | (Reference::Linear, Plant::Untransformed) => {
                Some((xr[0], xr[1]))
            }
            (Reference::Linear, _) => {
                let veh = &self.car.vehicle;
                let fr = self.car.rear_stiffness() * xr[0];
                let r = xr[1] + veh.wheelbase() * fr / (veh.mass * veh.a_f * v);
                Some((r * veh.a_r / v - xr[0], r))
            }
        }
    }
}

impl System for CarSystem {
    fn n_states(&self) -> usize {
        if self.baseline.is_some() {
            return if self.actuator.is_some() {
                layout::BASELINE_ACTUATED
            } else {
                layout::BASELINE
            };
        }
        if self.actuator.is_some() {
            layout::CLOSED_LOOP_ACTUATED
        } else if self.controlled() {
            layout::CLOSED_LOOP
        } else {
            layout::OPEN_LOOP
        }
    }
    fn n_params(&self) -> usize {
        3
    }
    fn state_names(&self) -> Vec<String> {
        let mut v: Vec<String> = match self.plant {
            Plant::Canonical => vec!["alpha_r".into(), "alpha_r_dot".into()],
            _ => vec!["beta".into(), "r".into()],
        };
        v.extend(["psi".into(), "X".into(), "Y".into()]);
        if self.controlled() {
            let r: [&str; 2] = match (self.reference, self.plant) {
                (Reference::Nonlinear, _) => ["beta_m", "r_m"],
                (Reference::Linear, Plant::Untransformed) => ["beta_m", "r_m"],
                (Reference::Linear, _) => ["alpha_r_m", "alpha_r_dot_m"],
            };
            v.extend(r.iter().map(|s| s.to_string()));
            v.extend(["k_i1".into(), "k_i2".into(), "k_ri".into()]);
        }
        if self.baseline.is_some() {
            v.extend(["beta_m".into(), "r_m".into(), "zeta".into()]);
        }
        if self.actuator.is_some() {
            v.push("delta_f".into());
        }
        v
    }
    fn param_names(&self) -> Vec<String> {
        vec!["delta".into(), "speed".into(), "mu".into()]
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let (rho, v, mu) = (p[0], p[1], p[2]);
        if let Some(b) = &self.baseline {
            let (u, mut dz, push, dref) = self.baseline_law(b, x, rho, v);
            let delta_f = match &self.actuator {
                Some(a) => {
                    let d = a.stop(x[layout::BASELINE_ACTUATOR]);
                    f[layout::BASELINE_ACTUATOR] = a.rate(u, d);
                    if self.anti_windup == AntiWindup::Conditional {
                        dz *= S::from(a.integration_factor(u.re(), d.re(), push.re()));
                    }
                    d
                }
                None => u,
            };
            self.plant_rhs(x, delta_f, v, mu, f);
            let (s, c) = fmath::sin_cos(x[layout::PSI] + x[0]);
            f[layout::PSI] = x[1];
            f[layout::X] = v * c;
            f[layout::Y] = v * s;
            f[layout::REFERENCE][0] = dref[0];
            f[layout::REFERENCE][1] = dref[1];
            f[layout::INTEGRAL] = dz;
            return;
        }
        let mut dk = [S::from(0.0); 3];
        let ((u, ye), dref) = self.control_with_reference(x, rho, v, mu, &mut dk);
        let delta_f = match &self.actuator {
            Some(a) => {
                // The mechanical stop: the wheels never pass the lock, even where the
                // integrated state overshoots it by the integration error.
                let d = a.stop(x[self.actuator_index()]);
                let rate = a.rate(u, d);
                f[self.actuator_index()] = rate;
                if self.anti_windup == AntiWindup::Conditional {
                    let keep = S::from(a.integration_factor(u.re(), d.re(), ye.re()));
                    for k in &mut dk {
                        *k *= keep;
                    }
                }
                d
            }
            None => u,
        };
        self.plant_rhs(x, delta_f, v, mu, f);
        let (beta, r) = self.beta_r(&x[..2], v, mu);
        let (s, c) = fmath::sin_cos(x[layout::PSI] + beta);
        f[layout::PSI] = r;
        f[layout::X] = v * c;
        f[layout::Y] = v * s;
        if self.controlled() {
            f[layout::REFERENCE][0] = dref[0];
            f[layout::REFERENCE][1] = dref[1];
            f[layout::GAINS][0] = dk[0];
            f[layout::GAINS][1] = dk[1];
            f[layout::GAIN_R] = dk[2];
        }
    }
}
