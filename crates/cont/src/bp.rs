//! Branch points located to round-off: Newton on the extended system MATCONT uses for BP
//! location (Govaerts, *Numerical Bifurcation Analysis of Equilibria*, SIAM 2000, §4.4),
//!
//! ```text
//! F(x, p) + b ψ = 0,   F_xᵀ ψ = 0,   ψᵀ F_p = 0,   ψᵀψ − 1 = 0,
//! ```
//!
//! in the `2n + 2` unknowns `(x, p, b, ψ)`; `b = 0` at the solution and `ψ` is the left null
//! vector of `F_z = [F_x F_p]`. The system is regular at a BP whose bifurcation equation has two
//! distinct roots, where a location along the branch is not: there the corrector works against a
//! singular `F_z` and leaves the point at about `√tol` of the scale. Its derivatives need
//! `ψᵀ D²F[e_j, e_k]`, from hyper-dual numbers.

use skidpad_core::linalg::{norm, svd, Lu};
use skidpad_core::{Evaluator, System};

/// A branch point located by [`locate_bp`].
#[derive(Debug, Clone)]
pub struct LocatedBp {
    /// `z = (x, p)` at the point.
    pub z: Vec<f64>,
    /// The left null vector `ψ` of `F_z`, unit.
    pub psi: Vec<f64>,
    /// Newton iterations used.
    pub iterations: usize,
    /// Largest residual of the extended system at the solution.
    pub residual: f64,
}

/// Newton on the extended BP system from `z0` (a point found by the sign change of the BP test
/// along the branch); `ψ` starts as the left singular vector of the smallest singular value of
/// `F_z`. `None` when it does not converge in `max_iter` iterations or moves farther than
/// `max_move` from `z0`.
pub fn locate_bp<M: System>(
    ev: &mut Evaluator<'_, M>,
    z0: &[f64],
    tol: f64,
    max_iter: usize,
    max_move: f64,
) -> Option<LocatedBp> {
    let n = ev.n();
    let m = n + 1;
    let size = 2 * n + 2;
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * m];
    ev.f_jac(z0, &mut f, &mut jac);
    let d = svd(&jac, n, m)?;
    let mut psi = d.u[n - 1].clone();
    let mut z = z0.to_vec();
    let mut b = 0.0;
    let mut d2 = vec![0.0; n];
    let mut e = vec![vec![0.0; m]; m];
    for (k, ek) in e.iter_mut().enumerate() {
        ek[k] = 1.0;
    }
    let scale = d.s[0].max(1e-300);
    for it in 1..=max_iter {
        ev.f_jac(&z, &mut f, &mut jac);
        // H[j][k] = ψᵀ D²F[e_j, e_k], symmetric.
        let mut h = vec![0.0; m * m];
        for j in 0..m {
            for k in j..m {
                ev.d2(&z, &e[j], &e[k], &mut d2);
                let v: f64 = psi.iter().zip(&d2).map(|(a, b)| a * b).sum();
                h[j * m + k] = v;
                h[k * m + j] = v;
            }
        }
        // Residual G and Jacobian DG in the unknowns (z, b, ψ).
        let mut g = vec![0.0; size];
        let mut dg = vec![0.0; size * size];
        for i in 0..n {
            g[i] = f[i] + b * psi[i];
            for k in 0..m {
                dg[i * size + k] = jac[i * m + k];
            }
            dg[i * size + m] = psi[i];
            dg[i * size + m + 1 + i] = b;
        }
        for j in 0..m {
            // Rows n..n+m: (F_zᵀ ψ)_j for j < n (F_xᵀψ) and j = n (ψᵀF_p).
            let row = n + j;
            g[row] = (0..n).map(|i| psi[i] * jac[i * m + j]).sum();
            for k in 0..m {
                dg[row * size + k] = h[j * m + k];
            }
            for i in 0..n {
                dg[row * size + m + 1 + i] = jac[i * m + j];
            }
        }
        let last = size - 1;
        g[last] = psi.iter().map(|v| v * v).sum::<f64>() - 1.0;
        for i in 0..n {
            dg[last * size + m + 1 + i] = 2.0 * psi[i];
        }
        let res = g.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let mut step = g.iter().map(|v| -v).collect::<Vec<_>>();
        if !Lu::new(dg, size).solve_in_place(&mut step) {
            return None;
        }
        for k in 0..m {
            z[k] += step[k];
        }
        b += step[m];
        for i in 0..n {
            psi[i] += step[m + 1 + i];
        }
        let dz = norm(&step[..m]);
        let moved: Vec<f64> = z.iter().zip(z0).map(|(a, b)| a - b).collect();
        let far = norm(&moved).partial_cmp(&max_move) != Some(std::cmp::Ordering::Less);
        if far || z.iter().any(|v| !v.is_finite()) {
            return None;
        }
        if dz <= tol * (1.0 + norm(&z)) && res <= 1e-9 * scale.max(1.0) {
            ev.f(&z, &mut f);
            return Some(LocatedBp {
                residual: norm(&f).max(b.abs()),
                z,
                psi,
                iterations: it,
            });
        }
    }
    None
}
