//! # skidpad-mcs — Minimal Control Synthesis
//!
//! The adaptive law of Stoten & Benchoubane as used by Catino, Santini & di Bernardo (CDC 2003),
//! Eqs. (4)–(5), for a plant of order `n` in phase-canonical form `x' = A x + B u + f(x)`,
//! `B = [0 … 0 b]ᵀ`, and a stable reference model `x_m' = A_m x_m + B_m ρ`:
//!
//! ```text
//! u    = K x + K_R ρ
//! K    = α ∫ y_e xᵀ dt + β_w y_e xᵀ,      K_R = α ∫ y_e ρ dt + β_w y_e ρ
//! y_e  = C_e (x_m − x),   C_e = [0 … 0 1] P,   P A_m + A_mᵀ P = −Q
//! ```
//!
//! The integral parts of the gains are ODE states of the closed loop (so an integrator sees
//! the whole loop); [`McsDesign::law`] evaluates `u` and the gain rates generically over the
//! scalar type, so closed-loop Jacobians come from automatic differentiation. Optional
//! σ-modification (leakage, `K_I' = α y_e x − σ K_I`) is off by default. [`McsLoop`] is the
//! closed loop of any phase-canonical plant as one system.
//!
//! ```
//! use skidpad_mcs::{McsDesign, McsWeights, ReferenceModel};
//!
//! let reference = ReferenceModel { n: 2, a_m: vec![0.0, 1.0, -4.0, -2.8], b_m: vec![0.0, 4.0] };
//! let weights = McsWeights { alpha: 500.0, beta_w: 50.0, sigma: 0.0 };
//! let design = McsDesign::new(reference, None, weights).unwrap();
//! // C_e = [0 1] P with P A_m + A_mᵀ P = −I.
//! assert!(design.lyapunov_residual < 1e-14);
//! assert_eq!(design.c_e.len(), 2);
//! // With no tracking error and no gains yet, the law commands nothing.
//! let mut dk = [0.0; 3];
//! let (u, y_e) = design.law(&[0.1, 0.0], &[0.1, 0.0], 0.0, &[0.0, 0.0], 0.0, &mut dk);
//! assert_eq!((u, y_e), (0.0, 0.0));
//! ```

use serde::{Deserialize, Serialize};
use skidpad_core::linalg::eigenvalues;
use skidpad_core::{Scalar, System};

/// Errors of the MCS design.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum McsError {
    /// A weight is out of range.
    #[error("MCS weight `{name}` = {value}: expected {expected}")]
    Weight {
        /// `alpha`, `beta_w`, `sigma` or `c_e`.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
    /// The reference model is not usable.
    #[error("reference model: {0}")]
    Reference(#[from] ReferenceError),
    /// The Lyapunov equation has no (accurate) solution.
    #[error("Lyapunov equation: {0}")]
    Lyapunov(#[from] LyapunovError),
}

/// Why a reference model is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    /// `A_m` is not `n × n` or `B_m` not of length `n` (or `n = 0`).
    #[error("A_m must be {n}×{n} and B_m of length {n}")]
    Shape {
        /// The order.
        n: usize,
    },
    /// An entry is NaN or infinite.
    #[error("non-finite entry")]
    NonFinite,
    /// The eigenvalue computation failed.
    #[error("eigenvalues failed")]
    Eigenvalues,
    /// `A_m` has an eigenvalue with non-negative real part.
    #[error("A_m is not stable: eigenvalue {re} {im:+}i")]
    Unstable {
        /// Real part.
        re: f64,
        /// Imaginary part.
        im: f64,
    },
}

/// Why the Lyapunov equation `P A + Aᵀ P = −Q` has no usable solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LyapunovError {
    /// The Kronecker system is singular.
    #[error("singular (A has eigenvalues λᵢ + λⱼ = 0)")]
    Singular,
    /// `Q` has the wrong size or a non-finite entry.
    #[error("Q must be a finite n×n matrix")]
    QShape,
    /// `Q` is not symmetric.
    #[error("Q must be symmetric")]
    QNotSymmetric,
    /// The eigenvalues of `Q` could not be computed.
    #[error("eigenvalues of Q failed")]
    QEigenvalues,
    /// `Q` is not positive definite.
    #[error("Q must be positive definite")]
    QNotPositiveDefinite,
    /// The solution's relative residual is too large.
    #[error("residual {residual:.3e} too large")]
    Residual {
        /// `‖P A + Aᵀ P + Q‖ / ‖Q‖`.
        residual: f64,
    },
}

/// A linear reference model `x_m' = A_m x_m + B_m ρ` (`A_m` row-major `n × n`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceModel {
    /// Order `n`.
    pub n: usize,
    /// `A_m`, row-major.
    pub a_m: Vec<f64>,
    /// `B_m`.
    pub b_m: Vec<f64>,
}

impl ReferenceModel {
    /// Checks sizes, finiteness and that `A_m` is Hurwitz (MCS needs a stable reference).
    pub fn validate(&self) -> Result<(), McsError> {
        let n = self.n;
        if n == 0 || self.a_m.len() != n * n || self.b_m.len() != n {
            return Err(ReferenceError::Shape { n }.into());
        }
        if self.a_m.iter().chain(&self.b_m).any(|v| !v.is_finite()) {
            return Err(ReferenceError::NonFinite.into());
        }
        let ev = eigenvalues(&self.a_m, n).ok_or(ReferenceError::Eigenvalues)?;
        if let Some(e) = ev.iter().find(|e| e.re >= 0.0) {
            return Err(ReferenceError::Unstable { re: e.re, im: e.im }.into());
        }
        Ok(())
    }

    /// `x_m' = A_m x_m + B_m ρ`, generic over the scalar type.
    #[inline(always)]
    pub fn rhs<S: Scalar>(&self, xm: &[S], rho: S, out: &mut [S]) {
        let n = self.n;
        for i in 0..n {
            let mut acc = rho * self.b_m[i];
            for j in 0..n {
                acc += xm[j] * self.a_m[i * n + j];
            }
            out[i] = acc;
        }
    }
}

/// Solves the Lyapunov equation `P A + Aᵀ P = −Q` (row-major `n × n`) through its Kronecker
/// form `(I ⊗ Aᵀ + Aᵀ ⊗ I) vec P = −vec Q`, and returns `P` symmetrised with the relative
/// residual `‖P A + Aᵀ P + Q‖ / ‖Q‖`.
pub fn lyapunov(a: &[f64], q: &[f64], n: usize) -> Result<(Vec<f64>, f64), McsError> {
    let ps = skidpad_core::linalg::lyapunov(a, q, n).ok_or(LyapunovError::Singular)?;
    let mut res = 0.0_f64;
    let qn = q
        .iter()
        .fold(0.0_f64, |a, v| a.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for i in 0..n {
        for j in 0..n {
            let mut r = q[i * n + j];
            for k in 0..n {
                r += ps[i * n + k] * a[k * n + j] + a[k * n + i] * ps[k * n + j];
            }
            res = res.max(r.abs());
        }
    }
    Ok((ps, res / qn))
}

/// Adaptation weights and options.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct McsWeights {
    /// Integral weight `α`.
    pub alpha: f64,
    /// Proportional weight `β_w` (the paper's `β`).
    pub beta_w: f64,
    /// Leakage `σ ≥ 0` (σ-modification); 0 = the plain MCS law.
    pub sigma: f64,
}

impl McsWeights {
    fn validate(&self) -> Result<(), McsError> {
        use skidpad_core::validate::{finite_non_negative, finite_positive};
        let weight = |name: &'static str, v: f64, check: fn(&str, f64) -> Result<f64, _>| {
            check(name, v)
                .map(|_| ())
                .map_err(|e: skidpad_core::InvalidValue| McsError::Weight {
                    name,
                    value: v,
                    expected: e.expected,
                })
        };
        weight("alpha", self.alpha, finite_positive)?;
        weight("beta_w", self.beta_w, finite_positive)?;
        weight("sigma", self.sigma, finite_non_negative)
    }
}

/// A complete MCS design: reference model, `P`, `C_e` and weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct McsDesign {
    /// The reference model.
    pub reference: ReferenceModel,
    /// `Q` (row-major).
    pub q: Vec<f64>,
    /// Lyapunov solution `P`.
    pub p: Vec<f64>,
    /// Relative residual of the Lyapunov solve.
    pub lyapunov_residual: f64,
    /// Output weights `C_e` (`[0 … 0 1] P` unless set by [`McsDesign::with_c_e`]).
    pub c_e: Vec<f64>,
    /// Adaptation weights.
    pub weights: McsWeights,
}

impl McsDesign {
    /// Designs MCS for `reference` with `Q` (identity when `None`) and `weights`.
    pub fn new(
        reference: ReferenceModel,
        q: Option<Vec<f64>>,
        weights: McsWeights,
    ) -> Result<Self, McsError> {
        reference.validate()?;
        weights.validate()?;
        let n = reference.n;
        let q = q.unwrap_or_else(|| {
            let mut q = vec![0.0; n * n];
            for i in 0..n {
                q[i * n + i] = 1.0;
            }
            q
        });
        if q.len() != n * n || q.iter().any(|v| !v.is_finite()) {
            return Err(LyapunovError::QShape.into());
        }
        // Q symmetric positive definite: symmetric and all eigenvalues positive.
        for i in 0..n {
            for j in 0..n {
                if (q[i * n + j] - q[j * n + i]).abs() > 1e-12 * (1.0 + q[i * n + j].abs()) {
                    return Err(LyapunovError::QNotSymmetric.into());
                }
            }
        }
        let qev = eigenvalues(&q, n).ok_or(LyapunovError::QEigenvalues)?;
        if qev.iter().any(|e| e.re <= 0.0) {
            return Err(LyapunovError::QNotPositiveDefinite.into());
        }
        let (p, res) = lyapunov(&reference.a_m, &q, n)?;
        if res.is_nan() || res >= 1e-8 {
            return Err(LyapunovError::Residual { residual: res }.into());
        }
        let c_e = p[(n - 1) * n..].to_vec();
        Ok(Self {
            reference,
            q,
            p,
            lyapunov_residual: res,
            c_e,
            weights,
        })
    }

    /// Replaces `C_e` (for plants not in phase-canonical form, where it is tuned numerically).
    pub fn with_c_e(mut self, c_e: Vec<f64>) -> Result<Self, McsError> {
        if c_e.len() != self.reference.n {
            return Err(McsError::Weight {
                name: "c_e",
                value: c_e.len() as f64,
                expected: "one weight per state",
            });
        }
        if let Some(v) = c_e.iter().find(|v| !v.is_finite()) {
            return Err(McsError::Weight {
                name: "c_e",
                value: *v,
                expected: "finite weights",
            });
        }
        self.c_e = c_e;
        Ok(self)
    }

    /// Order `n`.
    pub fn n(&self) -> usize {
        self.reference.n
    }

    /// The MCS law at plant state `x`, reference state `x_m`, input `ρ` and integral gains
    /// `k_i` (length `n`), `kr_i`: returns `(u, y_e)` and writes the rates of the integral
    /// gains into `dk` (length `n + 1`, the last entry for `K_R`).
    #[inline(always)]
    pub fn law<S: Scalar>(
        &self,
        x: &[S],
        xm: &[S],
        rho: S,
        k_i: &[S],
        kr_i: S,
        dk: &mut [S],
    ) -> (S, S) {
        let n = self.n();
        let w = &self.weights;
        let mut ye = S::from(0.0);
        for i in 0..n {
            ye += (xm[i] - x[i]) * self.c_e[i];
        }
        let mut u = S::from(0.0);
        for i in 0..n {
            let k = k_i[i] + ye * x[i] * w.beta_w;
            u += k * x[i];
            dk[i] = ye * x[i] * w.alpha - k_i[i] * w.sigma;
        }
        let kr = kr_i + ye * rho * w.beta_w;
        u += kr * rho;
        dk[n] = ye * rho * w.alpha - kr_i * w.sigma;
        (u, ye)
    }
}

/// Where each state of an [`McsLoop`] of order `n` sits in its state vector.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoopLayout {
    /// The plant's states `x`.
    pub plant: std::ops::Range<usize>,
    /// The reference model's states `x_m`.
    pub reference: std::ops::Range<usize>,
    /// The integral gains `K_I` (one per plant state).
    pub gains: std::ops::Range<usize>,
    /// The integral gain `K_R,I` on the input.
    pub gain_r: usize,
}

impl LoopLayout {
    /// The layout for a plant of order `n`: `[x, x_m, K_I, K_R,I]`, `3n + 1` states.
    pub fn of_order(n: usize) -> LoopLayout {
        LoopLayout {
            plant: 0..n,
            reference: n..2 * n,
            gains: 2 * n..3 * n,
            gain_r: 3 * n,
        }
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.gain_r + 1
    }

    /// Whether the layout holds no state (never: `K_R,I` is always there).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// The MCS closed loop of an n-th order phase-canonical plant, as one [`System`] an integrator
/// or the continuation engine can take: the plant's states, the reference model's and the
/// integral gains (see [`LoopLayout`]).
///
/// The plant is any [`System`] whose parameter 0 is its input `u` (in phase-canonical form,
/// `x' = A x + B u + f(x)` with `B = [0 … 0 b]ᵀ`); the loop's parameter 0 is the reference input
/// `ρ`, the others are passed to the plant unchanged. The plant's own `A`, `b` and `f` stay
/// unknown to the controller, which sees only `x`.
#[derive(Debug, Clone)]
pub struct McsLoop<P> {
    plant: P,
    design: McsDesign,
}

impl<P: System> McsLoop<P> {
    /// The loop of `plant` under `design`; the orders must agree.
    pub fn new(plant: P, design: McsDesign) -> Result<Self, McsError> {
        if plant.n_states() != design.n() || plant.n_params() == 0 {
            return Err(McsError::Reference(ReferenceError::Shape {
                n: plant.n_states(),
            }));
        }
        Ok(Self { plant, design })
    }

    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }

    /// The controller.
    pub fn design(&self) -> &McsDesign {
        &self.design
    }

    /// Where the states are.
    pub fn layout(&self) -> LoopLayout {
        LoopLayout::of_order(self.design.n())
    }

    /// The tracking error `x_m − x` at a loop state.
    pub fn tracking_error(&self, y: &[f64]) -> Vec<f64> {
        let l = self.layout();
        y[l.reference]
            .iter()
            .zip(&y[l.plant])
            .map(|(m, x)| m - x)
            .collect()
    }
}

impl<P: System> System for McsLoop<P> {
    fn n_states(&self) -> usize {
        self.layout().len()
    }
    fn n_params(&self) -> usize {
        self.plant.n_params()
    }
    fn state_names(&self) -> Vec<String> {
        let x = self.plant.state_names();
        let mut v = x.clone();
        v.extend(x.iter().map(|s| format!("{s}_m")));
        v.extend(x.iter().map(|s| format!("k_i_{s}")));
        v.push("k_r_i".into());
        v
    }
    fn param_names(&self) -> Vec<String> {
        let mut v = self.plant.param_names();
        v[0] = "rho".into();
        v
    }
    fn rhs<S: Scalar>(&self, y: &[S], p: &[S], f: &mut [S]) {
        let l = self.layout();
        let n = self.design.n();
        let rho = p[0];
        let mut dk = vec![S::from(0.0); n + 1];
        let (u, _) = self.design.law(
            &y[l.plant.clone()],
            &y[l.reference.clone()],
            rho,
            &y[l.gains.clone()],
            y[l.gain_r],
            &mut dk,
        );
        let mut pp = p.to_vec();
        pp[0] = u;
        self.plant.rhs(&y[l.plant.clone()], &pp, &mut f[l.plant]);
        self.design
            .reference
            .rhs(&y[l.reference.clone()], rho, &mut f[l.reference]);
        f[l.gains].copy_from_slice(&dk[..n]);
        f[l.gain_r] = dk[n];
    }
    /// The plant's domain (at the reference input in place of the control, which the domain of
    /// a phase-canonical plant does not depend on).
    fn in_domain(&self, y: &[f64], p: &[f64]) -> bool {
        self.plant.in_domain(&y[self.layout().plant], p) && y.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lyapunov_residual_is_round_off() {
        let a = vec![0.0, 1.0, -4.0, -2.5];
        let (p, res) = lyapunov(&a, &[1.0, 0.0, 0.0, 1.0], 2).unwrap();
        assert!(res < 1e-14, "{res}");
        assert!((p[1] - p[2]).abs() < 1e-15);
        // P positive definite for a stable A and Q > 0
        assert!(p[0] > 0.0 && p[0] * p[3] - p[1] * p[2] > 0.0);
    }

    #[test]
    fn bad_weights_and_references_are_errors() {
        let r = ReferenceModel {
            n: 2,
            a_m: vec![0.0, 1.0, -4.0, -2.5],
            b_m: vec![0.0, 4.0],
        };
        let w = McsWeights {
            alpha: 1.0,
            beta_w: 1.0,
            sigma: 0.0,
        };
        for (bad, name) in [
            (McsWeights { alpha: -1.0, ..w }, "alpha"),
            (
                McsWeights {
                    beta_w: f64::NAN,
                    ..w
                },
                "beta_w",
            ),
            (McsWeights { sigma: -0.1, ..w }, "sigma"),
        ] {
            let e = McsDesign::new(r.clone(), None, bad)
                .unwrap_err()
                .to_string();
            assert!(e.contains(name), "{e}");
        }
        let unstable = ReferenceModel {
            n: 2,
            a_m: vec![0.0, 1.0, 4.0, -2.5],
            b_m: vec![0.0, 4.0],
        };
        assert!(McsDesign::new(unstable, None, w)
            .unwrap_err()
            .to_string()
            .contains("not stable"));
        let e = McsDesign::new(r.clone(), Some(vec![1.0, 0.0, 0.0, -1.0]), w).unwrap_err();
        assert!(e.to_string().contains("positive definite"));
        let d = McsDesign::new(r, None, w).unwrap();
        assert!(d.with_c_e(vec![1.0]).is_err());
    }
}
