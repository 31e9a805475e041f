//! Small dense linear algebra for the corrector and the test functions.
//!
//! The systems solved here are tiny (`n + 1` unknowns with `n` the number of states, two or a
//! handful for vehicle models) and are solved thousands of times per diagram. A general-purpose
//! library pays more in allocation and dispatch than the O(n³) work costs at this size, so the
//! LU factorisation with partial pivoting is written here (about forty lines, checked against
//! faer in the tests). Eigenvalues of general matrices come from faer; only the 1×1 and 2×2
//! cases use the closed form, for the same reason.

use serde::{Deserialize, Serialize};

/// A complex eigenvalue `re + i·im`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Eigenvalue {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Eigenvalue {
    /// `[re, im]`, the form used in JSON output.
    pub fn pair(&self) -> [f64; 2] {
        [self.re, self.im]
    }
}

/// Row-major square matrix factorised in place by LU with partial pivoting.
#[derive(Debug, Clone)]
pub struct Lu {
    n: usize,
    a: Vec<f64>,
    /// LAPACK-style interchanges: at step `k` rows `k` and `piv[k]` were swapped.
    piv: Vec<usize>,
    /// Reciprocals of the pivots (the solve multiplies by them).
    rdiag: Vec<f64>,
    sign: f64,
    singular: bool,
}

impl Lu {
    /// Factorises the row-major `n × n` matrix `a`.
    ///
    /// # Panics
    /// When `a.len() != n²`.
    pub fn new(a: Vec<f64>, n: usize) -> Self {
        let mut lu = Self {
            n,
            a,
            piv: Vec::with_capacity(n),
            rdiag: Vec::with_capacity(n),
            sign: 1.0,
            singular: false,
        };
        lu.factor();
        lu
    }

    /// Re-factorises with the entries of `a` (of size `n × n`), reusing the storage.
    ///
    /// # Panics
    /// When `a.len() != n²`.
    pub fn refactor(&mut self, a: &[f64], n: usize) {
        self.n = n;
        self.a.clear();
        self.a.extend_from_slice(a);
        self.factor();
    }

    fn factor(&mut self) {
        let n = self.n;
        assert_eq!(self.a.len(), n * n, "an n × n matrix");
        self.piv.clear();
        self.piv.resize(n, 0);
        self.rdiag.clear();
        self.rdiag.resize(n, f64::NAN);
        // The sizes of vehicle models' corrector systems get their own copies of the loops,
        // with the size a constant (unrolled, no bounds checks); the same operations in the
        // same order as for any size.
        let (sign, singular) = match n {
            2 => factor_in(&mut self.a, &mut self.piv, &mut self.rdiag, 2),
            3 => factor_in(&mut self.a, &mut self.piv, &mut self.rdiag, 3),
            4 => factor_in(&mut self.a, &mut self.piv, &mut self.rdiag, 4),
            5 => factor_in(&mut self.a, &mut self.piv, &mut self.rdiag, 5),
            _ => factor_in(&mut self.a, &mut self.piv, &mut self.rdiag, n),
        };
        self.sign = sign;
        self.singular = singular;
    }

    /// True when a zero (or non-finite) pivot was met.
    pub fn is_singular(&self) -> bool {
        self.singular
    }

    /// Determinant of the factorised matrix.
    pub fn det(&self) -> f64 {
        let mut d = self.sign;
        for k in 0..self.n {
            d *= self.a[k * self.n + k];
        }
        d
    }

    /// Solves `A x = b`; `None` when the matrix is singular or the result is not finite.
    pub fn solve(&self, b: &[f64]) -> Option<Vec<f64>> {
        let mut x = b.to_vec();
        self.solve_in_place(&mut x).then_some(x)
    }

    /// Solves `A x = b` in place (`b` becomes `x`; no allocation, no scratch: the row
    /// interchanges are applied to `b` in the order they were made); false when the matrix is
    /// singular or the result is not finite.
    ///
    /// # Panics
    /// When `b.len()` is not the matrix's size.
    pub fn solve_in_place(&self, b: &mut [f64]) -> bool {
        if self.singular {
            return false;
        }
        let n = self.n;
        assert_eq!(b.len(), n, "a right-hand side of n entries");
        match n {
            2 => solve_in(&self.a, &self.piv, &self.rdiag, &mut b[..2], 2),
            3 => solve_in(&self.a, &self.piv, &self.rdiag, &mut b[..3], 3),
            4 => solve_in(&self.a, &self.piv, &self.rdiag, &mut b[..4], 4),
            5 => solve_in(&self.a, &self.piv, &self.rdiag, &mut b[..5], 5),
            _ => solve_in(&self.a, &self.piv, &self.rdiag, &mut b[..n], n),
        }
    }
}

/// LU with partial pivoting of the row-major `n × n` matrix `a` in place, the interchanges
/// into `piv` (`piv.len() == n`) and the pivots' reciprocals into `rdiag`; returns the
/// determinant's sign and whether a pivot was zero or not finite. Inlined into each call so
/// that a constant `n` unrolls it.
///
/// As LAPACK's `dgetf2`, the column below a pivot is scaled by the pivot's reciprocal (one
/// division per column, not one per entry) unless the pivot is below the smallest normal
/// number, where the reciprocal would overflow.
#[inline(always)]
fn factor_in(a: &mut [f64], piv: &mut [usize], rdiag: &mut [f64], n: usize) -> (f64, bool) {
    let a = &mut a[..n * n];
    let piv = &mut piv[..n];
    let rdiag = &mut rdiag[..n];
    let mut sign = 1.0;
    let mut singular = false;
    // The largest |entry| in four interleaved maxima (the same value as one running maximum:
    // max is exact and skips NaN either way), a chain a quarter as long.
    let mut lanes = [0.0_f64; 4];
    for (j, v) in a.iter().enumerate() {
        lanes[j % 4] = lanes[j % 4].max(v.abs());
    }
    let scale = lanes[0]
        .max(lanes[1])
        .max(lanes[2].max(lanes[3]))
        .max(f64::MIN_POSITIVE);
    for k in 0..n {
        piv[k] = k;
        let mut p = k;
        let mut best = a[k * n + k].abs();
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if best.is_nan() || best <= 1e-300 * scale || !best.is_finite() {
            singular = true;
            continue;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            piv[k] = p;
            sign = -sign;
        }
        let d = a[k * n + k];
        let rd = 1.0 / d;
        rdiag[k] = rd;
        let tiny = d.abs() < f64::MIN_POSITIVE;
        for i in k + 1..n {
            let l = if tiny {
                a[i * n + k] / d
            } else {
                a[i * n + k] * rd
            };
            a[i * n + k] = l;
            if l != 0.0 {
                for j in k + 1..n {
                    a[i * n + j] -= l * a[k * n + j];
                }
            }
        }
    }
    (sign, singular)
}

/// Solves with the factors of [`factor_in`]: `x` (of length `n`) goes from `b` to the
/// solution, multiplied by the pivots' reciprocals `rdiag` (a chain of products instead of
/// one of divisions; divided where a pivot is below the smallest normal number). Inlined
/// into each call so that a constant `n` unrolls it.
#[inline(always)]
fn solve_in(a: &[f64], piv: &[usize], rdiag: &[f64], x: &mut [f64], n: usize) -> bool {
    let a = &a[..n * n];
    let rdiag = &rdiag[..n];
    for (k, &p) in piv[..n].iter().enumerate() {
        x.swap(k, p);
    }
    for i in 0..n {
        let mut s = x[i];
        for j in 0..i {
            s -= a[i * n + j] * x[j];
        }
        x[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for j in i + 1..n {
            s -= a[i * n + j] * x[j];
        }
        let d = a[i * n + i];
        x[i] = if d.abs() < f64::MIN_POSITIVE {
            s / d
        } else {
            s * rdiag[i]
        };
    }
    x.iter().all(|v| v.is_finite())
}

/// The state block `∂F/∂x` (`n × n`) of a row-major `n × (n + 1)` Jacobian `∂F/∂(x, p)`.
pub fn state_block(jac: &[f64], n: usize) -> Vec<f64> {
    let mut a = vec![0.0; n * n];
    state_block_into(jac, n, &mut a);
    a
}

/// [`state_block`] into `out` (`n × n`, overwritten).
pub fn state_block_into(jac: &[f64], n: usize, out: &mut [f64]) {
    for i in 0..n {
        out[i * n..i * n + n].copy_from_slice(&jac[i * (n + 1)..i * (n + 1) + n]);
    }
}

/// Transpose of a row-major `n × n` matrix.
pub fn transpose(a: &[f64], n: usize) -> Vec<f64> {
    let mut t = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            t[j * n + i] = a[i * n + j];
        }
    }
    t
}

/// Euclidean norm.
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Dot product.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A unit vector spanning the null space of the nearly singular row-major `n × n` matrix `a`
/// (for a null space of higher dimension, some unit vector in it), by three steps of inverse
/// iteration with a shift of `10⁻¹⁰ max|aᵢⱼ|`. `None` when the shifted matrix is singular to
/// working precision or a result is not finite.
pub fn null_vector(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let scale = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if n == 0 || !scale.is_finite() {
        return None;
    }
    if scale == 0.0 {
        // The zero matrix: every vector is a null vector.
        let mut e = vec![0.0; n];
        e[0] = 1.0;
        return Some(e);
    }
    let shift = 1e-10 * scale;
    let mut m = a.to_vec();
    for i in 0..n {
        m[i * n + i] -= shift;
    }
    let lu = Lu::new(m, n);
    // A start vector with no special structure.
    let mut v: Vec<f64> = (0..n).map(|i| 1.0 + 0.37 * i as f64).collect();
    for _ in 0..3 {
        if !lu.solve_in_place(&mut v) {
            return None;
        }
        let nv = norm(&v);
        if !(nv.is_finite() && nv > 0.0) {
            return None;
        }
        v.iter_mut().for_each(|x| *x /= nv);
    }
    // Only a vector the matrix (nearly) annihilates is a null vector.
    let av = (0..n)
        .map(|i| (0..n).map(|j| a[i * n + j] * v[j]).sum::<f64>().powi(2))
        .sum::<f64>()
        .sqrt();
    (av <= 1e-6 * scale * n as f64).then_some(v)
}

/// A full singular value decomposition `A = U Σ Vᵀ` of a row-major `rows × cols` matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Svd {
    /// Singular values, non-increasing (`min(rows, cols)` of them).
    pub s: Vec<f64>,
    /// Left singular vectors, the columns of `U` (`rows` vectors of length `rows`).
    pub u: Vec<Vec<f64>>,
    /// Right singular vectors, the columns of `V` (`cols` vectors of length `cols`): those past
    /// `min(rows, cols)` span the null space that the shape forces.
    pub v: Vec<Vec<f64>>,
}

/// The full SVD of the row-major `rows × cols` matrix `a` (faer). `None` for a non-finite entry
/// or when the iteration fails. Used where a null space may have dimension two (branch points),
/// which inverse iteration ([`null_vector`]) cannot resolve.
pub fn svd(a: &[f64], rows: usize, cols: usize) -> Option<Svd> {
    if a.len() != rows * cols || a.iter().any(|v| !v.is_finite()) || rows == 0 || cols == 0 {
        return None;
    }
    let m = faer::Mat::<f64>::from_fn(rows, cols, |i, j| a[i * cols + j]);
    let d = m.svd().ok()?;
    let (u, v, s) = (d.U(), d.V(), d.S());
    let k = rows.min(cols);
    let mut out = Svd {
        s: (0..k).map(|i| s[i]).collect(),
        u: (0..rows)
            .map(|j| (0..rows).map(|i| u[(i, j)]).collect())
            .collect(),
        v: (0..cols)
            .map(|j| (0..cols).map(|i| v[(i, j)]).collect())
            .collect(),
    };
    // faer returns them non-increasing; sort defensively so that callers can rely on it.
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&x, &y| out.s[y].total_cmp(&out.s[x]));
    if order.iter().enumerate().any(|(i, &o)| i != o) {
        let (s0, u0, v0) = (out.s.clone(), out.u.clone(), out.v.clone());
        for (i, &o) in order.iter().enumerate() {
            out.s[i] = s0[o];
            out.u[i] = u0[o].clone();
            out.v[i] = v0[o].clone();
        }
    }
    out.s.iter().all(|x| x.is_finite()).then_some(out)
}

/// Eigenvalues of the row-major `n × n` matrix `a`, sorted by decreasing real part.
///
/// Returns `None` when the matrix holds a non-finite entry or the QR iteration fails.
pub fn eigenvalues(a: &[f64], n: usize) -> Option<Vec<Eigenvalue>> {
    if a.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut ev = match n {
        0 => Vec::new(),
        1 => vec![Eigenvalue { re: a[0], im: 0.0 }],
        2 => {
            // Closed form, written to avoid cancellation in the real case.
            let (p, q, r, s) = (a[0], a[1], a[2], a[3]);
            let half_tr = 0.5 * (p + s);
            let half_diff = 0.5 * (p - s);
            let disc = half_diff * half_diff + q * r;
            if disc >= 0.0 {
                let sq = disc.sqrt();
                let l1 = if half_tr >= 0.0 {
                    half_tr + sq
                } else {
                    half_tr - sq
                };
                let det = p * s - q * r;
                let l2 = if l1 != 0.0 { det / l1 } else { half_tr - sq };
                vec![
                    Eigenvalue { re: l1, im: 0.0 },
                    Eigenvalue { re: l2, im: 0.0 },
                ]
            } else {
                let w = (-disc).sqrt();
                vec![
                    Eigenvalue { re: half_tr, im: w },
                    Eigenvalue {
                        re: half_tr,
                        im: -w,
                    },
                ]
            }
        }
        _ => {
            let m = faer::Mat::<f64>::from_fn(n, n, |i, j| a[i * n + j]);
            m.eigenvalues()
                .ok()?
                .into_iter()
                .map(|c| Eigenvalue { re: c.re, im: c.im })
                .collect()
        }
    };
    ev.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    Some(ev)
}

/// Solves the Lyapunov equation `P A + Aᵀ P = −Q` (row-major `n × n`) through its Kronecker
/// form `(I ⊗ Aᵀ + Aᵀ ⊗ I) vec P = −vec Q` (`n² × n²`, for the small systems of controller
/// design) and returns `P` symmetrised; `None` when the Kronecker matrix is singular (`A` has
/// two eigenvalues summing to zero) or the result is not finite.
pub fn lyapunov(a: &[f64], q: &[f64], n: usize) -> Option<Vec<f64>> {
    let m = n * n;
    let mut big = vec![0.0; m * m];
    // (PA)_ij = Σ_k P_ik A_kj ; (AᵀP)_ij = Σ_k A_ki P_kj, with P_ij at index i n + j.
    for i in 0..n {
        for j in 0..n {
            let row = i * n + j;
            for k in 0..n {
                big[row * m + i * n + k] += a[k * n + j];
                big[row * m + k * n + j] += a[k * n + i];
            }
        }
    }
    let rhs: Vec<f64> = q.iter().map(|v| -v).collect();
    let p = Lu::new(big, m).solve(&rhs)?;
    let mut ps = vec![0.0; m];
    for i in 0..n {
        for j in 0..n {
            ps[i * n + j] = 0.5 * (p[i * n + j] + p[j * n + i]);
        }
    }
    Some(ps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svd_reconstructs_and_finds_a_two_dimensional_null_space() {
        // Rank one 2 × 3: a null space of dimension two, a left null vector (0, 1).
        let a = [0.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        let d = svd(&a, 2, 3).unwrap();
        assert!((d.s[0] - 1.0).abs() < 1e-15 && d.s[1].abs() < 1e-15);
        for v in &d.v[1..] {
            assert!(v[1].abs() < 1e-15, "null vector {v:?}");
        }
        assert!((d.u[1][1].abs() - 1.0).abs() < 1e-15);
        // A = Σ s_k u_k v_kᵀ for a full-rank matrix.
        let b = [1.0, 2.0, 3.0, -1.0, 0.5, 4.0];
        let d = svd(&b, 2, 3).unwrap();
        for i in 0..2 {
            for j in 0..3 {
                let r: f64 = (0..2).map(|k| d.s[k] * d.u[k][i] * d.v[k][j]).sum();
                assert!((r - b[i * 3 + j]).abs() < 1e-13);
            }
        }
        assert!(svd(&[f64::NAN], 1, 1).is_none());
    }

    #[test]
    fn lu_solves_and_det_match_faer() {
        let n = 4;
        let a: Vec<f64> = (0..n * n)
            .map(|k| ((k * 7919 % 23) as f64 - 11.0) / 3.0 + if k % 5 == 0 { 4.0 } else { 0.0 })
            .collect();
        let b: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
        let lu = Lu::new(a.clone(), n);
        let x = lu.solve(&b).unwrap();
        for i in 0..n {
            let r: f64 = (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>() - b[i];
            assert!(r.abs() < 1e-12, "residual {r}");
        }
        let m = faer::Mat::<f64>::from_fn(n, n, |i, j| a[i * n + j]);
        let d = m.determinant();
        assert!((lu.det() - d).abs() < 1e-10 * d.abs().max(1.0));
    }

    #[test]
    fn null_vector_of_a_rank_deficient_matrix() {
        // Rows 1 and 3 are multiples: the null space is spanned by (1, −2, 1) / √6.
        let a = [1.0, 1.0, 1.0, 2.0, 1.0, 0.0, 2.0, 2.0, 2.0];
        let v = null_vector(&a, 3).unwrap();
        let e = [1.0, -2.0, 1.0].map(|x: f64| x / 6f64.sqrt());
        let s = dot(&v, &e).signum();
        for (x, y) in v.iter().zip(e) {
            assert!((x - s * y).abs() < 1e-12, "{v:?}");
        }
    }

    #[test]
    fn null_vectors_of_the_zero_matrix_and_none_of_a_regular_one() {
        assert_eq!(null_vector(&[0.0; 4], 2), Some(vec![1.0, 0.0]));
        assert_eq!(null_vector(&[2.0, 0.0, 0.0, 3.0], 2), None);
    }

    #[test]
    fn singular_detected() {
        let lu = Lu::new(vec![1.0, 2.0, 2.0, 4.0], 2);
        assert!(lu.solve(&[1.0, 1.0]).is_none() || lu.is_singular());
        assert!(lu.det().abs() < 1e-14);
    }

    #[test]
    fn closed_form_2x2_matches_faer() {
        let cases = [
            [1.0, 2.0, 3.0, 4.0],
            [-1.0, 5.0, -2.0, -1.0],
            [0.0, 1.0, -1.0, 0.0],
            [1e-9, 1.0, 1.0, 1e-9],
        ];
        for a in cases {
            let ours = eigenvalues(&a, 2).unwrap();
            let m = faer::Mat::<f64>::from_fn(2, 2, |i, j| a[i * 2 + j]);
            let mut theirs: Vec<_> = m.eigenvalues().unwrap();
            theirs.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
            for (o, t) in ours.iter().zip(theirs) {
                assert!(
                    (o.re - t.re).abs() < 1e-12 && (o.im - t.im).abs() < 1e-12,
                    "{a:?}"
                );
            }
        }
    }
}
