//! # skidpad-core — the bottom layer
//!
//! What every other skidpad crate builds on, and nothing more:
//!
//! - [`System`]: a parametrised vector field `x' = F(x, p)`, written once generic over
//!   [`Scalar`] so that `f64`, dual and hyper-dual numbers all evaluate it; [`Evaluator`] gives
//!   exact Jacobians and second derivatives of it (no finite differences anywhere);
//! - [`fmath`]: `atan`, `sin`, `cos` within 1 ulp of libm, inlined into right-hand sides,
//!   generic over [`Scalar`] with exact derivatives;
//! - [`linalg`]: the small dense LU and the eigenvalues the engines need;
//! - [`newton`]: Newton's method for an equilibrium at fixed parameters;
//! - [`root`]: one bracketing root finder (Illinois), returning located-or-bracketed;
//! - [`validate`]: checks of numbers that name the field and what was expected;
//! - [`named_enum!`]: enums with a name per variant (`as_str`, `ALL`, `FromStr` with a typed
//!   error), the vocabulary of command lines, files and outputs.
//!
//! ```
//! use skidpad_core::{newton::solve_equilibrium, Scalar, System};
//!
//! /// x' = p − x², the fold normal form.
//! struct Fold;
//! impl System for Fold {
//!     fn n_states(&self) -> usize { 1 }
//!     fn n_params(&self) -> usize { 1 }
//!     fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) { f[0] = p[0] - x[0] * x[0]; }
//! }
//! let (x, _iterations) = solve_equilibrium(&Fold, &[4.0], &[1.5], 1e-12, 20).unwrap();
//! assert!((x[0] - 2.0).abs() < 1e-12);
//! assert_eq!(Fold.state_names(), ["x1"]);
//! ```

pub mod fmath;
pub mod interp;
pub mod linalg;
mod named;
pub mod newton;
pub mod riccati;
pub mod root;
pub mod system;
pub mod validate;

pub use linalg::Eigenvalue;
pub use named::ParseNameError;
pub use system::{EvalCounts, Evaluator, Scalar, System};
pub use validate::InvalidValue;
