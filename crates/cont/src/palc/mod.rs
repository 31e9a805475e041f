//! Pseudo-arclength continuation (PALC) of equilibria, written as a state machine
//! ([`Palc::init`], [`Palc::next_point`]) driven by [`continuation`], with an [`Observer`] hook
//! that can stop a run. One module per concern: `options` (options and errors),
//! the problem and its events, the state machine (here), the corrector, the location of special
//! points, and the driver.

mod corrector;
mod driver;
mod locate;
mod options;
pub(crate) use options::positive_option;
mod problem;

pub use corrector::project_on_curve;
pub(crate) use driver::run_both;
pub use driver::{continuation, continuation_from_point, continuation_with_observer};
pub use options::{ContError, ContinuationPar, Directions};
pub use problem::{Event, Flow, NoObserver, Observer, Problem, Step};

use crate::branch::{Label, Point, SpecialPoint, StopReason};
use skidpad_core::linalg::{dot, eigenvalues, norm, state_block_into, Eigenvalue, Lu};
use skidpad_core::{Evaluator, System};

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
    /// Reused buffers of [`Palc::next_point`] (the previous point, its tangent, the
    /// predictor) and of the chord corrector's right-hand side: no allocation per step for
    /// them. A buffer not handed back is only re-allocated on the next step.
    scratch: [Vec<f64>; 4],
    /// The storage of the point and the tangent a step replaced, handed to the next step's
    /// corrector and tangent, and the state block of the Jacobian for the eigenvalues: no
    /// allocation per step for them either (the diagram spent about a tenth of its time in
    /// `malloc` and `free`).
    spare_z: Vec<f64>,
    spare_tau: Vec<f64>,
    block: Vec<f64>,
    /// `cos` of `max_angle` and of half of it: the turning-angle tests compare the tangents'
    /// cosine with them (no `acos` per step; −∞ where the bound is π or more, which no angle
    /// passes).
    cos_max_angle: f64,
    cos_half_max_angle: f64,
}

/// `cos a` for an angle bound `a > 0`, or −∞ from `a = π` on (no angle exceeds it).
fn cos_of_bound(a: f64) -> f64 {
    if a >= std::f64::consts::PI {
        f64::NEG_INFINITY
    } else {
        a.cos()
    }
}

/// `‖a − b‖` without a vector for the difference (the same sums as `norm` of it).
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// `t · (a − b)` without a vector for the difference (the same sums as `dot` with it).
fn dot_diff(t: &[f64], a: &[f64], b: &[f64]) -> f64 {
    t.iter()
        .zip(a.iter().zip(b))
        .map(|(t, (x, y))| t * (x - y))
        .sum()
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

/// `(x, p)` of a special point.
fn zvec(sp: &SpecialPoint) -> Vec<f64> {
    let mut z = sp.state.clone();
    z.push(sp.param);
    z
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
            cos_max_angle: cos_of_bound(par.max_angle),
            cos_half_max_angle: cos_of_bound(0.5 * par.max_angle),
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
            scratch: Default::default(),
            spare_z: Vec::new(),
            spare_tau: Vec::new(),
            block: vec![0.0; n * n],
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
    fn analyse(&mut self, z: &[f64], tau: &[f64], bp: f64) -> Option<(Point, Tests)> {
        let n = self.n;
        let eig = if self.par.eigenvalues || self.par.detect_hopf {
            state_block_into(&self.jac, n, &mut self.block);
            eigenvalues(&self.block, n)?
        } else {
            Vec::new()
        };
        let tests = Tests {
            lp: tau[n],
            hopf: hopf_test(&eig),
            bp,
        };
        let pt = Point {
            param: z[n],
            state: z[..n].to_vec(),
            stable: !eig.is_empty() && stable(&eig),
            eigenvalues: eig,
            arclength: self.sign * self.arclength,
            label: None,
        };
        Some((pt, tests))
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
        let mut t = std::mem::take(&mut self.spare_tau);
        t.clear();
        t.resize(m, 0.0);
        t[n] = 1.0;
        if !self.lu.solve_in_place(&mut t) {
            return None;
        }
        let nt = norm(&t);
        let det = self.lu.det() * nt;
        t.iter_mut().for_each(|v| *v /= nt);
        Some((t, det))
    }

    /// Advances one step. New points are appended to [`Palc::points`].
    pub fn next_point(&mut self, obs: &mut dyn Observer) -> Step {
        let [mut z, mut tau, mut pred, rhs] = std::mem::take(&mut self.scratch);
        z.clone_from(&self.z);
        tau.clone_from(&self.tau);
        pred.clear();
        pred.extend(z.iter().zip(&tau).map(|(a, b)| a + self.ds * b));
        self.scratch[3] = rhs;
        let step = self.step_from(&z, &tau, &pred, obs);
        self.scratch[..3].swap_with_slice(&mut [z, tau, pred]);
        step
    }

    /// [`Palc::next_point`] from the current point `z` (a copy of `self.z`), its tangent `tau`
    /// and the predictor `pred`.
    fn step_from(&mut self, z: &[f64], tau: &[f64], pred: &[f64], obs: &mut dyn Observer) -> Step {
        let n = self.n;
        if self.points.len() >= self.par.max_points {
            return Step::Stopped(StopReason::PointBudget {
                max_points: self.par.max_points,
            });
        }
        let (tol, maxit) = (self.par.newton_tol, self.par.newton_max_iter);
        // Chord Newton first (the factorised Jacobian of the current point, only f64 residuals),
        // full Newton when it does not converge quickly.
        let corrected = self
            .correct_chord(pred, z, tau, self.ds, tol, 2 * maxit)
            .or_else(|| self.correct(pred, z, tau, self.ds, tol, maxit));
        let reject = |s: &mut Self, obs: &mut dyn Observer| {
            s.ds *= 0.5;
            s.rejected += 1;
            // A rejected step is retried whatever the observer says.
            let _ = obs.observe(Event::Rejected { ds: s.ds });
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
        let Some((mut t, mut bp)) = self.tangent(tau) else {
            return Step::Stopped(StopReason::SingularJacobian { param: z[n] });
        };
        let cosang = dot(&t, tau).clamp(-1.0, 1.0);
        // The turning angle acos(cosang) above max_angle, as a comparison of cosines.
        if cosang < self.cos_max_angle && self.ds > 2.0 * self.par.ds_min {
            return reject(self, obs);
        }
        let mut s_new = self.ds;
        // Whether the step (before any landing) stayed in the domain: a failed landing of a
        // step that had left it is reported as leaving the domain.
        let stayed_in = self.ev.in_domain(&y);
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
            match self.correct(&guess, z, &ep, bound - z[n], tol, 20) {
                Some((yb, _)) => {
                    y = yb;
                    y[n] = bound;
                    match self.tangent(tau) {
                        Some((tb, bpb)) => {
                            t = tb;
                            bp = bpb;
                        }
                        None => return Step::Stopped(StopReason::SingularJacobian { param: z[n] }),
                    }
                    s_new = dot_diff(tau, &y, z);
                }
                None if !stayed_in => {
                    return Step::Stopped(StopReason::LeftDomain { param: z[n] });
                }
                None => {
                    return Step::Stopped(StopReason::ParameterWindow { bound });
                }
            }
        }
        // The domain is checked on the point kept: a step that overshoots the window is first
        // shortened to the bound, so a window inside the domain is never left by a long step.
        let kept_in = if hit_bound.is_some() {
            self.ev.in_domain(&y)
        } else {
            stayed_in
        };
        if !kept_in {
            return Step::Stopped(StopReason::LeftDomain { param: z[n] });
        }
        let Some((mut pt, tests)) = self.analyse(&y, &t, bp) else {
            return Step::Stopped(StopReason::SingularJacobian { param: z[n] });
        };
        self.jz.copy_from_slice(&self.jac);
        let arclength_prev = self.arclength;
        self.arclength += distance(&y, z);
        pt.arclength = self.sign * self.arclength;

        // Detection of sign changes between the previous point and this one.
        let prev_tests = self.tests;
        let mut found: Vec<(f64, SpecialPoint, Point)> = Vec::new();
        if self.par.detect_lp && prev_tests.lp * tests.lp < 0.0 {
            if let Some(sp) = self.locate_lp(z, tau, &y, s_new, prev_tests.lp, tests.lp) {
                found.push(sp);
            }
        }
        if self.par.detect_hopf {
            if let (Some(ha), Some(hb)) = (prev_tests.hopf, tests.hopf) {
                if ha * hb < 0.0 {
                    if let Some(sp) = self.locate_hopf(z, tau, &y, s_new, ha, hb) {
                        found.push(sp);
                    }
                }
            }
        }
        if self.par.detect_bp && prev_tests.bp * tests.bp < 0.0 {
            if let Some(sp) =
                self.locate_generic(z, tau, &y, s_new, prev_tests.bp, tests.bp, Label::Bp)
            {
                found.push(sp);
            }
        }
        found.sort_by(|a, b| a.0.total_cmp(&b.0));
        // An H point at a BT (the pair of eigenvalues meets at zero) or an LP at a BP (the
        // turning of a pitchfork's second branch) is the same point reached by another test
        // function: merged into the BP/BT, in this step or the previous one.
        let merge_tol = 1e-6 * (1.0 + norm(z));
        let crossing = |l: Label| matches!(l, Label::Bp | Label::Bt);
        let absorbed = |l: Label| matches!(l, Label::Hopf | Label::Lp);
        let near = |a: &SpecialPoint, b: &SpecialPoint| {
            let d: Vec<f64> = zvec(a).iter().zip(zvec(b)).map(|(x, y)| x - y).collect();
            norm(&d) <= merge_tol
        };
        let mut kept: Vec<(f64, SpecialPoint, Point)> = Vec::new();
        for f in found {
            match kept.iter().position(|k| near(&k.1, &f.1)) {
                Some(i) if crossing(f.1.label) && absorbed(kept[i].1.label) => kept[i] = f,
                Some(_) => {}
                None => kept.push(f),
            }
        }
        let mut found = kept;
        if let Some(last) = self.special.last() {
            if found.iter().any(|f| near(&f.1, last)) {
                if absorbed(last.label) {
                    let idx = last.index;
                    self.special.pop();
                    self.points.remove(idx);
                } else {
                    found.retain(|f| !near(&f.1, last));
                }
            }
        }
        let mut flow = Flow::Continue;
        for (_, mut sp, mut spt) in found {
            let dz: Vec<f64> = spt
                .state
                .iter()
                .chain(std::iter::once(&spt.param))
                .zip(z)
                .map(|(a, b)| a - b)
                .collect();
            spt.arclength = self.sign * (arclength_prev + norm(&dz));
            sp.index = self.points.len();
            self.points.push(spt);
            if obs.observe(Event::Special(&sp)) == Flow::Stop {
                flow = Flow::Stop;
            }
            self.special.push(sp);
        }
        if obs.observe(Event::Point(&pt)) == Flow::Stop {
            flow = Flow::Stop;
        }
        self.points.push(pt);
        self.tests = tests;
        self.spare_z = std::mem::replace(&mut self.z, y);
        self.spare_tau = std::mem::replace(&mut self.tau, t);
        // Step-size adaptation on Newton iterations and the turning angle.
        if let Some(bound) = hit_bound {
            return Step::Stopped(StopReason::ParameterWindow { bound });
        }
        if flow == Flow::Stop {
            return Step::Stopped(StopReason::Observer { param: self.z[n] });
        }
        let grow = if iters <= 3 && cosang > self.cos_half_max_angle {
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
            // chord = self.z − z, to_start = self.start − z, without vectors of their own.
            let chord = self.z.iter().zip(z).map(|(a, b)| a - b);
            let to_start = self.start.iter().zip(z).map(|(a, b)| a - b);
            let len2: f64 = chord.clone().map(|c| c * c).sum();
            let s = if len2 > 0.0 {
                (to_start
                    .clone()
                    .zip(chord.clone())
                    .map(|(a, c)| a * c)
                    .sum::<f64>()
                    / len2)
                    .clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dist: f64 = to_start
                .zip(chord)
                .map(|(a, c)| (a - s * c).powi(2))
                .sum::<f64>()
                .sqrt();
            if dist < 1e-3 * len2.sqrt() + 1e-9 && dot(&self.tau, &self.tau_start) > 0.95 {
                return Step::Stopped(StopReason::ClosedLoop);
            }
        }
        Step::Accepted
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
