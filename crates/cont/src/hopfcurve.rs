//! Two-parameter continuation of Hopf points.
//!
//! A Hopf curve is continued as the branch of equilibria of the extended system in
//! `y = (x, v_re, v_im, ω, p_a)` with `p_b` free:
//!
//! ```text
//! F(x, p) = 0,   F_x v_re + ω v_im = 0,   F_x v_im − ω v_re = 0,   cᵀ v_re = 1,   cᵀ v_im = 0
//! ```
//!
//! (`F_x v = iω v` for `v = v_re + i v_im`), `3n + 2` equations in `3n + 2` unknowns, written
//! generically over the scalar type (`F_x v_re`, `F_x v_im` are dual-number sweeps of `F`), so
//! the PALC engine with exact AD Jacobians continues it unchanged.

use crate::branch::Branch;
use crate::palc::{continuation, solve_equilibrium, ContError, ContinuationPar, Problem};
use crate::system::{Scalar, System};
use num_dual::Dual;
use serde::{Deserialize, Serialize};

/// The Hopf extended system of `M` for parameters `pa` (a state here) and `pb` (free).
#[derive(Debug, Clone)]
pub struct HopfSystem<M> {
    /// The underlying system.
    pub system: M,
    /// Index of the parameter carried as a state.
    pub pa: usize,
    /// Normalisation vector `c`.
    pub c: Vec<f64>,
}

impl<M: System> System for HopfSystem<M> {
    fn n_states(&self) -> usize {
        3 * self.system.n_states() + 2
    }
    fn n_params(&self) -> usize {
        self.system.n_params()
    }
    fn state_names(&self) -> Vec<String> {
        let base = self.system.state_names();
        let mut v = base.clone();
        v.extend(base.iter().map(|s| format!("vre_{s}")));
        v.extend(base.iter().map(|s| format!("vim_{s}")));
        v.push("omega".into());
        v.push(self.system.param_names()[self.pa].clone());
        v
    }
    fn param_names(&self) -> Vec<String> {
        self.system.param_names()
    }
    fn rhs<S: Scalar>(&self, y: &[S], p: &[S], f: &mut [S]) {
        let n = self.system.n_states();
        let omega = y[3 * n];
        let mut pp: Vec<Dual<S>> = p.iter().map(|&v| Dual::from_re(v)).collect();
        pp[self.pa] = Dual::from_re(y[3 * n + 1]);
        let mut fr = vec![Dual::from_re(S::from(0.0)); n];
        let mut fi = vec![Dual::from_re(S::from(0.0)); n];
        let xr: Vec<Dual<S>> = (0..n).map(|i| Dual::new(y[i], y[n + i])).collect();
        let xi: Vec<Dual<S>> = (0..n).map(|i| Dual::new(y[i], y[2 * n + i])).collect();
        self.system.rhs(&xr, &pp, &mut fr);
        self.system.rhs(&xi, &pp, &mut fi);
        let (mut cr, mut ci) = (S::from(-1.0), S::from(0.0));
        for i in 0..n {
            f[i] = fr[i].re;
            f[n + i] = fr[i].eps + omega * y[2 * n + i];
            f[2 * n + i] = fi[i].eps - omega * y[n + i];
            cr += y[n + i] * self.c[i];
            ci += y[2 * n + i] * self.c[i];
        }
        f[3 * n] = cr;
        f[3 * n + 1] = ci;
    }
    fn in_domain(&self, y: &[f64], p: &[f64]) -> bool {
        let n = self.system.n_states();
        let mut pp = p.to_vec();
        pp[self.pa] = y[3 * n + 1];
        self.system.in_domain(&y[..n], &pp) && y[3 * n] > 0.0
    }
}

/// A point of a Hopf curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HopfPoint {
    /// `(p_a, p_b)`.
    pub params: [f64; 2],
    /// State.
    pub state: Vec<f64>,
    /// Frequency `ω`.
    pub omega: f64,
}

/// A continued Hopf curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HopfCurve {
    /// Parameter names `(p_a, p_b)`.
    pub param_names: [String; 2],
    /// Points along the curve.
    pub points: Vec<HopfPoint>,
    /// The extended-system branch (stop reasons, statistics).
    pub branch: Branch,
}

/// Continues the Hopf curve through a Hopf point at `(x0, params)` with frequency `omega0` and
/// an approximate eigenvector `v0 = v_re + i v_im` (`v_re`, `v_im` given separately; `F_x v = iω v`).
/// The curve stops where `ω` reaches 0 (a Bogdanov–Takens point: it leaves the domain).
#[allow(clippy::too_many_arguments)]
pub fn hopf_curve<M: System + Clone>(
    system: &M,
    params: &[f64],
    pa: usize,
    pb: usize,
    x0: &[f64],
    omega0: f64,
    v_re: &[f64],
    v_im: &[f64],
    par: &ContinuationPar,
) -> Result<HopfCurve, ContError> {
    let n = system.n_states();
    // Normalise: c = v_re/|v_re|², so cᵀv_re = 1; rotate v so that cᵀv_im = 0 holds after Newton.
    let nr: f64 = v_re.iter().map(|x| x * x).sum();
    if nr.is_nan() || nr <= 0.0 || omega0.is_nan() || omega0 <= 0.0 {
        return Err(ContError::NonFinite {
            what: "Hopf eigenvector or frequency",
        });
    }
    let c: Vec<f64> = v_re.iter().map(|x| x / nr.sqrt()).collect();
    let hs = HopfSystem {
        system: system.clone(),
        pa,
        c,
    };
    let mut y0 = x0.to_vec();
    y0.extend(v_re.iter().map(|x| x / nr.sqrt()));
    y0.extend(v_im.iter().map(|x| x / nr.sqrt()));
    y0.push(omega0);
    y0.push(params[pa]);
    let (y0, _) = solve_equilibrium(&hs, params, &y0, 1e-12, 50)?;
    let inner = ContinuationPar {
        detect_hopf: false,
        detect_bp: false,
        ..par.clone()
    };
    let branch = continuation(&Problem::new(hs, params.to_vec(), pb), &y0, &inner)?;
    let points = branch
        .points
        .iter()
        .map(|pt| HopfPoint {
            params: [pt.state[3 * n + 1], pt.param],
            state: pt.state[..n].to_vec(),
            omega: pt.state[3 * n],
        })
        .collect();
    Ok(HopfCurve {
        param_names: [
            system.param_names()[pa].clone(),
            system.param_names()[pb].clone(),
        ],
        points,
        branch,
    })
}
