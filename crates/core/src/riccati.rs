//! The continuous algebraic Riccati equation (CARE) of linear-quadratic regulator design:
//!
//! ```text
//! AᵀX + XA − X B R⁻¹ Bᵀ X + Q = 0,   K = R⁻¹ Bᵀ X,   u = −K x
//! ```
//!
//! for the small systems of controller design (a handful of states). No well-kept Rust crate
//! offers a CARE solver (the control crates on crates.io are unmaintained or wrap SLICOT
//! through Fortran, which this project does not build), so it is written here: the matrix sign
//! function of the Hamiltonian (Roberts 1971; with determinant scaling, Byers 1987) gives the
//! stabilising solution, then Newton–Kleinman steps (Kleinman 1968: one Lyapunov solve each)
//! polish it to round-off. The Lyapunov equations are solved through their Kronecker form
//! ([`crate::linalg::lyapunov`], `n² × n²`, fine for `n ≤ 8`).
//!
//! ```
//! use skidpad_core::riccati::care;
//! // The double integrator with Q = I, R = 1: X = [[√3, 1], [1, √3]], K = [1, √3].
//! let s = care(&[0.0, 1.0, 0.0, 0.0], &[0.0, 1.0], &[1.0, 0.0, 0.0, 1.0], &[1.0], 2, 1).unwrap();
//! assert!((s.k[1] - 3f64.sqrt()).abs() < 1e-12);
//! ```

use crate::linalg::{eigenvalues, lyapunov, Lu};

/// Why a Riccati equation has no stabilising solution here.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// Sizes do not fit, or an entry is not finite.
    #[error("LQR design: {0}")]
    Input(&'static str),
    /// `R` is not symmetric positive definite.
    #[error("LQR design: R must be symmetric positive definite")]
    R,
    /// The Hamiltonian has eigenvalues on the imaginary axis (the pair `(A, B)` is not
    /// stabilisable or `(Q, A)` not detectable) or the iteration did not converge.
    #[error("LQR design: no stabilising solution of the Riccati equation found ((A, B) not stabilisable, (Q, A) not detectable, or the weights too badly scaled)")]
    NoSolution,
    /// The solution found does not satisfy the equation to round-off.
    #[error("LQR design: Riccati residual {residual:e} after refinement (the weights may be too badly scaled)")]
    Residual {
        /// Relative residual `‖AᵀX + XA − XBR⁻¹BᵀX + Q‖ / (‖Q‖ + 2‖A‖‖X‖)`.
        residual: f64,
    },
}

/// The stabilising solution of a CARE.
#[derive(Debug, Clone, PartialEq)]
pub struct Care {
    /// `X` (`n × n`, row-major, symmetric positive semidefinite).
    pub x: Vec<f64>,
    /// The gain `K = R⁻¹BᵀX` (`m × n`, row-major).
    pub k: Vec<f64>,
    /// Relative residual of the equation at `X`.
    pub residual: f64,
    /// Largest real part of the eigenvalues of `A − BK` (negative).
    pub closed_loop_abscissa: f64,
}

fn matmul(a: &[f64], b: &[f64], n: usize, k: usize, m: usize) -> Vec<f64> {
    let mut c = vec![0.0; n * m];
    for i in 0..n {
        for l in 0..k {
            let a_il = a[i * k + l];
            for j in 0..m {
                c[i * m + j] += a_il * b[l * m + j];
            }
        }
    }
    c
}

fn transpose(a: &[f64], rows: usize, cols: usize) -> Vec<f64> {
    let mut t = vec![0.0; rows * cols];
    for i in 0..rows {
        for j in 0..cols {
            t[j * rows + i] = a[i * cols + j];
        }
    }
    t
}

fn inverse(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let lu = Lu::new(a.to_vec(), n);
    let mut inv = vec![0.0; n * n];
    for j in 0..n {
        let mut e = vec![0.0; n];
        e[j] = 1.0;
        if !lu.solve_in_place(&mut e) {
            return None;
        }
        for i in 0..n {
            inv[i * n + j] = e[i];
        }
    }
    Some(inv)
}

fn norm1(a: &[f64]) -> f64 {
    a.iter().map(|v| v.abs()).sum()
}

/// The CARE residual `AᵀX + XA − X G X + Q` with `G = B R⁻¹ Bᵀ`.
fn residual(a: &[f64], g: &[f64], q: &[f64], x: &[f64], n: usize) -> Vec<f64> {
    let at = transpose(a, n, n);
    let atx = matmul(&at, x, n, n, n);
    let xa = matmul(x, a, n, n, n);
    let xgx = matmul(&matmul(x, g, n, n, n), x, n, n, n);
    (0..n * n).map(|i| atx[i] + xa[i] - xgx[i] + q[i]).collect()
}

/// The stabilising solution of `AᵀX + XA − XBR⁻¹BᵀX + Q = 0` for row-major `A` (`n × n`),
/// `B` (`n × m`), symmetric `Q ⪰ 0` (`n × n`) and `R ≻ 0` (`m × m`), with the gain
/// `K = R⁻¹BᵀX`. See the [module docs](self) for the method.
pub fn care(
    a: &[f64],
    b: &[f64],
    q: &[f64],
    r: &[f64],
    n: usize,
    m: usize,
) -> Result<Care, RiccatiError> {
    if n == 0 || m == 0 || n > 8 {
        return Err(RiccatiError::Input(
            "expected 1 to 8 states and at least one input",
        ));
    }
    if a.len() != n * n || b.len() != n * m || q.len() != n * n || r.len() != m * m {
        return Err(RiccatiError::Input("matrix sizes do not fit n and m"));
    }
    if ![a, b, q, r].iter().all(|s| s.iter().all(|v| v.is_finite())) {
        return Err(RiccatiError::Input("an entry is not finite"));
    }
    for i in 0..m {
        for j in 0..m {
            if (r[i * m + j] - r[j * m + i]).abs() > 1e-12 * norm1(r) {
                return Err(RiccatiError::R);
            }
        }
    }
    let r_eig = eigenvalues(r, m).ok_or(RiccatiError::R)?;
    if r_eig.iter().any(|e| e.re <= 0.0) {
        return Err(RiccatiError::R);
    }
    let r_inv = inverse(r, m).ok_or(RiccatiError::R)?;
    let bt = transpose(b, n, m);
    let g = matmul(&matmul(b, &r_inv, n, m, m), &bt, n, m, n);
    // Hamiltonian H = [[A, −G], [−Q, −Aᵀ]] (2n × 2n).
    let nh = 2 * n;
    let mut z = vec![0.0; nh * nh];
    for i in 0..n {
        for j in 0..n {
            z[i * nh + j] = a[i * n + j];
            z[i * nh + n + j] = -g[i * n + j];
            z[(n + i) * nh + j] = -q[i * n + j];
            z[(n + i) * nh + n + j] = -a[j * n + i];
        }
    }
    // Sign iteration with determinant scaling.
    let mut converged = false;
    for _ in 0..100 {
        let lu = Lu::new(z.clone(), nh);
        if lu.is_singular() {
            return Err(RiccatiError::NoSolution);
        }
        let det = lu.det().abs();
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / nh as f64)
        } else {
            1.0
        };
        let zi = inverse(&z, nh).ok_or(RiccatiError::NoSolution)?;
        let next: Vec<f64> = z
            .iter()
            .zip(&zi)
            .map(|(v, w)| 0.5 * (c * v + w / c))
            .collect();
        let change = norm1(&next.iter().zip(&z).map(|(x, y)| x - y).collect::<Vec<_>>());
        z = next;
        if change <= 1e-12 * norm1(&z) {
            converged = true;
            break;
        }
    }
    if !converged || !z.iter().all(|v| v.is_finite()) {
        return Err(RiccatiError::NoSolution);
    }
    // The stable subspace [I; X] satisfies (W + I)[I; X] = 0: with M = [W12; W22 + I] and
    // N = [W11 + I; W21], M X = −N, solved by the normal equations (refined below).
    let w = |i: usize, j: usize| z[i * nh + j];
    let mut mm = vec![0.0; nh * n];
    let mut nn = vec![0.0; nh * n];
    for i in 0..nh {
        for j in 0..n {
            mm[i * n + j] = w(i, n + j) + if i >= n && i - n == j { 1.0 } else { 0.0 };
            nn[i * n + j] = w(i, j) + if i == j { 1.0 } else { 0.0 };
        }
    }
    let mt = transpose(&mm, nh, n);
    let mtm = matmul(&mt, &mm, n, nh, n);
    let mtn = matmul(&mt, &nn, n, nh, n);
    let lu = Lu::new(mtm, n);
    let mut x = vec![0.0; n * n];
    for j in 0..n {
        let mut col: Vec<f64> = (0..n).map(|i| -mtn[i * n + j]).collect();
        if !lu.solve_in_place(&mut col) {
            return Err(RiccatiError::NoSolution);
        }
        for i in 0..n {
            x[i * n + j] = col[i];
        }
    }
    for i in 0..n {
        for j in 0..i {
            let s = 0.5 * (x[i * n + j] + x[j * n + i]);
            x[i * n + j] = s;
            x[j * n + i] = s;
        }
    }
    // Newton–Kleinman refinement: with K = R⁻¹BᵀX and A_k = A − BK, solve
    // A_kᵀ X + X A_k + Q + KᵀRK = 0. Converges quadratically from a stabilising X.
    let gain = |x: &[f64]| matmul(&matmul(&r_inv, &bt, m, m, n), x, m, n, n);
    for _ in 0..4 {
        let k = gain(&x);
        let bk = matmul(b, &k, n, m, n);
        let ak: Vec<f64> = a.iter().zip(&bk).map(|(p, q)| p - q).collect();
        let krk = matmul(&matmul(&transpose(&k, m, n), r, n, m, m), &k, n, m, n);
        let c: Vec<f64> = q.iter().zip(&krk).map(|(p, q)| p + q).collect();
        match lyapunov(&ak, &c, n) {
            Some(next) => x = next,
            None => break,
        }
    }
    let k = gain(&x);
    let res = residual(a, &g, q, &x, n);
    let scale = norm1(q) + 2.0 * norm1(a) * norm1(&x) + norm1(&g) * norm1(&x).powi(2);
    let rel = norm1(&res) / scale.max(f64::MIN_POSITIVE);
    if !rel.is_finite() || rel > 1e-10 {
        return Err(RiccatiError::Residual { residual: rel });
    }
    let bk = matmul(b, &k, n, m, n);
    let ak: Vec<f64> = a.iter().zip(&bk).map(|(p, q)| p - q).collect();
    let abscissa = eigenvalues(&ak, n)
        .ok_or(RiccatiError::NoSolution)?
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max);
    if abscissa >= 0.0 {
        return Err(RiccatiError::NoSolution);
    }
    Ok(Care {
        x,
        k,
        residual: rel,
        closed_loop_abscissa: abscissa,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar CARE `2aX − b²X²/r + q = 0`: `X = r (a + √(a² + b²q/r)) / b²`, written as
    /// `q / (√(a² + b²q/r) − a)` (no cancellation for `a < 0`).
    #[test]
    fn scalar_closed_form() {
        for (a, b, q, r) in [
            (1.0, 2.0, 3.0, 0.5),
            (-2.0, 0.3, 1e-3, 4.0),
            (0.0, 1.0, 1.0, 1.0),
        ] {
            let s = care(&[a], &[b], &[q], &[r], 1, 1).unwrap();
            let exact = q / ((a * a + b * b * q / r).sqrt() - a);
            assert!(
                (s.x[0] - exact).abs() <= 1e-13 * exact.abs(),
                "{a} {b} {q} {r}"
            );
            assert!((s.k[0] - b * exact / r).abs() <= 1e-12 * (b * exact / r).abs());
        }
    }

    /// Double integrator, `Q = diag(q1, q2)`, `R = 1`: `K = [√q1, √(q2 + 2√q1)]` (closed form).
    #[test]
    fn double_integrator_closed_form() {
        for (q1, q2) in [(1.0, 1.0), (100.0, 0.1), (0.01, 5.0)] {
            let s = care(
                &[0.0, 1.0, 0.0, 0.0],
                &[0.0, 1.0],
                &[q1, 0.0, 0.0, q2],
                &[1.0],
                2,
                1,
            )
            .unwrap();
            let k1 = f64::sqrt(q1);
            let k2 = (q2 + 2.0 * k1).sqrt();
            assert!((s.k[0] - k1).abs() < 1e-12 * k1, "{:?}", s.k);
            assert!((s.k[1] - k2).abs() < 1e-12 * k2, "{:?}", s.k);
            assert!(s.closed_loop_abscissa < 0.0);
        }
    }

    /// An unstable 3-state system with two inputs: the residual is at round-off and the loop is
    /// stable; `X` is symmetric positive definite.
    #[test]
    fn three_states_two_inputs() {
        let a = [0.5, 1.0, 0.0, -1.0, 0.2, 0.3, 0.0, 2.0, -0.4];
        let b = [1.0, 0.0, 0.0, 0.0, 0.5, 1.0];
        let q = [2.0, 0.1, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0, 0.5];
        let r = [1.0, 0.2, 0.2, 2.0];
        let s = care(&a, &b, &q, &r, 3, 2).unwrap();
        assert!(s.residual < 1e-14, "{}", s.residual);
        assert!(s.closed_loop_abscissa < 0.0);
        let e = eigenvalues(&s.x, 3).unwrap();
        assert!(e.iter().all(|e| e.re > 0.0 && e.im == 0.0), "{e:?}");
    }

    #[test]
    fn unstabilisable_and_bad_input() {
        // An unstable mode the input cannot reach.
        let r = care(
            &[1.0, 0.0, 0.0, -1.0],
            &[0.0, 1.0],
            &[1.0, 0.0, 0.0, 1.0],
            &[1.0],
            2,
            1,
        );
        assert!(r.is_err(), "{r:?}");
        assert_eq!(
            care(&[1.0], &[1.0], &[1.0], &[-1.0], 1, 1),
            Err(RiccatiError::R)
        );
        assert!(matches!(
            care(&[1.0], &[1.0, 2.0], &[1.0], &[1.0], 1, 1),
            Err(RiccatiError::Input(_))
        ));
        assert!(matches!(
            care(&[f64::NAN], &[1.0], &[1.0], &[1.0], 1, 1),
            Err(RiccatiError::Input(_))
        ));
    }
}
