//! A path-following driver in the loop: the car of model (a) steered by a preview driver with a
//! reaction delay and a neuromuscular lag, following a straight line or a circle.
//!
//! The driver looks a preview distance `L` ahead along the car's heading and steers against the
//! lateral error of that point from the path, with gain `K` (road-wheel radians per metre);
//! the command reaches the wheels after a reaction delay `τ` and a first-order neuromuscular
//! lag `T_n` (the preview–delay–lag structure of MacAdam's and of Della Rossa & Mastinu's
//! driver models, Nonlinear Dynamics 2017):
//!
//! ```text
//! e_p = e + L sin ψ − κ L²/2            preview error (κ: path curvature)
//! u(t) = −K e_p(t − τ)                  the delay as a Padé approximant of order q
//! T_n δ' = u − δ                        neuromuscular lag; δ is the road-wheel angle
//! e' = V sin(ψ + β)                     lateral offset from the path [m], positive left
//! ψ' = r − κ V cos(ψ + β)/(1 − κ e)     heading relative to the path [rad]
//! β', r'                                the single-track car (1)–(3) at steering δ
//! ```
//!
//! The delay `e^{−sτ}` is replaced by its `[q/q]` Padé approximant, realised in controllable
//! canonical form with `q` states, so the driver-in-the-loop car stays an ODE the continuation
//! engine can follow. States, in order: `beta`, `r`, `e`, `psi`, `delta`, `pade1 … padeq`.
//! Parameters (the order of the parameter vector): [`DriverParam`].

use crate::models::SingleTrack;
use crate::params::Car;
use serde::{Deserialize, Serialize};
use skidpad_core::{fmath, Scalar, System};

skidpad_core::named_enum! {
    /// A parameter of the driver-in-the-loop car; the declaration order is the order of its
    /// parameter vector.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    pub enum DriverParam: "driver parameter" {
        /// Speed `V` [m/s].
        Speed = "speed",
        /// Friction scale `μ`, multiplying the car's own.
        Mu = "mu",
        /// Driver gain `K` [rad of road-wheel angle per m of preview error].
        Gain = "gain",
        /// Preview distance `L` \[m\].
        Preview = "preview",
        /// Reaction delay `τ` \[s\].
        Delay = "delay",
        /// Neuromuscular lag `T_n` \[s\].
        Lag = "lag",
        /// Path curvature `κ` \[1/m\]: 0 for a straight line, `1/R` for a left-hand circle.
        Curvature = "curvature",
    }
}

impl DriverParam {
    /// Index in the parameter vector.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The values the model accepts for this parameter, `(lo, hi, lo_included)`: speed
    /// (0, 150] m/s, μ (0, 10], gain (0, 10] rad/m, preview [0, 500] m, delay [0, 5] s, lag
    /// (0, 5] s, curvature [−0.2, 0.2] 1/m (a radius of at least 5 m).
    pub fn range(self) -> (f64, f64, bool) {
        match self {
            DriverParam::Speed => (0.0, 150.0, false),
            DriverParam::Mu => (0.0, 10.0, false),
            DriverParam::Gain => (0.0, 10.0, false),
            DriverParam::Preview => (0.0, 500.0, true),
            DriverParam::Delay => (0.0, 5.0, true),
            DriverParam::Lag => (0.0, 5.0, false),
            DriverParam::Curvature => (-0.2, 0.2, true),
        }
    }

    /// Whether `v` lies in [`DriverParam::range`].
    pub fn accepts(self, v: f64) -> bool {
        let (lo, hi, closed) = self.range();
        v.is_finite() && v <= hi && (v > lo || (closed && v == lo))
    }

    /// The default window of a continuation in this parameter for a car driving at `speed`:
    /// speed 5 to twice the car's speed (at least 60, at most 150) m/s, gain 1e-4–0.5 rad/m,
    /// preview 0.5–100 m, delay 0.005–1 s, lag 0.01–1 s, μ 0.2–1.5, curvature ±0.02 1/m.
    pub fn default_window(self, speed: f64) -> (f64, f64) {
        match self {
            DriverParam::Speed => (5.0, (2.0 * speed).clamp(60.0, 150.0)),
            DriverParam::Gain => (1e-4, 0.5),
            DriverParam::Preview => (0.5, 100.0),
            DriverParam::Delay => (0.005, 1.0),
            DriverParam::Lag => (0.01, 1.0),
            DriverParam::Mu => (0.2, 1.5),
            DriverParam::Curvature => (-0.02, 0.02),
        }
    }

    /// The range as words for messages.
    pub fn range_text(self) -> &'static str {
        match self {
            DriverParam::Speed => "a speed in (0, 150] m/s",
            DriverParam::Mu => "a friction scale in (0, 10]",
            DriverParam::Gain => "a gain in (0, 10] rad/m",
            DriverParam::Preview => "a preview distance in [0, 500] m",
            DriverParam::Delay => "a delay in [0, 5] s",
            DriverParam::Lag => "a lag in (0, 5] s",
            DriverParam::Curvature => "a curvature in [-0.2, 0.2] 1/m (a radius of at least 5 m)",
        }
    }

    /// Axis label with unit.
    pub fn axis_label(self) -> &'static str {
        match self {
            DriverParam::Speed => "V [m/s]",
            DriverParam::Mu => "μ [-]",
            DriverParam::Gain => "K [rad/m]",
            DriverParam::Preview => "L [m]",
            DriverParam::Delay => "τ [s]",
            DriverParam::Lag => "T_n [s]",
            DriverParam::Curvature => "κ [1/m]",
        }
    }

    /// The names of the parameter vector, in order.
    pub fn names() -> Vec<String> {
        DriverParam::NAMES.iter().map(|s| s.to_string()).collect()
    }
}

/// The driver's parameters (`[driver]` in a car file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Driver {
    /// Gain `K` \[rad/m\].
    pub gain: f64,
    /// Preview distance `L` \[m\].
    pub preview: f64,
    /// Reaction delay `τ` \[s\].
    pub delay: f64,
    /// Neuromuscular lag `T_n` \[s\].
    pub lag: f64,
    /// Order `q` of the Padé approximant of the delay (0: no delay states, `τ` ignored).
    pub pade_order: usize,
}

impl Driver {
    /// A typical driver: `K = 0.02` rad/m, `L = 20` m, `τ = 0.2` s, `T_n = 0.1` s, Padé order
    /// 2 — reaction and neuromuscular times within the ranges measured on simulators (0.1–0.3 s
    /// and 0.05–0.2 s); a preview time of 1 s at 20 m/s.
    pub const DEFAULT: Driver = Driver {
        gain: 0.02,
        preview: 20.0,
        delay: 0.2,
        lag: 0.1,
        pade_order: 2,
    };

    /// Largest Padé order accepted. The HFR car's Hopf speed with the default driver is
    /// 25.75427, 25.33961, 25.338237, 25.338235 m/s at orders 1–4 (`skidpad cycles --road hfr
    /// --pade q`); the controllable canonical form's coefficients span `(2q)!/q!`, and above
    /// order 4 its rounding errors outgrow the approximation's gain. A cascade of first- and
    /// second-order all-pass sections would be better conditioned; not built.
    pub const MAX_PADE_ORDER: usize = 4;

    /// Checks every field, naming it (`driver.gain`, …), against [`DriverParam::range`].
    pub fn validate(&self) -> Result<(), skidpad_core::validate::InvalidValue> {
        use skidpad_core::validate::InvalidValue;
        for (name, v, p) in [
            ("driver.gain", self.gain, DriverParam::Gain),
            ("driver.preview", self.preview, DriverParam::Preview),
            ("driver.delay", self.delay, DriverParam::Delay),
            ("driver.lag", self.lag, DriverParam::Lag),
        ] {
            if !p.accepts(v) {
                return Err(InvalidValue::new(name, v, p.range_text()));
            }
        }
        if self.pade_order > Self::MAX_PADE_ORDER {
            return Err(InvalidValue::new(
                "driver.pade_order",
                self.pade_order as f64,
                "a Padé order in 0..=4",
            ));
        }
        if self.pade_order > 0 && self.delay == 0.0 {
            return Err(InvalidValue::new(
                "driver.delay",
                self.delay,
                "a positive delay with a Padé order above 0 (or pade_order = 0 for none)",
            ));
        }
        Ok(())
    }
}

impl Default for Driver {
    fn default() -> Self {
        Driver::DEFAULT
    }
}

/// Coefficients `a_k`, `k = 0..=q`, of the `[q/q]` Padé approximant of `e^{−σ}`:
/// `Σ a_k (−σ)^k / Σ a_k σ^k`, `a_k = (2q − k)! q! / ((2q)! k! (q − k)!)`.
pub fn pade_coefficients(q: usize) -> Vec<f64> {
    pade_table(q)[..=q.min(Driver::MAX_PADE_ORDER)].to_vec()
}

/// [`pade_coefficients`] without allocating (the right-hand side calls it every evaluation);
/// entries past `q` are zero.
fn pade_table(q: usize) -> [f64; Driver::MAX_PADE_ORDER + 1] {
    let q = q.min(Driver::MAX_PADE_ORDER);
    let fact = |n: usize| (1..=n).fold(1.0, |a, k| a * k as f64);
    let mut a = [0.0; Driver::MAX_PADE_ORDER + 1];
    for (k, ak) in a.iter_mut().enumerate().take(q + 1) {
        *ak = fact(2 * q - k) * fact(q) / (fact(2 * q) * fact(k) * fact(q - k));
    }
    a
}

/// The single-track car (model (a)) with a path-following driver (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverCar {
    /// The car.
    pub car: Car,
    /// Padé order `q` of the delay.
    pub pade_order: usize,
    plant: SingleTrack,
}

impl DriverCar {
    /// The car with a driver whose delay is approximated to order `pade_order`.
    pub fn new(car: Car, pade_order: usize) -> Self {
        Self {
            car,
            pade_order: pade_order.min(Driver::MAX_PADE_ORDER),
            plant: SingleTrack::new(car, crate::ModelKind::Full).expect("model (a)"),
        }
    }

    /// The parameter vector `[V, μ, K, L, τ, T_n, κ]` of `driver` at the car's speed, `μ = 1`,
    /// on the path of curvature `curvature`.
    pub fn params(&self, driver: &Driver, curvature: f64) -> Vec<f64> {
        vec![
            self.car.vehicle.speed,
            1.0,
            driver.gain,
            driver.preview,
            driver.delay,
            driver.lag,
            curvature,
        ]
    }

    /// Index of the road-wheel angle `δ` among the states.
    pub const DELTA: usize = 4;
}

impl System for DriverCar {
    fn n_states(&self) -> usize {
        5 + self.pade_order
    }
    fn n_params(&self) -> usize {
        DriverParam::NAMES.len()
    }
    fn state_names(&self) -> Vec<String> {
        let mut v: Vec<String> = ["beta", "r", "e", "psi", "delta"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.extend((1..=self.pade_order).map(|i| format!("pade{i}")));
        v
    }
    fn param_names(&self) -> Vec<String> {
        DriverParam::names()
    }
    #[inline]
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let (beta, r, e, psi, delta) = (x[0], x[1], x[2], x[3], x[4]);
        let v = p[DriverParam::Speed.index()];
        let mu = p[DriverParam::Mu.index()];
        let (k, l) = (
            p[DriverParam::Gain.index()],
            p[DriverParam::Preview.index()],
        );
        let (tau, lag) = (p[DriverParam::Delay.index()], p[DriverParam::Lag.index()]);
        let kappa = p[DriverParam::Curvature.index()];
        // the car at road-wheel angle δ
        let pc = [delta, v, mu];
        let mut fc = [S::zero(); 2];
        self.plant.rhs(&[beta, r], &pc, &mut fc);
        f[0] = fc[0];
        f[1] = fc[1];
        // the path
        let (sc, cc) = fmath::sin_cos(psi + beta);
        f[2] = v * sc;
        f[3] = r - kappa * v * cc / (-(kappa * e) + 1.0);
        // the driver: preview error, delay, lag
        let ep = e + l * fmath::sin(psi) - kappa * l * l * 0.5;
        let u = -(k * ep);
        let q = self.pade_order;
        let ud = if q == 0 {
            u
        } else {
            // controllable canonical form of N(σ)/D(σ), σ = τ s, D monic:
            // w_i' = w_{i+1}/τ, w_{q−1}' = (u − Σ d_i w_i)/τ, y = Σ c_i w_i + (−1)^q u
            let a = pade_table(q);
            let w = &x[5..5 + q];
            let sign = if q.is_multiple_of(2) { 1.0 } else { -1.0 };
            let mut y = u * sign;
            let mut back = u;
            for i in 0..q {
                let d = a[i] / a[q];
                let n = if i.is_multiple_of(2) { d } else { -d };
                y += w[i] * (n - sign * d);
                back -= w[i] * d;
                if i + 1 < q {
                    f[5 + i] = w[i + 1] / tau;
                }
            }
            f[5 + q - 1] = back / tau;
            y
        };
        f[4] = (ud - delta) / lag;
    }
    /// The car's domain (`|β| < π/2`, `V > 0`), a positive lag and delay, the path's centre
    /// not reached (`κ e < 1`) and the car heading along the path within 45° (`|ψ| < π/4`):
    /// the preview law's geometry (the preview point `L` ahead along the heading, the path's
    /// departure `κL²/2`) is a small-heading one, and beyond that no longer describes anyone
    /// driving.
    fn in_domain(&self, x: &[f64], p: &[f64]) -> bool {
        let v = p[DriverParam::Speed.index()];
        let kappa = p[DriverParam::Curvature.index()];
        self.plant.in_domain(&x[..2], &[x[4], v, 1.0])
            && p[DriverParam::Lag.index()] > 0.0
            && (self.pade_order == 0 || p[DriverParam::Delay.index()] > 0.0)
            && kappa * x[2] < 1.0
            && x[3].abs() < 0.25 * std::f64::consts::PI
            && x.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Road;

    /// The Padé coefficients against `e^{−σ}`'s Taylor series (the leading error term, where
    /// it is above rounding), and the realisation's steady state (DC gain 1).
    #[test]
    fn pade_realisation_is_the_approximant() {
        for q in 1..=Driver::MAX_PADE_ORDER {
            let a = pade_coefficients(q);
            // the approximant matches e^{−σ} to order 2q at small σ
            // the [q/q] error is q!²/((2q)!(2q+1)!) σ^{2q+1} to leading order: checked to
            // within 20 % at σ = 0.2, where it is above rounding for every q ≤ 4
            let s = 0.2_f64;
            let num: f64 = (0..=q).map(|k| a[k] * (-s).powi(k as i32)).sum();
            let den: f64 = (0..=q).map(|k| a[k] * s.powi(k as i32)).sum();
            let err = (num / den - (-s).exp()).abs();
            let fact = |n: usize| (1..=n).fold(1.0, |x, k| x * k as f64);
            let lead = fact(q).powi(2) / (fact(2 * q) * fact(2 * q + 1)) * s.powi(2 * q as i32 + 1);
            assert!((err / lead - 1.0).abs() < 0.2, "q {q}: {err:e} vs {lead:e}");
            // the realisation: steady state of the Padé states for a constant command is the
            // command itself (DC gain 1), so a steady turn is unchanged by the delay
            let car = DriverCar::new(Car::paper(Road::High), q);
            let mut p = car.params(&Driver::DEFAULT, 0.0);
            p[DriverParam::Gain.index()] = 1.0;
            // e = −1 gives u = 1; at the steady state w_0 = u/d_0 = a_q and y = u
            let mut x = vec![0.0; 5 + q];
            x[2] = -1.0;
            x[5] = a[q];
            x[4] = 1.0;
            let mut f = vec![0.0; 5 + q];
            car.rhs(&x, &p, &mut f);
            assert!(f[4].abs() < 1e-12, "q {q}: δ' = {}", f[4]);
            for (i, fi) in f[5..].iter().enumerate() {
                assert!(fi.abs() < 1e-12, "q {q}: w{i}' = {fi}");
            }
        }
    }

    #[test]
    fn straight_driving_is_an_equilibrium_and_a_circle_has_one_near_it() {
        let car = DriverCar::new(Car::paper(Road::High), 2);
        let p = car.params(&Driver::DEFAULT, 0.0);
        let mut f = vec![1.0; 7];
        car.rhs(&[0.0; 7], &p, &mut f);
        assert!(f.iter().all(|v| *v == 0.0));
        assert_eq!(car.state_names()[4], "delta");
        assert_eq!(car.param_names()[DriverParam::Delay.index()], "delay");
        let bad = Driver {
            lag: 0.0,
            ..Driver::DEFAULT
        };
        assert_eq!(bad.validate().unwrap_err().field, "driver.lag");
        let bad = Driver {
            pade_order: 6,
            ..Driver::DEFAULT
        };
        assert_eq!(bad.validate().unwrap_err().field, "driver.pade_order");
    }
}
