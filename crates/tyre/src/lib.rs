//! Pacejka "Magic Formula" lateral tyre force (Eq. (2) of Catino, Santini & di Bernardo, CDC 2003).
//!
//! ```text
//! F(α) = μ·D · sin( C · atan( B (1 − E) α + E · atan(B α) ) )
//! ```
//!
//! The force is written once, generic over the scalar type, so that it can be evaluated with
//! `f64` or with any [`num_dual`] number (exact first and second derivatives by forward-mode
//! automatic differentiation). The friction scale `μ` multiplies the peak `D` only: the shape
//! factors `B`, `C`, `E` are unchanged, so the cornering stiffness `B·C·μ·D` scales with `μ`.
//!
//! The coefficient sets of the paper's Table 2 are built in ([`Road::Low`], [`Road::High`]).
//!
//! ```
//! use skidpad_tyre::Road;
//!
//! let [front, _rear] = Road::Low.formulas();
//! // Slope at the origin: the cornering stiffness B·C·D.
//! let h = 1e-7_f64;
//! let slope = (front.force(h, 1.0) - front.force(-h, 1.0)) / (2.0 * h);
//! assert!((slope - 11.275 * 1.56 * 2574.7).abs() < 1e-3 * slope);
//! assert!(front.force(0.3, 1.0) <= front.d);
//! ```

pub mod mf;
pub mod tir;

pub use mf::{AlphaStar, MfLateral, MfVersion};
pub use tir::{TirError, TirFile};

use num_dual::DualNum;
use serde::{Deserialize, Serialize};
use skidpad_core::fmath;

/// Error raised when a coefficient set is not physically meaningful.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TyreError {
    /// A coefficient is NaN or infinite.
    #[error("tyre field `{field}` = {value} must be a finite number")]
    NotFinite {
        /// Name of the offending field (e.g. `front.B`).
        field: String,
        /// The value given.
        value: f64,
    },
    /// A coefficient that must be positive is zero or negative.
    #[error("tyre field `{field}` = {value} must be positive")]
    NotPositive {
        /// Name of the offending field (e.g. `rear.D`).
        field: String,
        /// The value given.
        value: f64,
    },
}

/// Magic Formula coefficients of one axle (both tyres of the axle lumped together).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MagicFormula {
    /// Stiffness factor `B` [1/rad].
    #[serde(rename = "B")]
    pub b: f64,
    /// Shape factor `C` [-].
    #[serde(rename = "C")]
    pub c: f64,
    /// Peak factor `D` \[N\]: the largest lateral force at `μ = 1`.
    #[serde(rename = "D")]
    pub d: f64,
    /// Curvature factor `E` [-].
    #[serde(rename = "E")]
    pub e: f64,
}

impl MagicFormula {
    /// A coefficient set; use [`MagicFormula::validate`] before trusting user input.
    pub const fn new(b: f64, c: f64, d: f64, e: f64) -> Self {
        Self { b, c, d, e }
    }

    /// Lateral force at slip angle `alpha` \[rad\] with friction scale `mu` (multiplies `D`).
    #[inline(always)]
    pub fn force<S: DualNum<Primitive = f64> + Copy>(&self, alpha: S, mu: S) -> S {
        let ba = alpha * self.b;
        let inner = ba * (1.0 - self.e) + fmath::atan(ba) * self.e;
        fmath::sin_c_atan(inner, self.c) * mu * self.d
    }

    /// Cornering stiffness `B·C·D` [N/rad]: the slope of the force at `α = 0` for `μ = 1`.
    pub fn cornering_stiffness(&self) -> f64 {
        self.b * self.c * self.d
    }

    /// Checks that `B`, `C`, `D` are finite and positive and `E` is finite; `prefix` names the
    /// axle in the error (for example `"front"`).
    pub fn validate(&self, prefix: &str) -> Result<(), TyreError> {
        for (name, v, positive) in [
            ("B", self.b, true),
            ("C", self.c, true),
            ("D", self.d, true),
            ("E", self.e, false),
        ] {
            let field = if prefix.is_empty() {
                name.to_string()
            } else {
                format!("{prefix}.{name}")
            };
            if !v.is_finite() {
                return Err(TyreError::NotFinite { field, value: v });
            }
            if positive && v <= 0.0 {
                return Err(TyreError::NotPositive { field, value: v });
            }
        }
        Ok(())
    }
}

skidpad_core::named_enum! {
    /// How a friction scale `μ` acts on a `.tir` axle (the paper's `B, C, D, E` axles always
    /// scale the whole force: `μ` multiplies `D`, `B`, `C`, `E` kept).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
    #[serde(rename_all = "lowercase")]
    pub enum MuScaling: "mu scaling" {
        /// `μ` multiplies the whole force (the peak and the cornering stiffness), as `μ` on `D`
        /// does for the paper's tyres.
        #[default]
        Force = "force",
        /// `μ` multiplies `LMUY` (the peak friction only; the cornering stiffness `Kyα` is kept),
        /// as a friction scaling factor of MF-Tyre does.
        Peak = "peak",
    }
}

/// Two tyres of one axle from a `.tir` model, each at half the axle's load.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TirAxle {
    /// The tyre.
    pub model: MfLateral,
    /// How `μ` acts.
    pub scaling: MuScaling,
}

/// The lateral force law of one axle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
// The `.tir` variant is ~300 bytes beside 32: kept inline so that a `Car` stays `Copy` (it is
// copied into each model and sweep run, never in a hot loop).
#[allow(clippy::large_enum_variant)]
pub enum AxleTyre {
    /// The paper's lumped axle, Eq. (2): `F = μD sin(C atan(B(1 − E)α + E atan(Bα)))`, no
    /// load dependence.
    Formula(MagicFormula),
    /// Two `.tir` tyres (MF 5.2/6.1/6.2), each at half the axle load, in the model's convention
    /// (positive slip angle, positive force: an ISO-W file's `Fy` is negated).
    Tir(TirAxle),
}

impl AxleTyre {
    /// The same axle with its peak force multiplied by `peak` and its cornering stiffness by
    /// `stiffness` (the explorer's tyre sliders). The paper's formula: `D → peak·D` and
    /// `B → stiffness·B/peak`, so that `BCD` scales by `stiffness`; a `.tir` axle: its `LMUY`
    /// and `LKY` factors.
    pub fn scaled(self, peak: f64, stiffness: f64) -> AxleTyre {
        match self {
            AxleTyre::Formula(mf) => AxleTyre::Formula(MagicFormula {
                d: mf.d * peak,
                b: mf.b * stiffness / peak,
                ..mf
            }),
            AxleTyre::Tir(t) => AxleTyre::Tir(TirAxle {
                model: t.model.scaled(peak, stiffness),
                ..t
            }),
        }
    }

    /// Lateral axle force at slip angle `alpha` \[rad\], friction scale `mu` and static axle
    /// load `axle_load` \[N\] (unused by [`AxleTyre::Formula`]).
    #[inline(always)]
    pub fn force<S: DualNum<Primitive = f64> + Copy>(&self, alpha: S, mu: S, axle_load: f64) -> S {
        match self {
            AxleTyre::Formula(mf) => mf.force(alpha, mu),
            AxleTyre::Tir(t) => {
                let sign = if t.model.iso_w() { -2.0 } else { 2.0 };
                let fz = 0.5 * axle_load;
                match t.scaling {
                    MuScaling::Force => t.model.force(alpha, fz, S::one()) * mu * sign,
                    MuScaling::Peak => t.model.force(alpha, fz, mu) * sign,
                }
            }
        }
    }

    /// Cornering stiffness `∂F/∂α` at `α = 0`, `μ = 1` \[N/rad\] (for a `.tir` axle the exact
    /// derivative by a dual number; with offsets it differs from `Kyα`, the slope at `αy = 0`).
    pub fn cornering_stiffness(&self, axle_load: f64) -> f64 {
        match self {
            AxleTyre::Formula(mf) => mf.cornering_stiffness(),
            AxleTyre::Tir(_) => {
                let f = self.force(
                    num_dual::Dual64::new(0.0, 1.0),
                    num_dual::Dual64::from(1.0),
                    axle_load,
                );
                f.eps
            }
        }
    }

    /// The slope of the linearised axle, `∂F/∂α` at `α = 0` with friction scale `mu`: the
    /// cornering stiffness times `μ`, except for a `.tir` axle with [`MuScaling::Peak`], whose
    /// stiffness `μ` does not change.
    pub fn linear_slope<S: DualNum<Primitive = f64> + Copy>(&self, mu: S, axle_load: f64) -> S {
        let c0 = self.cornering_stiffness(axle_load);
        match self {
            AxleTyre::Tir(TirAxle {
                scaling: MuScaling::Peak,
                ..
            }) => S::from(c0),
            _ => mu * c0,
        }
    }

    /// The largest lateral force at `μ = 1` \[N\]: `D`, or twice `|Dy| + |SVy|` of a `.tir` tyre
    /// at half the axle load.
    pub fn peak_force(&self, axle_load: f64) -> f64 {
        match self {
            AxleTyre::Formula(mf) => mf.d,
            AxleTyre::Tir(t) => 2.0 * t.model.peak(0.5 * axle_load),
        }
    }

    /// The coefficients when this is the paper's formula.
    pub fn formula(&self) -> Option<&MagicFormula> {
        match self {
            AxleTyre::Formula(mf) => Some(mf),
            AxleTyre::Tir(_) => None,
        }
    }

    /// Checks the coefficients (a `.tir` model was checked when it was read).
    pub fn validate(&self, prefix: &str) -> Result<(), TyreError> {
        match self {
            AxleTyre::Formula(mf) => mf.validate(prefix),
            AxleTyre::Tir(_) => Ok(()),
        }
    }
}

/// The tyres of both axles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxleTyres {
    /// Front axle.
    pub front: AxleTyre,
    /// Rear axle.
    pub rear: AxleTyre,
}

impl AxleTyres {
    /// Validates both axles, naming `front.X` / `rear.X` in errors.
    pub fn validate(&self) -> Result<(), TyreError> {
        self.front.validate("front")?;
        self.rear.validate("rear")
    }
}

skidpad_core::named_enum! {
    /// The two road surfaces of the paper's Table 2 (named `lfr`, `hfr`; `low`, `high` are
    /// accepted too).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    pub enum Road: "road" {
        /// Low-friction road (LFR).
        Low = "lfr" | "low",
        /// High-friction road (HFR).
        High = "hfr" | "high",
    }
}

impl Road {
    /// Magic Formula coefficients of Table 2 for this road, `[front, rear]`.
    pub const fn formulas(self) -> [MagicFormula; 2] {
        match self {
            Road::Low => [
                MagicFormula::new(11.275, 1.56, 2574.7, -1.999),
                MagicFormula::new(18.631, 1.56, 1749.7, -1.7908),
            ],
            Road::High => [
                MagicFormula::new(6.7651, 1.3, 6436.8, -1.999),
                MagicFormula::new(9.0051, 1.3, 5430.0, -1.7908),
            ],
        }
    }

    /// The axles of Table 2 for this road.
    pub const fn tyres(self) -> AxleTyres {
        let [front, rear] = self.formulas();
        AxleTyres {
            front: AxleTyre::Formula(front),
            rear: AxleTyre::Formula(rear),
        }
    }

    /// Human-readable name.
    pub const fn long_name(self) -> &'static str {
        match self {
            Road::Low => "low-friction road",
            Road::High => "high-friction road",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    #[test]
    fn derivative_matches_cornering_stiffness() {
        for road in Road::ALL {
            for mf in road.formulas() {
                let f = mf.force(Dual64::new(0.0, 1.0), Dual64::from(1.0));
                assert!((f.eps - mf.cornering_stiffness()).abs() < 1e-9 * mf.cornering_stiffness());
                // μ scales the stiffness
                let f = mf.force(Dual64::new(0.0, 1.0), Dual64::from(0.5));
                assert!((f.eps - 0.5 * mf.cornering_stiffness()).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn force_is_odd_and_bounded_by_peak() {
        let mf = Road::Low.formulas()[0];
        for i in 0..=400 {
            let a = -1.0 + 0.005 * i as f64;
            let f = mf.force(a, 1.0);
            assert!((f + mf.force(-a, 1.0)).abs() < 1e-9);
            assert!(f.abs() <= mf.d * (1.0 + 1e-12));
        }
    }

    #[test]
    fn dual_value_equals_f64() {
        let mf = Road::High.formulas()[1];
        let a = 0.0731;
        let d = mf.force(Dual64::new(a, 1.0), Dual64::from(0.8));
        assert_eq!(d.re, mf.force(a, 0.8));
        let h = 1e-6;
        let fd = (mf.force(a + h, 0.8) - mf.force(a - h, 0.8)) / (2.0 * h);
        assert!((d.eps - fd).abs() < 1e-5 * fd.abs().max(1.0));
    }

    #[test]
    fn validation_names_field() {
        let mut f = Road::Low.formulas();
        let axles = |f: [MagicFormula; 2]| AxleTyres {
            front: AxleTyre::Formula(f[0]),
            rear: AxleTyre::Formula(f[1]),
        };
        f[1].d = -1.0;
        let e = axles(f).validate().unwrap_err().to_string();
        assert!(e.contains("rear.D"), "{e}");
        f[1].d = 1.0;
        f[0].e = f64::NAN;
        assert!(axles(f)
            .validate()
            .unwrap_err()
            .to_string()
            .contains("front.E"));
    }
}

#[cfg(test)]
mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The Magic Formula is odd in α and bounded by μD, for any physical coefficient set.
        #[test]
        fn odd_and_bounded(b in 0.1f64..50.0, c in 0.1f64..3.0, d in 1.0f64..1e4, e in -5.0f64..1.0,
                           alpha in -3.0f64..3.0, mu in 0.01f64..2.0) {
            let mf = MagicFormula::new(b, c, d, e);
            let f = mf.force(alpha, mu);
            prop_assert!((f + mf.force(-alpha, mu)).abs() <= 1e-9 * d);
            prop_assert!(f.abs() <= mu * d * (1.0 + 1e-12));
        }
    }
}
