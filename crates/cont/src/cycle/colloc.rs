//! Orthogonal collocation of a periodic orbit, as AUTO-07p discretises it.
//!
//! Time is scaled to `t ∈ [0, 1]`, `x' = T F(x, p)`. The mesh `0 = τ₀ < … < τ_N = 1` has `N`
//! intervals (AUTO's NTST); on interval `j` the orbit is the polynomial of degree `m` (NCOL)
//! through `m + 1` equally spaced nodes, and the differential equation holds at the `m` Gauss
//! points. The last node is the first one (periodicity), so the unknowns are `N m` node values,
//! the period `T` and the parameter `p`, and two scalar equations close the system: the integral
//! phase condition `∫ x·x̂' dt = 0` against a reference orbit `x̂` and the pseudo-arclength
//! condition.
//!
//! The Newton systems are solved by condensation of parameters (AUTO's method): on every
//! interval the `m − 1` inner nodes are eliminated (Gaussian elimination with partial pivoting),
//! which leaves `N n + 2` equations in the mesh values, `T` and `p`, solved by dense LU. The
//! same condensed blocks give the Floquet multipliers: eliminating the inner nodes relates the
//! mesh values of neighbouring intervals, `C_L,j x_j + C_R,j x_{j+1} = 0`, so the monodromy
//! matrix of the discretised variational equation is `∏ (−C_R,j⁻¹ C_L,j)`.
//!
//! Written here rather than taken from a crate: no Rust crate does collocation of boundary
//! value problems, and the structure (condensation, monodromy from the same blocks) is the
//! method itself.

use skidpad_core::linalg::Lu;
use skidpad_core::{Evaluator, System};

/// Gauss–Legendre points and weights on `[0, 1]`, by Newton's method on `P_m`.
pub(crate) fn gauss_legendre(m: usize) -> (Vec<f64>, Vec<f64>) {
    let mut z = vec![0.0; m];
    let mut w = vec![0.0; m];
    for i in 0..m {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (m as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // P_m(x) and P_m'(x) by the three-term recurrence
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=m {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pm = if m == 0 { 1.0 } else { p1 };
            let pm1 = if m == 1 { 1.0 } else { p0 };
            dp = m as f64 * (x * pm - pm1) / (x * x - 1.0);
            let dx = pm / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        // map [-1, 1] to [0, 1], ascending
        z[m - 1 - i] = 0.5 * (1.0 + x);
        w[m - 1 - i] = 1.0 / ((1.0 - x * x) * dp * dp);
    }
    (z, w)
}

/// The polynomial basis of one interval: Lagrange polynomials on the nodes `k/m` evaluated
/// (and differentiated) at the Gauss points.
#[derive(Debug, Clone)]
pub(crate) struct Basis {
    /// Collocation degree `m` (NCOL).
    pub m: usize,
    /// Gauss weights on `[0, 1]`.
    pub w: Vec<f64>,
    /// `l[i][k] = ℓ_k(z_i)`, row-major `m × (m + 1)`.
    pub l: Vec<f64>,
    /// `d[i][k] = ℓ_k'(z_i)` (per unit of the interval's local coordinate).
    pub d: Vec<f64>,
}

/// Values of the Lagrange polynomials on the nodes `k/m` at `z`.
pub(crate) fn lagrange(m: usize, z: f64, out: &mut [f64]) {
    for (k, o) in out.iter_mut().enumerate().take(m + 1) {
        let tk = k as f64 / m as f64;
        let mut v = 1.0;
        for l in 0..=m {
            if l != k {
                let tl = l as f64 / m as f64;
                v *= (z - tl) / (tk - tl);
            }
        }
        *o = v;
    }
}

fn lagrange_derivative(m: usize, z: f64, k: usize) -> f64 {
    let node = |i: usize| i as f64 / m as f64;
    let mut sum = 0.0;
    for q in 0..=m {
        if q == k {
            continue;
        }
        let mut v = 1.0 / (node(k) - node(q));
        for l in 0..=m {
            if l != k && l != q {
                v *= (z - node(l)) / (node(k) - node(l));
            }
        }
        sum += v;
    }
    sum
}

impl Basis {
    pub(crate) fn new(m: usize) -> Self {
        let (z, w) = gauss_legendre(m);
        let mut l = vec![0.0; m * (m + 1)];
        let mut d = vec![0.0; m * (m + 1)];
        for i in 0..m {
            lagrange(m, z[i], &mut l[i * (m + 1)..(i + 1) * (m + 1)]);
            for k in 0..=m {
                d[i * (m + 1) + k] = lagrange_derivative(m, z[i], k);
            }
        }
        Self { m, w, l, d }
    }
}

/// The unknowns of the discretised problem: node values (periodic node omitted), `T`, `p`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Unknowns {
    /// `N m` node values of `n` states, node after node.
    pub x: Vec<f64>,
    /// Period.
    pub period: f64,
    /// Free parameter.
    pub param: f64,
}

impl Unknowns {
    pub(crate) fn axpy(&self, s: f64, d: &Unknowns) -> Unknowns {
        Unknowns {
            x: self.x.iter().zip(&d.x).map(|(a, b)| a + s * b).collect(),
            period: self.period + s * d.period,
            param: self.param + s * d.param,
        }
    }
}

/// One bordering row of the Newton system: a linear functional of the unknowns.
#[derive(Debug, Clone)]
pub(crate) struct Border {
    /// Coefficients on the node values (`N m n`).
    pub x: Vec<f64>,
    /// Coefficient on `T`.
    pub period: f64,
    /// Coefficient on `p`.
    pub param: f64,
}

impl Border {
    pub(crate) fn apply(&self, u: &Unknowns) -> f64 {
        self.x.iter().zip(&u.x).map(|(a, b)| a * b).sum::<f64>()
            + self.period * u.period
            + self.param * u.param
    }
}

/// What one interval leaves after its inner nodes are eliminated.
#[derive(Debug, Clone, Default)]
struct Condensed {
    /// Eliminated rows (`(m − 1) n`), each of width `cols`: upper triangular in the inner
    /// block, then the coefficients on the left node, right node, `T`, `p` and the right-hand
    /// sides.
    top: Vec<f64>,
    /// The `n` condensed rows, same layout (zero in the inner block).
    bottom: Vec<f64>,
}

/// The discretisation of one system on one mesh, with its scratch space.
pub(crate) struct Colloc<'a, M: System> {
    pub ev: Evaluator<'a, M>,
    pub basis: Basis,
    pub n: usize,
    /// Mesh `τ₀ = 0 … τ_N = 1`.
    pub mesh: Vec<f64>,
    f: Vec<f64>,
    jac: Vec<f64>,
    xi: Vec<f64>,
    cond: Vec<Condensed>,
}

/// The result of one linear solve: the Newton step (or tangent) for each right-hand side.
pub(crate) struct Solved {
    pub steps: Vec<Unknowns>,
    /// Monodromy matrix of the discretised variational equation (row-major `n × n`), when asked.
    pub monodromy: Option<Vec<f64>>,
}

impl<'a, M: System> Colloc<'a, M> {
    pub(crate) fn new(ev: Evaluator<'a, M>, m: usize, mesh: Vec<f64>) -> Self {
        let n = ev.n();
        Self {
            ev,
            basis: Basis::new(m),
            n,
            mesh,
            f: vec![0.0; n],
            jac: vec![0.0; n * (n + 1)],
            xi: vec![0.0; n + 1],
            cond: Vec::new(),
        }
    }

    /// Number of mesh intervals.
    pub(crate) fn ntst(&self) -> usize {
        self.mesh.len() - 1
    }

    /// Index of node `k` of interval `j` (the node after the last is the first).
    #[inline]
    pub(crate) fn node(&self, j: usize, k: usize) -> usize {
        let i = j * self.basis.m + k;
        if i == self.ntst() * self.basis.m {
            0
        } else {
            i
        }
    }

    /// Values of the orbit (`vals`, `N m n`) at every Gauss point: `N m` vectors of `n`.
    pub(crate) fn at_gauss(&self, x: &[f64]) -> Vec<f64> {
        let (m, n) = (self.basis.m, self.n);
        let mut out = vec![0.0; self.ntst() * m * n];
        for j in 0..self.ntst() {
            for i in 0..m {
                let o = &mut out[(j * m + i) * n..(j * m + i + 1) * n];
                for k in 0..=m {
                    let c = self.basis.l[i * (m + 1) + k];
                    let xn = &x[self.node(j, k) * n..self.node(j, k) * n + n];
                    for a in 0..n {
                        o[a] += c * xn[a];
                    }
                }
            }
        }
        out
    }

    /// Time derivatives `dx/dt` (scaled time) of the orbit at every Gauss point.
    pub(crate) fn derivative_at_gauss(&self, x: &[f64]) -> Vec<f64> {
        let (m, n) = (self.basis.m, self.n);
        let mut out = vec![0.0; self.ntst() * m * n];
        for j in 0..self.ntst() {
            let h = self.mesh[j + 1] - self.mesh[j];
            for i in 0..m {
                let o = &mut out[(j * m + i) * n..(j * m + i + 1) * n];
                for k in 0..=m {
                    let c = self.basis.d[i * (m + 1) + k] / h;
                    let xn = &x[self.node(j, k) * n..self.node(j, k) * n + n];
                    for a in 0..n {
                        o[a] += c * xn[a];
                    }
                }
            }
        }
        out
    }

    /// The functional `u ↦ ∫ u(t)·g(t) dt` (Gauss quadrature) on node values, for `g` given at
    /// the Gauss points: the phase condition (`g = x̂'`) and the orbit part of the inner product.
    pub(crate) fn functional(&self, g: &[f64]) -> Vec<f64> {
        let (m, n) = (self.basis.m, self.n);
        let mut out = vec![0.0; self.ntst() * m * n];
        for j in 0..self.ntst() {
            let h = self.mesh[j + 1] - self.mesh[j];
            for i in 0..m {
                let gi = &g[(j * m + i) * n..(j * m + i + 1) * n];
                let wi = h * self.basis.w[i];
                for k in 0..=m {
                    let c = wi * self.basis.l[i * (m + 1) + k];
                    let node = self.node(j, k);
                    for a in 0..n {
                        out[node * n + a] += c * gi[a];
                    }
                }
            }
        }
        out
    }

    /// `∫ u·v dt + u_T v_T + u_p v_p`: the inner product of the pseudo-arclength condition.
    pub(crate) fn inner(&self, u: &Unknowns, v: &Unknowns) -> f64 {
        let (gu, gv) = (self.at_gauss(&u.x), self.at_gauss(&v.x));
        let (m, n) = (self.basis.m, self.n);
        let mut s = 0.0;
        for j in 0..self.ntst() {
            let h = self.mesh[j + 1] - self.mesh[j];
            for i in 0..m {
                let o = (j * m + i) * n;
                let d: f64 = (0..n).map(|a| gu[o + a] * gv[o + a]).sum();
                s += h * self.basis.w[i] * d;
            }
        }
        s + u.period * v.period + u.param * v.param
    }

    /// The border row of the inner product with `v`.
    pub(crate) fn inner_border(&self, v: &Unknowns) -> Border {
        Border {
            x: self.functional(&self.at_gauss(&v.x)),
            period: v.period,
            param: v.param,
        }
    }

    /// Collocation residuals at `u`; `false` when `F` is not finite.
    pub(crate) fn residual(&mut self, u: &Unknowns, out: &mut Vec<f64>) -> bool {
        let (m, n) = (self.basis.m, self.n);
        out.clear();
        out.resize(self.ntst() * m * n, 0.0);
        for j in 0..self.ntst() {
            let h = self.mesh[j + 1] - self.mesh[j];
            for i in 0..m {
                self.xi.iter_mut().for_each(|v| *v = 0.0);
                let o = (j * m + i) * n;
                for k in 0..=m {
                    let node = self.node(j, k);
                    let (c, d) = (
                        self.basis.l[i * (m + 1) + k],
                        self.basis.d[i * (m + 1) + k] / h,
                    );
                    for a in 0..n {
                        self.xi[a] += c * u.x[node * n + a];
                        out[o + a] += d * u.x[node * n + a];
                    }
                }
                self.xi[n] = u.param;
                self.ev.f(&self.xi, &mut self.f);
                for a in 0..n {
                    out[o + a] -= u.period * self.f[a];
                }
            }
        }
        out.iter().all(|v| v.is_finite())
    }

    /// Solves `J δ = b` for each right-hand side, where `J` is the Jacobian of the collocation
    /// equations at `u` bordered by the rows `borders` (two), and `b = (rhs_colloc, rhs_border)`.
    /// `None` when a factorisation is singular or a value is not finite.
    pub(crate) fn solve(
        &mut self,
        u: &Unknowns,
        borders: [&Border; 2],
        rhs: &[(Vec<f64>, [f64; 2])],
        want_monodromy: bool,
    ) -> Option<Solved> {
        let (m, n, ntst) = (self.basis.m, self.n, self.ntst());
        let nr = rhs.len();
        let ni = (m - 1) * n; // inner unknowns of an interval
        let rows = m * n;
        // local columns: inner | left | right | T | p | rhs…
        let (cl, cr, ct) = (ni, ni + n, ni + 2 * n);
        let cols = ni + 2 * n + 2 + nr;
        let local_col = |k: usize| -> usize {
            if k == 0 {
                cl
            } else if k == m {
                cr
            } else {
                (k - 1) * n
            }
        };
        self.cond.resize(ntst, Condensed::default());
        let mut e = vec![0.0; rows * cols];
        for j in 0..ntst {
            let h = self.mesh[j + 1] - self.mesh[j];
            e.iter_mut().for_each(|v| *v = 0.0);
            for i in 0..m {
                self.xi.iter_mut().for_each(|v| *v = 0.0);
                for k in 0..=m {
                    let node = self.node(j, k);
                    let c = self.basis.l[i * (m + 1) + k];
                    for a in 0..n {
                        self.xi[a] += c * u.x[node * n + a];
                    }
                }
                self.xi[n] = u.param;
                self.ev.f_jac(&self.xi, &mut self.f, &mut self.jac);
                for a in 0..n {
                    let row = &mut e[(i * n + a) * cols..(i * n + a + 1) * cols];
                    for k in 0..=m {
                        let (lk, dk) = (
                            self.basis.l[i * (m + 1) + k],
                            self.basis.d[i * (m + 1) + k] / h,
                        );
                        let c0 = local_col(k);
                        row[c0 + a] += dk;
                        for c in 0..n {
                            row[c0 + c] -= u.period * self.jac[a * (n + 1) + c] * lk;
                        }
                    }
                    row[ct] = -self.f[a];
                    row[ct + 1] = -u.period * self.jac[a * (n + 1) + n];
                    for (q, (b, _)) in rhs.iter().enumerate() {
                        row[ct + 2 + q] = b[(j * m + i) * n + a];
                    }
                }
            }
            if !e.iter().all(|v| v.is_finite()) {
                return None;
            }
            // eliminate the inner block with partial pivoting
            for c in 0..ni {
                let (mut best, mut piv) = (0.0, c);
                for r in c..rows {
                    let v = e[r * cols + c].abs();
                    if v > best {
                        best = v;
                        piv = r;
                    }
                }
                if best == 0.0 {
                    return None;
                }
                if piv != c {
                    for q in 0..cols {
                        e.swap(c * cols + q, piv * cols + q);
                    }
                }
                let d = e[c * cols + c];
                for r in c + 1..rows {
                    let f = e[r * cols + c] / d;
                    if f != 0.0 {
                        for q in c..cols {
                            e[r * cols + q] -= f * e[c * cols + q];
                        }
                    }
                }
            }
            let cd = &mut self.cond[j];
            cd.top.clear();
            cd.top.extend_from_slice(&e[..ni * cols]);
            cd.bottom.clear();
            cd.bottom.extend_from_slice(&e[ni * cols..]);
        }
        // the border rows, with the inner nodes substituted: a_I·I = y·(rhs − T_L L − …) where
        // U_Iᵀ y = a_I; coefficients on the mesh values and (T, p), and their right-hand sides
        let size = ntst * n + 2;
        let mut brow = [vec![0.0; size], vec![0.0; size]];
        let mut brhs = [vec![0.0; nr], vec![0.0; nr]];
        let mut y = vec![0.0; ni];
        for (b, border) in borders.iter().enumerate() {
            let row = &mut brow[b];
            row[ntst * n] = border.period;
            row[ntst * n + 1] = border.param;
            for (q, (_, br)) in rhs.iter().enumerate() {
                brhs[b][q] = br[b];
            }
            for j in 0..ntst {
                let top = &self.cond[j].top;
                // mesh node j (left) coefficient of the border itself
                let left = self.node(j, 0);
                for a in 0..n {
                    row[j * n + a] += border.x[left * n + a];
                }
                for c in 0..ni {
                    let node = self.node(j, 1 + c / n);
                    let mut s = border.x[node * n + c % n];
                    for r in 0..c {
                        s -= top[r * cols + c] * y[r];
                    }
                    y[c] = s / top[c * cols + c];
                }
                let jl = j * n;
                let jr = ((j + 1) % ntst) * n;
                for (r, &yr) in y.iter().enumerate() {
                    if yr == 0.0 {
                        continue;
                    }
                    let tr = &top[r * cols..(r + 1) * cols];
                    for a in 0..n {
                        row[jl + a] -= yr * tr[cl + a];
                        row[jr + a] -= yr * tr[cr + a];
                    }
                    row[ntst * n] -= yr * tr[ct];
                    row[ntst * n + 1] -= yr * tr[ct + 1];
                    for q in 0..nr {
                        brhs[b][q] -= yr * tr[ct + 2 + q];
                    }
                }
            }
        }
        let sols = self.reduced_solve(&brow, &brhs, cols, nr)?;
        let mut steps = Vec::with_capacity(nr);
        for (q, s) in sols.iter().enumerate() {
            let (dt, dp) = (s[ntst * n], s[ntst * n + 1]);
            let mut dx = vec![0.0; ntst * m * n];
            for j in 0..ntst {
                let jl = j * n;
                let jr = ((j + 1) % ntst) * n;
                dx[self.node(j, 0) * n..self.node(j, 0) * n + n].copy_from_slice(&s[jl..jl + n]);
                let top = &self.cond[j].top;
                // back substitution for the inner nodes
                let mut inner = vec![0.0; ni];
                for r in (0..ni).rev() {
                    let tr = &top[r * cols..(r + 1) * cols];
                    let mut v = tr[ct + 2 + q] - tr[ct] * dt - tr[ct + 1] * dp;
                    for a in 0..n {
                        v -= tr[cl + a] * s[jl + a] + tr[cr + a] * s[jr + a];
                    }
                    for c in r + 1..ni {
                        v -= tr[c] * inner[c];
                    }
                    inner[r] = v / tr[r];
                }
                for (c, v) in inner.iter().enumerate() {
                    let node = self.node(j, 1 + c / n);
                    dx[node * n + c % n] = *v;
                }
            }
            if !dx.iter().all(|v| v.is_finite()) || !dt.is_finite() || !dp.is_finite() {
                return None;
            }
            steps.push(Unknowns {
                x: dx,
                period: dt,
                param: dp,
            });
        }
        let monodromy = if want_monodromy {
            Some(self.monodromy(cols, cl, cr)?)
        } else {
            None
        };
        Some(Solved { steps, monodromy })
    }

    /// Solves the reduced system — the condensed rows `C_L,j Y_j + C_R,j Y_{j+1} + C_g,j g = r_j`
    /// (`Y_N = Y_0`) and the two border rows — for the mesh values `Y_j` and `g = (T, p)`, one
    /// solution (`N n + 2` values) per right-hand side.
    ///
    /// The system is cyclic block-bidiagonal with two dense rows and columns; instead of a dense
    /// LU (`(N n)³`) the mesh values are eliminated one after the other (`N n³`), each by
    /// Gaussian elimination with partial pivoting over the `2n` rows that hold it (the rows
    /// accumulated so far and the next interval's), as a banded LU pivots within its band. The
    /// border rows are carried along, and the last `n + 2` equations in `(Y_0, g)` are solved
    /// densely; back substitution gives the rest.
    fn reduced_solve(
        &self,
        brow: &[Vec<f64>; 2],
        brhs: &[Vec<f64>; 2],
        cols: usize,
        nr: usize,
    ) -> Option<Vec<Vec<f64>>> {
        let (m, n, ntst) = (self.basis.m, self.n, self.ntst());
        let ni = (m - 1) * n;
        let (cl, cr, ct) = (ni, ni + n, ni + 2 * n);
        // work rows: [Y_j (n) | Y_0 (n) | Y_{j+1} (n) | T, p | rhs (nr)]
        let w = 3 * n + 2 + nr;
        let (oj, o0, on, og, or) = (0, n, 2 * n, 3 * n, 3 * n + 2);
        let bottom = |j: usize, a: usize| &self.cond[j].bottom[a * cols..(a + 1) * cols];
        // the accumulated block: interval 0's rows, in Y_0 and Y_1
        let mut acc = vec![0.0; n * w];
        for a in 0..n {
            let src = bottom(0, a);
            let row = &mut acc[a * w..(a + 1) * w];
            row[o0..o0 + n].copy_from_slice(&src[cl..cl + n]);
            // Y_1 is the next to eliminate
            row[oj..oj + n].copy_from_slice(&src[cr..cr + n]);
            row[og..og + 2 + nr].copy_from_slice(&src[ct..ct + 2 + nr]);
        }
        // the border rows in the same layout, their Y_1 coefficients in the Y_j slot
        let mut bw = vec![0.0; 2 * w];
        for b in 0..2 {
            let row = &mut bw[b * w..(b + 1) * w];
            row[o0..o0 + n].copy_from_slice(&brow[b][..n]);
            row[oj..oj + n].copy_from_slice(&brow[b][n..2 * n]);
            row[og..og + 2].copy_from_slice(&brow[b][ntst * n..ntst * n + 2]);
            row[or..or + nr].copy_from_slice(&brhs[b][..nr]);
        }
        let mut pivots: Vec<Vec<f64>> = Vec::with_capacity(ntst);
        let mut stack = vec![0.0; 2 * n * w];
        for j in 1..ntst {
            let last = j + 1 == ntst;
            stack[..n * w].copy_from_slice(&acc);
            stack[n * w..].iter_mut().for_each(|v| *v = 0.0);
            for a in 0..n {
                let src = bottom(j, a);
                let row = &mut stack[(n + a) * w..(n + a + 1) * w];
                row[oj..oj + n].copy_from_slice(&src[cl..cl + n]);
                // Y_N is Y_0
                let next = if last { o0 } else { on };
                for c in 0..n {
                    row[next + c] += src[cr + c];
                }
                row[og..og + 2 + nr].copy_from_slice(&src[ct..ct + 2 + nr]);
            }
            // eliminate Y_j with partial pivoting over the 2n rows
            for c in 0..n {
                let (mut best, mut piv) = (0.0, c);
                for r in c..2 * n {
                    let v = stack[r * w + oj + c].abs();
                    if v > best {
                        best = v;
                        piv = r;
                    }
                }
                if best == 0.0 || !best.is_finite() {
                    return None;
                }
                if piv != c {
                    for q in 0..w {
                        stack.swap(c * w + q, piv * w + q);
                    }
                }
                let d = stack[c * w + oj + c];
                for r in c + 1..2 * n {
                    let f = stack[r * w + oj + c] / d;
                    if f != 0.0 {
                        for q in c..w {
                            stack[r * w + q] -= f * stack[c * w + q];
                        }
                    }
                }
            }
            // the border rows lose their Y_j coefficients: y·U = b_j
            let piv = &stack[..n * w];
            for b in 0..2 {
                let mut y = vec![0.0; n];
                for c in 0..n {
                    let mut s = bw[b * w + oj + c];
                    for (r, yr) in y.iter().enumerate().take(c) {
                        s -= piv[r * w + oj + c] * yr;
                    }
                    y[c] = s / piv[c * w + oj + c];
                }
                let row = &mut bw[b * w..(b + 1) * w];
                for (r, &yr) in y.iter().enumerate() {
                    if yr == 0.0 {
                        continue;
                    }
                    for q in n..w {
                        row[q] -= yr * piv[r * w + q];
                    }
                }
                // the next mesh value's own coefficient joins the Y_j slot
                for c in 0..n {
                    row[oj + c] = row[on + c] + if last { 0.0 } else { brow[b][(j + 1) * n + c] };
                    row[on + c] = 0.0;
                }
                if last {
                    for c in 0..n {
                        row[oj + c] = 0.0;
                    }
                }
            }
            pivots.push(piv.to_vec());
            // the new accumulated block: in Y_0 and Y_{j+1} (moved to the Y_j slot)
            for a in 0..n {
                let src = &stack[(n + a) * w..(n + a + 1) * w];
                let row = &mut acc[a * w..(a + 1) * w];
                row.copy_from_slice(src);
                for c in 0..n {
                    row[oj + c] = src[on + c];
                    row[on + c] = 0.0;
                }
            }
        }
        // (at least two intervals: `check_mesh_size`)
        // n + 2 equations in (Y_0, T, p)
        let k = n + 2;
        let mut a = vec![0.0; k * k];
        let mut rhs = vec![vec![0.0; k]; nr];
        for (i, row) in acc.chunks(w).chain(bw.chunks(w)).enumerate() {
            for c in 0..n {
                a[i * k + c] = row[o0 + c];
            }
            a[i * k + n] = row[og];
            a[i * k + n + 1] = row[og + 1];
            for q in 0..nr {
                rhs[q][i] = row[or + q];
            }
        }
        let lu = Lu::new(a, k);
        if lu.is_singular() {
            return None;
        }
        let mut out = Vec::with_capacity(nr);
        for r in rhs {
            let z = lu.solve(&r)?;
            let mut s = vec![0.0; ntst * n + 2];
            s[..n].copy_from_slice(&z[..n]);
            s[ntst * n] = z[n];
            s[ntst * n + 1] = z[n + 1];
            // back substitution, last mesh value first (Y_N = Y_0)
            for j in (1..ntst).rev() {
                let piv = &pivots[j - 1];
                let q = out.len();
                let next = if j + 1 == ntst { 0 } else { (j + 1) * n };
                let mut yj = vec![0.0; n];
                for c in (0..n).rev() {
                    let row = &piv[c * w..(c + 1) * w];
                    let mut v = row[or + q] - row[og] * z[n] - row[og + 1] * z[n + 1];
                    for d in 0..n {
                        v -= row[o0 + d] * s[d];
                        if j + 1 < ntst {
                            v -= row[on + d] * s[next + d];
                        }
                    }
                    for d in c + 1..n {
                        v -= row[oj + d] * yj[d];
                    }
                    yj[c] = v / row[oj + c];
                }
                s[j * n..(j + 1) * n].copy_from_slice(&yj);
            }
            if !s.iter().all(|v| v.is_finite()) {
                return None;
            }
            out.push(s);
        }
        Some(out)
    }

    /// `∏ (−C_R,j⁻¹ C_L,j)` from the condensed blocks of the last [`Colloc::solve`].
    fn monodromy(&self, cols: usize, cl: usize, cr: usize) -> Option<Vec<f64>> {
        let n = self.n;
        let mut mono = vec![0.0; n * n];
        for i in 0..n {
            mono[i * n + i] = 1.0;
        }
        for cd in &self.cond {
            let mut a = vec![0.0; n * n];
            let mut b = vec![0.0; n * n];
            for r in 0..n {
                for c in 0..n {
                    a[r * n + c] = cd.bottom[r * cols + cl + c];
                    b[r * n + c] = cd.bottom[r * cols + cr + c];
                }
            }
            let lu = Lu::new(b, n);
            if lu.is_singular() {
                return None;
            }
            // next = −B⁻¹ A · mono
            let mut next = vec![0.0; n * n];
            for c in 0..n {
                let col: Vec<f64> = (0..n)
                    .map(|r| -(0..n).map(|k| a[r * n + k] * mono[k * n + c]).sum::<f64>())
                    .collect();
                let s = lu.solve(&col)?;
                for r in 0..n {
                    next[r * n + c] = s[r];
                }
            }
            mono = next;
        }
        mono.iter().all(|v| v.is_finite()).then_some(mono)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_points_integrate_polynomials_exactly() {
        for m in 1..=7 {
            let (z, w) = gauss_legendre(m);
            // ∫₀¹ t^k dt = 1/(k+1) for k ≤ 2m − 1
            for k in 0..2 * m {
                let q: f64 = z.iter().zip(&w).map(|(z, w)| w * z.powi(k as i32)).sum();
                assert!((q - 1.0 / (k as f64 + 1.0)).abs() < 1e-14, "m {m} k {k}");
            }
        }
    }

    /// A nonlinear 3-state system for the linear-algebra check.
    struct Three;
    impl System for Three {
        fn n_states(&self) -> usize {
            3
        }
        fn n_params(&self) -> usize {
            1
        }
        fn rhs<S: skidpad_core::Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
            f[0] = x[1] * p[0] - x[0] * x[2];
            f[1] = -x[0] + x[1] * x[2].sin();
            f[2] = x[0] * x[1] - x[2] * 0.5 + p[0] * p[0];
        }
    }

    #[test]
    fn the_condensed_solve_solves_the_full_newton_system() {
        // J δ = b checked row by row: the collocation rows by central differences of the
        // residual along δ (independent of the condensation), the border rows directly
        for (ntst, m) in [(2, 2), (5, 3), (9, 4), (6, 7)] {
            let mesh: Vec<f64> = (0..=ntst)
                .map(|j| (j as f64 / ntst as f64).powf(1.3))
                .collect();
            let ev = Evaluator::new(&Three, &[0.7], 0);
            let mut co = Colloc::new(ev, m, mesh);
            let nodes = ntst * m * 3;
            let wiggle = |i: usize, a: f64| ((i as f64 * a).sin() * 0.8).tanh();
            let u = Unknowns {
                x: (0..nodes).map(|i| wiggle(i, 1.3)).collect(),
                period: 4.2,
                param: 0.7,
            };
            let b0 = Border {
                x: (0..nodes).map(|i| wiggle(i, 2.1)).collect(),
                period: 0.3,
                param: -0.2,
            };
            let b1 = Border {
                x: (0..nodes).map(|i| wiggle(i, 0.7) * 0.1).collect(),
                period: -0.5,
                param: 1.1,
            };
            let rhs: Vec<f64> = (0..nodes).map(|i| wiggle(i, 0.37)).collect();
            let br = [0.25, -0.75];
            let sol = co
                .solve(&u, [&b0, &b1], &[(rhs.clone(), br)], false)
                .expect("nonsingular");
            let d = &sol.steps[0];
            let h = 1e-6;
            let (mut rp, mut rm) = (Vec::new(), Vec::new());
            co.residual(&u.axpy(h, d), &mut rp);
            co.residual(&u.axpy(-h, d), &mut rm);
            let scale = rhs.iter().fold(1.0_f64, |a, v| a.max(v.abs()));
            for i in 0..nodes {
                let jd = (rp[i] - rm[i]) / (2.0 * h);
                assert!(
                    (jd - rhs[i]).abs() < 1e-6 * scale,
                    "ntst {ntst} m {m} row {i}: {jd} vs {}",
                    rhs[i]
                );
            }
            assert!((b0.apply(d) - br[0]).abs() < 1e-10);
            assert!((b1.apply(d) - br[1]).abs() < 1e-10);
        }
    }

    #[test]
    fn lagrange_derivatives_differentiate_polynomials_exactly() {
        let m = 4;
        let b = Basis::new(m);
        // p(t) = t³ − 2t: nodes k/m, p' at the Gauss points
        let p = |t: f64| t.powi(3) - 2.0 * t;
        let dp = |t: f64| 3.0 * t * t - 2.0;
        let (z, _) = gauss_legendre(m);
        for i in 0..m {
            let d: f64 = (0..=m)
                .map(|k| b.d[i * (m + 1) + k] * p(k as f64 / m as f64))
                .sum();
            assert!((d - dp(z[i])).abs() < 1e-13);
        }
    }
}
