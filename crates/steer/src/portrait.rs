//! Phase portraits of the (β, r) plane: equilibria with their type, the separatrices (stable
//! and unstable manifolds of each saddle, integrated from its eigenvectors in both time
//! directions), and the basin of attraction of the stable equilibrium with its area.

use rayon::prelude::*;
use skidpad_cont::linalg::{eigenvalues, Eigenvalue};
use skidpad_cont::{
    continuation, solve_equilibrium, ContinuationPar, Evaluator, Problem, Scalar, System,
};
use skidpad_sim::{simulate, Constant, Event, Output, SimOptions, Status};
use skidpad_vehicle::{Car, ModelKind, VehicleModel, DELTA};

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

/// A phase portrait.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Portrait {
    /// Steering angle.
    pub delta: f64,
    /// Window `[(β_min, β_max), (r_min, r_max)]`.
    pub window: [(f64, f64); 2],
    /// Equilibria inside the window.
    pub equilibria: Vec<Equilibrium>,
    /// Separatrices.
    pub separatrices: Vec<Separatrix>,
    /// Basin grid (row-major, `n × n`, β fastest): whether each cell centre converges to the
    /// stable equilibrium.
    pub basin: Vec<bool>,
    /// Grid size `n`.
    pub grid: usize,
    /// Area of the basin inside the window [rad²/s].
    pub basin_area: f64,
    /// Fraction of the window in the basin.
    pub basin_fraction: f64,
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
struct Reversed<'a>(&'a VehicleModel);
impl System for Reversed<'_> {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        3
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

/// Equilibria of `model` at steering `delta` inside `window`: the crossings of the
/// one-parameter branch with `δ`, polished by Newton.
pub fn equilibria(model: &VehicleModel, delta: f64, window: [(f64, f64); 2]) -> Vec<Equilibrium> {
    let par = ContinuationPar {
        p_min: -1.0,
        p_max: 1.0,
        ..Default::default()
    };
    let Ok(b) = continuation(
        &Problem::new(*model, model.default_params(0.0), DELTA),
        &[0.0, 0.0],
        &par,
    ) else {
        return Vec::new();
    };
    let p = [delta, model.car().vehicle.speed, 1.0];
    let mut out: Vec<Equilibrium> = Vec::new();
    for w in b.points.windows(2) {
        if (w[0].param - delta) * (w[1].param - delta) > 0.0 || w[0].param == w[1].param {
            continue;
        }
        let s = (delta - w[0].param) / (w[1].param - w[0].param);
        let g = [
            w[0].state[0] + s * (w[1].state[0] - w[0].state[0]),
            w[0].state[1] + s * (w[1].state[1] - w[0].state[1]),
        ];
        let Ok((x, _)) = solve_equilibrium(model, &p, &g, 1e-13, 50) else {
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
        let mut ev = Evaluator::new(model, &p, DELTA);
        let (mut f, mut j) = (vec![0.0; 2], vec![0.0; 6]);
        ev.f_jac(&[x[0], x[1], delta], &mut f, &mut j);
        let a = [j[0], j[1], j[3], j[4]];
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

/// Computes the portrait of the car at steering `delta` in `window` with an `n × n` basin grid.
pub fn portrait(car: &Car, delta: f64, window: [(f64, f64); 2], n: usize, t_end: f64) -> Portrait {
    let model = VehicleModel::new(*car, ModelKind::Full);
    let p = vec![delta, car.vehicle.speed, 1.0];
    let eqs = equilibria(&model, delta, window);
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
        let mut ev = Evaluator::new(&model, &p, DELTA);
        let (mut f, mut j) = (vec![0.0; 2], vec![0.0; 6]);
        ev.f_jac(&[e.state[0], e.state[1], delta], &mut f, &mut j);
        let a = [j[0], j[1], j[3], j[4]];
        for (lam, stable) in [(e.eigenvalues[0].re, false), (e.eigenvalues[1].re, true)] {
            let v = eigvec(a, lam);
            for sign in [1.0, -1.0] {
                let eps = 1e-6 * scale;
                let y0 = [
                    e.state[0] + sign * eps * v[0],
                    e.state[1] + sign * eps * v[1],
                ];
                let tr = if stable {
                    simulate(
                        &Reversed(&model),
                        &Constant(p.clone()),
                        &y0,
                        0.0,
                        t_end,
                        &opts,
                        &[&leave],
                    )
                } else {
                    simulate(
                        &model,
                        &Constant(p.clone()),
                        &y0,
                        0.0,
                        t_end,
                        &opts,
                        &[&leave],
                    )
                };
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
    let (basin, area, frac) = basin_grid(
        &model,
        &p,
        window,
        n,
        t_end,
        stable_index.map(|i| eqs[i].state),
    );
    Portrait {
        delta,
        window,
        equilibria: eqs,
        separatrices: seps,
        basin,
        grid: n,
        basin_area: area,
        basin_fraction: frac,
        stable_index,
    }
}

/// The basin on an `n × n` grid of cell centres: each initial state is integrated for `t_end`
/// and counted when it ends within a small distance of the stable equilibrium.
pub fn basin_grid(
    model: &VehicleModel,
    p: &[f64],
    window: [(f64, f64); 2],
    n: usize,
    t_end: f64,
    target: Option<[f64; 2]>,
) -> (Vec<bool>, f64, f64) {
    let Some(target) = target else {
        return (vec![false; n * n], 0.0, 0.0);
    };
    let [(b0, b1), (r0, r1)] = window;
    let opts = SimOptions {
        output: Output::End,
        max_steps: 20_000,
        ..Default::default()
    };
    let spin = skidpad_spin();
    let cells: Vec<bool> = (0..n * n)
        .into_par_iter()
        .map(|k| {
            let (i, jr) = (k % n, k / n);
            let y0 = [
                b0 + (i as f64 + 0.5) * (b1 - b0) / n as f64,
                r0 + (jr as f64 + 0.5) * (r1 - r0) / n as f64,
            ];
            match simulate(
                model,
                &Constant(p.to_vec()),
                &y0,
                0.0,
                t_end,
                &opts,
                &[&spin],
            ) {
                Ok(tr) if tr.status == Status::Completed => {
                    let y = tr.final_state();
                    (y[0] - target[0]).abs() < 1e-3 && (y[1] - target[1]).abs() < 1e-3
                }
                _ => false,
            }
        })
        .collect();
    let frac = cells.iter().filter(|c| **c).count() as f64 / (n * n) as f64;
    (cells, frac * (b1 - b0) * (r1 - r0), frac)
}

struct SpinEv;
impl Event for SpinEv {
    fn name(&self) -> &str {
        "spun"
    }
    fn value(&self, _t: f64, y: &[f64]) -> f64 {
        std::f64::consts::FRAC_PI_2 - y[0].abs()
    }
}

fn skidpad_spin() -> SpinEv {
    SpinEv
}
