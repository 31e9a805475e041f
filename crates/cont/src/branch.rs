//! What a continuation returns: a branch of points with stability, its special points, the
//! reasons it stopped and the work it took.

use serde::{Deserialize, Serialize};
use skidpad_core::{Eigenvalue, EvalCounts};
use std::fmt;

skidpad_core::named_enum! {
    /// Special-point labels, as MATCONT and AUTO-07p name them.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    pub enum Label: "special-point label" {
        /// Limit point (saddle-node, fold): `∂F/∂x` has a simple zero eigenvalue, the branch turns.
        #[serde(rename = "LP")]
        Lp = "LP",
        /// Hopf point: a pair of eigenvalues `±iω`, `ω > 0`, crosses the imaginary axis.
        #[serde(rename = "H")]
        Hopf = "H",
        /// Branch point: two branches of equilibria cross (`F_z` has rank `n − 1`); labelled so
        /// only when the second branch was found ([`SpecialPoint::second_tangent`]).
        #[serde(rename = "BP")]
        Bp = "BP",
        /// Double zero eigenvalue (Bogdanov–Takens type): `∂F/∂x` has a zero eigenvalue of
        /// algebraic multiplicity two, and is not zero. Generic only in two parameters (where an
        /// LP curve and an H curve meet); on a one-parameter branch it appears when a structure
        /// forces it — for a car, both axles reaching their peak force at the same steady turn.
        /// Found where the branch-point test changes sign; a second branch may cross there too.
        #[serde(rename = "BT")]
        Bt = "BT",
    }
}

/// How well a special point was located.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Location {
    /// Located to the tolerance: an LP by Newton on the minimally augmented fold system, H and
    /// BP by the zero of their test function along the branch.
    Located,
    /// Only bracketed: the defining system did not converge (an LP is then the zero of the
    /// tangent's parameter component, without normal form) or the iteration budget ran out.
    Bracketed,
}

/// What a special point carries so that it can be continued in two parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Kernel {
    /// At an LP: `F_x q = 0`, `F_xᵀ p = 0`, `‖q‖ = 1`, `pᵀ q = 1`, `q` with its largest
    /// component positive.
    Fold {
        /// Right null vector `q`.
        q: Vec<f64>,
        /// Left null vector `p`.
        p: Vec<f64>,
    },
    /// At an H point: `F_x v = iω v` for `v = v_re + i v_im`, `‖v_re‖² + ‖v_im‖² = 1`.
    Hopf {
        /// Real part of the critical eigenvector.
        v_re: Vec<f64>,
        /// Imaginary part.
        v_im: Vec<f64>,
    },
}

/// One equilibrium on a branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Value of the free parameter.
    pub param: f64,
    /// State `x`.
    pub state: Vec<f64>,
    /// Eigenvalues of `∂F/∂x`, sorted by decreasing real part.
    pub eigenvalues: Vec<Eigenvalue>,
    /// All eigenvalues have negative real part. `false` at a located special point (LP, BP,
    /// H, BT), where an eigenvalue lies on the imaginary axis by definition and the sign of its
    /// computed real part is round-off.
    pub stable: bool,
    /// Signed pseudo-arclength from the start point (negative on the backward half).
    pub arclength: f64,
    /// Label when this point is a located special point.
    pub label: Option<Label>,
}

/// A located special point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpecialPoint {
    /// LP, H or BP.
    pub label: Label,
    /// Value of the free parameter.
    pub param: f64,
    /// State `x`.
    pub state: Vec<f64>,
    /// Eigenvalues of `∂F/∂x` at the point.
    pub eigenvalues: Vec<Eigenvalue>,
    /// Index of the point in [`Branch::points`].
    pub index: usize,
    /// Normal-form coefficient: for an LP MATCONT's `a = ½ pᵀ B(q, q)` (`‖q‖ = 1`, `pᵀq = 1`;
    /// `a ≠ 0` means a non-degenerate fold); for an H point the first Lyapunov coefficient `l₁`
    /// (`< 0` supercritical, `> 0` subcritical); `None` for BP.
    pub normal_form: Option<f64>,
    /// Hopf frequency `ω` for H points.
    pub frequency: Option<f64>,
    /// Residual `‖F‖` of the located point, and of the defining test function.
    pub residual: f64,
    /// Newton (or secant) iterations spent locating the point.
    pub iterations: usize,
    /// Located or only bracketed.
    pub status: Location,
    /// Unit tangent `(ẋ, ṗ)` of the branch at the point.
    pub tangent: Vec<f64>,
    /// Null vectors (LP) or critical eigenvector (H); `None` for BP or when not computable.
    pub kernel: Option<Kernel>,
    /// At a BP (always) or a BT (when a branch crosses there): the unit tangent of the second
    /// branch, from the bifurcation equation and confirmed by a corrector step onto it; start
    /// [`crate::switch_branch`] from the point to follow it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_tangent: Option<Vec<f64>>,
}

/// Why one direction of a continuation stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StopReason {
    /// The free parameter reached a bound of the window (the last point lies on it).
    ParameterWindow {
        /// The bound reached.
        bound: f64,
    },
    /// The per-direction point budget was used up.
    PointBudget {
        /// The budget.
        max_points: usize,
    },
    /// The step size fell below the minimum after repeated corrector failures.
    StepSizeTooSmall {
        /// Parameter value at the last accepted point.
        param: f64,
        /// The step size that failed.
        ds: f64,
    },
    /// The branch left the system's domain of validity (see `System::in_domain`).
    LeftDomain {
        /// Parameter value at the last accepted point.
        param: f64,
    },
    /// The Jacobian became singular or non-finite so that no tangent could be computed.
    SingularJacobian {
        /// Parameter value at the last accepted point.
        param: f64,
    },
    /// The branch closed on itself (returned to the start point).
    ClosedLoop,
    /// The observer asked to stop (see `Flow::Stop`).
    Observer {
        /// Parameter value at the last accepted point.
        param: f64,
    },
    /// The other parameter of a two-parameter curve (carried as a state) left its window; the
    /// curve ends at its last point inside.
    CarriedWindow {
        /// The carried parameter's name.
        name: String,
        /// The bound of its window it crossed.
        bound: f64,
        /// The free parameter's value at the curve's last point inside the window.
        param: f64,
    },
}

impl StopReason {
    /// One line naming the free parameter, e.g. `step size below minimum at delta = 0.0158`.
    pub fn describe(&self, param: &str) -> String {
        use skidpad_core::validate::short;
        match self {
            StopReason::ParameterWindow { bound } => {
                format!("parameter window reached at {param} = {}", short(*bound))
            }
            StopReason::PointBudget { max_points } => {
                format!("point budget reached ({max_points} points)")
            }
            StopReason::StepSizeTooSmall { param: p, ds } => {
                format!(
                    "step size below minimum at {param} = {} (ds = {ds:.3e})",
                    short(*p)
                )
            }
            StopReason::LeftDomain { param: p } => {
                format!(
                    "left the model's domain of validity at {param} = {}",
                    short(*p)
                )
            }
            StopReason::SingularJacobian { param: p } => {
                format!("singular or non-finite Jacobian at {param} = {}", short(*p))
            }
            StopReason::ClosedLoop => "branch closed on itself".to_string(),
            StopReason::Observer { param: p } => {
                format!("stopped by the observer at {param} = {}", short(*p))
            }
            StopReason::CarriedWindow {
                name,
                bound,
                param: p,
            } => format!(
                "{name} left its window at {name} = {} after {param} = {}",
                short(*bound),
                short(*p)
            ),
        }
    }

    /// Whether the direction ended as asked (window reached or branch closed) rather than early.
    pub fn is_normal(&self) -> bool {
        matches!(
            self,
            StopReason::ParameterWindow { .. }
                | StopReason::ClosedLoop
                | StopReason::CarriedWindow { .. }
        )
    }
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe("p"))
    }
}

/// Solver statistics of one continuation run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Points on the branch (including located special points).
    pub points: usize,
    /// Newton iterations: corrector, start point and special-point location.
    pub newton_iterations: u64,
    /// Rejected continuation steps.
    pub rejected_steps: u64,
    /// Function evaluation counters.
    #[serde(flatten)]
    pub evals: EvalCounts,
    /// Wall time of the engine in seconds.
    pub wall_time_s: f64,
}

/// A branch of equilibria in one free parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Branch {
    /// Name of the free parameter.
    pub param_name: String,
    /// The problem's whole parameter vector, the free one at its start value.
    pub params: Vec<f64>,
    /// Index of the free parameter in `params`.
    pub free: usize,
    /// Names of the states.
    pub state_names: Vec<String>,
    /// Points in order of arclength (backward half first, reversed).
    pub points: Vec<Point>,
    /// Located special points, in order along the branch.
    pub special_points: Vec<SpecialPoint>,
    /// Stop reason of the forward direction (increasing parameter at the start), if run.
    pub stop_forward: Option<StopReason>,
    /// Stop reason of the backward direction, if run.
    pub stop_backward: Option<StopReason>,
    /// Work done.
    pub stats: Stats,
}

impl Point {
    /// Eigenvalues with positive real part: 0 for a stable point, the dimension of the unstable
    /// manifold otherwise (1 for a saddle of a planar system).
    pub fn unstable_dim(&self) -> usize {
        self.eigenvalues.iter().filter(|e| e.re > 0.0).count()
    }
}

impl Branch {
    /// The regular points just before and just after the special point `sp` along the branch
    /// (skipping other special points at its index): where the stability on either side of it
    /// is read. `None` at an end of the branch.
    pub fn sides(&self, sp: &SpecialPoint) -> (Option<&Point>, Option<&Point>) {
        let i = sp.index.min(self.points.len());
        let before = self.points[..i].iter().rev().find(|p| p.label.is_none());
        let after = self
            .points
            .get(i + 1..)
            .and_then(|r| r.iter().find(|p| p.label.is_none()));
        (before, after)
    }

    /// The parameter vector at the special point `sp` of this branch, checked for a two-parameter
    /// continuation in the branch's free parameter and `pb`.
    pub fn params_at(&self, sp: &SpecialPoint, pb: usize) -> Result<Vec<f64>, crate::ContError> {
        let mut params = self.params.clone();
        if self.free >= params.len() || pb >= params.len() || pb == self.free {
            return Err(crate::ContError::Dimension {
                what: "second parameter index",
                got: pb,
                expected: params.len(),
            });
        }
        params[self.free] = sp.param;
        Ok(params)
    }

    /// Both stop reasons in one line.
    pub fn stop_summary(&self) -> String {
        let mut parts = Vec::new();
        if let Some(r) = &self.stop_forward {
            parts.push(format!("forward: {}", r.describe(&self.param_name)));
        }
        if let Some(r) = &self.stop_backward {
            parts.push(format!("backward: {}", r.describe(&self.param_name)));
        }
        parts.join("; ")
    }

    /// Special points with the given label.
    pub fn special(&self, label: Label) -> impl Iterator<Item = &SpecialPoint> {
        self.special_points.iter().filter(move |s| s.label == label)
    }
}
