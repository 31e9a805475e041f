//! Continuation options and the engine's errors.

use crate::branch::Label;
use serde::{Deserialize, Serialize};
use skidpad_core::newton::NewtonError;
use skidpad_core::validate::finite_positive;

/// Which way(s) to continue from the start point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Directions {
    /// Both: first increasing the parameter, then decreasing it.
    Both,
    /// Increasing parameter at the start only.
    Forward,
    /// Decreasing parameter at the start only.
    Backward,
}

/// Continuation options, one struct with sane defaults (as BifurcationKit's `ContinuationPar`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContinuationPar {
    /// Initial pseudo-arclength step.
    pub ds: f64,
    /// Smallest step before giving up.
    pub ds_min: f64,
    /// Largest step.
    pub ds_max: f64,
    /// Lower bound of the parameter window.
    pub p_min: f64,
    /// Upper bound of the parameter window.
    pub p_max: f64,
    /// Point budget per direction.
    pub max_points: usize,
    /// Corrector tolerance on `‖F‖` and on the Newton step (relative to `1 + ‖z‖`).
    pub newton_tol: f64,
    /// Corrector iteration limit; a step that needs more is rejected and halved.
    pub newton_max_iter: usize,
    /// Largest angle \[rad\] between successive tangents; a sharper turn halves the step.
    pub max_angle: f64,
    /// Tolerance of special-point location (on the Newton step / bracket width).
    pub locate_tol: f64,
    /// Directions to run.
    pub directions: Directions,
    /// Detect and locate limit points.
    pub detect_lp: bool,
    /// Detect and locate Hopf points.
    pub detect_hopf: bool,
    /// Detect and locate branch points.
    pub detect_bp: bool,
    /// Compute every point's eigenvalues and stability (Hopf detection needs them and turns
    /// them on). Off, points carry no eigenvalues and `stable` is `false`: for extended systems
    /// (fold and Hopf curves) whose own spectrum means nothing and would cost a dense QR
    /// iteration per point.
    #[serde(default = "yes")]
    pub eigenvalues: bool,
}

fn yes() -> bool {
    true
}

impl Default for ContinuationPar {
    fn default() -> Self {
        Self {
            ds: 1e-3,
            ds_min: 1e-9,
            ds_max: 0.05,
            p_min: f64::NEG_INFINITY,
            p_max: f64::INFINITY,
            max_points: 2000,
            newton_tol: 1e-10,
            newton_max_iter: 8,
            max_angle: 0.15,
            locate_tol: 1e-14,
            directions: Directions::Both,
            detect_lp: true,
            detect_hopf: true,
            detect_bp: true,
            eigenvalues: true,
        }
    }
}

/// Errors of the continuation engine: invalid input, or a start point where Newton fails.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContError {
    /// An option is out of range.
    #[error("continuation option `{name}` = {value}: expected {expected}")]
    InvalidOption {
        /// Field name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
    /// Vector lengths do not match the system.
    #[error("{what} has length {got}, expected {expected}")]
    Dimension {
        /// Which input.
        what: &'static str,
        /// Length given.
        got: usize,
        /// Length expected.
        expected: usize,
    },
    /// An input value is NaN or infinite.
    #[error("{what} contains a non-finite value")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// The start point lies outside the parameter window.
    #[error("start parameter {p} lies outside the window [{p_min}, {p_max}]")]
    StartOutsideWindow {
        /// Start parameter.
        p: f64,
        /// Window lower bound.
        p_min: f64,
        /// Window upper bound.
        p_max: f64,
    },
    /// Newton's method failed to find an equilibrium at the start parameter.
    #[error("Newton did not converge at the start point, residual {residual:.3e} after {iterations} iterations")]
    StartNotConverged {
        /// Residual `‖F‖` reached.
        residual: f64,
        /// Iterations spent.
        iterations: usize,
    },
    /// The start point is outside the system's domain.
    #[error("the start point lies outside the model's domain of validity")]
    StartOutsideDomain,
    /// The start point is an equilibrium but the branch has no unique tangent there
    /// (`[F_x F_p]` is rank-deficient, or the first point could not be analysed).
    #[error("no tangent at the start point: [F_x F_p] is rank-deficient there (a singular point), or its eigenvalues could not be computed")]
    StartTangent,
    /// The special point given to a two-parameter continuation has the wrong label.
    #[error("a {wanted} curve starts from a {wanted} point, not from a {got} point")]
    WrongLabel {
        /// The label needed.
        wanted: Label,
        /// The label given.
        got: Label,
    },
    /// The special point carries no null vectors (its kernel could not be computed).
    #[error("the {label} point at {param} carries no null vector to start a curve from")]
    NoKernel {
        /// Its label.
        label: Label,
        /// Its parameter value.
        param: f64,
    },
    /// The first periodic orbit of a cycle branch did not converge.
    #[error("the first periodic orbit did not converge at {param} (first step {ds}): try a smaller first step, a finer mesh, or another start")]
    CycleNotConverged {
        /// Parameter value of the start.
        param: f64,
        /// The first step (0 for a start from an orbit).
        ds: f64,
    },
    /// Branch switching found no second branch at the point: `F_z` has no two-dimensional null
    /// space there, the bifurcation equation has no second real root, or the corrector did not
    /// converge onto it.
    #[error("no second branch found at the {label} point at {param}: the bifurcation equation has no second real root there, or the corrector did not converge onto it")]
    NoSecondBranch {
        /// Its label.
        label: Label,
        /// Its parameter value.
        param: f64,
    },
}

impl From<NewtonError> for ContError {
    fn from(e: NewtonError) -> Self {
        match e {
            NewtonError::Dimension {
                what,
                got,
                expected,
            } => ContError::Dimension {
                what,
                got,
                expected,
            },
            NewtonError::NonFinite => ContError::NonFinite {
                what: "start point or parameters",
            },
            NewtonError::NotConverged {
                residual,
                iterations,
            } => ContError::StartNotConverged {
                residual,
                iterations,
            },
        }
    }
}

/// `v` must be finite and positive: the option error naming `name` otherwise (shared by the
/// equilibrium and the cycle options).
pub(crate) fn positive_option(name: &'static str, v: f64) -> Result<(), ContError> {
    finite_positive(name, v)
        .map(|_| ())
        .map_err(|e| ContError::InvalidOption {
            name,
            value: v,
            expected: e.expected,
        })
}

impl ContinuationPar {
    /// Checks every option, naming the offending one.
    pub fn validate(&self) -> Result<(), ContError> {
        let pos = positive_option;
        pos("ds", self.ds)?;
        pos("ds_min", self.ds_min)?;
        pos("ds_max", self.ds_max)?;
        pos("newton_tol", self.newton_tol)?;
        pos("max_angle", self.max_angle)?;
        pos("locate_tol", self.locate_tol)?;
        if self.ds_min > self.ds_max {
            return Err(ContError::InvalidOption {
                name: "ds_min",
                value: self.ds_min,
                expected: "ds_min <= ds_max",
            });
        }
        if self.p_min.is_nan() || self.p_max.is_nan() || self.p_min >= self.p_max {
            return Err(ContError::InvalidOption {
                name: "p_min",
                value: self.p_min,
                expected: "a non-empty window p_min < p_max",
            });
        }
        if self.max_points == 0 {
            return Err(ContError::InvalidOption {
                name: "max_points",
                value: 0.0,
                expected: "at least 1",
            });
        }
        if self.newton_max_iter == 0 {
            return Err(ContError::InvalidOption {
                name: "newton_max_iter",
                value: 0.0,
                expected: "at least 1",
            });
        }
        Ok(())
    }
}
