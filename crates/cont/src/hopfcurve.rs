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

use crate::branch::{Branch, Kernel, Label, SpecialPoint};
use crate::palc::{ContError, ContinuationPar, Problem};
use num_dual::Dual;
use serde::{Deserialize, Serialize};
use skidpad_core::newton::solve_equilibrium;
use skidpad_core::system::with_scratch;
use skidpad_core::{Scalar, System};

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
        let zero = Dual::from_re(S::from(0.0));
        // Five buffers (parameters, the state along Re v and Im v, their images) from one
        // scratch slice.
        with_scratch(p.len() + 4 * n, zero, |buf| {
            let (pp, rest) = buf.split_at_mut(p.len());
            let (xr, rest) = rest.split_at_mut(n);
            let (xi, rest) = rest.split_at_mut(n);
            let (fr, fi) = rest.split_at_mut(n);
            for (d, &v) in pp.iter_mut().zip(p) {
                *d = Dual::from_re(v);
            }
            pp[self.pa] = Dual::from_re(y[3 * n + 1]);
            for i in 0..n {
                xr[i] = Dual::new(y[i], y[n + i]);
                xi[i] = Dual::new(y[i], y[2 * n + i]);
            }
            self.system.rhs(xr, pp, fr);
            self.system.rhs(xi, pp, fi);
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
        });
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

/// Where a Hopf curve starts: a Hopf point found elsewhere.
#[derive(Debug, Clone, PartialEq)]
pub struct HopfStart {
    /// All parameter values, `params[pa]` at the Hopf point.
    pub params: Vec<f64>,
    /// The parameter carried as a state on the curve.
    pub pa: usize,
    /// The second parameter (free on the curve).
    pub pb: usize,
    /// State at the Hopf point.
    pub x0: Vec<f64>,
    /// Frequency `ω > 0`.
    pub omega: f64,
    /// Real part of an approximate eigenvector `v`, `F_x v = iω v`.
    pub v_re: Vec<f64>,
    /// Imaginary part of it.
    pub v_im: Vec<f64>,
}

impl HopfStart {
    /// The start of the Hopf curve through the H point `h` of `branch`, in the branch's free
    /// parameter and `pb`, from the frequency and critical eigenvector `h` carries.
    pub fn at(branch: &Branch, h: &SpecialPoint, pb: usize) -> Result<HopfStart, ContError> {
        if h.label != Label::Hopf {
            return Err(ContError::WrongLabel {
                wanted: Label::Hopf,
                got: h.label,
            });
        }
        let (Some(Kernel::Hopf { v_re, v_im }), Some(omega)) = (&h.kernel, h.frequency) else {
            return Err(ContError::NoKernel {
                label: h.label,
                param: h.param,
            });
        };
        Ok(HopfStart {
            params: branch.params_at(h, pb)?,
            pa: branch.free,
            pb,
            x0: h.state.clone(),
            omega,
            v_re: v_re.clone(),
            v_im: v_im.clone(),
        })
    }
}

/// Continues the Hopf curve through the H point `h` of `branch` (a branch of `system`) in the
/// branch's free parameter and `pb`, in one call. The curve stops where `ω` reaches 0 (a
/// Bogdanov–Takens point: it leaves the domain).
pub fn hopf_curve<M: System + Clone>(
    system: &M,
    branch: &Branch,
    h: &SpecialPoint,
    pb: usize,
    par: &ContinuationPar,
) -> Result<HopfCurve, ContError> {
    hopf_curve_from(system, &HopfStart::at(branch, h, pb)?, par)
}

/// Continues the Hopf curve from `start`.
pub fn hopf_curve_from<M: System + Clone>(
    system: &M,
    start: &HopfStart,
    par: &ContinuationPar,
) -> Result<HopfCurve, ContError> {
    hopf_curve_within(system, start, (f64::NEG_INFINITY, f64::INFINITY), par)
}

/// Continues the Hopf curve from `start` with the carried parameter `p_a` kept in
/// `pa_window` as `p_b` is in `par`'s window: a direction stops where `p_a` leaves it
/// ([`crate::StopReason::CarriedWindow`]), and the curve holds only the points inside.
pub fn hopf_curve_within<M: System + Clone>(
    system: &M,
    start: &HopfStart,
    pa_window: (f64, f64),
    par: &ContinuationPar,
) -> Result<HopfCurve, ContError> {
    let (params, pa, pb, x0, omega0) = (
        &start.params[..],
        start.pa,
        start.pb,
        &start.x0[..],
        start.omega,
    );
    let (v_re, v_im) = (&start.v_re[..], &start.v_im[..]);
    let n = system.n_states();
    if [x0.len(), v_re.len(), v_im.len()] != [n; 3] {
        return Err(ContError::Dimension {
            what: "Hopf start state or eigenvector",
            got: x0.len().max(v_re.len()).max(v_im.len()),
            expected: n,
        });
    }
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
        eigenvalues: false,
        detect_bp: false,
        ..par.clone()
    };
    let name = system
        .param_names()
        .get(pa)
        .cloned()
        .unwrap_or_else(|| format!("p{}", pa + 1));
    let branch = crate::foldcurve::continue_within(
        &Problem::new(hs, params.to_vec(), pb),
        &y0,
        &inner,
        3 * n + 1,
        pa_window,
        &name,
    )?;
    let points = branch
        .points
        .iter()
        .filter(|pt| (pa_window.0..=pa_window.1).contains(&pt.state[3 * n + 1]))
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
