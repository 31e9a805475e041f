//! Limit points: the minimally augmented fold system (Govaerts, *Numerical Bifurcation Analysis
//! of Equilibria*, SIAM 2000; the formulation MATCONT uses) and the fold normal form.
//!
//! With `A = ∂F/∂x` and bordering vectors `b, c ∈ ℝⁿ`, the scalar `g(x, p)` is defined by
//!
//! ```text
//! [ A   b ] [v]   [0]        [ Aᵀ  c ] [w]   [0]
//! [ cᵀ  0 ] [g] = [1],       [ bᵀ  0 ] [g] = [1],
//! ```
//!
//! and vanishes exactly where `A` is singular. The fold is the regular solution of the `n + 1`
//! equations `F(x, p) = 0`, `g(x, p) = 0`, solved here by Newton's method with the exact
//! derivative `∂g/∂z_k = −wᵀ (∂A/∂z_k) v`, a second derivative obtained by hyper-dual numbers.

use skidpad_core::linalg::{dot, norm, state_block, transpose, Lu};
use skidpad_core::{Evaluator, System};

/// The fold test function and its null vectors at one point.
#[derive(Debug, Clone)]
pub struct FoldTest {
    /// `g(x, p)`.
    pub g: f64,
    /// Right vector `v` (`A v = −g b`).
    pub v: Vec<f64>,
    /// Left vector `w` (`Aᵀ w = −g c`).
    pub w: Vec<f64>,
}

/// Evaluates `g` and the vectors `v`, `w` for the `n × n` block `a` (row-major) with borders.
pub fn fold_test(a: &[f64], n: usize, b: &[f64], c: &[f64]) -> Option<FoldTest> {
    let m = n + 1;
    let mut big = vec![0.0; m * m];
    for i in 0..n {
        big[i * m..i * m + n].copy_from_slice(&a[i * n..i * n + n]);
        big[i * m + n] = b[i];
        big[n * m + i] = c[i];
    }
    let mut rhs = vec![0.0; m];
    rhs[n] = 1.0;
    let vg = Lu::new(big.clone(), m).solve(&rhs)?;
    let wg = Lu::new(transpose(&big, m), m).solve(&rhs)?;
    Some(FoldTest {
        g: vg[n],
        v: vg[..n].to_vec(),
        w: wg[..n].to_vec(),
    })
}

/// A fold located by [`locate_fold`].
#[derive(Debug, Clone)]
pub struct LocatedFold {
    /// `z = (x, p)` at the fold.
    pub z: Vec<f64>,
    /// Newton iterations used.
    pub iterations: usize,
    /// `max(‖F‖, |g|)` at the fold.
    pub residual: f64,
    /// Normal-form coefficient `a = ½ pᵀ B(q, q)`, `‖q‖ = 1`, `pᵀ q = 1`.
    pub normal_form: f64,
}

/// Newton's method on the minimally augmented fold system from the guess `z0`, with `v0` an
/// approximate right null vector of `∂F/∂x` (the state part of the branch tangent serves).
///
/// Returns `None` when Newton does not converge within `max_iter` iterations. Counts its
/// iterations into `newton_iterations`.
pub fn locate_fold<M: System>(
    ev: &mut Evaluator<'_, M>,
    z0: &[f64],
    v0: &[f64],
    tol: f64,
    max_iter: usize,
    newton_iterations: &mut u64,
) -> Option<LocatedFold> {
    let n = ev.n();
    let m = n + 1;
    let mut z = z0.to_vec();
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * m];
    let mut d2 = vec![0.0; n];
    let nv = norm(v0);
    if nv.is_nan() || nv <= 0.0 {
        return None;
    }
    let mut c: Vec<f64> = v0.iter().map(|v| v / nv).collect();
    // Left border: one step of inverse iteration on Aᵀ gives an approximate left null vector.
    ev.f_jac(&z, &mut f, &mut jac);
    let a = state_block(&jac, n);
    let mut b = match Lu::new(transpose(&a, n), n).solve(&c) {
        Some(w) if norm(&w) > 0.0 => {
            let nw = norm(&w);
            w.iter().map(|x| x / nw).collect()
        }
        _ => c.clone(),
    };
    let mut converged_once = false;
    for it in 0..max_iter {
        if it > 0 {
            ev.f_jac(&z, &mut f, &mut jac);
        }
        let a = state_block(&jac, n);
        let t = fold_test(&a, n, &b, &c)?;
        // Newton matrix [F_z; g_z].
        let mut big = vec![0.0; m * m];
        big[..n * m].copy_from_slice(&jac);
        let mut vext = t.v.clone();
        vext.push(0.0);
        let mut ek = vec![0.0; m];
        for k in 0..m {
            ek[k] = 1.0;
            ev.d2(&z, &vext, &ek, &mut d2);
            ek[k] = 0.0;
            big[n * m + k] = -dot(&t.w, &d2);
        }
        let mut rhs = f.clone();
        rhs.push(t.g);
        let res = norm(&f).max(t.g.abs());
        let delta = Lu::new(big, m).solve(&rhs)?;
        for (zi, di) in z.iter_mut().zip(&delta) {
            *zi -= di;
        }
        *newton_iterations += 1;
        let step = norm(&delta);
        // Re-centre the borders on the current null vectors (keeps the bordered matrix well
        // conditioned; g's zero set does not depend on the borders).
        let (nv, nw) = (norm(&t.v), norm(&t.w));
        if nv > 0.0 && nw > 0.0 {
            c = t.v.iter().map(|x| x / nv).collect();
            b = t.w.iter().map(|x| x / nw).collect();
        }
        if step <= tol * (1.0 + norm(&z)) {
            if converged_once || step == 0.0 || res < 1e-12 {
                return finish(ev, z, it + 1, &b, &c);
            }
            converged_once = true;
        }
        if !z.iter().all(|v| v.is_finite()) {
            return None;
        }
    }
    None
}

fn finish<M: System>(
    ev: &mut Evaluator<'_, M>,
    z: Vec<f64>,
    iterations: usize,
    b: &[f64],
    c: &[f64],
) -> Option<LocatedFold> {
    let n = ev.n();
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * (n + 1)];
    ev.f_jac(&z, &mut f, &mut jac);
    let a = state_block(&jac, n);
    let t = fold_test(&a, n, b, c)?;
    let residual = norm(&f).max(t.g.abs());
    let normal_form = fold_normal_form(ev, &z, &t.v, &t.w);
    Some(LocatedFold {
        z,
        iterations,
        residual,
        normal_form,
    })
}

/// MATCONT's fold coefficient `a = ½ pᵀ B(q, q)` with `q = v/‖v‖`, `p = w/(wᵀq)`.
///
/// The sign of `a` depends on the orientation of `q` (`q → −q` gives `p → −p`, `a → −a`); to
/// make it reproducible, `q` is oriented so that its largest-magnitude component is positive.
pub fn fold_normal_form<M: System>(
    ev: &mut Evaluator<'_, M>,
    z: &[f64],
    v: &[f64],
    w: &[f64],
) -> f64 {
    let n = ev.n();
    let nv = norm(v);
    let imax = (0..n).fold(0, |m, i| if v[i].abs() > v[m].abs() { i } else { m });
    let sgn = if v[imax] < 0.0 { -1.0 } else { 1.0 };
    let mut q: Vec<f64> = v.iter().map(|x| sgn * x / nv).collect();
    let wq = dot(w, &q);
    let p: Vec<f64> = w.iter().map(|x| x / wq).collect();
    q.push(0.0);
    let mut bqq = vec![0.0; n];
    ev.d2(z, &q, &q, &mut bqq);
    0.5 * dot(&p, &bqq)
}
