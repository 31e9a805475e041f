//! Periodic orbits: continuation of limit cycles in one parameter, as AUTO-07p and MATCONT do it.
//!
//! A cycle is discretised by orthogonal collocation on an adaptive mesh (Gauss
//! points, integral phase condition, the period as an unknown) and followed by pseudo-arclength
//! continuation. A branch starts from a Hopf point of an equilibrium branch
//! ([`cycles_from_hopf`]: the critical eigenvector gives the shape, the first Lyapunov
//! coefficient and the crossing speed the parameter of the first small cycle) or from a
//! periodic orbit found otherwise, for example by simulation ([`cycles_from_orbit`]). Every
//! point carries its Floquet multipliers (from the monodromy matrix the condensation yields),
//! and the bifurcations of cycles are detected and located: the fold of cycles (LPC), period
//! doubling (PD) and Neimark–Sacker (NS). A branch stops when the period blows up (an orbit
//! approaching a homoclinic orbit) or the orbit shrinks to an equilibrium, besides the reasons
//! of equilibrium branches.
//!
//! ```
//! use skidpad_cont::{continuation, cycles_from_hopf, ContinuationPar, CycleOptions, Label,
//!                    Problem, Scalar, System};
//!
//! /// The Hopf normal form: a stable circle of radius √p for p > 0, period 2π.
//! struct HopfNormalForm;
//! impl System for HopfNormalForm {
//!     fn n_states(&self) -> usize { 2 }
//!     fn n_params(&self) -> usize { 1 }
//!     fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
//!         let r2 = x[0] * x[0] + x[1] * x[1];
//!         f[0] = p[0] * x[0] - x[1] - x[0] * r2;
//!         f[1] = x[0] + p[0] * x[1] - x[1] * r2;
//!     }
//! }
//! let problem = Problem::new(HopfNormalForm, vec![-0.5], 0);
//! let par = ContinuationPar { p_min: -0.5, p_max: 1.0, ..Default::default() };
//! let eq = continuation(&problem, &[0.0, 0.0], &par).unwrap();
//! let h = eq.special(Label::Hopf).next().unwrap();
//! let opts = CycleOptions { p_max: 1.0, ..Default::default() };
//! let cycles = cycles_from_hopf(&problem, &eq, h, &opts).unwrap();
//! let last = cycles.points.last().unwrap();
//! assert!((last.max[0] - last.param.sqrt()).abs() < 1e-7); // O(h^{m+1}) between mesh points
//! assert!((last.period - 2.0 * std::f64::consts::PI).abs() < 1e-9);
//! assert!(last.stable);
//! ```

pub(crate) mod colloc;

use crate::branch::{Branch, Kernel, Label, Location, SpecialPoint};
use crate::palc::{ContError, Problem};
use colloc::{lagrange, Border, Colloc, Unknowns};
use serde::{Deserialize, Serialize};
use skidpad_core::linalg::eigenvalues;
use skidpad_core::root::{illinois, Root};
use skidpad_core::validate::{finite_positive, short};
use skidpad_core::{Eigenvalue, EvalCounts, Evaluator, System};
use std::time::Instant;

skidpad_core::named_enum! {
    /// Bifurcations of cycles, labelled as MATCONT labels them.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    pub enum CycleLabel: "cycle label" {
        /// Fold (limit point) of cycles: a second multiplier reaches +1, the branch turns.
        #[serde(rename = "LPC")]
        Lpc = "LPC",
        /// Period doubling (flip): a multiplier crosses −1.
        #[serde(rename = "PD")]
        Pd = "PD",
        /// Neimark–Sacker (torus): a complex pair of multipliers crosses the unit circle.
        #[serde(rename = "NS")]
        Ns = "NS",
    }
}

/// A periodic orbit on its collocation mesh: a piecewise polynomial in the scaled time
/// `t ∈ [0, 1]` (physical time `t T`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Orbit {
    /// Number of states `n`.
    pub n: usize,
    /// Collocation degree (AUTO's NCOL).
    pub ncol: usize,
    /// Mesh `0 = τ₀ < … < τ_N = 1` (AUTO's NTST is `N`).
    pub mesh: Vec<f64>,
    /// Node values: `N ncol` nodes of `n` states each, node after node; the node at `t = 1`
    /// is the first one and not stored.
    pub nodes: Vec<f64>,
    /// Period `T`.
    pub period: f64,
    /// Value of the free parameter.
    pub param: f64,
}

impl Orbit {
    /// Number of mesh intervals.
    pub fn ntst(&self) -> usize {
        self.mesh.len().saturating_sub(1)
    }

    /// The state at scaled time `t` (taken modulo 1).
    pub fn state_at(&self, t: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        self.eval(t, &mut out);
        out
    }

    fn eval(&self, t: f64, out: &mut [f64]) {
        let t = t.rem_euclid(1.0);
        let ntst = self.ntst();
        let j = match self
            .mesh
            .binary_search_by(|v| v.partial_cmp(&t).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(j) => j.min(ntst - 1),
            Err(j) => j.saturating_sub(1).min(ntst - 1),
        };
        let h = self.mesh[j + 1] - self.mesh[j];
        let z = ((t - self.mesh[j]) / h).clamp(0.0, 1.0);
        let m = self.ncol.min(7);
        let mut l = [0.0; 8];
        lagrange(m, z, &mut l[..m + 1]);
        let l = &l[..m + 1];
        out.iter_mut().for_each(|v| *v = 0.0);
        for (k, lk) in l.iter().enumerate() {
            let node = (j * m + k) % (ntst * m);
            for a in 0..self.n {
                out[a] += lk * self.nodes[node * self.n + a];
            }
        }
    }

    /// `samples` states equally spaced in time over one period, from `t = 0` (the first state
    /// is repeated at the end, so a plotted orbit closes).
    pub fn sample(&self, samples: usize) -> Vec<Vec<f64>> {
        let k = samples.max(2);
        (0..=k)
            .map(|i| self.state_at(i as f64 / k as f64))
            .collect()
    }

    /// Minimum and maximum of state `a` over the orbit (of the collocation polynomial,
    /// refined by golden-section search around the extreme samples).
    pub fn extrema(&self, a: usize) -> (f64, f64) {
        let (lo, hi) = self.all_extrema();
        (lo[a], hi[a])
    }

    /// Minima and maxima of every state: one pass over `2 NCOL` samples per interval for all
    /// states, then a golden-section refinement of each extreme on the polynomial.
    pub fn all_extrema(&self) -> (Vec<f64>, Vec<f64>) {
        let (ntst, n) = (self.ntst(), self.n);
        let per = 2 * self.ncol;
        let mut x = vec![0.0; n];
        let mut tmin = vec![0.0; n];
        let mut tmax = vec![0.0; n];
        let mut vmin = vec![f64::INFINITY; n];
        let mut vmax = vec![f64::NEG_INFINITY; n];
        // the Lagrange weights of the sample points, the same on every interval
        let m = self.ncol;
        let mut weights = vec![0.0; per * (m + 1)];
        for q in 0..per {
            lagrange(
                m,
                q as f64 / per as f64,
                &mut weights[q * (m + 1)..(q + 1) * (m + 1)],
            );
        }
        for j in 0..ntst {
            let h = self.mesh[j + 1] - self.mesh[j];
            for q in 0..per {
                let t = self.mesh[j] + h * q as f64 / per as f64;
                x.iter_mut().for_each(|v| *v = 0.0);
                for (k, lk) in weights[q * (m + 1)..(q + 1) * (m + 1)].iter().enumerate() {
                    let node = (j * m + k) % (ntst * m);
                    for (xa, na) in x.iter_mut().zip(&self.nodes[node * n..(node + 1) * n]) {
                        *xa += lk * na;
                    }
                }
                for i in 0..n {
                    if x[i] < vmin[i] {
                        (vmin[i], tmin[i]) = (x[i], t);
                    }
                    if x[i] > vmax[i] {
                        (vmax[i], tmax[i]) = (x[i], t);
                    }
                }
            }
        }
        let spacing = |t: f64| {
            let j = self.mesh.partition_point(|m| *m <= t).clamp(1, ntst) - 1;
            (self.mesh[j + 1] - self.mesh[j]) / per as f64
        };
        // 32 golden-section steps shrink the bracket by 0.618^32 ≈ 2e-7 of a sample spacing; at
        // an extremum the value's error is quadratic in that (≈ 1e-16 relative)
        let refine = |t0: f64, i: usize, sign: f64, x: &mut Vec<f64>| {
            let mut value = |t: f64| {
                self.eval(t, x);
                sign * x[i]
            };
            let w = spacing(t0);
            let (mut lo, mut hi) = (t0 - w, t0 + w);
            let g = 0.5 * (5f64.sqrt() - 1.0);
            let (mut c, mut d) = (hi - g * (hi - lo), lo + g * (hi - lo));
            let (mut fc, mut fd) = (value(c), value(d));
            for _ in 0..32 {
                if fc > fd {
                    hi = d;
                    (d, fd) = (c, fc);
                    c = hi - g * (hi - lo);
                    fc = value(c);
                } else {
                    lo = c;
                    (c, fc) = (d, fd);
                    d = lo + g * (hi - lo);
                    fd = value(d);
                }
            }
            sign * fc.max(fd)
        };
        for i in 0..n {
            vmax[i] = refine(tmax[i], i, 1.0, &mut x).max(vmax[i]);
            vmin[i] = refine(tmin[i], i, -1.0, &mut x).min(vmin[i]);
        }
        (vmin, vmax)
    }

    /// `√(∫₀¹ ‖x(t)‖² dt)`: AUTO's L2-NORM of the orbit.
    pub fn l2_norm(&self) -> f64 {
        let (z, w) = colloc::gauss_legendre(self.ncol);
        let mut s = 0.0;
        for j in 0..self.ntst() {
            let h = self.mesh[j + 1] - self.mesh[j];
            for (zi, wi) in z.iter().zip(&w) {
                let x = self.state_at(self.mesh[j] + h * zi);
                s += h * wi * x.iter().map(|v| v * v).sum::<f64>();
            }
        }
        s.sqrt()
    }

    /// The orbit from `states` sampled at the times `times` (ascending, spanning one period
    /// `period` from `times[0]`; the state at `times[0] + period` closes it and may be given
    /// as the last sample), interpolated linearly onto a uniform mesh of `ntst` intervals of
    /// degree `ncol`: a start for [`cycles_from_orbit`], which corrects it.
    pub fn from_samples(
        times: &[f64],
        states: &[Vec<f64>],
        period: f64,
        param: f64,
        ntst: usize,
        ncol: usize,
    ) -> Result<Orbit, ContError> {
        check_mesh_size(ntst, ncol)?;
        finite_positive("period", period).map_err(|e| ContError::InvalidOption {
            name: "period",
            value: period,
            expected: e.expected,
        })?;
        if times.len() < 3 || states.len() != times.len() {
            return Err(ContError::Dimension {
                what: "orbit samples",
                got: states.len(),
                expected: times.len().max(3),
            });
        }
        let n = states[0].len();
        if n == 0 || states.iter().any(|s| s.len() != n) {
            return Err(ContError::Dimension {
                what: "orbit sample state",
                got: states
                    .iter()
                    .map(|s| s.len())
                    .find(|l| *l != n)
                    .unwrap_or(0),
                expected: n.max(1),
            });
        }
        if !times.iter().all(|t| t.is_finite())
            || !states.iter().flatten().all(|v| v.is_finite())
            || !param.is_finite()
        {
            return Err(ContError::NonFinite {
                what: "orbit samples",
            });
        }
        if times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(ContError::InvalidOption {
                name: "times",
                value: times[0],
                expected: "strictly increasing sample times",
            });
        }
        let t0 = times[0];
        if times[times.len() - 1] - t0 < 0.5 * period {
            return Err(ContError::InvalidOption {
                name: "times",
                value: times[times.len() - 1] - t0,
                expected: "samples spanning at least half the period (one period is best)",
            });
        }
        // samples over one period, closed by the first one at t0 + T
        let mut ts: Vec<f64> = Vec::new();
        let mut xs: Vec<&[f64]> = Vec::new();
        for (t, x) in times.iter().zip(states) {
            if *t - t0 < period * (1.0 - 1e-12) {
                ts.push((*t - t0) / period);
                xs.push(x);
            }
        }
        ts.push(1.0);
        xs.push(&states[0]);
        let mesh: Vec<f64> = (0..=ntst).map(|j| j as f64 / ntst as f64).collect();
        let mut nodes = vec![0.0; ntst * ncol * n];
        for node in 0..ntst * ncol {
            let t = node as f64 / (ntst * ncol) as f64;
            let i = ts.partition_point(|v| *v <= t).clamp(1, ts.len() - 1);
            let (ta, tb) = (ts[i - 1], ts[i]);
            let s = if tb > ta { (t - ta) / (tb - ta) } else { 0.0 };
            for a in 0..n {
                nodes[node * n + a] = xs[i - 1][a] + s * (xs[i][a] - xs[i - 1][a]);
            }
        }
        Ok(Orbit {
            n,
            ncol,
            mesh,
            nodes,
            period,
            param,
        })
    }
}

fn check_mesh_size(ntst: usize, ncol: usize) -> Result<(), ContError> {
    if !(2..=1000).contains(&ntst) {
        return Err(ContError::InvalidOption {
            name: "ntst",
            value: ntst as f64,
            expected: "a number of mesh intervals in [2, 1000]",
        });
    }
    if !(2..=7).contains(&ncol) {
        return Err(ContError::InvalidOption {
            name: "ncol",
            value: ncol as f64,
            expected: "a collocation degree in [2, 7]",
        });
    }
    Ok(())
}

/// Options of a cycle continuation, with AUTO-07p's names where they exist.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleOptions {
    /// Mesh intervals (NTST).
    pub ntst: usize,
    /// Collocation points per interval (NCOL).
    pub ncol: usize,
    /// First pseudo-arclength step (DS); from a Hopf point it is the first cycle's amplitude
    /// in the orbit's L2 norm.
    pub ds: f64,
    /// Smallest step before giving up (DSMIN).
    pub ds_min: f64,
    /// Largest step (DSMAX).
    pub ds_max: f64,
    /// Lower bound of the parameter window.
    pub p_min: f64,
    /// Upper bound of the parameter window.
    pub p_max: f64,
    /// Point budget (NMX).
    pub max_points: usize,
    /// The branch stops when the period exceeds this (an orbit approaching a homoclinic one).
    pub period_max: f64,
    /// Newton tolerance on the step (relative to `1 + ‖u‖∞`) (EPSL/EPSU).
    pub newton_tol: f64,
    /// Newton iteration limit (ITNW); a step that needs more is rejected and halved.
    pub newton_max_iter: usize,
    /// Largest angle \[rad\] between successive tangents; a sharper turn halves the step.
    pub max_angle: f64,
    /// Adapt the mesh every this many points (IAD); 0 keeps the mesh.
    pub adapt_every: usize,
    /// Detect and locate folds (LPC), period doublings (PD) and Neimark–Sacker points (NS).
    pub detect: bool,
    /// Location tolerance on the pseudo-arclength of a special point.
    pub locate_tol: f64,
}

impl Default for CycleOptions {
    fn default() -> Self {
        Self {
            ntst: 20,
            ncol: 4,
            ds: 1e-2,
            ds_min: 1e-8,
            ds_max: 0.1,
            p_min: f64::NEG_INFINITY,
            p_max: f64::INFINITY,
            max_points: 300,
            period_max: 1e4,
            newton_tol: 1e-11,
            newton_max_iter: 8,
            max_angle: 0.35,
            adapt_every: 3,
            detect: true,
            locate_tol: 1e-11,
        }
    }
}

impl CycleOptions {
    /// Checks every option, naming the offending one.
    pub fn validate(&self) -> Result<(), ContError> {
        check_mesh_size(self.ntst, self.ncol)?;
        let pos = crate::palc::positive_option;
        pos("ds", self.ds)?;
        pos("ds_min", self.ds_min)?;
        pos("ds_max", self.ds_max)?;
        pos("period_max", self.period_max)?;
        pos("newton_tol", self.newton_tol)?;
        pos("max_angle", self.max_angle)?;
        pos("locate_tol", self.locate_tol)?;
        if self.ds_min > self.ds_max {
            return Err(ContError::InvalidOption {
                name: "ds_min",
                value: self.ds_min,
                expected: "at most ds_max",
            });
        }
        if self.ds > self.ds_max || self.ds < self.ds_min {
            return Err(ContError::InvalidOption {
                name: "ds",
                value: self.ds,
                expected: "a first step between ds_min and ds_max",
            });
        }
        if self.p_min.is_nan() || self.p_max.is_nan() || self.p_min >= self.p_max {
            return Err(ContError::InvalidOption {
                name: "p_min",
                value: self.p_min,
                expected: "below p_max",
            });
        }
        if self.max_points == 0 || self.newton_max_iter == 0 {
            return Err(ContError::InvalidOption {
                name: if self.max_points == 0 {
                    "max_points"
                } else {
                    "newton_max_iter"
                },
                value: 0.0,
                expected: "at least 1",
            });
        }
        Ok(())
    }
}

/// One periodic orbit on a branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CyclePoint {
    /// Value of the free parameter.
    pub param: f64,
    /// Period `T`.
    pub period: f64,
    /// Minimum of each state over the orbit.
    pub min: Vec<f64>,
    /// Maximum of each state over the orbit.
    pub max: Vec<f64>,
    /// `√∫‖x‖²` over the scaled period (AUTO's L2-NORM).
    pub l2_norm: f64,
    /// Floquet multipliers, sorted by decreasing modulus; one of them is the trivial `1`.
    pub multipliers: Vec<Eigenvalue>,
    /// Distance of the multiplier nearest to `1` from `1`: the accuracy of the multipliers.
    pub trivial_error: f64,
    /// Every non-trivial multiplier lies inside the unit circle.
    pub stable: bool,
    /// Whether the multipliers are accurate enough to detect bifurcations
    /// (`trivial_error < 1e-5`); far from it near a homoclinic orbit, where some multipliers
    /// are huge.
    pub multipliers_trusted: bool,
    /// Signed pseudo-arclength from the start.
    pub arclength: f64,
    /// Label when this point is a located special point.
    pub label: Option<CycleLabel>,
    /// Newton iterations of its corrector.
    pub newton_iterations: usize,
}

/// A located bifurcation of cycles, with the orbit at it (to start from).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleSpecial {
    /// LPC, PD or NS.
    pub label: CycleLabel,
    /// Index of the point in [`CycleBranch::points`].
    pub index: usize,
    /// Value of the free parameter.
    pub param: f64,
    /// Period.
    pub period: f64,
    /// Floquet multipliers there.
    pub multipliers: Vec<Eigenvalue>,
    /// The test function's value at the located point.
    pub test_value: f64,
    /// Located or only bracketed.
    pub status: Location,
    /// Corrector solves spent locating it.
    pub iterations: usize,
    /// The orbit.
    pub orbit: Orbit,
}

/// Why a cycle branch stopped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CycleStop {
    /// The free parameter reached a bound of the window (the last orbit lies on it).
    ParameterWindow {
        /// The bound reached.
        bound: f64,
    },
    /// The point budget was used up.
    PointBudget {
        /// The budget.
        max_points: usize,
    },
    /// The period exceeded the limit: the orbit approaches a homoclinic (or heteroclinic)
    /// orbit, or an equilibrium appears on it.
    PeriodBlowUp {
        /// Parameter value at the last orbit.
        param: f64,
        /// Its period.
        period: f64,
    },
    /// The orbit shrank to an equilibrium: the branch returned to a Hopf point.
    Collapsed {
        /// Parameter value where it did.
        param: f64,
    },
    /// The step fell below the minimum after repeated corrector failures.
    StepSizeTooSmall {
        /// Parameter value at the last accepted orbit.
        param: f64,
        /// The step size that failed.
        ds: f64,
    },
    /// An orbit left the system's domain of validity (`System::in_domain`).
    LeftDomain {
        /// Parameter value at the last accepted orbit.
        param: f64,
    },
    /// The collocation system became singular or non-finite.
    SingularJacobian {
        /// Parameter value at the last accepted orbit.
        param: f64,
    },
}

impl CycleStop {
    /// One line naming the free parameter.
    pub fn describe(&self, param: &str) -> String {
        match self {
            CycleStop::ParameterWindow { bound } => {
                format!("parameter window reached at {param} = {}", short(*bound))
            }
            CycleStop::PointBudget { max_points } => {
                format!("point budget reached ({max_points} points)")
            }
            CycleStop::PeriodBlowUp { param: p, period } => format!(
                "period {} above the limit at {param} = {} (the orbit slows down: a homoclinic orbit is near, or the restoring action vanishes)",
                short(*period),
                short(*p)
            ),
            CycleStop::Collapsed { param: p } => format!(
                "the orbit shrank to an equilibrium at {param} = {} (another Hopf point)",
                short(*p)
            ),
            CycleStop::StepSizeTooSmall { param: p, ds } => format!(
                "step size below minimum at {param} = {} (ds = {ds:.3e})",
                short(*p)
            ),
            CycleStop::LeftDomain { param: p } => format!(
                "left the model's domain of validity at {param} = {}",
                short(*p)
            ),
            CycleStop::SingularJacobian { param: p } => format!(
                "singular or non-finite collocation system at {param} = {}",
                short(*p)
            ),
        }
    }
}

/// The Hopf point a branch of cycles started from, with its normal form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HopfOrigin {
    /// Parameter value of the Hopf point.
    pub param: f64,
    /// The equilibrium.
    pub state: Vec<f64>,
    /// Frequency `ω` (the first cycle's period is near `2π/ω`).
    pub omega: f64,
    /// First Lyapunov coefficient `l₁` (`< 0` supercritical: stable cycles on the side where
    /// the equilibrium is unstable; `> 0` subcritical).
    pub l1: Option<f64>,
    /// `d Re λ / dp` of the critical pair at the Hopf point.
    pub transversality: Option<f64>,
    /// Predicted `p − p_H` per squared amplitude: cycles of amplitude `ρ` (of the critical
    /// eigenvector's coordinate, `x − x_H ≈ 2ρ Re(q e^{iωt})` with `‖q‖ = 1`) lie at
    /// `p ≈ p_H + c ρ²`, `c = −ω l₁ / (d Re λ/dp)`.
    pub amplitude_coefficient: Option<f64>,
}

/// Work done by a cycle continuation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct CycleStats {
    /// Orbits on the branch (including located special points).
    pub points: usize,
    /// Newton iterations (corrector and location).
    pub newton_iterations: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Linear solves of the condensed collocation system.
    pub linear_solves: u64,
    /// Function evaluation counters.
    #[serde(flatten)]
    pub evals: EvalCounts,
    /// Wall time in seconds.
    pub wall_time_s: f64,
}

/// A branch of periodic orbits in one free parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleBranch {
    /// Name of the free parameter.
    pub param_name: String,
    /// The problem's whole parameter vector (the free one at the start value).
    pub params: Vec<f64>,
    /// Index of the free parameter.
    pub free: usize,
    /// Names of the states.
    pub state_names: Vec<String>,
    /// Orbits in order of arclength.
    pub points: Vec<CyclePoint>,
    /// The orbit of every point (same order), on its mesh.
    pub orbits: Vec<Orbit>,
    /// Located bifurcations of cycles.
    pub special_points: Vec<CycleSpecial>,
    /// The Hopf point the branch started from, if it did.
    pub hopf: Option<HopfOrigin>,
    /// Why the branch stopped.
    pub stop: CycleStop,
    /// Work done.
    pub stats: CycleStats,
}

impl CycleBranch {
    /// Special points with the given label.
    pub fn special(&self, label: CycleLabel) -> impl Iterator<Item = &CycleSpecial> {
        self.special_points.iter().filter(move |s| s.label == label)
    }
}

/// The state of the continuation between steps.
struct State {
    /// Whether its multipliers are accurate enough for the test functions.
    trusted: bool,
    u: Unknowns,
    tau: Unknowns,
    tests: Tests,
}

#[derive(Debug, Clone, Copy)]
struct Tests {
    lpc: f64,
    pd: f64,
    ns: f64,
}

/// A converged orbit with its tangent and multipliers.
struct Corrected {
    u: Unknowns,
    tau: Unknowns,
    multipliers: Vec<Eigenvalue>,
    iterations: usize,
}

enum Failure {
    NotConverged,
    Singular,
}

struct Engine<'a, M: System> {
    co: Colloc<'a, M>,
    opts: CycleOptions,
    stats: CycleStats,
}

/// Whether multipliers are accurate enough for the test functions (the trivial one within
/// [`TRIVIAL_TOL`] of 1): a product of many blocks loses the small multipliers' accuracy when
/// some of them are huge (near a homoclinic orbit).
fn trusted(mu: &[Eigenvalue]) -> bool {
    mu.get(trivial_index(mu))
        .is_some_and(|m0| (m0.re - 1.0).hypot(m0.im) < TRIVIAL_TOL)
}

/// Largest distance of the trivial multiplier from 1 for which the multipliers are trusted
/// for the detection of PD, NS and LPC (the product of the condensed blocks loses the small
/// multipliers' accuracy when others are huge).
const TRIVIAL_TOL: f64 = 1e-5;

/// Sorted by decreasing modulus.
fn sort_multipliers(mut mu: Vec<Eigenvalue>) -> Vec<Eigenvalue> {
    mu.sort_by(|a, b| {
        b.re.hypot(b.im)
            .partial_cmp(&a.re.hypot(a.im))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    mu
}

/// Index of the multiplier nearest to `1`.
fn trivial_index(mu: &[Eigenvalue]) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (i, m) in mu.iter().enumerate() {
        let d = (m.re - 1.0).hypot(m.im);
        if d < best.0 {
            best = (d, i);
        }
    }
    best.1
}

/// Test functions: `τ_p` (LPC), `∏(μ + 1)` (PD), `∏_{i<j}(μ_i μ_j − 1)` (NS), over the
/// non-trivial multipliers.
fn tests_of(tau_p: f64, mu: &[Eigenvalue]) -> Tests {
    let t = trivial_index(mu);
    let others: Vec<(f64, f64)> = mu
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != t)
        .map(|(_, m)| (m.re, m.im))
        .collect();
    let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let mut pd = (1.0, 0.0);
    for m in &others {
        pd = mul(pd, (m.0 + 1.0, m.1));
    }
    let mut ns = (1.0, 0.0);
    for i in 0..others.len() {
        for j in i + 1..others.len() {
            let p = mul(others[i], others[j]);
            ns = mul(ns, (p.0 - 1.0, p.1));
        }
    }
    Tests {
        lpc: tau_p,
        pd: pd.0,
        ns: ns.0,
    }
}

fn is_stable(mu: &[Eigenvalue]) -> bool {
    let t = trivial_index(mu);
    mu.iter()
        .enumerate()
        .all(|(i, m)| i == t || m.re.hypot(m.im) < 1.0)
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, b| a.max(b.abs()))
}

impl<'a, M: System> Engine<'a, M> {
    fn orbit(&self, u: &Unknowns) -> Orbit {
        Orbit {
            n: self.co.n,
            ncol: self.co.basis.m,
            mesh: self.co.mesh.clone(),
            nodes: u.x.clone(),
            period: u.period,
            param: u.param,
        }
    }

    fn phase_border(&self, reference: &Unknowns) -> Border {
        Border {
            x: self
                .co
                .functional(&self.co.derivative_at_gauss(&reference.x)),
            period: 0.0,
            param: 0.0,
        }
    }

    /// Newton on the collocation equations, the phase condition against `reference` and the
    /// last row `last·u = value`; then the tangent (the null direction of the first `N m n + 1`
    /// rows, normalised, oriented along `orient`) and the multipliers.
    fn correct(
        &mut self,
        mut u: Unknowns,
        reference: &Unknowns,
        last: &Border,
        value: f64,
        orient: Option<&Unknowns>,
    ) -> Result<Corrected, Failure> {
        let phase = self.phase_border(reference);
        let phase0 = phase.apply(reference);
        let mut res = Vec::new();
        let mut iterations = 0;
        let mut converged = false;
        for it in 0..self.opts.newton_max_iter {
            iterations = it + 1;
            if !self.co.residual(&u, &mut res) {
                return Err(Failure::NotConverged);
            }
            let rb = [-(phase.apply(&u) - phase0), -(last.apply(&u) - value)];
            let neg: Vec<f64> = res.iter().map(|v| -v).collect();
            self.stats.linear_solves += 1;
            let Some(s) = self.co.solve(&u, [&phase, last], &[(neg, rb)], false) else {
                return Err(Failure::Singular);
            };
            let d = &s.steps[0];
            u = u.axpy(1.0, d);
            let scale = 1.0 + inf_norm(&u.x).max(u.period.abs()).max(u.param.abs());
            let step = inf_norm(&d.x).max(d.period.abs()).max(d.param.abs());
            if !step.is_finite() {
                return Err(Failure::NotConverged);
            }
            if step <= self.opts.newton_tol * scale {
                converged = true;
                break;
            }
        }
        self.stats.newton_iterations += iterations as u64;
        if !converged || u.period <= 0.0 {
            return Err(Failure::NotConverged);
        }
        // tangent and multipliers at the converged orbit
        let zero = vec![0.0; u.x.len()];
        self.stats.linear_solves += 1;
        let Some(s) = self
            .co
            .solve(&u, [&phase, last], &[(zero, [0.0, 1.0])], true)
        else {
            return Err(Failure::Singular);
        };
        let mut tau = s.steps.into_iter().next().ok_or(Failure::Singular)?;
        let nrm = self.co.inner(&tau, &tau).sqrt();
        if !(nrm.is_finite() && nrm > 0.0) {
            return Err(Failure::Singular);
        }
        let mut sign = 1.0 / nrm;
        if let Some(o) = orient {
            if self.co.inner(&tau, o) < 0.0 {
                sign = -sign;
            }
        }
        tau = Unknowns {
            x: tau.x.iter().map(|v| v * sign).collect(),
            period: tau.period * sign,
            param: tau.param * sign,
        };
        let mono = s.monodromy.ok_or(Failure::Singular)?;
        let mu = eigenvalues(&mono, self.co.n).ok_or(Failure::Singular)?;
        Ok(Corrected {
            u,
            tau,
            multipliers: sort_multipliers(mu),
            iterations,
        })
    }

    /// A pseudo-arclength step of length `ds` from `st`.
    fn step(&mut self, st: &State, ds: f64) -> Result<Corrected, Failure> {
        let pred = st.u.axpy(ds, &st.tau);
        let arc = self.co.inner_border(&st.tau);
        let value = arc.apply(&st.u) + ds;
        self.correct(pred, &st.u, &arc, value, Some(&st.tau))
    }

    /// The orbit at `p = bound` from `st` (the natural-parameter row `p = bound`).
    fn at_bound(&mut self, st: &State, ds: f64, bound: f64) -> Result<Corrected, Failure> {
        let s = if st.tau.param != 0.0 {
            ((bound - st.u.param) / st.tau.param).clamp(0.0, ds)
        } else {
            ds
        };
        let pred = st.u.axpy(s, &st.tau);
        let row = Border {
            x: vec![0.0; st.u.x.len()],
            period: 0.0,
            param: 1.0,
        };
        self.correct(pred, &st.u, &row, bound, Some(&st.tau))
    }

    fn point(&self, c: &Corrected, arclength: f64, label: Option<CycleLabel>) -> CyclePoint {
        let orbit = self.orbit(&c.u);
        let (min, max) = orbit.all_extrema();
        let t = trivial_index(&c.multipliers);
        let m0 = c
            .multipliers
            .get(t)
            .copied()
            .unwrap_or(Eigenvalue { re: 1.0, im: 0.0 });
        CyclePoint {
            param: c.u.param,
            period: c.u.period,
            min,
            max,
            l2_norm: orbit.l2_norm(),
            multipliers: c.multipliers.clone(),
            trivial_error: (m0.re - 1.0).hypot(m0.im),
            stable: is_stable(&c.multipliers),
            multipliers_trusted: (m0.re - 1.0).hypot(m0.im) < TRIVIAL_TOL,
            arclength,
            label,
            newton_iterations: c.iterations,
        }
    }

    /// The spread of the orbit (largest `max − min` over the states).
    fn spread(&self, u: &Unknowns) -> f64 {
        let n = self.co.n;
        (0..n)
            .map(|a| {
                let (lo, hi) =
                    u.x.chunks(n)
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                            (lo.min(x[a]), hi.max(x[a]))
                        });
                hi - lo
            })
            .fold(0.0, f64::max)
    }

    /// The orbit's deviation from its mean at every Gauss point (`N m` vectors of `n`) and the
    /// quadrature weights of those points: what the size of an orbit and the comparison of two
    /// are computed from.
    fn deviation(&self, u: &Unknowns) -> (Vec<f64>, Vec<f64>) {
        let n = self.co.n;
        let mut g = self.co.at_gauss(&u.x);
        let m = self.co.basis.m;
        let mut w = Vec::with_capacity(g.len() / n);
        for j in 0..self.co.ntst() {
            let h = self.co.mesh[j + 1] - self.co.mesh[j];
            for i in 0..m {
                w.push(h * self.co.basis.w[i]);
            }
        }
        let mut mean = vec![0.0; n];
        for (k, wk) in w.iter().enumerate() {
            for i in 0..n {
                mean[i] += wk * g[k * n + i];
            }
        }
        for x in g.chunks_mut(n) {
            for (xi, mi) in x.iter_mut().zip(&mean) {
                *xi -= mi;
            }
        }
        (g, w)
    }

    /// Whether the mean-free parts of the orbits `a` and `b` point opposite ways,
    /// `∫ (x_a − x̄_a)·(x_b − x̄_b) dt < 0`: between them the branch passed through an orbit
    /// of zero amplitude (a Hopf point).
    fn flipped(&self, a: &Unknowns, b: &Unknowns) -> bool {
        let n = self.co.n;
        let ((da, w), (db, _)) = (self.deviation(a), self.deviation(b));
        let dot: f64 = w
            .iter()
            .enumerate()
            .map(|(k, wk)| wk * (0..n).map(|i| da[k * n + i] * db[k * n + i]).sum::<f64>())
            .sum();
        dot < 0.0
    }

    fn in_domain(&mut self, u: &Unknowns) -> bool {
        let n = self.co.n;
        let mut z = vec![0.0; n + 1];
        z[n] = u.param;
        u.x.chunks(n).all(|x| {
            z[..n].copy_from_slice(x);
            self.co.ev.in_domain(&z)
        })
    }

    /// New mesh equidistributing `‖x^{(m+1)}‖^{1/(m+1)}` (AUTO's adaptation); `u` and `tau`
    /// are interpolated onto it.
    fn adapt(&mut self, u: &Unknowns, tau: &Unknowns) -> (Unknowns, Unknowns) {
        let (m, n, ntst) = (self.co.basis.m, self.co.n, self.co.ntst());
        let mesh = self.co.mesh.clone();
        let h: Vec<f64> = (0..ntst).map(|j| mesh[j + 1] - mesh[j]).collect();
        // m-th derivative on each interval: the m-th difference of its nodes / (h/m)^m
        let binom =
            |k: usize| -> f64 { (0..k).fold(1.0, |acc, i| acc * (m - i) as f64 / (i + 1) as f64) };
        let mut dm = vec![0.0; ntst * n];
        for j in 0..ntst {
            for k in 0..=m {
                let c = binom(k) * if (m - k) % 2 == 0 { 1.0 } else { -1.0 };
                let node = (j * m + k) % (ntst * m);
                for a in 0..n {
                    dm[j * n + a] += c * u.x[node * n + a];
                }
            }
            let scale = (m as f64 / h[j]).powi(m as i32);
            for a in 0..n {
                dm[j * n + a] *= scale;
            }
        }
        let mut phi = vec![0.0; ntst];
        for j in 0..ntst {
            let (jp, jm) = ((j + 1) % ntst, (j + ntst - 1) % ntst);
            let mut e = 0.0_f64;
            for a in 0..n {
                let fwd = (dm[jp * n + a] - dm[j * n + a]).abs() / (0.5 * (h[j] + h[jp]));
                let bwd = (dm[j * n + a] - dm[jm * n + a]).abs() / (0.5 * (h[j] + h[jm]));
                e = e.max(0.5 * (fwd + bwd));
            }
            phi[j] = e.powf(1.0 / (m as f64 + 1.0));
        }
        let top = phi.iter().cloned().fold(0.0, f64::max);
        if !(top.is_finite() && top > 0.0) {
            return (u.clone(), tau.clone());
        }
        // a floor keeps the mesh from emptying flat stretches
        phi.iter_mut().for_each(|v| *v += 0.05 * top);
        let total: f64 = phi.iter().zip(&h).map(|(p, h)| p * h).sum();
        let mut new_mesh = vec![0.0; ntst + 1];
        let (mut j, mut acc) = (0usize, 0.0);
        for (i, nm) in new_mesh.iter_mut().enumerate().take(ntst).skip(1) {
            let target = total * i as f64 / ntst as f64;
            while j < ntst - 1 && acc + phi[j] * h[j] < target {
                acc += phi[j] * h[j];
                j += 1;
            }
            *nm = mesh[j] + (target - acc) / phi[j];
        }
        new_mesh[ntst] = 1.0;
        if new_mesh.windows(2).any(|w| w[1] <= w[0]) {
            return (u.clone(), tau.clone());
        }
        let old_u = self.orbit(u);
        let old_t = Orbit {
            nodes: tau.x.clone(),
            ..old_u.clone()
        };
        let resample = |o: &Orbit| {
            let mut x = vec![0.0; ntst * m * n];
            for jj in 0..ntst {
                let hh = new_mesh[jj + 1] - new_mesh[jj];
                for k in 0..m {
                    let t = new_mesh[jj] + hh * k as f64 / m as f64;
                    o.eval(t, &mut x[(jj * m + k) * n..(jj * m + k + 1) * n]);
                }
            }
            x
        };
        let nu = Unknowns {
            x: resample(&old_u),
            ..u.clone()
        };
        let nt = Unknowns {
            x: resample(&old_t),
            ..tau.clone()
        };
        self.co.mesh = new_mesh;
        (nu, nt)
    }

    /// Locates the zero of test `which` between `st` (step 0) and the step `ds` that gave
    /// `new`, by Illinois iteration on the step.
    fn locate(
        &mut self,
        st: &State,
        ds: f64,
        fa: f64,
        fb: f64,
        which: CycleLabel,
    ) -> Option<(Corrected, f64, Root)> {
        let mut last: Option<Corrected> = None;
        let tol = self.opts.locate_tol;
        let root = illinois(
            |s| {
                let c = self.step(st, s).map_err(|_| ())?;
                let t = tests_of(c.tau.param, &c.multipliers);
                let v = match which {
                    CycleLabel::Lpc => t.lpc,
                    CycleLabel::Pd => t.pd,
                    CycleLabel::Ns => t.ns,
                };
                last = Some(c);
                Ok::<f64, ()>(v)
            },
            (0.0, ds),
            (fa, fb),
            |w, _| w < tol,
            40,
        )
        .ok()?;
        let c = last?;
        let t = tests_of(c.tau.param, &c.multipliers);
        let v = match which {
            CycleLabel::Lpc => t.lpc,
            CycleLabel::Pd => t.pd,
            CycleLabel::Ns => t.ns,
        };
        Some((c, v, root))
    }

    /// Detects and locates the bifurcations of cycles between `st` and `c` (the orbit at
    /// pseudo-arclength `ds` from it) and appends them to the branch, in order.
    #[allow(clippy::too_many_arguments)]
    fn detect(
        &mut self,
        st: &State,
        ds: f64,
        c: &Corrected,
        arclength: f64,
        points: &mut Vec<CyclePoint>,
        orbits: &mut Vec<Orbit>,
        special: &mut Vec<CycleSpecial>,
    ) {
        let tests = tests_of(c.tau.param, &c.multipliers);
        if !(self.opts.detect && trusted(&c.multipliers) && st.trusted) {
            return;
        }
        let mut found: Vec<(CycleLabel, f64, f64)> = Vec::new();
        let pairs = [
            (CycleLabel::Lpc, st.tests.lpc, tests.lpc),
            (CycleLabel::Pd, st.tests.pd, tests.pd),
            (CycleLabel::Ns, st.tests.ns, tests.ns),
        ];
        for (label, a, b) in pairs {
            if a * b < 0.0 {
                found.push((label, a, b));
            }
        }
        let mut located = Vec::new();
        for (label, a, b) in found {
            let Some((lc, v, root)) = self.locate(st, ds, a, b, label) else {
                continue;
            };
            if label == CycleLabel::Ns && !has_unit_complex_pair(&lc.multipliers) {
                // a neutral saddle (two real multipliers with product 1), not NS
                continue;
            }
            located.push((root.x(), label, lc, v, root));
        }
        located.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal));
        for (s, label, lc, v, root) in located {
            points.push(self.point(&lc, arclength + s, Some(label)));
            orbits.push(self.orbit(&lc.u));
            special.push(CycleSpecial {
                label,
                index: points.len() - 1,
                param: lc.u.param,
                period: lc.u.period,
                multipliers: lc.multipliers.clone(),
                test_value: v,
                status: if root.is_located() {
                    Location::Located
                } else {
                    Location::Bracketed
                },
                iterations: root.iterations(),
                orbit: self.orbit(&lc.u),
            });
        }
    }

    /// A rejected step: counted and halved; the stop once the step falls below `ds_min`.
    fn reject(&mut self, ds: &mut f64, param: f64) -> Option<CycleStop> {
        self.stats.rejected_steps += 1;
        *ds *= 0.5;
        (*ds < self.opts.ds_min).then_some(CycleStop::StepSizeTooSmall { param, ds: *ds })
    }

    /// The L2 norm of an orbit's deviation from its mean: its size.
    fn amplitude(&self, u: &Unknowns) -> f64 {
        let n = self.co.n;
        let (d, w) = self.deviation(u);
        w.iter()
            .enumerate()
            .map(|(k, wk)| wk * d[k * n..(k + 1) * n].iter().map(|v| v * v).sum::<f64>())
            .sum::<f64>()
            .sqrt()
    }

    /// Follows the branch from the corrected first orbit `first`.
    fn run(
        &mut self,
        first: Corrected,
        ds0: f64,
    ) -> (Vec<CyclePoint>, Vec<Orbit>, Vec<CycleSpecial>, CycleStop) {
        let mut points = vec![self.point(&first, 0.0, None)];
        let mut orbits = vec![self.orbit(&first.u)];
        let mut special = Vec::new();
        let mut st = State {
            trusted: trusted(&first.multipliers),
            tests: tests_of(first.tau.param, &first.multipliers),
            u: first.u,
            tau: first.tau,
        };
        let mut ds = ds0.clamp(self.opts.ds_min, self.opts.ds_max);
        let mut arclength = 0.0;
        let mut peak = self.spread(&st.u);
        let mut since_adapt = 0;
        let mut stalled = 0;
        loop {
            if points.len() >= self.opts.max_points {
                return (
                    points,
                    orbits,
                    special,
                    CycleStop::PointBudget {
                        max_points: self.opts.max_points,
                    },
                );
            }
            let c = match self.step(&st, ds) {
                Ok(c) if self.co.inner(&c.tau, &st.tau) >= self.opts.max_angle.cos() => c,
                Ok(_) | Err(Failure::NotConverged) => {
                    if let Some(stop) = self.reject(&mut ds, st.u.param) {
                        return (points, orbits, special, stop);
                    }
                    continue;
                }
                Err(Failure::Singular) => {
                    self.stats.rejected_steps += 1;
                    ds *= 0.5;
                    if ds < self.opts.ds_min {
                        return (
                            points,
                            orbits,
                            special,
                            CycleStop::SingularJacobian { param: st.u.param },
                        );
                    }
                    continue;
                }
            };
            // the window: the last orbit lies on the bound
            let bound = if c.u.param > self.opts.p_max {
                Some(self.opts.p_max)
            } else if c.u.param < self.opts.p_min {
                Some(self.opts.p_min)
            } else {
                None
            };
            if let Some(b) = bound {
                if let Ok(cb) = self.at_bound(&st, ds, b) {
                    // a bifurcation between the last orbit and the bound is still located
                    let sb = self.co.inner(&cb.u.axpy(-1.0, &st.u), &st.tau);
                    if sb > 0.0 {
                        self.detect(
                            &st,
                            sb,
                            &cb,
                            arclength,
                            &mut points,
                            &mut orbits,
                            &mut special,
                        );
                    }
                    arclength += sb;
                    points.push(self.point(&cb, arclength, None));
                    orbits.push(self.orbit(&cb.u));
                }
                return (
                    points,
                    orbits,
                    special,
                    CycleStop::ParameterWindow { bound: b },
                );
            }
            // through zero amplitude: the orbit's deviation from its mean turns over (the branch
            // passed a Hopf point and runs back along the same orbits, shifted by half a
            // period) — stop at the last orbit before it; no test function is trusted there
            if self.flipped(&st.u, &c.u) {
                // through zero amplitude both orbits are small (within a step of it); a large
                // orbit that turns over is a phase jump of the corrector: a smaller step
                let small = 2.0 * ds;
                if self.amplitude(&st.u) <= small && self.amplitude(&c.u) <= small {
                    return (
                        points,
                        orbits,
                        special,
                        CycleStop::Collapsed { param: st.u.param },
                    );
                }
                if let Some(stop) = self.reject(&mut ds, st.u.param) {
                    return (points, orbits, special, stop);
                }
                continue;
            }
            if self.spread(&c.u) < 1e-4 * peak {
                return (
                    points,
                    orbits,
                    special,
                    CycleStop::Collapsed { param: st.u.param },
                );
            }
            if !self.in_domain(&c.u) {
                // close in on the domain's edge: the last orbit within a few minimum steps of it
                if ds > 16.0 * self.opts.ds_min {
                    self.stats.rejected_steps += 1;
                    ds *= 0.5;
                    continue;
                }
                return (
                    points,
                    orbits,
                    special,
                    CycleStop::LeftDomain { param: st.u.param },
                );
            }
            peak = peak.max(self.spread(&c.u));
            let tests = tests_of(c.tau.param, &c.multipliers);
            self.detect(
                &st,
                ds,
                &c,
                arclength,
                &mut points,
                &mut orbits,
                &mut special,
            );
            arclength += ds;
            points.push(self.point(&c, arclength, None));
            orbits.push(self.orbit(&c.u));
            // the parameter stalls while the period grows: an orbit running into a homoclinic
            // one (each step only lengthens its time near the saddle)
            if (c.u.param - st.u.param).abs() <= 1e-9 * (1.0 + c.u.param.abs())
                && c.u.period > st.u.period
            {
                stalled += 1;
            } else {
                stalled = 0;
            }
            if c.u.period > self.opts.period_max || stalled >= 8 {
                return (
                    points,
                    orbits,
                    special,
                    CycleStop::PeriodBlowUp {
                        param: c.u.param,
                        period: c.u.period,
                    },
                );
            }
            // step control by the Newton count
            if c.iterations <= 3 {
                ds = (ds * 1.5).min(self.opts.ds_max);
            } else if c.iterations >= 6 {
                ds = (ds * 0.6).max(self.opts.ds_min);
            }
            st = State {
                trusted: trusted(&c.multipliers),
                u: c.u,
                tau: c.tau,
                tests,
            };
            since_adapt += 1;
            if self.opts.adapt_every > 0 && since_adapt >= self.opts.adapt_every {
                since_adapt = 0;
                let (u, tau) = self.adapt(&st.u, &st.tau);
                let nrm = self.co.inner(&tau, &tau).sqrt();
                st.u = u;
                st.tau = if nrm.is_finite() && nrm > 0.0 {
                    Unknowns {
                        x: tau.x.iter().map(|v| v / nrm).collect(),
                        period: tau.period / nrm,
                        param: tau.param / nrm,
                    }
                } else {
                    tau
                };
            }
        }
    }
}

fn has_unit_complex_pair(mu: &[Eigenvalue]) -> bool {
    mu.iter()
        .any(|m| m.im.abs() > 1e-8 && (m.re.hypot(m.im) - 1.0).abs() < 1e-4)
}

fn check_problem<M: System>(problem: &Problem<M>) -> Result<(), ContError> {
    let np = problem.system.n_params();
    if problem.params.len() != np {
        return Err(ContError::Dimension {
            what: "parameter vector",
            got: problem.params.len(),
            expected: np,
        });
    }
    if problem.free >= np {
        return Err(ContError::Dimension {
            what: "free parameter index",
            got: problem.free,
            expected: np,
        });
    }
    if !problem.params.iter().all(|v| v.is_finite()) {
        return Err(ContError::NonFinite { what: "parameters" });
    }
    Ok(())
}

fn finish<M: System>(
    problem: &Problem<M>,
    mut engine: Engine<'_, M>,
    first: Corrected,
    hopf: Option<HopfOrigin>,
    start: Instant,
) -> CycleBranch {
    let ds = engine.opts.ds;
    let (points, orbits, special_points, stop) = engine.run(first, ds);
    let mut stats = engine.stats;
    stats.points = points.len();
    stats.evals = engine.co.ev.counts;
    stats.wall_time_s = start.elapsed().as_secs_f64();
    let mut params = problem.params.clone();
    if let Some(p) = points.first() {
        params[problem.free] = p.param;
    }
    CycleBranch {
        param_name: problem.system.param_names()[problem.free].clone(),
        params,
        free: problem.free,
        state_names: problem.system.state_names(),
        points,
        orbits,
        special_points,
        hopf,
        stop,
        stats,
    }
}

/// The branch of cycles born at the Hopf point `h` of the equilibrium branch `branch` of
/// `problem` (whose free parameter is the branch's).
///
/// The first orbit is predicted from the normal form — the critical eigenvector `q` gives the
/// shape `x_H + 2ρ Re(q e^{2πit})`, the period is `2π/ω`, and the first Lyapunov coefficient
/// with the crossing speed `d Re λ/dp` gives its parameter `p_H + c ρ²` — and corrected with the
/// pseudo-arclength condition along that eigenfunction at distance `opts.ds`; the branch is
/// then followed away from the Hopf point.
pub fn cycles_from_hopf<M: System>(
    problem: &Problem<M>,
    branch: &Branch,
    h: &SpecialPoint,
    opts: &CycleOptions,
) -> Result<CycleBranch, ContError> {
    let start = Instant::now();
    opts.validate()?;
    check_problem(problem)?;
    if h.label != Label::Hopf {
        return Err(ContError::WrongLabel {
            wanted: Label::Hopf,
            got: h.label,
        });
    }
    let Some(Kernel::Hopf { v_re, v_im }) = &h.kernel else {
        return Err(ContError::NoKernel {
            label: h.label,
            param: h.param,
        });
    };
    let omega = h
        .frequency
        .filter(|w| w.is_finite() && *w > 0.0)
        .ok_or(ContError::NoKernel {
            label: h.label,
            param: h.param,
        })?;
    let n = problem.system.n_states();
    if v_re.len() != n || v_im.len() != n || h.state.len() != n || branch.free != problem.free {
        return Err(ContError::Dimension {
            what: "Hopf point",
            got: h.state.len(),
            expected: n,
        });
    }
    let mut params = branch.params.clone();
    params[problem.free] = h.param;
    let mut ev = Evaluator::new(&problem.system, &params, problem.free);
    let mut z = h.state.clone();
    z.push(h.param);
    let l1 = h
        .normal_form
        .or_else(|| crate::lyapunov::first_lyapunov(&mut ev, &z, omega));
    let transversality = crate::lyapunov::hopf_transversality(&mut ev, &z, omega, &h.tangent);
    let coefficient = match (l1, transversality) {
        (Some(l), Some(a)) if a != 0.0 => Some(-omega * l / a),
        _ => None,
    };
    let hopf = HopfOrigin {
        param: h.param,
        state: h.state.clone(),
        omega,
        l1,
        transversality,
        amplitude_coefficient: coefficient,
    };
    let (ntst, m) = (opts.ntst, opts.ncol);
    let mesh: Vec<f64> = (0..=ntst).map(|j| j as f64 / ntst as f64).collect();
    let co = Colloc::new(ev, m, mesh);
    let mut engine = Engine {
        co,
        opts: opts.clone(),
        stats: CycleStats::default(),
    };
    let nodes = ntst * m;
    let u0 = Unknowns {
        x: (0..nodes).flat_map(|_| h.state.iter().copied()).collect(),
        period: 2.0 * std::f64::consts::PI / omega,
        param: h.param,
    };
    let mut phi = Unknowns {
        x: vec![0.0; nodes * n],
        period: 0.0,
        param: 0.0,
    };
    for node in 0..nodes {
        let t = node as f64 / nodes as f64;
        let (s, c) = (2.0 * std::f64::consts::PI * t).sin_cos();
        for a in 0..n {
            phi.x[node * n + a] = v_re[a] * c - v_im[a] * s;
        }
    }
    let nrm = engine.co.inner(&phi, &phi).sqrt();
    if !(nrm.is_finite() && nrm > 0.0) {
        return Err(ContError::NoKernel {
            label: h.label,
            param: h.param,
        });
    }
    phi.x.iter_mut().for_each(|v| *v /= nrm);
    // x − x_H = ds φ/‖φ‖ = 2ρ Re(q e^{…}) with ‖Re(q e^{…})‖ = ‖q‖/√2 = 1/√2, so ρ = ds/√2
    let ds = opts.ds;
    let rho = ds / std::f64::consts::SQRT_2;
    let mut pred = u0.axpy(ds, &phi);
    // the prediction is unbounded where d Re λ/dp vanishes (a Hopf curve turning): only a
    // shift of at most the step is used
    if let Some(c) = coefficient.filter(|c| (c * rho * rho).abs() <= ds) {
        pred.param += c * rho * rho;
    }
    let arc = engine.co.inner_border(&phi);
    let value = arc.apply(&u0) + ds;
    // the phase reference is the eigenfunction: ∫ x·φ' = ∫ x_H·φ' = 0 at the start
    let reference = u0.axpy(1.0, &phi);
    let first = engine
        .correct(pred, &reference, &arc, value, Some(&phi))
        .map_err(|_| ContError::CycleNotConverged { param: h.param, ds })?;
    Ok(finish(problem, engine, first, Some(hopf), start))
}

/// The branch of cycles through the periodic orbit `orbit` (for example one sampled from a
/// simulation with [`Orbit::from_samples`]) of `problem` at `p = orbit.param`: the orbit is
/// first corrected at fixed `p`, then followed in the direction of increasing `p`
/// (`forward`) or decreasing `p`.
pub fn cycles_from_orbit<M: System>(
    problem: &Problem<M>,
    orbit: &Orbit,
    forward: bool,
    opts: &CycleOptions,
) -> Result<CycleBranch, ContError> {
    let start = Instant::now();
    opts.validate()?;
    check_problem(problem)?;
    let n = problem.system.n_states();
    if orbit.n != n
        || n == 0
        || orbit.nodes.len() != orbit.ntst() * orbit.ncol * n
        || orbit.mesh.len() < 3
    {
        return Err(ContError::Dimension {
            what: "orbit",
            got: orbit.n,
            expected: n,
        });
    }
    if !orbit.nodes.iter().all(|v| v.is_finite()) || !orbit.period.is_finite() {
        return Err(ContError::NonFinite { what: "orbit" });
    }
    if orbit.mesh.first() != Some(&0.0)
        || orbit.mesh.last() != Some(&1.0)
        || orbit.mesh.windows(2).any(|w| w[1] <= w[0])
        || orbit.period <= 0.0
    {
        return Err(ContError::InvalidOption {
            name: "orbit.mesh",
            value: orbit.period,
            expected: "a mesh increasing from 0 to 1 and a positive period",
        });
    }
    check_mesh_size(orbit.ntst(), orbit.ncol)?;
    let mut params = problem.params.clone();
    params[problem.free] = orbit.param;
    let ev = Evaluator::new(&problem.system, &params, problem.free);
    let co = Colloc::new(ev, orbit.ncol, orbit.mesh.clone());
    let mut engine = Engine {
        co,
        opts: opts.clone(),
        stats: CycleStats::default(),
    };
    let u0 = Unknowns {
        x: orbit.nodes.clone(),
        period: orbit.period,
        param: orbit.param,
    };
    let row = Border {
        x: vec![0.0; u0.x.len()],
        period: 0.0,
        param: 1.0,
    };
    let dir = Unknowns {
        x: vec![0.0; u0.x.len()],
        period: 0.0,
        param: if forward { 1.0 } else { -1.0 },
    };
    let first = engine
        .correct(u0.clone(), &u0, &row, orbit.param, Some(&dir))
        .map_err(|_| ContError::CycleNotConverged {
            param: orbit.param,
            ds: 0.0,
        })?;
    Ok(finish(problem, engine, first, None, start))
}

#[cfg(test)]
mod tests;
