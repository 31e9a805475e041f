//! Two-parameter continuation of limit points (fold curves).
//!
//! A fold curve is continued as the branch of equilibria of the **extended (Moore–Spence)
//! system** in `y = (x, v, p_a)` with `p_b` free:
//!
//! ```text
//! F(x, p_a, p_b) = 0,     F_x(x, p_a, p_b) v = 0,     cᵀ v − 1 = 0
//! ```
//!
//! written generically over the scalar type (`F_x v` is one dual-number sweep of `F` along
//! `v`), so the engine's PALC with exact AD Jacobians applies unchanged; `c` is the null vector
//! at the start. On the curve two test functions are monitored:
//!
//! - **CP (cusp)**: `½ wᵀ F_xx[q, q]` with unit null vectors `q`, `w` (oriented continuously
//!   along the curve) changes sign — the fold coefficient `a` up to the factor `1/(wᵀq)`, which
//!   would blow up at a BT point and fake a sign change there;
//! - **BT (Bogdanov–Takens)**: `wᵀ v` of the unit left and right null vectors changes sign (they
//!   become orthogonal when the zero eigenvalue is double with a Jordan block).
//!
//! Both are located by bisection on the chord between the bracketing points, each trial
//! projected back onto the curve by Newton at fixed `p_b`.

use crate::branch::{Branch, Kernel, Label, Point, SpecialPoint, StopReason};
use crate::fold::fold_test;
use crate::palc::{project_on_curve, ContError, ContinuationPar, Problem};
use num_dual::Dual;
use serde::{Deserialize, Serialize};
use skidpad_core::linalg::{dot, eigenvalues, norm, state_block, transpose, Eigenvalue, Lu};
use skidpad_core::newton::solve_equilibrium;
use skidpad_core::system::with_scratch;
use skidpad_core::{Evaluator, Scalar, System};

/// The Moore–Spence extended system of `M` for parameters `a` (a state here) and `b` (free).
#[derive(Debug, Clone)]
pub struct MooreSpence<M> {
    /// The underlying system.
    pub system: M,
    /// Index of the parameter continued as a state (`p_a`).
    pub pa: usize,
    /// Normalisation vector `c` (length n).
    pub c: Vec<f64>,
}

impl<M: System> System for MooreSpence<M> {
    fn n_states(&self) -> usize {
        2 * self.system.n_states() + 1
    }
    fn n_params(&self) -> usize {
        self.system.n_params()
    }
    fn state_names(&self) -> Vec<String> {
        let mut v = self.system.state_names();
        v.extend(self.system.state_names().iter().map(|s| format!("v_{s}")));
        v.push(self.system.param_names()[self.pa].clone());
        v
    }
    fn param_names(&self) -> Vec<String> {
        self.system.param_names()
    }
    fn rhs<S: Scalar>(&self, y: &[S], p: &[S], f: &mut [S]) {
        let n = self.system.n_states();
        let zero = Dual::from_re(S::from(0.0));
        // Three buffers (parameters, the state along `v`, its image) from one scratch slice.
        with_scratch(p.len() + 2 * n, zero, |buf| {
            let (pp, rest) = buf.split_at_mut(p.len());
            let (xd, fd) = rest.split_at_mut(n);
            for (d, &v) in pp.iter_mut().zip(p) {
                *d = Dual::from_re(v);
            }
            pp[self.pa] = Dual::from_re(y[2 * n]);
            for (i, d) in xd.iter_mut().enumerate() {
                *d = Dual::new(y[i], y[n + i]);
            }
            self.system.rhs(xd, pp, fd);
            let mut cv = S::from(-1.0);
            for i in 0..n {
                f[i] = fd[i].re;
                f[n + i] = fd[i].eps;
                cv += y[n + i] * self.c[i];
            }
            f[2 * n] = cv;
        });
    }
    fn in_domain(&self, y: &[f64], p: &[f64]) -> bool {
        let n = self.system.n_states();
        let mut pp = p.to_vec();
        pp[self.pa] = y[2 * n];
        self.system.in_domain(&y[..n], &pp)
    }
}

/// Codimension-two points on a fold curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FoldLabel {
    /// Cusp.
    #[serde(rename = "CP")]
    Cp,
    /// Bogdanov–Takens.
    #[serde(rename = "BT")]
    Bt,
}

/// A located codimension-two point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoldSpecial {
    /// CP or BT.
    pub label: FoldLabel,
    /// `(p_a, p_b)`.
    pub params: [f64; 2],
    /// State.
    pub state: Vec<f64>,
    /// Eigenvalues of `F_x` there.
    pub eigenvalues: Vec<Eigenvalue>,
    /// Bisection steps used.
    pub iterations: usize,
}

/// A point of a fold curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoldPoint {
    /// `(p_a, p_b)`.
    pub params: [f64; 2],
    /// State `x` at the fold.
    pub state: Vec<f64>,
    /// Eigenvalues of `F_x`.
    pub eigenvalues: Vec<Eigenvalue>,
    /// Normal-form coefficient `a` (continuous orientation along the curve).
    pub normal_form: f64,
    /// `wᵀ v` of the unit null vectors (BT test).
    pub bt_test: f64,
}

/// A continued fold curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoldCurve {
    /// Parameter names `(p_a, p_b)`.
    pub param_names: [String; 2],
    /// State names.
    pub state_names: Vec<String>,
    /// Points in order along the curve.
    pub points: Vec<FoldPoint>,
    /// CP and BT points.
    pub special_points: Vec<FoldSpecial>,
    /// The underlying branch of the extended system (stop reasons, statistics).
    pub branch: Branch,
}

/// What is monitored at a fold-curve point.
struct Quantities {
    eig: Vec<Eigenvalue>,
    cp: f64,
    bt: f64,
    q: Vec<f64>,
    w: Vec<f64>,
}

/// Unit null vectors (oriented along the hints), the CP and BT tests at `(x, params)`. Only
/// state derivatives are taken, so which parameter the evaluator holds free (`pa`) is immaterial.
fn fold_quantities<M: System>(
    sys: &M,
    params: &[f64],
    pa: usize,
    x: &[f64],
    q_hint: &[f64],
    w_hint: Option<&[f64]>,
) -> Option<Quantities> {
    let n = sys.n_states();
    let mut ev = Evaluator::new(sys, params, pa);
    let mut z = x.to_vec();
    z.push(params[pa]);
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * (n + 1)];
    ev.f_jac(&z, &mut f, &mut jac);
    let a = state_block(&jac, n);
    let eig = eigenvalues(&a, n)?;
    let nh = norm(q_hint);
    let c: Vec<f64> = q_hint.iter().map(|x| x / nh).collect();
    let b: Vec<f64> = match w_hint {
        Some(w) => w.to_vec(),
        None => {
            let w0 = Lu::new(transpose(&a, n), n)
                .solve(&c)
                .unwrap_or_else(|| c.clone());
            let nw = norm(&w0);
            w0.iter().map(|x| x / nw).collect()
        }
    };
    let t = fold_test(&a, n, &b, &c)?;
    let (nv, nw) = (norm(&t.v), norm(&t.w));
    let mut q: Vec<f64> = t.v.iter().map(|x| x / nv).collect();
    if dot(&q, q_hint) < 0.0 {
        q.iter_mut().for_each(|x| *x = -*x);
    }
    let mut w: Vec<f64> = t.w.iter().map(|x| x / nw).collect();
    let w_ref = w_hint.unwrap_or(&q);
    if dot(&w, w_ref) < 0.0 {
        w.iter_mut().for_each(|x| *x = -*x);
    }
    let mut qe = q.clone();
    qe.push(0.0);
    let mut bqq = vec![0.0; n];
    ev.d2(&z, &qe, &qe, &mut bqq);
    Some(Quantities {
        eig,
        cp: 0.5 * dot(&w, &bqq),
        bt: dot(&w, &q),
        q,
        w,
    })
}

/// Where a fold curve starts: a limit point of a one-parameter branch.
#[derive(Debug, Clone, PartialEq)]
pub struct FoldStart {
    /// All parameter values, `params[pa]` at the fold.
    pub params: Vec<f64>,
    /// The parameter of the one-parameter branch (carried as a state on the curve).
    pub pa: usize,
    /// The second parameter (free on the curve).
    pub pb: usize,
    /// State at the fold.
    pub x0: Vec<f64>,
    /// An approximate null vector of `F_x` there.
    pub v0: Vec<f64>,
}

impl FoldStart {
    /// The start of the fold curve through the LP `lp` of `branch` in the branch's free
    /// parameter and `pb`. The normalisation vector of the Moore–Spence system is the secant
    /// through the branch points on either side of the LP (the state part of the tangent
    /// there, to the step size), or the LP's right null vector `q` when it lies at an end of
    /// the branch.
    pub fn at(branch: &Branch, lp: &SpecialPoint, pb: usize) -> Result<FoldStart, ContError> {
        if lp.label != Label::Lp {
            return Err(ContError::WrongLabel {
                wanted: Label::Lp,
                got: lp.label,
            });
        }
        let i = lp.index;
        let v0 = match (
            i.checked_sub(1).and_then(|k| branch.points.get(k)),
            branch.points.get(i + 1),
        ) {
            (Some(a), Some(b)) => b.state.iter().zip(&a.state).map(|(y, x)| y - x).collect(),
            _ => match &lp.kernel {
                Some(Kernel::Fold { q, .. }) => q.clone(),
                _ => {
                    return Err(ContError::NoKernel {
                        label: lp.label,
                        param: lp.param,
                    })
                }
            },
        };
        Ok(FoldStart {
            params: branch.params_at(lp, pb)?,
            pa: branch.free,
            pb,
            x0: lp.state.clone(),
            v0,
        })
    }
}

/// Continues the fold curve through the limit point `lp` of `branch` (a branch of `system`) in
/// the branch's free parameter `p_a` (carried as a state) and `pb` (free), within the window of
/// `par` for `pb` and `pa_window` for `p_a`: the BifurcationKit-style one call from
/// `(branch, special point)`.
pub fn fold_curve<M: System + Clone>(
    system: &M,
    branch: &Branch,
    lp: &SpecialPoint,
    pb: usize,
    pa_window: (f64, f64),
    par: &ContinuationPar,
) -> Result<FoldCurve, ContError> {
    fold_curve_from(system, &FoldStart::at(branch, lp, pb)?, pa_window, par)
}

/// Continues the fold curve from `start` (a fold found elsewhere) in the parameters `pa`
/// (carried as a state) and `pb` (free), within the window of `par` for `pb` and `pa_window`
/// for `pa`.
pub fn fold_curve_from<M: System + Clone>(
    system: &M,
    start: &FoldStart,
    pa_window: (f64, f64),
    par: &ContinuationPar,
) -> Result<FoldCurve, ContError> {
    let (params, pa, pb, x0, v0) = (
        &start.params[..],
        start.pa,
        start.pb,
        &start.x0[..],
        &start.v0[..],
    );
    let n = system.n_states();
    let nv = norm(v0);
    if nv.is_nan() || nv <= 0.0 {
        return Err(ContError::NonFinite {
            what: "fold null vector",
        });
    }
    let c: Vec<f64> = v0.iter().map(|x| x / nv).collect();
    let ms = MooreSpence {
        system: system.clone(),
        pa,
        c: c.clone(),
    };
    let mut y0 = x0.to_vec();
    y0.extend(&c);
    y0.push(params[pa]);
    let prob = Problem::new(ms.clone(), params.to_vec(), pb);
    // Polish the start point on the extended system.
    let (y0, _) = solve_equilibrium(&ms, params, &y0, 1e-12, 50)?;
    let inner = ContinuationPar {
        detect_hopf: false,
        eigenvalues: false,
        detect_bp: false,
        ..par.clone()
    };
    // Stop a direction as soon as the carried parameter leaves its window, and say so.
    let name = system
        .param_names()
        .get(pa)
        .cloned()
        .unwrap_or_else(|| format!("p{}", pa + 1));
    let branch = continue_within(&prob, &y0, &inner, 2 * n, pa_window, &name)?;
    let mut points = Vec::with_capacity(branch.points.len());
    let mut q_prev = c.clone();
    let mut w_prev: Option<Vec<f64>> = None;
    let mut keep: Vec<usize> = Vec::new();
    let mut tests: Vec<(f64, f64)> = Vec::new();
    for (k, pt) in branch.points.iter().enumerate() {
        let pa_v = pt.state[2 * n];
        if pa_v < pa_window.0 || pa_v > pa_window.1 {
            continue;
        }
        let mut pp = params.to_vec();
        pp[pa] = pa_v;
        pp[pb] = pt.param;
        let x = &pt.state[..n];
        let Some(qt) = fold_quantities(system, &pp, pa, x, &q_prev, w_prev.as_deref()) else {
            continue;
        };
        let a_nf = if qt.bt != 0.0 {
            qt.cp / qt.bt
        } else {
            f64::INFINITY
        };
        points.push(FoldPoint {
            params: [pa_v, pt.param],
            state: x.to_vec(),
            eigenvalues: qt.eig,
            normal_form: a_nf,
            bt_test: qt.bt,
        });
        tests.push((qt.cp, qt.bt));
        q_prev = qt.q;
        w_prev = Some(qt.w);
        keep.push(k);
    }
    let mut special = Vec::new();
    for i in 1..points.len() {
        let q = &points[i];
        if keep[i] != keep[i - 1] + 1 {
            continue;
        }
        let ((cpa, bta), (cpb, btb)) = (tests[i - 1], tests[i]);
        for (label, fa, fb) in [(FoldLabel::Cp, cpa, cpb), (FoldLabel::Bt, bta, btb)] {
            if fb == 0.0 && fa != 0.0 {
                // The test vanishes exactly at a computed point (for instance a cusp located
                // as the turning point of the extended system).
                special.push(FoldSpecial {
                    label,
                    params: q.params,
                    state: q.state.clone(),
                    eigenvalues: q.eigenvalues.clone(),
                    iterations: 0,
                });
                continue;
            }
            if fa.is_finite() && fb.is_finite() && fa * fb < 0.0 {
                let wh = w_at(system, params, pa, pb, &branch.points[keep[i - 1]], n);
                if let Some(sp) = locate_codim2(
                    &ms,
                    params,
                    pa,
                    pb,
                    &branch.points[keep[i - 1]],
                    &branch.points[keep[i]],
                    label,
                    fa,
                    wh.as_deref(),
                ) {
                    special.push(sp);
                }
            }
        }
    }
    Ok(FoldCurve {
        param_names: [
            system.param_names()[pa].clone(),
            system.param_names()[pb].clone(),
        ],
        state_names: system.state_names(),
        points,
        special_points: special,
        branch,
    })
}

/// The unit left null vector at a branch point of the extended system (orientation hint).
fn w_at<M: System>(
    system: &M,
    params: &[f64],
    pa: usize,
    pb: usize,
    pt: &Point,
    n: usize,
) -> Option<Vec<f64>> {
    let mut pp = params.to_vec();
    pp[pa] = pt.state[2 * n];
    pp[pb] = pt.param;
    fold_quantities(system, &pp, pa, &pt.state[..n], &pt.state[n..2 * n], None).map(|q| q.w)
}

/// Bisection on the chord between two curve points for the sign change of a test function,
/// each trial projected onto the curve by Newton on the extended system at fixed `p_b`.
#[allow(clippy::too_many_arguments)]
fn locate_codim2<M: System + Clone>(
    ms: &MooreSpence<M>,
    params: &[f64],
    pa: usize,
    pb: usize,
    p0: &Point,
    p1: &Point,
    label: FoldLabel,
    f0: f64,
    w_hint: Option<&[f64]>,
) -> Option<FoldSpecial> {
    let n = ms.system.n_states();
    let mut za = p0.state.clone();
    za.push(p0.param);
    let mut zb = p1.state.clone();
    zb.push(p1.param);
    let normal: Vec<f64> = zb.iter().zip(&za).map(|(b, a)| b - a).collect();
    let nn = norm(&normal);
    let normal: Vec<f64> = normal.iter().map(|x| x / nn).collect();
    let eval = |s: f64| -> Option<(Vec<f64>, f64, f64, Vec<Eigenvalue>)> {
        let guess: Vec<f64> = za.iter().zip(&zb).map(|(a, b)| a + s * (b - a)).collect();
        let mut ev = Evaluator::new(ms, params, pb);
        let z = project_on_curve(&mut ev, &guess, &normal, 1e-12, 30)?;
        let pbv = z[2 * n + 1];
        let y = z[..2 * n + 1].to_vec();
        let mut pp = params.to_vec();
        pp[pb] = pbv;
        let mut q = pp.clone();
        q[pa] = y[2 * n];
        let qt = fold_quantities(&ms.system, &q, pa, &y[..n], &y[n..2 * n], w_hint)?;
        let val = match label {
            FoldLabel::Cp => qt.cp,
            FoldLabel::Bt => qt.bt,
        };
        Some((y, pbv, val, qt.eig))
    };
    // The sign at the left end with the same orientation hints as the trials.
    let f0 = eval(0.0).map(|r| r.2).unwrap_or(f0);
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut last = None;
    let mut it = 0;
    while it < 60 && hi - lo > 1e-13 {
        let mid = 0.5 * (lo + hi);
        let r = eval(mid)?;
        if (r.2 > 0.0) == (f0 > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
        last = Some(r);
        it += 1;
    }
    let (y, pbv, _, eig) = last?;
    Some(FoldSpecial {
        label,
        params: [y[2 * n], pbv],
        state: y[..n].to_vec(),
        eigenvalues: eig,
        iterations: it,
    })
}

/// Continues `prob` from `y0`, stopping a direction as soon as the parameter carried as state
/// `index` leaves `window` (stop reason [`StopReason::CarriedWindow`] naming it `name`): the
/// two-parameter curves' carried parameter keeps its window like the free one.
pub(crate) fn continue_within<M: System>(
    prob: &Problem<M>,
    y0: &[f64],
    par: &ContinuationPar,
    index: usize,
    window: (f64, f64),
    name: &str,
) -> Result<Branch, ContError> {
    struct Window {
        index: usize,
        window: (f64, f64),
        /// `(param of the first point outside, bound crossed, param of the last point inside)`.
        crossed: Vec<(f64, f64, f64)>,
        last_inside: f64,
        start: f64,
    }
    impl crate::Observer for Window {
        fn observe(&mut self, event: crate::Event<'_>) -> crate::Flow {
            match event {
                crate::Event::Point(pt) => {
                    let v = pt.state[self.index];
                    if v < self.window.0 || v > self.window.1 {
                        let bound = if v < self.window.0 {
                            self.window.0
                        } else {
                            self.window.1
                        };
                        self.crossed.push((pt.param, bound, self.last_inside));
                        return crate::Flow::Stop;
                    }
                    self.last_inside = pt.param;
                }
                // The other direction starts again from the start point.
                crate::Event::Stopped(_) => self.last_inside = self.start,
                _ => {}
            }
            crate::Flow::Continue
        }
    }
    let p0 = prob.params[prob.free];
    let mut obs = Window {
        index,
        window,
        crossed: Vec::new(),
        last_inside: p0,
        start: p0,
    };
    let mut branch = crate::continuation_with_observer(prob, y0, par, &mut obs)?;
    for stop in [&mut branch.stop_forward, &mut branch.stop_backward] {
        if let Some(StopReason::Observer { param }) = stop {
            if let Some(&(_, bound, inside)) = obs.crossed.iter().find(|(p, ..)| p == param) {
                *stop = Some(StopReason::CarriedWindow {
                    name: name.to_string(),
                    bound,
                    param: inside,
                });
            }
        }
    }
    Ok(branch)
}
