//! Branch points: the second branch's tangent from the algebraic bifurcation equation, its
//! confirmation by a corrector step onto it, and branch switching (continuing the second branch
//! from `(branch, BP)`, as AUTO-07p's `ISW = -1` and BifurcationKit's `continuation(br, ind)`).
//!
//! At a branch point `z₀ = (x₀, p₀)` the `n × (n + 1)` Jacobian `F_z` has rank `n − 1`: a null
//! space spanned by `φ₁` (the tangent of the branch that led there) and `φ₂ ⊥ φ₁`, and a left
//! null vector `ψ`. The tangents `t = ξ₁φ₁ + ξ₂φ₂` of the branches through `z₀` solve the
//! bifurcation equation `ψᵀ F_zz[t, t] = 0`, a quadratic form `a₁₁ξ₁² + 2a₁₂ξ₁ξ₂ + a₂₂ξ₂² = 0`
//! with `aᵢⱼ = ψᵀ F_zz[φᵢ, φⱼ]` (Keller; Doedel's AUTO notes, §"branch switching"). Two real
//! roots mean two branches cross; one of them is (close to) `φ₁`, the other is the new tangent.
//! A negative discriminant means an isolated solution: no branch crosses.

use crate::branch::{Branch, Label, SpecialPoint};
use crate::palc::{project_on_curve, ContError, ContinuationPar, Observer};
use skidpad_core::linalg::{dot, norm, svd};
use skidpad_core::{Evaluator, System};

/// The crossing branch at a branch point, as found from the bifurcation equation.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    /// Unit tangent `(ẋ, ṗ)` of the second branch at the branch point.
    pub tangent: Vec<f64>,
    /// A point of the second branch at pseudo-arclength `h` from the branch point, corrected
    /// onto it (Newton on `F = 0` in the hyperplane through the predictor normal to `tangent`).
    pub point: Vec<f64>,
    /// The distance `h` of that point from the branch point along `tangent`.
    pub h: f64,
}

/// The second tangent at a (near) branch point `z0`, given a tangent `hint` of the branch that
/// led there: `None` when `F_z` does not have a two-dimensional null space there to working
/// accuracy or the bifurcation equation has no real second root.
pub fn second_tangent<M: System>(
    ev: &mut Evaluator<'_, M>,
    z0: &[f64],
    hint: &[f64],
) -> Option<Vec<f64>> {
    let n = ev.n();
    let m = n + 1;
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * m];
    ev.f_jac(z0, &mut f, &mut jac);
    let d = svd(&jac, n, m)?;
    let scale = d.s[0].max(1e-300);
    // Rank n − 1: the n-th singular value small against the largest. The location tolerance
    // leaves it at about sqrt(locate_tol) of the scale at worst; a generic point has it O(1).
    if n == 0 || d.s[n - 1] > 1e-4 * scale {
        return None;
    }
    let psi = &d.u[n - 1];
    // φ₁: the hint projected on the null space span{v_{n-1}, v_n}; φ₂ the orthogonal one.
    let (va, vb) = (&d.v[n - 1], &d.v[n]);
    let (ca, cb) = (dot(hint, va), dot(hint, vb));
    let c = ca.hypot(cb);
    if c < 0.5 {
        // The branch's tangent does not lie in the null space: not a branch point of it.
        return None;
    }
    let phi1: Vec<f64> = va
        .iter()
        .zip(vb)
        .map(|(a, b)| (ca * a + cb * b) / c)
        .collect();
    let phi2: Vec<f64> = va
        .iter()
        .zip(vb)
        .map(|(a, b)| (-cb * a + ca * b) / c)
        .collect();
    let mut w = vec![0.0; n];
    let mut a = [[0.0; 2]; 2];
    let phis = [&phi1, &phi2];
    for i in 0..2 {
        for j in i..2 {
            ev.d2(z0, phis[i], phis[j], &mut w);
            a[i][j] = dot(psi, &w);
        }
    }
    a[1][0] = a[0][1];
    // q(θ) = ψᵀF_zz[t, t] for t = cos θ φ₁ + sin θ φ₂ is A + B cos 2θ + C sin 2θ.
    let big_a = 0.5 * (a[0][0] + a[1][1]);
    let big_b = 0.5 * (a[0][0] - a[1][1]);
    let big_c = a[0][1];
    let r = big_b.hypot(big_c);
    let qscale = a.iter().flatten().fold(0.0_f64, |s, v| s.max(v.abs()));
    if !(r.is_finite() && r > 1e-12 * qscale.max(1e-300)) || big_a.abs() > r {
        return None;
    }
    let phase = big_c.atan2(big_b);
    let spread = (-big_a / r).acos();
    // The two roots (mod π); the new branch is the one farther from φ₁ (θ = 0).
    let roots = [0.5 * (phase + spread), 0.5 * (phase - spread)];
    let dist = |th: f64| th.sin().abs();
    let th = if dist(roots[0]) >= dist(roots[1]) {
        roots[0]
    } else {
        roots[1]
    };
    if dist(th) < 1e-6 {
        // A double root: the branches touch (tangency), no transversal crossing to switch to.
        return None;
    }
    let (cs, sn) = (th.cos(), th.sin());
    let mut t: Vec<f64> = phi1
        .iter()
        .zip(&phi2)
        .map(|(p1, p2)| cs * p1 + sn * p2)
        .collect();
    // Orient with increasing parameter (or the last state component if ṗ = 0).
    let key = if t[n].abs() > 1e-12 { t[n] } else { t[0] };
    if key < 0.0 {
        t.iter_mut().for_each(|v| *v = -*v);
    }
    let nt = norm(&t);
    t.iter_mut().for_each(|v| *v /= nt);
    Some(t)
}

/// The second branch at a (near) branch point `z0`: its tangent ([`second_tangent`]) confirmed by
/// correcting a predictor `z0 + h·t` onto the solution set. The corrected point must lie off the
/// first branch (its distance from the line `z0 + s·hint` at least half of what the angle between
/// the tangents predicts); `None` otherwise.
pub fn crossing<M: System>(
    ev: &mut Evaluator<'_, M>,
    z0: &[f64],
    hint: &[f64],
    h: f64,
    tol: f64,
) -> Option<Crossing> {
    let t = second_tangent(ev, z0, hint)?;
    let nh = norm(hint);
    let u: Vec<f64> = hint.iter().map(|v| v / nh).collect();
    let sin_angle = (1.0 - dot(&t, &u).powi(2)).max(0.0).sqrt();
    // The predictor is tried at h, then at h/4 and h/16: a strongly curved second branch (a
    // pitchfork's parabola) is reached by the corrector only from close by.
    for k in 0..3 {
        let h = h / 4f64.powi(k);
        let guess: Vec<f64> = z0.iter().zip(&t).map(|(a, b)| a + h * b).collect();
        let Some(z) = project_on_curve(ev, &guess, &t, tol, 30) else {
            continue;
        };
        let d: Vec<f64> = z.iter().zip(z0).map(|(a, b)| a - b).collect();
        let along = dot(&d, &u);
        let off: f64 = d
            .iter()
            .zip(&u)
            .map(|(a, b)| (a - along * b).powi(2))
            .sum::<f64>()
            .sqrt();
        if off >= 0.5 * h * sin_angle && norm(&d) <= 2.0 * h {
            return Some(Crossing {
                tangent: t,
                point: z,
                h,
            });
        }
    }
    None
}

/// Continues the second branch through the branch point `sp` of `branch` (a BP, or a BT that is
/// also a crossing, as [`SpecialPoint::second_tangent`] says), in both directions from the
/// confirmed point next to it, with the same options as any continuation. `system` is the one
/// that computed `branch`; the parameters are the branch's, the free one at the point.
pub fn switch_branch<M: System>(
    system: &M,
    branch: &Branch,
    sp: &SpecialPoint,
    par: &ContinuationPar,
    obs: &mut dyn Observer,
) -> Result<Branch, ContError> {
    par.validate()?;
    if !matches!(sp.label, Label::Bp | Label::Bt) {
        return Err(ContError::WrongLabel {
            wanted: Label::Bp,
            got: sp.label,
        });
    }
    let mut params = branch.params.clone();
    params[branch.free] = sp.param;
    let mut ev = Evaluator::new(system, &params, branch.free);
    let mut z0 = sp.state.clone();
    z0.push(sp.param);
    let hint = branch_tangent_at(branch, sp);
    let h = crossing_step(par, &z0);
    let c = crossing(&mut ev, &z0, &hint, h, par.newton_tol).ok_or(ContError::NoSecondBranch {
        label: sp.label,
        param: sp.param,
    })?;
    let start = ev.counts;
    crate::palc::run_both(
        system,
        &params,
        branch.free,
        &c.point,
        &c.tangent,
        par,
        obs,
        (0, start, std::time::Instant::now()),
    )
}

/// The step from a branch point to the first point of its second branch: a tenth of the largest
/// step, between 10⁻⁵ and 10⁻³ of `1 + ‖z₀‖` (far beyond the location error of the point, small
/// against the curvature of the branches).
pub(crate) fn crossing_step(par: &ContinuationPar, z0: &[f64]) -> f64 {
    let s = 1.0 + norm(z0);
    (0.1 * par.ds_max).clamp(1e-5 * s, 1e-3 * s)
}

/// The branch's tangent at `sp`: the chord between its neighbours on the branch (robust at the
/// point itself, where the tangent computed by bordering is ill-conditioned).
pub(crate) fn branch_tangent_at(branch: &Branch, sp: &SpecialPoint) -> Vec<f64> {
    let z = |i: usize| {
        let p = &branch.points[i];
        let mut v = p.state.clone();
        v.push(p.param);
        v
    };
    let i = sp.index.min(branch.points.len().saturating_sub(1));
    let lo = i.saturating_sub(1);
    let hi = (i + 1).min(branch.points.len().saturating_sub(1));
    if hi > lo {
        let d: Vec<f64> = z(hi).iter().zip(z(lo)).map(|(a, b)| a - b).collect();
        let nd = norm(&d);
        if nd > 0.0 {
            return d.iter().map(|v| v / nd).collect();
        }
    }
    sp.tangent.clone()
}
