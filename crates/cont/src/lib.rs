//! # skidpad-cont — numerical continuation of equilibria
//!
//! A model-agnostic engine for branches of equilibria of `x' = F(x, p)` in one free parameter,
//! in the language of MATCONT and AUTO-07p: points with eigenvalues and stability, and special
//! points labelled LP (limit point / fold), H (Hopf) and BP (branch point), each located to
//! round-off, with solver statistics.
//!
//! ```
//! use skidpad_cont::{continuation, ContinuationPar, Problem, Scalar, System, Label};
//!
//! /// The fold normal form x' = p − x².
//! struct Fold;
//! impl System for Fold {
//!     fn n_states(&self) -> usize { 1 }
//!     fn n_params(&self) -> usize { 1 }
//!     fn state_names(&self) -> Vec<String> { vec!["x".into()] }
//!     fn param_names(&self) -> Vec<String> { vec!["p".into()] }
//!     fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) { f[0] = p[0] - x[0] * x[0]; }
//! }
//! let par = ContinuationPar { p_min: -1.0, p_max: 1.0, ..Default::default() };
//! let branch = continuation(&Problem::new(Fold, vec![1.0], 0), &[1.0], &par).unwrap();
//! let lp = branch.special(Label::Lp).next().unwrap();
//! assert!(lp.param.abs() < 1e-12);
//! ```
//!
//! Method: pseudo-arclength predictor–corrector with an adaptive step (Newton iteration count
//! and turning angle), exact Jacobians and second derivatives by forward-mode automatic
//! differentiation (`num-dual`), eigenvalues by faer. Test functions: the parameter component of
//! the tangent (LP), `∏_{i<j}(λᵢ+λⱼ)` (H; neutral saddles are discarded), and the determinant of
//! the augmented Jacobian `[F_z; τᵀ]` (BP). LPs are located by Newton on the minimally augmented
//! fold system ([`fold`]), H and BP by Illinois iteration along the branch. A zero of the BP test
//! is a BP only when the second branch is found there ([`switch`]: the bifurcation equation and a
//! corrector step onto the second branch); where `∂F/∂x` has a double zero eigenvalue it is
//! labelled BT, and an H point that coincides with it is the same point and merged into it.

pub mod bp;
pub mod branch;
pub mod cycle;
pub mod fold;
pub mod foldcurve;
pub mod hopfcurve;
pub mod lyapunov;
pub mod palc;
pub mod switch;

pub use branch::{Branch, Kernel, Label, Location, Point, SpecialPoint, Stats, StopReason};
pub use cycle::{
    cycles_from_hopf, cycles_from_orbit, CycleBranch, CycleLabel, CycleOptions, CyclePoint,
    CycleSpecial, CycleStats, CycleStop, HopfOrigin, Orbit,
};
pub use foldcurve::{
    fold_curve, fold_curve_from, FoldCurve, FoldLabel, FoldPoint, FoldSpecial, FoldStart,
    MooreSpence,
};
pub use hopfcurve::{
    hopf_curve, hopf_curve_from, hopf_curve_within, HopfCurve, HopfPoint, HopfStart, HopfSystem,
};
pub use palc::{
    continuation, continuation_from_point, continuation_with_observer, project_on_curve, ContError,
    ContinuationPar, Directions, Event, Flow, NoObserver, Observer, Palc, Problem, Step,
};
/// The problem interface and the Newton solve, from the bottom layer.
pub use skidpad_core::{
    newton::solve_equilibrium, Eigenvalue, EvalCounts, Evaluator, Scalar, System,
};
pub use switch::{crossing, second_tangent, switch_branch, Crossing};
