//! The problem interface: a parametrised vector field `x' = F(x, p)`, and exact derivatives of it
//! by forward-mode automatic differentiation.

use num_dual::{Dual64, DualNum, DualSVec64, HyperDual64};

/// The scalar types a [`System`] is evaluated with: `f64`, and the dual numbers of `num-dual`
/// that carry exact first and second derivatives.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// A parametrised vector field `x' = F(x, p)` with `n_states` states and `n_params` parameters.
///
/// Write [`System::rhs`] once, generic over [`Scalar`]: the engine evaluates it with `f64` for
/// residuals, with [`Dual64`] for Jacobians and with [`HyperDual64`] for the second derivatives
/// the fold system and the normal forms need. No finite differences are used anywhere.
pub trait System {
    /// Number of states `n`.
    fn n_states(&self) -> usize;
    /// Number of parameters.
    fn n_params(&self) -> usize;
    /// Names of the states, in order (used for output keys); `x1, x2, …` by default.
    fn state_names(&self) -> Vec<String> {
        (1..=self.n_states()).map(|i| format!("x{i}")).collect()
    }
    /// Names of the parameters, in order; `p1, p2, …` by default.
    fn param_names(&self) -> Vec<String> {
        (1..=self.n_params()).map(|i| format!("p{i}")).collect()
    }
    /// Evaluates `f = F(x, p)`.
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]);
    /// Whether `(x, p)` lies where the model is valid (continuation stops with a "left the
    /// domain" reason when a point leaves it). Defaults to everywhere.
    fn in_domain(&self, _x: &[f64], _p: &[f64]) -> bool {
        true
    }
}

impl<T: System + ?Sized> System for &T {
    fn n_states(&self) -> usize {
        (**self).n_states()
    }
    fn n_params(&self) -> usize {
        (**self).n_params()
    }
    fn state_names(&self) -> Vec<String> {
        (**self).state_names()
    }
    fn param_names(&self) -> Vec<String> {
        (**self).param_names()
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        (**self).rhs(x, p, f)
    }
    fn in_domain(&self, x: &[f64], p: &[f64]) -> bool {
        (**self).in_domain(x, p)
    }
}

/// Counters of the work done by an evaluator.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct EvalCounts {
    /// Plain `f64` evaluations of the right-hand side.
    pub rhs_evals: u64,
    /// Full Jacobians `∂F/∂(x, p)` (each costs `n + 1` dual-number sweeps).
    pub jacobian_evals: u64,
    /// Hyper-dual sweeps for second directional derivatives.
    pub second_derivative_evals: u64,
}

/// Evaluates a system with one free parameter: `z = (x, p_free)`, `F(z) ∈ ℝⁿ`.
///
/// Holds reusable scratch buffers so that the hot loop does not allocate per sweep.
#[derive(Debug)]
pub struct Evaluator<'a, M: System> {
    sys: &'a M,
    params: Vec<f64>,
    free: usize,
    n: usize,
    xd: Vec<Dual64>,
    pd: Vec<Dual64>,
    fd: Vec<Dual64>,
    xh: Vec<HyperDual64>,
    ph: Vec<HyperDual64>,
    fh: Vec<HyperDual64>,
    pf: Vec<f64>,
    /// Work counters.
    pub counts: EvalCounts,
}

impl<'a, M: System> Evaluator<'a, M> {
    /// An evaluator of `sys` at the parameter vector `params` with parameter `free` free.
    pub fn new(sys: &'a M, params: &[f64], free: usize) -> Self {
        let n = sys.n_states();
        let np = params.len();
        Self {
            sys,
            params: params.to_vec(),
            free,
            n,
            xd: vec![Dual64::from(0.0); n],
            pd: params.iter().map(|&v| Dual64::from(v)).collect(),
            fd: vec![Dual64::from(0.0); n],
            xh: vec![HyperDual64::from(0.0); n],
            ph: params.iter().map(|&v| HyperDual64::from(v)).collect(),
            fh: vec![HyperDual64::from(0.0); n],
            pf: vec![0.0; np],
            counts: EvalCounts::default(),
        }
    }

    /// Number of states.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The system.
    pub fn system(&self) -> &'a M {
        self.sys
    }

    /// The full parameter vector with the free parameter set to `p`.
    pub fn params_at(&self, p: f64) -> Vec<f64> {
        let mut v = self.params.clone();
        v[self.free] = p;
        v
    }

    /// Whether every fixed parameter is finite.
    pub fn params_finite(&self) -> bool {
        self.params.iter().all(|v| v.is_finite())
    }

    /// Whether `z` lies in the model's domain.
    pub fn in_domain(&mut self, z: &[f64]) -> bool {
        self.pf.copy_from_slice(&self.params);
        self.pf[self.free] = z[self.n];
        self.sys.in_domain(&z[..self.n], &self.pf)
    }

    /// `F(z)`.
    pub fn f(&mut self, z: &[f64], out: &mut [f64]) {
        self.counts.rhs_evals += 1;
        self.pf.copy_from_slice(&self.params);
        self.pf[self.free] = z[self.n];
        self.sys.rhs(&z[..self.n], &self.pf, out);
    }

    /// `F(z)` and the row-major `n × (n + 1)` Jacobian `∂F/∂(x, p)`, exact by dual numbers.
    ///
    /// Up to 16 columns in one sweep of vector dual numbers (every elementary function of the
    /// model evaluated once, its derivative carried along all directions), beyond that one
    /// sweep of [`Dual64`] per column.
    pub fn f_jac(&mut self, z: &[f64], f: &mut [f64], jac: &mut [f64]) {
        self.counts.jacobian_evals += 1;
        // Three widths only (unused directions stay zero): each width is a monomorphised copy
        // of the model's `rhs`.
        match self.n + 1 {
            0..=4 => self.f_jac_vector::<4>(z, f, jac),
            5..=8 => self.f_jac_vector::<8>(z, f, jac),
            9..=16 => self.f_jac_vector::<16>(z, f, jac),
            _ => self.f_jac_sweeps(z, f, jac),
        }
    }

    fn f_jac_vector<const N: usize>(&mut self, z: &[f64], f: &mut [f64], jac: &mut [f64]) {
        let n = self.n;
        let np = self.params.len();
        let zero = DualSVec64::<N>::from_re(0.0);
        with_scratch(2 * n + np, zero, |buf| {
            let (x, rest) = buf.split_at_mut(n);
            let (p, out) = rest.split_at_mut(np);
            for (i, xi) in x.iter_mut().enumerate() {
                *xi = DualSVec64::<N>::from_re(z[i]).derivative(i);
            }
            for (k, pk) in p.iter_mut().enumerate() {
                *pk = if k == self.free {
                    DualSVec64::<N>::from_re(z[n]).derivative(n)
                } else {
                    DualSVec64::<N>::from_re(self.params[k])
                };
            }
            self.sys.rhs(x, p, out);
            for (i, o) in out.iter().enumerate() {
                f[i] = o.re;
                let row = &mut jac[i * (n + 1)..(i + 1) * (n + 1)];
                match &o.eps.0 {
                    Some(d) => row.copy_from_slice(&d.as_slice()[..=n]),
                    None => row.fill(0.0),
                }
            }
        });
    }

    fn f_jac_sweeps(&mut self, z: &[f64], f: &mut [f64], jac: &mut [f64]) {
        let n = self.n;
        for (k, pdk) in self.pd.iter_mut().enumerate() {
            *pdk = Dual64::from(if k == self.free { z[n] } else { self.params[k] });
        }
        for i in 0..n {
            self.xd[i] = Dual64::from(z[i]);
        }
        for dir in 0..=n {
            if dir < n {
                self.xd[dir].eps = 1.0;
            } else {
                self.pd[self.free].eps = 1.0;
            }
            self.sys.rhs(&self.xd, &self.pd, &mut self.fd);
            for i in 0..n {
                jac[i * (n + 1) + dir] = self.fd[i].eps;
            }
            if dir < n {
                self.xd[dir].eps = 0.0;
            } else {
                self.pd[self.free].eps = 0.0;
            }
        }
        for i in 0..n {
            f[i] = self.fd[i].re;
        }
    }

    /// `F(z)` and the state block `∂F/∂x` (row-major `n × n`) of the Jacobian, exact by dual
    /// numbers: what eigenvalues and Newton steps need.
    pub fn f_state_jac(&mut self, z: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let (mut f, mut jac) = (vec![0.0; n], vec![0.0; n * (n + 1)]);
        self.f_jac(z, &mut f, &mut jac);
        (f, crate::linalg::state_block(&jac, n))
    }

    /// Second directional derivative `D²F(z)[u, v]` for `u, v ∈ ℝⁿ⁺¹`, exact by hyper-duals.
    pub fn d2(&mut self, z: &[f64], u: &[f64], v: &[f64], out: &mut [f64]) {
        let n = self.n;
        self.counts.second_derivative_evals += 1;
        for i in 0..n {
            self.xh[i] = HyperDual64::new(z[i], u[i], v[i], 0.0);
        }
        for (k, phk) in self.ph.iter_mut().enumerate() {
            *phk = if k == self.free {
                HyperDual64::new(z[n], u[n], v[n], 0.0)
            } else {
                HyperDual64::from(self.params[k])
            };
        }
        self.sys.rhs(&self.xh, &self.ph, &mut self.fh);
        for i in 0..n {
            out[i] = self.fh[i].eps1eps2;
        }
    }
}

/// Runs `f` on a scratch slice of `len` copies of `fill`: on the stack up to 32 entries, on
/// the heap beyond. For wrappers of a [`System`] (extended systems, closed loops) that need
/// per-evaluation buffers of dual numbers in `rhs`, where a heap allocation per call would
/// cost more than a small model's evaluation.
#[inline]
pub fn with_scratch<T: Copy, R>(len: usize, fill: T, f: impl FnOnce(&mut [T]) -> R) -> R {
    const STACK: usize = 32;
    if len <= STACK {
        let mut buf = [fill; STACK];
        f(&mut buf[..len])
    } else {
        f(&mut vec![fill; len])
    }
}
