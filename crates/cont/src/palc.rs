//! Pseudo-arclength continuation (PALC) of equilibria, written as a state machine
//! ([`Palc::init`], [`Palc::next_point`]) driven by [`continuation`], with an [`Observer`] hook.

use crate::branch::{Branch, Kernel, Label, Location, Point, SpecialPoint, Stats, StopReason};
use crate::fold::locate_fold;
use serde::{Deserialize, Serialize};
use skidpad_core::linalg::{dot, eigenvalues, norm, null_vector, state_block, Eigenvalue, Lu};
use skidpad_core::newton::{newton_on, NewtonError};
use skidpad_core::{Evaluator, System};
use std::time::Instant;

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

impl ContinuationPar {
    /// Checks every option, naming the offending one.
    pub fn validate(&self) -> Result<(), ContError> {
        let pos = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ContError::InvalidOption {
                    name,
                    value: v,
                    expected: "a finite positive number",
                })
            }
        };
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

/// A continuation problem: a system, its full parameter vector and the index of the free one.
#[derive(Debug, Clone)]
pub struct Problem<M> {
    /// The vector field.
    pub system: M,
    /// All parameter values; the free one holds the start value.
    pub params: Vec<f64>,
    /// Index of the free parameter.
    pub free: usize,
}

impl<M: System> Problem<M> {
    /// A problem with parameter `free` free, starting at `params[free]`.
    pub fn new(system: M, params: Vec<f64>, free: usize) -> Self {
        Self {
            system,
            params,
            free,
        }
    }
}

/// Events reported to an [`Observer`].
#[derive(Debug)]
pub enum Event<'e> {
    /// A point was accepted.
    Point(&'e Point),
    /// A step was rejected; the new step size is given.
    Rejected {
        /// New step size.
        ds: f64,
    },
    /// A special point was located.
    Special(&'e SpecialPoint),
    /// A direction stopped.
    Stopped(&'e StopReason),
}

/// Receives progress events (for logging or progress bars).
pub trait Observer {
    /// Called for each event.
    fn observe(&mut self, event: Event<'_>);
}

/// An observer that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct NoObserver;
impl Observer for NoObserver {
    fn observe(&mut self, _event: Event<'_>) {}
}

/// Result of one [`Palc::next_point`] call.
#[derive(Debug)]
pub enum Step {
    /// New points (special points located in the step first, then the new regular point).
    Accepted,
    /// The step was rejected and will be retried with a smaller step.
    Rejected,
    /// The direction is finished.
    Stopped(StopReason),
}

/// Test-function values at a point, for sign-change detection.
#[derive(Debug, Clone, Copy)]
struct Tests {
    lp: f64,
    hopf: Option<f64>,
    bp: f64,
}

/// A zero of a test function located along the branch.
struct OnBranch {
    /// `(x, p)` there.
    z: Vec<f64>,
    /// The unit tangent there.
    tangent: Vec<f64>,
    /// The analysed point.
    point: Point,
    /// Test-function evaluations spent.
    iterations: usize,
    /// Located to tolerance (not only bracketed).
    located: bool,
}

/// The PALC state machine for one direction.
#[derive(Debug)]
pub struct Palc<'a, M: System> {
    ev: Evaluator<'a, M>,
    par: ContinuationPar,
    n: usize,
    z: Vec<f64>,
    tau: Vec<f64>,
    ds: f64,
    tests: Tests,
    start: Vec<f64>,
    tau_start: Vec<f64>,
    arclength: f64,
    sign: f64,
    /// Points produced in this direction, in order (the start point first).
    pub points: Vec<Point>,
    /// Special points located in this direction (indices refer to `points`).
    pub special: Vec<SpecialPoint>,
    newton_iterations: u64,
    rejected: u64,
    /// Jacobian at the current point `z` (for the chord corrector).
    jz: Vec<f64>,
    big: Vec<f64>,
    lu: Lu,
    // scratch
    f: Vec<f64>,
    jac: Vec<f64>,
}

/// Eigenvalue-based Hopf test function `∏_{i<j} (λᵢ + λⱼ)`, real for real matrices; `None`
/// for `n < 2`. It vanishes at Hopf points and at neutral saddles (told apart on location).
fn hopf_test(ev: &[Eigenvalue]) -> Option<f64> {
    if ev.len() < 2 {
        return None;
    }
    let (mut re, mut im) = (1.0_f64, 0.0_f64);
    for i in 0..ev.len() {
        for j in i + 1..ev.len() {
            let (a, b) = (ev[i].re + ev[j].re, ev[i].im + ev[j].im);
            let nr = re * a - im * b;
            im = re * b + im * a;
            re = nr;
        }
    }
    Some(re)
}

fn stable(ev: &[Eigenvalue]) -> bool {
    ev.iter().all(|e| e.re < 0.0)
}

impl<'a, M: System> Palc<'a, M> {
    /// Sets up one direction from a converged start point `z0 = (x0, p0)` with unit tangent
    /// `tau0` (its sign chooses the direction).
    pub fn init(
        ev: Evaluator<'a, M>,
        par: &ContinuationPar,
        z0: &[f64],
        tau0: &[f64],
    ) -> Option<Self> {
        let n = ev.n();
        let mut s = Self {
            ev,
            par: par.clone(),
            n,
            z: z0.to_vec(),
            tau: tau0.to_vec(),
            ds: par.ds.min(par.ds_max),
            tests: Tests {
                lp: 0.0,
                hopf: None,
                bp: 0.0,
            },
            start: z0.to_vec(),
            tau_start: tau0.to_vec(),
            arclength: 0.0,
            sign: 1.0,
            points: Vec::new(),
            special: Vec::new(),
            newton_iterations: 0,
            rejected: 0,
            jz: vec![0.0; n * (n + 1)],
            big: vec![0.0; (n + 1) * (n + 1)],
            lu: Lu::new(vec![1.0], 1),
            f: vec![0.0; n],
            jac: vec![0.0; n * (n + 1)],
        };
        let z = s.z.clone();
        s.ev.f_jac(&z, &mut s.f, &mut s.jac);
        s.jz.copy_from_slice(&s.jac);
        let (_, bp) = s.tangent(tau0)?;
        let (pt, tests) = s.analyse(&z, tau0, bp)?;
        s.tests = tests;
        s.points.push(pt);
        Some(s)
    }

    /// Sets the sign applied to arclengths (−1 for the backward half of a two-sided run).
    pub fn set_arclength_sign(&mut self, sign: f64) {
        self.sign = sign;
        if let Some(p) = self.points.first_mut() {
            p.arclength = 0.0;
        }
    }

    /// Eigenvalues, stability and test functions at `z` (with `self.jac` evaluated there).
    ///
    /// `bp` is `det [F_z; τᵀ]`, the branch-point test, as returned by [`Palc::tangent`].
    fn analyse(&self, z: &[f64], tau: &[f64], bp: f64) -> Option<(Point, Tests)> {
        let n = self.n;
        let a = state_block(&self.jac, n);
        let eig = eigenvalues(&a, n)?;
        let tests = Tests {
            lp: tau[n],
            hopf: hopf_test(&eig),
            bp,
        };
        let pt = Point {
            param: z[n],
            state: z[..n].to_vec(),
            stable: stable(&eig),
            eigenvalues: eig,
            arclength: self.sign * self.arclength,
            label: None,
        };
        Some((pt, tests))
    }

    /// PALC corrector: Newton on `F(y) = 0`, `tau·(y − anchor) = s` from `guess`. On success
    /// `self.f`, `self.jac` hold the values at the solution. Returns the iteration count.
    fn correct(
        &mut self,
        guess: &[f64],
        anchor: &[f64],
        tau: &[f64],
        s: f64,
        tol: f64,
        max_iter: usize,
    ) -> Option<(Vec<f64>, usize)> {
        let r = newton_on_hyperplane(
            &mut self.ev,
            guess,
            anchor,
            tau,
            s,
            tol,
            max_iter,
            &mut self.f,
            &mut self.jac,
        );
        if let Some((_, it)) = &r {
            self.newton_iterations += *it as u64;
        }
        r
    }

    /// Chord corrector: like [`Palc::correct`] but with the matrix `[F_z(z); τᵀ]` of the
    /// current point factorised once, so each iteration costs one plain `f64` residual. On
    /// success the full Jacobian is evaluated at the solution (for tangent and eigenvalues).
    fn correct_chord(
        &mut self,
        guess: &[f64],
        anchor: &[f64],
        tau: &[f64],
        s: f64,
        tol: f64,
        max_iter: usize,
    ) -> Option<(Vec<f64>, usize)> {
        let n = self.n;
        let m = n + 1;
        self.big[..n * m].copy_from_slice(&self.jz);
        self.big[n * m..].copy_from_slice(tau);
        self.lu.refactor(&self.big, m);
        let mut y = guess.to_vec();
        let mut last_step = f64::INFINITY;
        let mut f = std::mem::take(&mut self.f);
        let mut rhs = vec![0.0; m];
        for it in 0..=max_iter {
            self.ev.f(&y, &mut f);
            let res = norm(&f);
            if !res.is_finite() {
                return None;
            }
            if res <= tol && last_step <= tol * (1.0 + norm(&y)) {
                self.ev.f_jac(&y, &mut f, &mut self.jac);
                self.f = f;
                return Some((y, it));
            }
            // Divergence or slow contraction: leave it to full Newton.
            if it == max_iter || (it > 1 && last_step > 1e-1 * s.abs().max(1e-12)) {
                break;
            }
            rhs[..n].copy_from_slice(&f);
            rhs[n] = tau
                .iter()
                .zip(&y)
                .zip(anchor)
                .map(|((t, a), b)| t * (a - b))
                .sum::<f64>()
                - s;
            if !self.lu.solve_in_place(&mut rhs) {
                break;
            }
            for (yi, di) in y.iter_mut().zip(&rhs) {
                *yi -= di;
            }
            last_step = norm(&rhs);
            self.newton_iterations += 1;
        }
        self.f = f;
        None
    }

    /// Unit tangent at the current Jacobian, oriented along `prev`, and the branch-point test
    /// `det [F_z; τᵀ]` of the new tangent τ.
    ///
    /// With `t` solving `[F_z; prevᵀ] t = e_{n+1}` and `τ = t/‖t‖`: only the component of the
    /// last row along the null direction of `F_z` enters the determinant, so
    /// `det [F_z; τᵀ] = det [F_z; prevᵀ] · ‖t‖` — one factorisation gives both.
    fn tangent(&mut self, prev: &[f64]) -> Option<(Vec<f64>, f64)> {
        let n = self.n;
        let m = n + 1;
        self.big[..n * m].copy_from_slice(&self.jac);
        self.big[n * m..].copy_from_slice(prev);
        self.lu.refactor(&self.big, m);
        let mut t = vec![0.0; m];
        t[n] = 1.0;
        if !self.lu.solve_in_place(&mut t) {
            return None;
        }
        let nt = norm(&t);
        let det = self.lu.det() * nt;
        t.iter_mut().for_each(|v| *v /= nt);
        Some((t, det))
    }

    /// Point on the secant family `tau_a·(y − z_a) = s`, with its tangent and test values.
    fn point_at(
        &mut self,
        za: &[f64],
        taua: &[f64],
        s: f64,
    ) -> Option<(Vec<f64>, Vec<f64>, Point, Tests)> {
        let guess: Vec<f64> = za.iter().zip(taua).map(|(z, t)| z + s * t).collect();
        let tol = self.par.locate_tol.max(1e-15);
        let (y, _) = self.correct(&guess, za, taua, s, tol.max(1e-13), 20)?;
        // At a branch point itself the tangent is not unique: keep the secant direction.
        let (t, bp) = self.tangent(taua).unwrap_or_else(|| (taua.to_vec(), 0.0));
        let (pt, tests) = self.analyse(&y, &t, bp)?;
        Some((y, t, pt, tests))
    }

    /// Illinois (modified regula falsi, [`skidpad_core::root`]) on the arclength `s ∈ [0, s1]`
    /// for the test function picked by `pick`. Returns the located point, the iterations, and
    /// whether the test function's zero was located to `locate_tol` (else only bracketed).
    fn locate_on_branch(
        &mut self,
        za: &[f64],
        taua: &[f64],
        s1: f64,
        phi_a: f64,
        phi_b: f64,
        pick: fn(&Tests) -> f64,
    ) -> Option<OnBranch> {
        let mut best: Option<(Vec<f64>, Vec<f64>, Point)> = None;
        let tol = self.par.locate_tol * (1.0 + s1.abs());
        let root = skidpad_core::root::illinois(
            |sc| {
                let (y, t, pt, tests) = self.point_at(za, taua, sc).ok_or(())?;
                self.newton_iterations += 1;
                best = Some((y, t, pt));
                Ok::<f64, ()>(pick(&tests))
            },
            (0.0, s1),
            (phi_a, phi_b),
            |width, _| width <= tol,
            100,
        )
        .ok()?;
        let (z, tangent, point) = best?;
        Some(OnBranch {
            z,
            tangent,
            point,
            iterations: root.iterations(),
            located: root.is_located(),
        })
    }

    /// Advances one step. New points are appended to [`Palc::points`].
    pub fn next_point(&mut self, obs: &mut dyn Observer) -> Step {
        let n = self.n;
        if self.points.len() >= self.par.max_points {
            return Step::Stopped(StopReason::PointBudget {
                max_points: self.par.max_points,
            });
        }
        let z = self.z.clone();
        let tau = self.tau.clone();
        let pred: Vec<f64> = z.iter().zip(&tau).map(|(a, b)| a + self.ds * b).collect();
        let (tol, maxit) = (self.par.newton_tol, self.par.newton_max_iter);
        // Chord Newton first (the factorised Jacobian of the current point, only f64 residuals),
        // full Newton when it does not converge quickly.
        let corrected = self
            .correct_chord(&pred, &z, &tau, self.ds, tol, 2 * maxit)
            .or_else(|| self.correct(&pred, &z, &tau, self.ds, tol, maxit));
        let reject = |s: &mut Self, obs: &mut dyn Observer| {
            s.ds *= 0.5;
            s.rejected += 1;
            obs.observe(Event::Rejected { ds: s.ds });
            if s.ds < s.par.ds_min {
                Step::Stopped(StopReason::StepSizeTooSmall {
                    param: z[n],
                    ds: s.ds,
                })
            } else {
                Step::Rejected
            }
        };
        let Some((mut y, iters)) = corrected else {
            return reject(self, obs);
        };
        let Some((mut t, mut bp)) = self.tangent(&tau) else {
            return Step::Stopped(StopReason::SingularJacobian { param: z[n] });
        };
        let cosang = dot(&t, &tau).clamp(-1.0, 1.0);
        let angle = cosang.acos();
        if angle > self.par.max_angle && self.ds > 2.0 * self.par.ds_min {
            return reject(self, obs);
        }
        if !self.ev.in_domain(&y) {
            return Step::Stopped(StopReason::LeftDomain { param: z[n] });
        }
        let mut s_new = self.ds;
        // Parameter window: land exactly on the bound.
        let mut hit_bound = None;
        let p_new = y[n];
        if p_new > self.par.p_max || p_new < self.par.p_min {
            let bound = if p_new > self.par.p_max {
                self.par.p_max
            } else {
                self.par.p_min
            };
            hit_bound = Some(bound);
            // Natural-parameter solve at p = bound: the hyperplane e_pᵀ (y − z) = bound − p.
            let mut ep = vec![0.0; n + 1];
            ep[n] = 1.0;
            let frac = (bound - z[n]) / (p_new - z[n]);
            let guess: Vec<f64> = z.iter().zip(&y).map(|(a, b)| a + frac * (b - a)).collect();
            match self.correct(&guess, &z, &ep, bound - z[n], tol, 20) {
                Some((yb, _)) => {
                    y = yb;
                    y[n] = bound;
                    match self.tangent(&tau) {
                        Some((tb, bpb)) => {
                            t = tb;
                            bp = bpb;
                        }
                        None => return Step::Stopped(StopReason::SingularJacobian { param: z[n] }),
                    }
                    let diff: Vec<f64> = y.iter().zip(&z).map(|(a, b)| a - b).collect();
                    s_new = dot(&tau, &diff);
                }
                None => {
                    return Step::Stopped(StopReason::ParameterWindow { bound });
                }
            }
        }
        let Some((mut pt, tests)) = self.analyse(&y, &t, bp) else {
            return Step::Stopped(StopReason::SingularJacobian { param: z[n] });
        };
        self.jz.copy_from_slice(&self.jac);
        let arclength_prev = self.arclength;
        self.arclength += norm(&y.iter().zip(&z).map(|(a, b)| a - b).collect::<Vec<_>>());
        pt.arclength = self.sign * self.arclength;

        // Detection of sign changes between the previous point and this one.
        let prev_tests = self.tests;
        let mut found: Vec<(f64, SpecialPoint, Point)> = Vec::new();
        if self.par.detect_lp && prev_tests.lp * tests.lp < 0.0 {
            if let Some(sp) = self.locate_lp(&z, &tau, &y, s_new, prev_tests.lp, tests.lp) {
                found.push(sp);
            }
        }
        if self.par.detect_hopf {
            if let (Some(ha), Some(hb)) = (prev_tests.hopf, tests.hopf) {
                if ha * hb < 0.0 {
                    if let Some(sp) = self.locate_hopf(&z, &tau, s_new, ha, hb) {
                        found.push(sp);
                    }
                }
            }
        }
        if self.par.detect_bp && prev_tests.bp * tests.bp < 0.0 {
            if let Some(sp) =
                self.locate_generic(&z, &tau, s_new, prev_tests.bp, tests.bp, Label::Bp)
            {
                found.push(sp);
            }
        }
        found.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, mut sp, mut spt) in found {
            let dz: Vec<f64> = spt
                .state
                .iter()
                .chain(std::iter::once(&spt.param))
                .zip(&z)
                .map(|(a, b)| a - b)
                .collect();
            spt.arclength = self.sign * (arclength_prev + norm(&dz));
            sp.index = self.points.len();
            self.points.push(spt);
            obs.observe(Event::Special(&sp));
            self.special.push(sp);
        }
        obs.observe(Event::Point(&pt));
        self.points.push(pt);
        self.tests = tests;
        self.z = y;
        self.tau = t;
        // Step-size adaptation on Newton iterations and the turning angle.
        if let Some(bound) = hit_bound {
            return Step::Stopped(StopReason::ParameterWindow { bound });
        }
        let grow = if iters <= 3 && angle < 0.5 * self.par.max_angle {
            1.5
        } else if iters >= 7 {
            0.6
        } else {
            1.0
        };
        self.ds = (self.ds * grow).min(self.par.ds_max);
        // Closed branch: the last chord passes (close to) the start point, in the start
        // direction, after a real excursion.
        if self.points.len() > 3 && self.arclength > 4.0 * self.ds {
            let chord: Vec<f64> = self.z.iter().zip(&z).map(|(a, b)| a - b).collect();
            let to_start: Vec<f64> = self.start.iter().zip(&z).map(|(a, b)| a - b).collect();
            let len2 = dot(&chord, &chord);
            let s = if len2 > 0.0 {
                (dot(&to_start, &chord) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dist: f64 = to_start
                .iter()
                .zip(&chord)
                .map(|(a, c)| (a - s * c).powi(2))
                .sum::<f64>()
                .sqrt();
            if dist < 1e-3 * len2.sqrt() + 1e-9 && dot(&self.tau, &self.tau_start) > 0.95 {
                return Step::Stopped(StopReason::ClosedLoop);
            }
        }
        Step::Accepted
    }

    fn locate_lp(
        &mut self,
        z: &[f64],
        tau: &[f64],
        y: &[f64],
        s1: f64,
        phi_a: f64,
        phi_b: f64,
    ) -> Option<(f64, SpecialPoint, Point)> {
        let n = self.n;
        // Start Newton from the end with the smaller tangent parameter component; its tangent's
        // state part approximates the null vector.
        let (z0, v0) = if phi_a.abs() <= phi_b.abs() {
            (z.to_vec(), tau[..n].to_vec())
        } else {
            (y.to_vec(), self.tau_guess_at(y, tau)?[..n].to_vec())
        };
        let mut its = self.newton_iterations;
        let lf = locate_fold(&mut self.ev, &z0, &v0, self.par.locate_tol, 30, &mut its);
        self.newton_iterations = its;
        let lf = match lf {
            // Accept only a fold that lies between the two bracketing points.
            Some(lf) if between(z, tau, s1, &lf.z) => lf,
            // The fold system did not converge: the zero of the tangent's parameter component
            // is reported, as only bracketed and without a normal form.
            _ => {
                let b = self.locate_on_branch(z, tau, s1, phi_a, phi_b, |t| t.lp)?;
                let mut sp =
                    self.special_from(Label::Lp, &b.z, b.point, b.iterations, b.tangent, false);
                sp.1.normal_form = None;
                return Some(sp);
            }
        };
        self.ev.f_jac(&lf.z, &mut self.f, &mut self.jac);
        let (t, bp) = self.tangent(tau)?;
        let (pt, _) = self.analyse(&lf.z, &t, bp)?;
        let mut out = self.special_from(Label::Lp, &lf.z, pt, lf.iterations, t, true);
        out.1.normal_form = Some(lf.normal_form);
        out.1.residual = lf.residual;
        Some(out)
    }

    fn tau_guess_at(&mut self, y: &[f64], tau: &[f64]) -> Option<Vec<f64>> {
        self.ev.f_jac(y, &mut self.f, &mut self.jac);
        self.tangent(tau).map(|(t, _)| t)
    }

    fn locate_hopf(
        &mut self,
        z: &[f64],
        tau: &[f64],
        s1: f64,
        phi_a: f64,
        phi_b: f64,
    ) -> Option<(f64, SpecialPoint, Point)> {
        let OnBranch {
            z: yz,
            tangent: t,
            point: pt,
            iterations: it,
            located,
        } = self.locate_on_branch(z, tau, s1, phi_a, phi_b, |t| t.hopf.unwrap_or(0.0))?;
        // Tell a Hopf point from a neutral saddle: the pair whose sum vanishes must be complex.
        let ev = &pt.eigenvalues;
        let mut best = (f64::INFINITY, 0.0);
        for i in 0..ev.len() {
            for j in i + 1..ev.len() {
                let s = ((ev[i].re + ev[j].re).powi(2) + (ev[i].im + ev[j].im).powi(2)).sqrt();
                if s < best.0 {
                    best = (s, ev[i].im.abs().min(ev[j].im.abs()));
                }
            }
        }
        let scale = ev.iter().map(|e| e.re.hypot(e.im)).fold(1e-300, f64::max);
        if best.1 <= 1e-8 * scale {
            return None; // neutral saddle: real pair λ, −λ
        }
        let mut sp = self.special_from(Label::Hopf, &yz, pt, it, t, located);
        sp.1.frequency = Some(best.1);
        sp.1.kernel = hopf_kernel(&state_block(&self.jac, self.n), self.n, best.1);
        // First Lyapunov coefficient (negative: supercritical).
        sp.1.normal_form = crate::lyapunov::first_lyapunov(&mut self.ev, &yz, best.1);
        Some(sp)
    }

    fn locate_generic(
        &mut self,
        z: &[f64],
        tau: &[f64],
        s1: f64,
        phi_a: f64,
        phi_b: f64,
        label: Label,
    ) -> Option<(f64, SpecialPoint, Point)> {
        let b = self.locate_on_branch(z, tau, s1, phi_a, phi_b, |t| t.bp)?;
        Some(self.special_from(label, &b.z, b.point, b.iterations, b.tangent, b.located))
    }

    fn special_from(
        &mut self,
        label: Label,
        yz: &[f64],
        mut pt: Point,
        iterations: usize,
        tangent: Vec<f64>,
        located: bool,
    ) -> (f64, SpecialPoint, Point) {
        let n = self.n;
        // `self.jac` holds the Jacobian at `yz` (the last point corrected or located).
        let kernel = (label == Label::Lp)
            .then(|| fold_kernel(&state_block(&self.jac, n), n))
            .flatten();
        let mut f = vec![0.0; n];
        self.ev.f(yz, &mut f);
        pt.label = Some(label);
        let key = dot(
            &self.tau,
            &yz.iter()
                .zip(&self.z)
                .map(|(a, b)| a - b)
                .collect::<Vec<_>>(),
        );
        let sp = SpecialPoint {
            label,
            param: yz[n],
            state: yz[..n].to_vec(),
            eigenvalues: pt.eigenvalues.clone(),
            index: 0,
            normal_form: None,
            frequency: None,
            residual: norm(&f),
            iterations,
            status: if located {
                Location::Located
            } else {
                Location::Bracketed
            },
            tangent,
            kernel,
        };
        (key, sp, pt)
    }

    /// Newton iterations and rejected steps so far.
    pub fn counters(&self) -> (u64, u64) {
        (self.newton_iterations, self.rejected)
    }

    /// The evaluator (for its counters).
    pub fn evaluator(&self) -> &Evaluator<'a, M> {
        &self.ev
    }
}

/// Null vectors of the state Jacobian `a` at an LP: `q` unit with its largest component
/// positive, `p` scaled so that `pᵀ q = 1`.
fn fold_kernel(a: &[f64], n: usize) -> Option<Kernel> {
    let mut q = null_vector(a, n)?;
    let big = q
        .iter()
        .copied()
        .fold(0.0_f64, |m, v| if v.abs() > m.abs() { v } else { m });
    if big < 0.0 {
        q.iter_mut().for_each(|v| *v = -*v);
    }
    let mut p = null_vector(&skidpad_core::linalg::transpose(a, n), n)?;
    let pq = dot(&p, &q);
    if pq == 0.0 || !pq.is_finite() {
        return None;
    }
    p.iter_mut().for_each(|v| *v /= pq);
    Some(Kernel::Fold { q, p })
}

/// The critical eigenvector `v = v_re + i v_im`, `a v = iω v`, at an H point: a null vector of
/// the real `2n × 2n` matrix `[[a, ωI], [−ωI, a]]`.
fn hopf_kernel(a: &[f64], n: usize, omega: f64) -> Option<Kernel> {
    let m = 2 * n;
    let mut big = vec![0.0; m * m];
    for i in 0..n {
        for j in 0..n {
            big[i * m + j] = a[i * n + j];
            big[(n + i) * m + n + j] = a[i * n + j];
        }
        big[i * m + n + i] = omega;
        big[(n + i) * m + i] = -omega;
    }
    let u = null_vector(&big, m)?;
    Some(Kernel::Hopf {
        v_re: u[..n].to_vec(),
        v_im: u[n..].to_vec(),
    })
}

/// Whether `c` lies on the step from `z` (tangent `tau`, step `s1`): its arclength projection
/// within the step (with a margin) and its distance from `z` of the order of the step.
fn between(z: &[f64], tau: &[f64], s1: f64, c: &[f64]) -> bool {
    let d: Vec<f64> = c.iter().zip(z).map(|(a, b)| a - b).collect();
    let s = dot(tau, &d) / s1;
    (-0.25..=1.25).contains(&s) && norm(&d) <= 2.0 * s1.abs()
}

/// Newton's method on `F(z) = 0`, `normal · (z − anchor) = s` from `guess` (the
/// pseudo-arclength corrector; it works through turning points in `p`). On success `f` and
/// `jac` hold `F` and `∂F/∂z` at the solution; returns it with the number of Newton updates.
/// A matrix that is exactly singular (a branch point hit on the nose) is accepted only at a
/// point that already satisfies the equations.
#[allow(clippy::too_many_arguments)]
fn newton_on_hyperplane<M: System>(
    ev: &mut Evaluator<'_, M>,
    guess: &[f64],
    anchor: &[f64],
    normal: &[f64],
    s: f64,
    tol: f64,
    max_iter: usize,
    f: &mut [f64],
    jac: &mut [f64],
) -> Option<(Vec<f64>, usize)> {
    let n = ev.n();
    let m = n + 1;
    let mut y = guess.to_vec();
    let mut last_step = f64::INFINITY;
    for it in 0..=max_iter {
        ev.f_jac(&y, f, jac);
        let res = norm(f);
        if !res.is_finite() {
            return None;
        }
        let scale = 1.0 + norm(&y);
        if res <= tol && last_step <= tol * scale {
            return Some((y, it));
        }
        if it == max_iter {
            return None;
        }
        let mut big = vec![0.0; m * m];
        big[..n * m].copy_from_slice(jac);
        big[n * m..].copy_from_slice(normal);
        let mut rhs = f.to_vec();
        let diff: Vec<f64> = y.iter().zip(anchor).map(|(a, b)| a - b).collect();
        rhs.push(dot(normal, &diff) - s);
        let Some(delta) = Lu::new(big, m).solve(&rhs) else {
            return (res <= tol && rhs[n].abs() <= tol * scale).then_some((y, it));
        };
        for (yi, di) in y.iter_mut().zip(&delta) {
            *yi -= di;
        }
        last_step = norm(&delta);
    }
    None
}

/// Projects `guess = (x, p)` onto the solution curve of `F(x, p) = 0` along the hyperplane
/// `normal · (z − guess) = 0` by Newton (the pseudo-arclength corrector), so that it works through
/// turning points in `p`. Returns `None` when Newton does not converge.
pub fn project_on_curve<M: System>(
    ev: &mut Evaluator<'_, M>,
    guess: &[f64],
    normal: &[f64],
    tol: f64,
    max_iter: usize,
) -> Option<Vec<f64>> {
    let n = ev.n();
    let (mut f, mut jac) = (vec![0.0; n], vec![0.0; n * (n + 1)]);
    newton_on_hyperplane(
        ev, guess, guess, normal, 0.0, tol, max_iter, &mut f, &mut jac,
    )
    .map(|(z, _)| z)
}

/// Continues the equilibria of `problem` from the state guess `x0` at `params[free]`, in both
/// directions (or as `par.directions` says), detecting and locating LP, H and BP points.
pub fn continuation<M: System>(
    problem: &Problem<M>,
    x0: &[f64],
    par: &ContinuationPar,
) -> Result<Branch, ContError> {
    continuation_with_observer(problem, x0, par, &mut NoObserver)
}

/// [`continuation`] with an observer receiving every event.
pub fn continuation_with_observer<M: System>(
    problem: &Problem<M>,
    x0: &[f64],
    par: &ContinuationPar,
    obs: &mut dyn Observer,
) -> Result<Branch, ContError> {
    let t0 = Instant::now();
    par.validate()?;
    let sys = &problem.system;
    let n = sys.n_states();
    if problem.free >= sys.n_params() {
        return Err(ContError::Dimension {
            what: "free parameter index",
            got: problem.free,
            expected: sys.n_params(),
        });
    }
    let p0 = problem
        .params
        .get(problem.free)
        .copied()
        .unwrap_or(f64::NAN);
    if !(p0 >= par.p_min && p0 <= par.p_max) {
        return Err(ContError::StartOutsideWindow {
            p: p0,
            p_min: par.p_min,
            p_max: par.p_max,
        });
    }
    let mut ev = Evaluator::new(sys, &problem.params, problem.free);
    if x0.len() != n {
        return Err(ContError::Dimension {
            what: "start state",
            got: x0.len(),
            expected: n,
        });
    }
    let mut z0 = x0.to_vec();
    z0.push(p0);
    let (z0, start_iters) = newton_on(&mut ev, &z0, 1e-12, 50)?;
    if !ev.in_domain(&z0) {
        return Err(ContError::StartOutsideDomain);
    }
    // Initial tangent: bordered by e_p (so the parameter increases), else by the state axes.
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * (n + 1)];
    ev.f_jac(&z0, &mut f, &mut jac);
    let m = n + 1;
    let mut tau0 = None;
    for border in (0..m).rev() {
        let mut big = vec![0.0; m * m];
        big[..n * m].copy_from_slice(&jac);
        big[n * m + border] = 1.0;
        let mut rhs = vec![0.0; m];
        rhs[n] = 1.0;
        if let Some(t) = Lu::new(big, m).solve(&rhs) {
            let nt = norm(&t);
            let mut t: Vec<f64> = t.iter().map(|v| v / nt).collect();
            if t[n] < 0.0 {
                t.iter_mut().for_each(|v| *v = -*v);
            }
            tau0 = Some(t);
            break;
        }
    }
    let tau0 = tau0.ok_or(ContError::StartTangent)?;
    let mut stats = Stats {
        newton_iterations: start_iters as u64,
        ..Stats::default()
    };
    stats.evals = ev.counts;

    let run = |sign: f64, stats: &mut Stats, obs: &mut dyn Observer| {
        let tau: Vec<f64> = tau0.iter().map(|v| sign * v).collect();
        let ev = Evaluator::new(sys, &problem.params, problem.free);
        let mut palc = Palc::init(ev, par, &z0, &tau)?;
        palc.set_arclength_sign(sign);
        let reason = loop {
            match palc.next_point(obs) {
                Step::Accepted | Step::Rejected => {}
                Step::Stopped(r) => break r,
            }
        };
        obs.observe(Event::Stopped(&reason));
        let (ni, rj) = palc.counters();
        stats.newton_iterations += ni;
        stats.rejected_steps += rj;
        let c = palc.evaluator().counts;
        stats.evals.rhs_evals += c.rhs_evals;
        stats.evals.jacobian_evals += c.jacobian_evals;
        stats.evals.second_derivative_evals += c.second_derivative_evals;
        Some((palc.points, palc.special, reason))
    };
    let (fw, bw) = match par.directions {
        Directions::Both => (true, true),
        Directions::Forward => (true, false),
        Directions::Backward => (false, true),
    };
    let mut points = Vec::new();
    let mut special = Vec::new();
    let mut stop_backward = None;
    let mut stop_forward = None;
    if bw {
        let (pts, sps, r) = run(-1.0, &mut stats, obs).ok_or(ContError::StartTangent)?;
        let len = pts.len();
        let skip_start = if fw { 1 } else { 0 };
        // reverse: index i -> len-1-i; drop the start point when the forward half follows.
        let mut rev: Vec<Point> = pts.into_iter().rev().collect();
        rev.truncate(len - skip_start);
        let mut sps_rev: Vec<SpecialPoint> = sps
            .into_iter()
            .map(|mut s| {
                s.index = len - 1 - s.index;
                s
            })
            .collect();
        sps_rev.reverse();
        points.extend(rev);
        special.extend(sps_rev);
        stop_backward = Some(r);
    }
    if fw {
        let offset = points.len();
        let (pts, sps, r) = run(1.0, &mut stats, obs).ok_or(ContError::StartTangent)?;
        points.extend(pts);
        special.extend(sps.into_iter().map(|mut s| {
            s.index += offset;
            s
        }));
        stop_forward = Some(r);
    }
    stats.points = points.len();
    stats.wall_time_s = t0.elapsed().as_secs_f64();
    Ok(Branch {
        param_name: sys.param_names()[problem.free].clone(),
        params: problem.params.clone(),
        free: problem.free,
        state_names: sys.state_names(),
        points,
        special_points: special,
        stop_forward,
        stop_backward,
        stats,
    })
}
