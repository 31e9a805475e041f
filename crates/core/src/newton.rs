//! Newton's method for an equilibrium `F(x, p) = 0` at fixed parameters.

use crate::linalg::{norm, Lu};
use crate::system::{Evaluator, System};

/// Why [`solve_equilibrium`] gave no equilibrium.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NewtonError {
    /// A vector has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    Dimension {
        /// Which vector.
        what: &'static str,
        /// Length given.
        got: usize,
        /// Length expected.
        expected: usize,
    },
    /// The start state or a parameter is NaN or infinite.
    #[error("the start state or a parameter is not finite")]
    NonFinite,
    /// Newton did not reach the tolerance (singular Jacobian, divergence or too few
    /// iterations).
    #[error("Newton did not converge: residual {residual:.3e} after {iterations} iterations")]
    NotConverged {
        /// `‖F‖` reached.
        residual: f64,
        /// Iteration budget.
        iterations: usize,
    },
}

/// Newton's method for an equilibrium `F(x, p) = 0` at the fixed parameters `params`, from
/// `x0`, with exact Jacobians. Returns the state and the iterations used.
pub fn solve_equilibrium<M: System>(
    sys: &M,
    params: &[f64],
    x0: &[f64],
    tol: f64,
    max_iter: usize,
) -> Result<(Vec<f64>, usize), NewtonError> {
    let n = sys.n_states();
    if x0.len() != n {
        return Err(NewtonError::Dimension {
            what: "start state",
            got: x0.len(),
            expected: n,
        });
    }
    if params.len() != sys.n_params() {
        return Err(NewtonError::Dimension {
            what: "parameter vector",
            got: params.len(),
            expected: sys.n_params(),
        });
    }
    if params.is_empty() || x0.iter().chain(params).any(|v| !v.is_finite()) {
        return Err(NewtonError::NonFinite);
    }
    let mut ev = Evaluator::new(sys, params, 0);
    let mut z = x0.to_vec();
    z.push(params[0]);
    let (mut z, it) = newton_on(&mut ev, &z, tol, max_iter)?;
    z.pop();
    Ok((z, it))
}

/// Newton's method on the states of `z = (x, p)` with the evaluator's free parameter held at
/// `p`: the work is counted by the evaluator. Returns the converged `z` and the iterations.
pub fn newton_on<M: System>(
    ev: &mut Evaluator<'_, M>,
    z0: &[f64],
    tol: f64,
    max_iter: usize,
) -> Result<(Vec<f64>, usize), NewtonError> {
    let n = ev.n();
    if z0.len() != n + 1 {
        return Err(NewtonError::Dimension {
            what: "start point (states and the free parameter)",
            got: z0.len(),
            expected: n + 1,
        });
    }
    if z0.iter().any(|v| !v.is_finite()) || !ev.params_finite() {
        return Err(NewtonError::NonFinite);
    }
    let mut z = z0.to_vec();
    let mut res = f64::INFINITY;
    for it in 0..=max_iter {
        let (f, a) = ev.f_state_jac(&z);
        res = norm(&f);
        if !res.is_finite() {
            break;
        }
        if res <= tol {
            return Ok((z, it));
        }
        if it == max_iter {
            break;
        }
        let Some(dx) = Lu::new(a, n).solve(&f) else {
            break;
        };
        for i in 0..n {
            z[i] -= dx[i];
        }
    }
    Err(NewtonError::NotConverged {
        residual: res,
        iterations: max_iter,
    })
}
