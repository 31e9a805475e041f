//! The corrector: Newton on the pseudo-arclength hyperplane, the chord variant that reuses one
//! factorisation, and the projection of a point onto the curve.

use super::{Palc, Tests};
use crate::branch::Point;
use skidpad_core::linalg::{norm, Lu};
use skidpad_core::{Evaluator, System};

impl<'a, M: System> Palc<'a, M> {
    /// PALC corrector: Newton on `F(y) = 0`, `tau·(y − anchor) = s` from `guess`. On success
    /// `self.f`, `self.jac` hold the values at the solution. Returns the iteration count.
    pub(super) fn correct(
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
    pub(super) fn correct_chord(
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
        let mut y = std::mem::take(&mut self.spare_z);
        y.clear();
        y.extend_from_slice(guess);
        let mut f = std::mem::take(&mut self.f);
        let mut rhs = std::mem::take(&mut self.scratch[3]);
        rhs.clear();
        rhs.resize(m, 0.0);
        let out = self.chord_iterations(&mut y, &mut f, &mut rhs, anchor, tau, s, tol, max_iter);
        self.f = f;
        self.scratch[3] = rhs;
        out.map(|it| (y, it))
    }

    /// The iterations of [`Palc::correct_chord`] on `y`, with `f` and `rhs` as scratch.
    #[allow(clippy::too_many_arguments)]
    fn chord_iterations(
        &mut self,
        y: &mut [f64],
        f: &mut [f64],
        rhs: &mut [f64],
        anchor: &[f64],
        tau: &[f64],
        s: f64,
        tol: f64,
        max_iter: usize,
    ) -> Option<usize> {
        let n = self.n;
        let mut last_step = f64::INFINITY;
        for it in 0..=max_iter {
            self.ev.f(y, f);
            let res = norm(f);
            if !res.is_finite() {
                return None;
            }
            if res <= tol && last_step <= tol * (1.0 + norm(y)) {
                self.ev.f_jac(y, f, &mut self.jac);
                return Some(it);
            }
            // Divergence or slow contraction: leave it to full Newton.
            if it == max_iter || (it > 1 && last_step > 1e-1 * s.abs().max(1e-12)) {
                break;
            }
            rhs[..n].copy_from_slice(f);
            rhs[n] = tau
                .iter()
                .zip(y.iter())
                .zip(anchor)
                .map(|((t, a), b)| t * (a - b))
                .sum::<f64>()
                - s;
            if !self.lu.solve_in_place(rhs) {
                break;
            }
            for (yi, di) in y.iter_mut().zip(rhs.iter()) {
                *yi -= di;
            }
            last_step = norm(rhs);
            self.newton_iterations += 1;
        }
        None
    }

    /// Point on the secant family `tau_a·(y − z_a) = s`, with its tangent and test values.
    pub(super) fn point_at(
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
    // One matrix, right-hand side and factorisation for all iterations.
    let mut big = vec![0.0; m * m];
    let mut rhs = vec![0.0; m];
    let mut lu: Option<Lu> = None;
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
        big[..n * m].copy_from_slice(jac);
        big[n * m..].copy_from_slice(normal);
        let lu = match &mut lu {
            Some(lu) => {
                lu.refactor(&big, m);
                lu
            }
            None => lu.insert(Lu::new(big.clone(), m)),
        };
        rhs[..n].copy_from_slice(f);
        rhs[n] = normal
            .iter()
            .zip(y.iter().zip(anchor))
            .map(|(t, (a, b))| t * (a - b))
            .sum::<f64>()
            - s;
        let hyperplane = rhs[n];
        if !lu.solve_in_place(&mut rhs) {
            return (res <= tol && hyperplane.abs() <= tol * scale).then_some((y, it));
        }
        for (yi, di) in y.iter_mut().zip(&rhs) {
            *yi -= di;
        }
        last_step = norm(&rhs);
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
