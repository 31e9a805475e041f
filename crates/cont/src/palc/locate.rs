//! Locating special points between two branch points: LP by the fold system (with a fallback
//! on the test function), H and BP by Illinois iteration on their test functions, and the
//! kernels (null vectors, critical eigenvector) a special point carries.

use super::{OnBranch, Palc, Tests};
use crate::branch::{Kernel, Label, Location, Point, SpecialPoint};
use crate::fold::locate_fold;
use skidpad_core::linalg::{dot, norm, null_vector, state_block};
use skidpad_core::System;

impl<'a, M: System> Palc<'a, M> {
    /// Illinois (modified regula falsi, [`skidpad_core::root`]) on the arclength `s ∈ [0, s1]`
    /// for the test function picked by `pick`. Returns the located point, the iterations, and
    /// whether the test function's zero was located to `locate_tol` (else only bracketed).
    pub(super) fn locate_on_branch(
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

    pub(super) fn locate_lp(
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

    pub(super) fn tau_guess_at(&mut self, y: &[f64], tau: &[f64]) -> Option<Vec<f64>> {
        self.ev.f_jac(y, &mut self.f, &mut self.jac);
        self.tangent(tau).map(|(t, _)| t)
    }

    pub(super) fn locate_hopf(
        &mut self,
        z: &[f64],
        tau: &[f64],
        y: &[f64],
        s1: f64,
        phi_a: f64,
        phi_b: f64,
    ) -> Option<(f64, SpecialPoint, Point)> {
        let Some(OnBranch {
            z: yz,
            tangent: t,
            point: pt,
            iterations: it,
            located,
        }) = self.locate_on_branch(z, tau, s1, phi_a, phi_b, |t| t.hopf.unwrap_or(0.0))
        else {
            // The corrector failed inside the step: near a branch point it works against a
            // singular `F_z`. The extended BP system, regular there, may still find it.
            return self.bp_from_ends(z, tau, y, s1);
        };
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
        // Where the pair meets at zero it is not a Hopf point (nor a neutral saddle, whose pair
        // is ±λ ≠ 0) but a double zero (BT), and the BP test need not change sign within the
        // step there (two nearly equal determinants either side). If the extended BP system
        // converges from here, inside the step, the point is a branch point: refined, its
        // crossing branch looked for, labelled BT where the zero eigenvalue is double.
        let a = state_block(&self.jac, self.n);
        let small_pair = best.1 <= 0.1 * a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let refined = if small_pair {
            self.refine_bp(z, tau, s1, &yz)
        } else {
            None
        };
        if refined.is_some() {
            let b = OnBranch {
                z: yz,
                tangent: t,
                point: pt,
                iterations: it,
                located,
            };
            return Some(self.branch_point(tau, b, refined));
        }
        self.ev.f_jac(&yz, &mut self.f, &mut self.jac);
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

    #[allow(clippy::too_many_arguments)]
    pub(super) fn locate_generic(
        &mut self,
        z: &[f64],
        tau: &[f64],
        y: &[f64],
        s1: f64,
        phi_a: f64,
        phi_b: f64,
        label: Label,
    ) -> Option<(f64, SpecialPoint, Point)> {
        let Some(b) = self.locate_on_branch(z, tau, s1, phi_a, phi_b, |t| t.bp) else {
            return if label == Label::Bp {
                self.bp_from_ends(z, tau, y, s1)
            } else {
                None
            };
        };
        if label != Label::Bp {
            return Some(self.special_from(
                label,
                &b.z,
                b.point,
                b.iterations,
                b.tangent,
                b.located,
            ));
        }
        let refined = self.refine_bp(z, tau, s1, &b.z);
        Some(self.branch_point(tau, b, refined))
    }

    /// A branch point in the step from `z` to `y`, by the extended BP system started from either
    /// end, when the location along the branch failed.
    fn bp_from_ends(
        &mut self,
        z: &[f64],
        tau: &[f64],
        y: &[f64],
        s1: f64,
    ) -> Option<(f64, SpecialPoint, Point)> {
        for start in [z, y] {
            if let Some(lb) = self.refine_bp(z, tau, s1, start) {
                self.ev.f_jac(&lb.z, &mut self.f, &mut self.jac);
                let (point, _) = self.analyse(&lb.z, tau, 0.0)?;
                let b = OnBranch {
                    z: lb.z.clone(),
                    tangent: tau.to_vec(),
                    point,
                    iterations: 0,
                    located: true,
                };
                return Some(self.branch_point(tau, b, Some(lb)));
            }
        }
        None
    }

    /// The extended BP system solved from `from`, kept only when its solution lies on the step
    /// from `z`.
    fn refine_bp(
        &mut self,
        z: &[f64],
        tau: &[f64],
        s1: f64,
        from: &[f64],
    ) -> Option<crate::bp::LocatedBp> {
        crate::bp::locate_bp(&mut self.ev, from, 1e-13, 25, 2.0 * s1.abs())
            .filter(|lb| between(z, tau, s1, &lb.z))
    }

    /// A zero of the BP test (or an H point with a double zero eigenvalue) found along the
    /// step with tangent `tau` as `b`, taken at `refined` (its solution of the extended BP system,
    /// [`Palc::refine_bp`]: regular at the point, where the location along the branch only
    /// reaches about `√tol` as the corrector works against a singular `F_z`) when there is one;
    /// confirmed by the second branch (bifurcation equation and one corrector step onto it), and
    /// labelled BT where `∂F/∂x` has a double zero eigenvalue.
    pub(super) fn branch_point(
        &mut self,
        tau: &[f64],
        b: OnBranch,
        refined: Option<crate::bp::LocatedBp>,
    ) -> (f64, SpecialPoint, Point) {
        let mut its = b.iterations;
        let fallback = |s: &mut Self, b: OnBranch| {
            s.ev.f_jac(&b.z, &mut s.f, &mut s.jac);
            (b.z, b.point, b.tangent, b.located)
        };
        let (bz, bpoint, btangent, blocated) = match refined {
            Some(lb) => {
                its += lb.iterations;
                self.newton_iterations += lb.iterations as u64;
                self.ev.f_jac(&lb.z, &mut self.f, &mut self.jac);
                // The tangent by bordering is ill-conditioned at the point itself: the step's.
                match self.analyse(&lb.z, tau, 0.0) {
                    Some((pt, _)) => (lb.z, pt, tau.to_vec(), true),
                    None => fallback(self, b),
                }
            }
            None => fallback(self, b),
        };
        let mut out = self.special_from(Label::Bp, &bz, bpoint, its, btangent, blocated);
        let h = crate::switch::crossing_step(&self.par, &bz);
        let c = crate::switch::crossing(&mut self.ev, &bz, tau, h, self.par.newton_tol);
        out.1.second_tangent = c.map(|c| c.tangent);
        if double_zero(&self.ev.f_state_jac(&bz).1, &out.1.eigenvalues, self.n) {
            out.1.label = Label::Bt;
            out.2.label = Some(Label::Bt);
        }
        out
    }

    pub(super) fn special_from(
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
        // At a located LP, BP or H (and so BT) an eigenvalue, a pair at H, lies on the
        // imaginary axis by definition: its computed real part is round-off (+3.2·10⁻¹⁵ at the
        // LFR car's LPs, −1.4·10⁻¹⁵ at the HFR car's) and its sign says nothing. Such a point is
        // not asymptotically stable, whatever that sign. A bracketed point keeps what its
        // eigenvalues say.
        if located {
            pt.stable = false;
        }
        let key = super::dot_diff(&self.tau, yz, &self.z);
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
            second_tangent: None,
        };
        (key, sp, pt)
    }
}

/// Whether `∂F/∂x` (`a`, with eigenvalues `ev`) has a double zero eigenvalue to the accuracy a
/// located point allows: two eigenvalues below `10⁻³` of the largest entry of `a`. (At a
/// nilpotent double zero located to `ε`, the eigenvalues are `O(√ε)`; a simple zero leaves the
/// other eigenvalue at the scale of `a`.)
pub(super) fn double_zero(a: &[f64], ev: &[skidpad_core::Eigenvalue], n: usize) -> bool {
    let scale = a.iter().take(n * n).fold(0.0_f64, |m, v| m.max(v.abs()));
    scale > 0.0
        && ev
            .iter()
            .filter(|e| e.re.hypot(e.im) <= 1e-3 * scale)
            .count()
            >= 2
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
    // Any complex multiple e^{iθ} v is an eigenvector: rotate so that the real part is the
    // larger and orthogonal to the imaginary part (a Hopf curve normalises by v_re).
    let (vr, vi) = (&u[..n], &u[n..]);
    let (a, b, c) = (dot(vr, vr), dot(vi, vi), dot(vr, vi));
    let th = 0.5 * (-2.0 * c).atan2(a - b);
    let (cs, sn) = (th.cos(), th.sin());
    Some(Kernel::Hopf {
        v_re: vr.iter().zip(vi).map(|(r, i)| r * cs - i * sn).collect(),
        v_im: vr.iter().zip(vi).map(|(r, i)| r * sn + i * cs).collect(),
    })
}

/// Whether `c` lies on the step from `z` (tangent `tau`, step `s1`): its arclength projection
/// within the step (with a margin) and its distance from `z` of the order of the step.
fn between(z: &[f64], tau: &[f64], s1: f64, c: &[f64]) -> bool {
    let d: Vec<f64> = c.iter().zip(z).map(|(a, b)| a - b).collect();
    let s = dot(tau, &d) / s1;
    (-0.25..=1.25).contains(&s) && norm(&d) <= 2.0 * s1.abs()
}
