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
//! let front = Road::Low.tyres().front;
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
    #[inline]
    pub fn force<S: DualNum<Primitive = f64> + Copy>(&self, alpha: S, mu: S) -> S {
        let ba = alpha * self.b;
        let inner = ba * (1.0 - self.e) + ba.atan() * self.e;
        (inner.atan() * self.c).sin() * mu * self.d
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

/// The tyres of both axles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxleTyres {
    /// Front axle.
    pub front: MagicFormula,
    /// Rear axle.
    pub rear: MagicFormula,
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
    /// Magic Formula coefficients of Table 2 for this road.
    pub const fn tyres(self) -> AxleTyres {
        match self {
            Road::Low => AxleTyres {
                front: MagicFormula::new(11.275, 1.56, 2574.7, -1.999),
                rear: MagicFormula::new(18.631, 1.56, 1749.7, -1.7908),
            },
            Road::High => AxleTyres {
                front: MagicFormula::new(6.7651, 1.3, 6436.8, -1.999),
                rear: MagicFormula::new(9.0051, 1.3, 5430.0, -1.7908),
            },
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
            for mf in [road.tyres().front, road.tyres().rear] {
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
        let mf = Road::Low.tyres().front;
        for i in 0..=400 {
            let a = -1.0 + 0.005 * i as f64;
            let f = mf.force(a, 1.0);
            assert!((f + mf.force(-a, 1.0)).abs() < 1e-9);
            assert!(f.abs() <= mf.d * (1.0 + 1e-12));
        }
    }

    #[test]
    fn dual_value_equals_f64() {
        let mf = Road::High.tyres().rear;
        let a = 0.0731;
        let d = mf.force(Dual64::new(a, 1.0), Dual64::from(0.8));
        assert_eq!(d.re, mf.force(a, 0.8));
        let h = 1e-6;
        let fd = (mf.force(a + h, 0.8) - mf.force(a - h, 0.8)) / (2.0 * h);
        assert!((d.eps - fd).abs() < 1e-5 * fd.abs().max(1.0));
    }

    #[test]
    fn validation_names_field() {
        let mut t = Road::Low.tyres();
        t.rear.d = -1.0;
        let e = t.validate().unwrap_err().to_string();
        assert!(e.contains("rear.D"), "{e}");
        t.rear.d = 1.0;
        t.front.e = f64::NAN;
        assert!(t.validate().unwrap_err().to_string().contains("front.E"));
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
