//! Where the uncontrolled car spins, by brute force over a grid of step steers and speeds,
//! against where its fold curve says a stable steady state stops existing.

use crate::sweep::{run_one, Design, Row, RowStatus, SweepParam};
use rayon::prelude::*;
use skidpad_analysis::{fold_curves, DiagramError};
use skidpad_cont::FoldCurve;
use skidpad_sim::Output;
use skidpad_steer::{SimSpec, Steering};
use skidpad_vehicle::{Car, ModelKind, Param, Road};

/// Why a spin map could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpinMapError {
    /// The fold curves failed.
    #[error("fold curves of the spin map: {0}")]
    Folds(#[from] DiagramError),
    /// No fold curve reaches positive `δ`.
    #[error("the car has no fold curve at positive delta")]
    NoPositiveFold,
}

/// The grid's cells by side of the fold curve and outcome.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SpinCounts {
    /// Beyond the fold (no stable steady state) and spun.
    pub beyond_spun: usize,
    /// Beyond the fold and not (yet) spun.
    pub beyond_kept: usize,
    /// Inside the fold (a stable steady state exists) and spun.
    pub inside_spun: usize,
    /// Inside the fold and not spun.
    pub inside_kept: usize,
}

/// A spin map.
#[derive(Debug, Clone, PartialEq)]
pub struct SpinMap {
    /// The grid: `delta` then `speed`.
    pub grid: Design,
    /// Run length \[s\].
    pub t_end: f64,
    /// One row per cell.
    pub rows: Vec<Row>,
    /// The fold curve at positive `δ` in `(δ, V)`.
    pub fold: FoldCurve,
    /// The cells counted by side and outcome.
    pub counts: SpinCounts,
}

impl SpinMap {
    /// `δ` of the fold at speed `v` (linear interpolation on the curve), if the curve spans `v`.
    pub fn fold_at(&self, v: f64) -> Option<f64> {
        skidpad_core::interp::first_at(&self.fold.points, |p| p.params[1], |p| p.params[0], v)
    }
}

/// Step steers `δ` on `delta = (lo, hi, n)` × speeds on `speed = (lo, hi, n)` from rest, each
/// for `t_end` seconds without control, against the fold curve of `car` in `(δ, V)` over
/// `V ∈ [5, 60]`.
pub fn spin_map(
    car: &Car,
    delta: (f64, f64, usize),
    speed: (f64, f64, usize),
    t_end: f64,
) -> Result<SpinMap, SpinMapError> {
    let grid = Design::Grid(vec![
        (SweepParam::Delta, delta.0, delta.1, delta.2),
        (SweepParam::Speed, speed.0, speed.1, speed.2),
    ]);
    let mut base = SimSpec::new(
        Road::Low,
        Steering::Step {
            amplitude: 0.03,
            at: 0.0,
        },
    );
    base.car = *car;
    base.t_end = t_end;
    base.options.output = Output::End;
    let rows: Vec<Row> = (0..grid.len())
        .into_par_iter()
        .map(|i| run_one(&base, &grid, i))
        .collect();
    let curves = fold_curves(car, ModelKind::Full, Param::Speed, (5.0, 60.0), (-0.5, 0.5))?;
    let fold = curves
        .into_iter()
        .find(|c| c.points.iter().any(|q| q.params[0] > 0.0))
        .ok_or(SpinMapError::NoPositiveFold)?;
    let mut map = SpinMap {
        grid,
        t_end,
        rows,
        fold,
        counts: SpinCounts::default(),
    };
    let mut counts = SpinCounts::default();
    for r in &map.rows {
        let (d, v) = (r.values[0], r.values[1]);
        let spun = r.status == RowStatus::Spun;
        match (map.fold_at(v).is_some_and(|f| d > f), spun) {
            (true, true) => counts.beyond_spun += 1,
            (true, false) => counts.beyond_kept += 1,
            (false, true) => counts.inside_spun += 1,
            (false, false) => counts.inside_kept += 1,
        }
    }
    map.counts = counts;
    Ok(map)
}
