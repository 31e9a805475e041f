//! The driver: both directions of a continuation from a start guess, assembled into a branch.

use super::{Event, NoObserver, Observer, Palc, Problem, Step};
use crate::branch::{Branch, Point, SpecialPoint, Stats};
use crate::palc::{ContError, ContinuationPar, Directions};
use skidpad_core::linalg::{norm, Lu};
use skidpad_core::newton::newton_on;
use skidpad_core::{Evaluator, System};
use std::time::Instant;

/// Continues the equilibria of `problem` from the state guess `x0` at `params[free]`, in both
/// directions (or as `par.directions` says), detecting and locating LP, H and BP points.
pub fn continuation<M: System>(
    problem: &Problem<M>,
    x0: &[f64],
    par: &ContinuationPar,
) -> Result<Branch, ContError> {
    continuation_with_observer(problem, x0, par, &mut NoObserver)
}

/// [`continuation`] with an observer receiving every event.
pub fn continuation_with_observer<M: System>(
    problem: &Problem<M>,
    x0: &[f64],
    par: &ContinuationPar,
    obs: &mut dyn Observer,
) -> Result<Branch, ContError> {
    let t0 = Instant::now();
    par.validate()?;
    let sys = &problem.system;
    let n = sys.n_states();
    if problem.free >= sys.n_params() {
        return Err(ContError::Dimension {
            what: "free parameter index",
            got: problem.free,
            expected: sys.n_params(),
        });
    }
    let p0 = problem
        .params
        .get(problem.free)
        .copied()
        .unwrap_or(f64::NAN);
    if !(p0 >= par.p_min && p0 <= par.p_max) {
        return Err(ContError::StartOutsideWindow {
            p: p0,
            p_min: par.p_min,
            p_max: par.p_max,
        });
    }
    if problem.params.len() != sys.n_params() {
        return Err(ContError::Dimension {
            what: "parameter vector",
            got: problem.params.len(),
            expected: sys.n_params(),
        });
    }
    let mut ev = Evaluator::new(sys, &problem.params, problem.free);
    if x0.len() != n {
        return Err(ContError::Dimension {
            what: "start state",
            got: x0.len(),
            expected: n,
        });
    }
    let mut z0 = x0.to_vec();
    z0.push(p0);
    let (z0, start_iters) = newton_on(&mut ev, &z0, 1e-12, 50)?;
    if !ev.in_domain(&z0) {
        return Err(ContError::StartOutsideDomain);
    }
    // Initial tangent: bordered by e_p (so the parameter increases), else by the state axes.
    let mut f = vec![0.0; n];
    let mut jac = vec![0.0; n * (n + 1)];
    ev.f_jac(&z0, &mut f, &mut jac);
    let m = n + 1;
    let mut tau0 = None;
    for border in (0..m).rev() {
        let mut big = vec![0.0; m * m];
        big[..n * m].copy_from_slice(&jac);
        big[n * m + border] = 1.0;
        let mut rhs = vec![0.0; m];
        rhs[n] = 1.0;
        if let Some(t) = Lu::new(big, m).solve(&rhs) {
            let nt = norm(&t);
            let mut t: Vec<f64> = t.iter().map(|v| v / nt).collect();
            if t[n] < 0.0 {
                t.iter_mut().for_each(|v| *v = -*v);
            }
            tau0 = Some(t);
            break;
        }
    }
    let tau0 = tau0.ok_or(ContError::StartTangent)?;
    let start = ev.counts;
    run_both(
        sys,
        &problem.params,
        problem.free,
        &z0,
        &tau0,
        par,
        obs,
        (start_iters as u64, start, t0),
    )
}

/// Continues from a converged point `z0 = (x0, p0)` with a unit tangent `tau0` given (a point
/// next to a branch point on its second branch, or any point of a known branch): both directions
/// as `par.directions` says, "forward" along `tau0`. Nothing is solved first, so a start near a
/// branch point stays on the branch `tau0` points along; `F(z0)` must vanish to `par.newton_tol`.
pub fn continuation_from_point<M: System>(
    problem: &Problem<M>,
    z0: &[f64],
    tau0: &[f64],
    par: &ContinuationPar,
    obs: &mut dyn Observer,
) -> Result<Branch, ContError> {
    let t0 = Instant::now();
    par.validate()?;
    let sys = &problem.system;
    let n = sys.n_states();
    if problem.free >= sys.n_params() || problem.params.len() != sys.n_params() {
        return Err(ContError::Dimension {
            what: "parameter vector or free parameter index",
            got: problem.params.len(),
            expected: sys.n_params(),
        });
    }
    for (what, v) in [("start point", z0), ("start tangent", tau0)] {
        if v.len() != n + 1 {
            return Err(ContError::Dimension {
                what,
                got: v.len(),
                expected: n + 1,
            });
        }
    }
    if !(z0[n] >= par.p_min && z0[n] <= par.p_max) {
        return Err(ContError::StartOutsideWindow {
            p: z0[n],
            p_min: par.p_min,
            p_max: par.p_max,
        });
    }
    let mut ev = Evaluator::new(sys, &problem.params, problem.free);
    let mut f = vec![0.0; n];
    ev.f(z0, &mut f);
    let res = norm(&f);
    if res.is_nan() || res > par.newton_tol * (1.0 + norm(z0)) {
        return Err(ContError::StartNotConverged {
            residual: res,
            iterations: 0,
        });
    }
    if !ev.in_domain(z0) {
        return Err(ContError::StartOutsideDomain);
    }
    let nt = norm(tau0);
    if !(nt.is_finite() && nt > 0.0) {
        return Err(ContError::StartTangent);
    }
    let tau0: Vec<f64> = tau0.iter().map(|v| v / nt).collect();
    let start = ev.counts;
    run_both(
        sys,
        &problem.params,
        problem.free,
        z0,
        &tau0,
        par,
        obs,
        (0, start, t0),
    )
}

/// Both directions from `(z0, tau0)`, assembled into a branch; `start` carries the Newton
/// iterations and evaluations already spent and the wall-clock start.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_both<M: System>(
    sys: &M,
    params: &[f64],
    free: usize,
    z0: &[f64],
    tau0: &[f64],
    par: &ContinuationPar,
    obs: &mut dyn Observer,
    start: (u64, skidpad_core::EvalCounts, Instant),
) -> Result<Branch, ContError> {
    let (start_iters, start_counts, t0) = start;
    let mut stats = Stats {
        newton_iterations: start_iters,
        ..Stats::default()
    };
    stats.evals = start_counts;

    let run = |sign: f64, stats: &mut Stats, obs: &mut dyn Observer| {
        let tau: Vec<f64> = tau0.iter().map(|v| sign * v).collect();
        let ev = Evaluator::new(sys, params, free);
        let mut palc = Palc::init(ev, par, z0, &tau)?;
        palc.set_arclength_sign(sign);
        let reason = loop {
            match palc.next_point(obs) {
                Step::Accepted | Step::Rejected => {}
                Step::Stopped(r) => break r,
            }
        };
        let _ = obs.observe(Event::Stopped(&reason));
        let (ni, rj) = palc.counters();
        stats.newton_iterations += ni;
        stats.rejected_steps += rj;
        let c = palc.evaluator().counts;
        stats.evals.rhs_evals += c.rhs_evals;
        stats.evals.jacobian_evals += c.jacobian_evals;
        stats.evals.second_derivative_evals += c.second_derivative_evals;
        Some((palc.points, palc.special, reason))
    };
    let (fw, bw) = match par.directions {
        Directions::Both => (true, true),
        Directions::Forward => (true, false),
        Directions::Backward => (false, true),
    };
    let mut points = Vec::new();
    let mut special = Vec::new();
    let mut stop_backward = None;
    let mut stop_forward = None;
    if bw {
        let (pts, sps, r) = run(-1.0, &mut stats, obs).ok_or(ContError::StartTangent)?;
        let len = pts.len();
        let skip_start = if fw { 1 } else { 0 };
        // reverse: index i -> len-1-i; drop the start point when the forward half follows.
        let mut rev: Vec<Point> = pts.into_iter().rev().collect();
        rev.truncate(len - skip_start);
        let mut sps_rev: Vec<SpecialPoint> = sps
            .into_iter()
            .map(|mut s| {
                s.index = len - 1 - s.index;
                s
            })
            .collect();
        sps_rev.reverse();
        points.extend(rev);
        special.extend(sps_rev);
        stop_backward = Some(r);
    }
    if fw {
        let offset = points.len();
        let (pts, sps, r) = run(1.0, &mut stats, obs).ok_or(ContError::StartTangent)?;
        points.extend(pts);
        special.extend(sps.into_iter().map(|mut s| {
            s.index += offset;
            s
        }));
        stop_forward = Some(r);
    }
    stats.points = points.len();
    stats.wall_time_s = t0.elapsed().as_secs_f64();
    Ok(Branch {
        param_name: sys.param_names()[free].clone(),
        params: {
            let mut p = params.to_vec();
            p[free] = z0[sys.n_states()];
            p
        },
        free,
        state_names: sys.state_names(),
        points,
        special_points: special,
        stop_forward,
        stop_backward,
        stats,
    })
}
