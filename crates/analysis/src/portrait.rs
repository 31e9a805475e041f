//! Phase portraits of planar systems — for the car, the (β, r) plane: equilibria with their
//! type, the separatrices (stable and unstable manifolds of each saddle, integrated from its
//! eigenvectors in both time directions), and the basin of attraction of the stable equilibrium
//! with its area.
//!
//! [`portrait`] works for any two-state [`System`]; [`car_portrait`] finds the car's equilibria
//! on its branch from straight-ahead driving and stops trajectories that spin.

use rayon::prelude::*;
use skidpad_cont::{continuation, ContinuationPar, Problem};
use skidpad_core::linalg::{eigenvalues, Eigenvalue};
use skidpad_core::newton::solve_equilibrium;
use skidpad_core::{Evaluator, Scalar, System};
use skidpad_sim::{simulate, Constant, Event, Output, SimOptions, Status};
use skidpad_vehicle::{Car, ModelKind, Param, VehicleModel};

const DELTA: usize = Param::Delta.index();

/// Type of an equilibrium of a planar system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EqType {
    /// Real eigenvalues, both negative.
    StableNode,
    /// Complex pair, negative real part.
    StableFocus,
    /// Real eigenvalues of opposite sign.
    Saddle,
    /// Real eigenvalues, both positive.
    UnstableNode,
    /// Complex pair, positive real part.
    UnstableFocus,
    /// A zero eigenvalue or real part (not hyperbolic).
    NonHyperbolic,
}

/// An equilibrium in the window.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Equilibrium {
    /// `(β, r)`.
    pub state: [f64; 2],
    /// Eigenvalues.
    pub eigenvalues: Vec<Eigenvalue>,
    /// Type.
    pub kind: EqType,
}

/// A separatrix.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Separatrix {
    /// Index of its saddle in [`Portrait::equilibria`].
    pub saddle: usize,
    /// `true` for a branch of the stable manifold (integrated backward in time).
    pub stable: bool,
    /// Points, starting at the saddle.
    pub points: Vec<[f64; 2]>,
    /// Integration time of each point from the saddle's neighbourhood (backward in time for
    /// the stable manifold).
    pub times: Vec<f64>,
}

/// The basin of attraction of an equilibrium on a grid of initial states.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Basin {
    /// Row-major `n × n` cells (first state fastest): whether the cell centre converges to the
    /// equilibrium.
    pub cells: Vec<bool>,
    /// Grid size `n`.
    pub grid: usize,
    /// Area of the basin inside the window (units of state 1 × state 2).
    pub area: f64,
    /// Fraction of the window in the basin.
    pub fraction: f64,
}

/// A phase portrait.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Portrait {
    /// The parameter vector.
    pub params: Vec<f64>,
    /// Window `[(x1_min, x1_max), (x2_min, x2_max)]` (for the car, β and r).
    pub window: [(f64, f64); 2],
    /// Equilibria inside the window.
    pub equilibria: Vec<Equilibrium>,
    /// Separatrices.
    pub separatrices: Vec<Separatrix>,
    /// The basin of the stable equilibrium (empty when there is none).
    pub basin: Basin,
    /// Index of the stable equilibrium, if any.
    pub stable_index: Option<usize>,
}

fn classify(ev: &[Eigenvalue]) -> EqType {
    let scale = ev.iter().map(|e| e.re.hypot(e.im)).fold(1e-300, f64::max);
    let tiny = 1e-9 * scale;
    if ev.iter().any(|e| e.re.abs() <= tiny) {
        return EqType::NonHyperbolic;
    }
    let complex = ev.iter().any(|e| e.im.abs() > tiny);
    let neg = ev.iter().filter(|e| e.re < 0.0).count();
    match (complex, neg) {
        (true, 2) => EqType::StableFocus,
        (true, _) => EqType::UnstableFocus,
        (false, 2) => EqType::StableNode,
        (false, 0) => EqType::UnstableNode,
        _ => EqType::Saddle,
    }
}

/// The vector field with time reversed (for stable manifolds).
struct Reversed<'a, M>(&'a M);
impl<M: System> System for Reversed<'_, M> {
    fn n_states(&self) -> usize {
        self.0.n_states()
    }
    fn n_params(&self) -> usize {
        self.0.n_params()
    }
    fn state_names(&self) -> Vec<String> {
        self.0.state_names()
    }
    fn param_names(&self) -> Vec<String> {
        self.0.param_names()
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        self.0.rhs(x, p, f);
        f[0] = -f[0];
        f[1] = -f[1];
    }
}

/// Stops a run as soon as `cancelled` answers `true` (checked at every step), so that a
/// cancelled portrait gives its cores back within one step of each trajectory.
struct Halt<'a>(&'a (dyn Fn() -> bool + Sync));
impl Event for Halt<'_> {
    fn name(&self) -> &str {
        "cancelled"
    }
    fn value(&self, _t: f64, _y: &[f64]) -> f64 {
        if (self.0)() {
            -1.0
        } else {
            1.0
        }
    }
}

/// Stops when the trajectory leaves the (slightly enlarged) window.
struct Leave([(f64, f64); 2]);
impl Event for Leave {
    fn name(&self) -> &str {
        "left"
    }
    fn value(&self, _t: f64, y: &[f64]) -> f64 {
        let [(b0, b1), (r0, r1)] = self.0;
        let (wb, wr) = (0.05 * (b1 - b0), 0.05 * (r1 - r0));
        (y[0] - (b0 - wb))
            .min((b1 + wb) - y[0])
            .min(y[1] - (r0 - wr))
            .min((r1 + wr) - y[1])
    }
}

/// The car's equilibria at steering `delta` inside `window`: Newton from the crossings of its
/// branch in `δ` from straight-ahead driving (over `|δ| ≤ 1`) with `δ`, and from a 16 × 16 grid
/// of starts over the window — so that equilibria on other branches (a branch crossing at a BP
/// or BT, an isolated family) are found too.
pub fn car_equilibria(
    model: &VehicleModel,
    delta: f64,
    window: [(f64, f64); 2],
) -> Vec<Equilibrium> {
    let par = ContinuationPar {
        p_min: -1.0,
        p_max: 1.0,
        ..Default::default()
    };
    let b = continuation(
        &Problem::new(*model, model.default_params(0.0), DELTA),
        &[0.0, 0.0],
        &par,
    )
    .map(|b| b.points)
    .unwrap_or_default();
    let mut guesses = skidpad_core::interp::crossings(&b, |p| p.param, delta)
        .map(|(i, s)| {
            let (p, q) = (&b[i].state, &b[i + 1].state);
            [p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])]
        })
        .collect::<Vec<_>>();
    let n = 16;
    let [(b0, b1), (r0, r1)] = window;
    for i in 0..n {
        for j in 0..n {
            guesses.push([
                b0 + (i as f64 + 0.5) * (b1 - b0) / n as f64,
                r0 + (j as f64 + 0.5) * (r1 - r0) / n as f64,
            ]);
        }
    }
    equilibria(model, &model.default_params(delta), &guesses, window)
}

/// The equilibria of the planar `system` at `params` that Newton reaches from `guesses`, inside
/// `window`, with their eigenvalues and type, without duplicates, sorted by the first state.
pub fn equilibria<M: System>(
    system: &M,
    params: &[f64],
    guesses: &[[f64; 2]],
    window: [(f64, f64); 2],
) -> Vec<Equilibrium> {
    let mut out: Vec<Equilibrium> = Vec::new();
    for g in guesses {
        let Ok((x, _)) = solve_equilibrium(system, params, g, 1e-13, 50) else {
            continue;
        };
        let inside = x[0] >= window[0].0
            && x[0] <= window[0].1
            && x[1] >= window[1].0
            && x[1] <= window[1].1;
        if !inside
            || out
                .iter()
                .any(|e| (e.state[0] - x[0]).abs() + (e.state[1] - x[1]).abs() < 1e-9)
        {
            continue;
        }
        let a = jacobian(system, params, [x[0], x[1]]);
        let eig = eigenvalues(&a, 2).unwrap_or_default();
        out.push(Equilibrium {
            state: [x[0], x[1]],
            kind: classify(&eig),
            eigenvalues: eig,
        });
    }
    out.sort_by(|a, b| a.state[0].total_cmp(&b.state[0]));
    out
}

/// `∂F/∂x` of a planar system at `x`, row-major.
fn jacobian<M: System>(system: &M, params: &[f64], x: [f64; 2]) -> Vec<f64> {
    let mut ev = Evaluator::new(system, params, 0);
    ev.f_state_jac(&[x[0], x[1], params[0]]).1
}

/// Eigenvector of the 2×2 matrix `a` for the real eigenvalue `l`.
fn eigvec(a: [f64; 4], l: f64) -> [f64; 2] {
    let (p, q, r, s) = (a[0] - l, a[1], a[2], a[3] - l);
    let v = if p.abs() + q.abs() >= r.abs() + s.abs() {
        [-q, p]
    } else {
        [-s, r]
    };
    let n = v[0].hypot(v[1]);
    [v[0] / n, v[1] / n]
}

/// Where and how finely a portrait is computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PortraitSpec {
    /// Window `[(x1_min, x1_max), (x2_min, x2_max)]`.
    pub window: [(f64, f64); 2],
    /// Basin grid cells per axis.
    pub grid: usize,
    /// Integration time of separatrices and basin cells.
    pub t_end: f64,
}

/// The portrait of the car (model (a)) at steering `delta`: equilibria on the branch from
/// straight-ahead driving, separatrices, and the basin, where a trajectory that spins
/// (`|β| = π/2`) does not count as converging.
pub fn car_portrait(car: &Car, delta: f64, spec: &PortraitSpec) -> Portrait {
    car_portrait_with_progress(car, delta, spec, &|_| {})
}

/// [`car_portrait`], telling `progress` how many basin cells were finished (for a progress
/// bar: the basin is `grid²` simulations).
pub fn car_portrait_with_progress(
    car: &Car,
    delta: f64,
    spec: &PortraitSpec,
    progress: &(dyn Fn(u64) + Sync),
) -> Portrait {
    car_portrait_cancellable(car, delta, spec, progress, &|| false)
        .expect("a portrait that is never cancelled completes")
}

/// [`car_portrait_with_progress`] that gives up when `cancelled` answers `true` (asked before
/// each row of basin cells): `None` then. An interactive client starts a new portrait when its
/// user moves on, and the old one stops within one row's work.
pub fn car_portrait_cancellable(
    car: &Car,
    delta: f64,
    spec: &PortraitSpec,
    progress: &(dyn Fn(u64) + Sync),
    cancelled: &(dyn Fn() -> bool + Sync),
) -> Option<Portrait> {
    let model = VehicleModel::new(*car, ModelKind::Full);
    let eqs = car_equilibria(&model, delta, spec.window);
    portrait_cancellable(
        &model,
        &model.default_params(delta),
        eqs,
        spec,
        &SpinEv,
        progress,
        cancelled,
    )
}

/// A trajectory of the open-loop car (model (a)) at fixed steering `delta` from `state`
/// `(β, r)` for `t_end` seconds, sampled every `dt`, ended when the car spins (`|β| = π/2`):
/// what a portrait's reader follows from a point of the plane. DOP853 at rtol 1e-9, atol 1e-12.
pub fn car_trajectory(
    car: &Car,
    delta: f64,
    state: [f64; 2],
    t_end: f64,
    dt: f64,
) -> Result<skidpad_sim::Trajectory, skidpad_sim::SimError> {
    let model = VehicleModel::new(*car, ModelKind::Full);
    let opts = SimOptions {
        output: Output::Every(dt),
        rtol: 1e-9,
        atol: 1e-12,
        ..Default::default()
    };
    simulate(
        &model,
        &Constant(model.default_params(delta)),
        &state,
        0.0,
        t_end,
        &opts,
        &[&SpinEv],
    )
}

/// The portrait of a planar `system` at `params` from its equilibria `eqs` (see
/// [`equilibria`]): separatrices of every saddle and the basin of the stable equilibrium, with
/// trajectories ended by the terminal event `stop` (for instance leaving the model's domain).
pub fn portrait<M: System + Sync, E: Event + Sync>(
    system: &M,
    params: &[f64],
    eqs: Vec<Equilibrium>,
    spec: &PortraitSpec,
    stop: &E,
) -> Portrait {
    portrait_with_progress(system, params, eqs, spec, stop, &|_| {})
}

/// [`portrait`], telling `progress` how many basin cells were finished.
pub fn portrait_with_progress<M: System + Sync, E: Event + Sync>(
    system: &M,
    params: &[f64],
    eqs: Vec<Equilibrium>,
    spec: &PortraitSpec,
    stop: &E,
    progress: &(dyn Fn(u64) + Sync),
) -> Portrait {
    portrait_cancellable(system, params, eqs, spec, stop, progress, &|| false)
        .expect("a portrait that is never cancelled completes")
}

/// [`portrait_with_progress`] that gives up (`None`) when `cancelled` answers `true`, asked
/// before each separatrix and each row of basin cells.
#[allow(clippy::too_many_arguments)]
pub fn portrait_cancellable<M: System + Sync, E: Event + Sync>(
    system: &M,
    params: &[f64],
    eqs: Vec<Equilibrium>,
    spec: &PortraitSpec,
    stop: &E,
    progress: &(dyn Fn(u64) + Sync),
    cancelled: &(dyn Fn() -> bool + Sync),
) -> Option<Portrait> {
    let (window, t_end) = (spec.window, spec.t_end);
    let p = params.to_vec();
    let leave = Leave(window);
    let opts = SimOptions {
        output: Output::Steps,
        rtol: 1e-9,
        atol: 1e-12,
        ..Default::default()
    };
    let mut seps = Vec::new();
    let scale = (window[0].1 - window[0].0).hypot(window[1].1 - window[1].0);
    for (k, e) in eqs
        .iter()
        .enumerate()
        .filter(|(_, e)| e.kind == EqType::Saddle)
    {
        let j = jacobian(system, &p, e.state);
        let a = [j[0], j[1], j[2], j[3]];
        for (lam, stable) in [(e.eigenvalues[0].re, false), (e.eigenvalues[1].re, true)] {
            let v = eigvec(a, lam);
            for sign in [1.0, -1.0] {
                if cancelled() {
                    return None;
                }
                let eps = 1e-6 * scale;
                let y0 = [
                    e.state[0] + sign * eps * v[0],
                    e.state[1] + sign * eps * v[1],
                ];
                let input = Constant(p.clone());
                // From 1e-6 of the window off the saddle, a slow direction (small |λ|) needs
                // about 14/|λ| to reach the window's scale: integrate that long (at most 600 s;
                // leaving the window ends the run).
                let t_sep = t_end.max((15.0 / lam.abs().max(1e-12)).min(600.0));
                let halt = Halt(cancelled);
                let tr = if stable {
                    simulate(
                        &Reversed(system),
                        &input,
                        &y0,
                        0.0,
                        t_sep,
                        &opts,
                        &[&leave, &halt],
                    )
                } else {
                    simulate(system, &input, &y0, 0.0, t_sep, &opts, &[&leave, &halt])
                };
                if cancelled() {
                    return None;
                }
                if let Ok(tr) = tr {
                    let mut pts = vec![e.state];
                    pts.extend(tr.y.iter().map(|y| [y[0], y[1]]));
                    let mut times = vec![0.0];
                    times.extend(tr.t.iter().copied());
                    seps.push(Separatrix {
                        saddle: k,
                        stable,
                        points: pts,
                        times,
                    });
                }
            }
        }
    }
    let stable_index = eqs
        .iter()
        .position(|e| matches!(e.kind, EqType::StableNode | EqType::StableFocus));
    // A weakly damped stable state needs longer than `t_end` to be reached to the basin's
    // tolerance: its cells run for ten time constants of its slowest mode (at most 600 s).
    let basin_t = stable_index
        .map(|i| {
            let slow = eqs[i]
                .eigenvalues
                .iter()
                .map(|e| e.re.abs())
                .fold(f64::INFINITY, f64::min);
            t_end.max((10.0 / slow).min(600.0))
        })
        .unwrap_or(t_end);
    let basin = basin_grid_cancellable(
        system,
        &p,
        window,
        spec.grid,
        basin_t,
        stable_index.map(|i| eqs[i].state),
        stop,
        progress,
        cancelled,
    )?;
    Some(Portrait {
        params: p,
        window,
        equilibria: eqs,
        separatrices: seps,
        basin,
        stable_index,
    })
}

/// The basin of `target` on an `n × n` grid of cell centres: each initial state is integrated
/// for `t_end` (or until the terminal event `stop`) and counted when it ends within `10⁻³` of
/// `target` in both states. No target: an empty basin.
pub fn basin_grid<M: System + Sync, E: Event + Sync>(
    system: &M,
    p: &[f64],
    window: [(f64, f64); 2],
    n: usize,
    t_end: f64,
    target: Option<[f64; 2]>,
    stop: &E,
) -> Basin {
    basin_grid_with_progress(system, p, window, n, t_end, target, stop, &|_| {})
}

/// [`basin_grid`], telling `progress` of every finished row of cells (`n` cells at a time).
#[allow(clippy::too_many_arguments)]
pub fn basin_grid_with_progress<M: System + Sync, E: Event + Sync>(
    system: &M,
    p: &[f64],
    window: [(f64, f64); 2],
    n: usize,
    t_end: f64,
    target: Option<[f64; 2]>,
    stop: &E,
    progress: &(dyn Fn(u64) + Sync),
) -> Basin {
    basin_grid_cancellable(system, p, window, n, t_end, target, stop, progress, &|| {
        false
    })
    .expect("a basin that is never cancelled completes")
}

/// [`basin_grid_with_progress`] that gives up (`None`) when `cancelled` answers `true`, asked
/// before each row of cells.
#[allow(clippy::too_many_arguments)]
pub fn basin_grid_cancellable<M: System + Sync, E: Event + Sync>(
    system: &M,
    p: &[f64],
    window: [(f64, f64); 2],
    n: usize,
    t_end: f64,
    target: Option<[f64; 2]>,
    stop: &E,
    progress: &(dyn Fn(u64) + Sync),
    cancelled: &(dyn Fn() -> bool + Sync),
) -> Option<Basin> {
    let Some(target) = target else {
        return Some(Basin {
            cells: vec![false; n * n],
            grid: n,
            area: 0.0,
            fraction: 0.0,
        });
    };
    let [(b0, b1), (r0, r1)] = window;
    let opts = SimOptions {
        output: Output::End,
        max_steps: 20_000,
        ..Default::default()
    };
    let halt = Halt(cancelled);
    let cell = |k: usize| {
        let (i, jr) = (k % n, k / n);
        let y0 = [
            b0 + (i as f64 + 0.5) * (b1 - b0) / n as f64,
            r0 + (jr as f64 + 0.5) * (r1 - r0) / n as f64,
        ];
        match simulate(
            system,
            &Constant(p.to_vec()),
            &y0,
            0.0,
            t_end,
            &opts,
            &[stop, &halt],
        ) {
            Ok(tr) if tr.status == Status::Completed => {
                let y = tr.final_state();
                (y[0] - target[0]).abs() < 1e-3 && (y[1] - target[1]).abs() < 1e-3
            }
            _ => false,
        }
    };
    // Row by row, each row in parallel, so progress is reported as rows finish.
    let mut cells = Vec::with_capacity(n * n);
    for row in 0..n {
        if cancelled() {
            return None;
        }
        let r: Vec<bool> = (row * n..(row + 1) * n).into_par_iter().map(cell).collect();
        cells.extend(r);
        progress(n as u64);
    }
    // A run halted in the last row would count as not converging.
    if cancelled() {
        return None;
    }
    let fraction = cells.iter().filter(|c| **c).count() as f64 / (n * n) as f64;
    Some(Basin {
        cells,
        grid: n,
        area: fraction * (b1 - b0) * (r1 - r0),
        fraction,
    })
}

/// The car spins: `|β|` (state 1) reaches π/2.
#[derive(Debug, Clone, Copy, Default)]
pub struct SpinEv;
impl Event for SpinEv {
    fn name(&self) -> &str {
        "spun"
    }
    fn value(&self, _t: f64, y: &[f64]) -> f64 {
        std::f64::consts::FRAC_PI_2 - y[0].abs()
    }
}

/// The vector field of a planar `system` at `params` on an `n × n` grid of cell centres over
/// `window`: rows `[x1, x2, f1, f2]`, first state fastest (for drawing arrows).
pub fn vector_field<M: System>(
    system: &M,
    params: &[f64],
    window: [(f64, f64); 2],
    n: usize,
) -> Vec<[f64; 4]> {
    let [(b0, b1), (r0, r1)] = window;
    let mut out = Vec::with_capacity(n * n);
    let mut f = [0.0; 2];
    for j in 0..n {
        for i in 0..n {
            let x = [
                b0 + (i as f64 + 0.5) * (b1 - b0) / n as f64,
                r0 + (j as f64 + 0.5) * (r1 - r0) / n as f64,
            ];
            system.rhs(&x, params, &mut f);
            out.push([x[0], x[1], f[0], f[1]]);
        }
    }
    out
}
