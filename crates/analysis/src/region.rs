//! The stability region of straight-ahead driving in two parameters, whatever bounds it: on a
//! grid of the second parameter (speed or friction), the branch in `δ` from the straight-ahead
//! equilibrium is continued both ways and the first special point where it loses stability is
//! taken on each side — an LP, an H, a BP or a BT, each located to round-off on its
//! one-parameter branch. The robust backstop of the fold and Hopf curves: it never misses a
//! boundary because of its type, and a map that finds none says why.

use crate::diagram::{diagram, DiagramError, DiagramSpec};
use rayon::prelude::*;
use skidpad_cont::{Branch, Label, Point, Stats};
use skidpad_vehicle::{Car, ModelKind, Param};

/// Where the stable part of the branch from straight-ahead ends on one side.
#[derive(Debug, Clone, PartialEq)]
pub enum Edge {
    /// At a located special point, stable on the inner side and unstable beyond.
    Special {
        /// Steering angle there \[rad\].
        delta: f64,
        /// Its label.
        label: Label,
        /// State `(β, r)` there.
        state: Vec<f64>,
    },
    /// Between two regular points of the branch (no special point located between them):
    /// stable at `stable`, unstable at `unstable`.
    Bracketed {
        /// `δ` of the last stable point.
        stable: f64,
        /// `δ` of the first unstable point.
        unstable: f64,
    },
    /// Stable up to the end of the branch at `delta` (the window's bound, or where the branch
    /// stopped early, as `stop` says).
    End {
        /// `δ` at the end.
        delta: f64,
        /// Why the branch ended there.
        stop: String,
    },
}

impl Edge {
    /// The steering angle of the edge (for a bracketed edge, the last stable point's).
    pub fn delta(&self) -> f64 {
        match self {
            Edge::Special { delta, .. } | Edge::End { delta, .. } => *delta,
            Edge::Bracketed { stable, .. } => *stable,
        }
    }

    /// Short name: the label, `bracketed`, or `window_end`.
    pub fn kind(&self) -> &str {
        match self {
            Edge::Special { label, .. } => label.as_str(),
            Edge::Bracketed { .. } => "bracketed",
            Edge::End { .. } => "window_end",
        }
    }
}

/// One value of the second parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionRow {
    /// The second parameter's value.
    pub value: f64,
    /// Whether straight-ahead driving (`δ = 0`) is stable there.
    pub straight_stable: bool,
    /// The edge on the side of negative `δ` (`None` when straight-ahead is unstable).
    pub lower: Option<Edge>,
    /// The edge on the side of positive `δ`.
    pub upper: Option<Edge>,
    /// Work of its branch.
    pub stats: Stats,
}

/// The region on the whole grid.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityRegion {
    /// The second parameter.
    pub second: Param,
    /// The `δ` window of the branches.
    pub delta_window: (f64, f64),
    /// One row per grid value, in increasing order.
    pub rows: Vec<RegionRow>,
}

impl StabilityRegion {
    /// Whether any row has a stable straight-ahead state.
    pub fn is_empty(&self) -> bool {
        !self.rows.iter().any(|r| r.straight_stable)
    }

    /// The labels of the special points that bound the region, each once, in order of
    /// appearance.
    pub fn boundary_labels(&self) -> Vec<Label> {
        let mut v = Vec::new();
        for r in &self.rows {
            for e in [&r.lower, &r.upper].into_iter().flatten() {
                if let Edge::Special { label, .. } = e {
                    if !v.contains(label) {
                        v.push(*label);
                    }
                }
            }
        }
        v
    }
}

/// The stability region of `car` in `δ` (over `delta_window`) and `second` (on `n` evenly
/// spaced values over `window`, both ends included). Rows run in parallel and come back in
/// grid order. A row whose branch cannot start is an error naming the value.
pub fn stability_region(
    car: &Car,
    model: ModelKind,
    second: Param,
    window: (f64, f64),
    delta_window: (f64, f64),
    n: usize,
) -> Result<StabilityRegion, DiagramError> {
    if second == Param::Delta {
        return Err(DiagramError::SecondParam(second));
    }
    skidpad_core::validate::window(second.as_str(), window)?;
    skidpad_core::validate::window("delta", delta_window)?;
    if !(delta_window.0 < 0.0 && delta_window.1 > 0.0) {
        return Err(DiagramError::Param(skidpad_core::InvalidValue::new(
            "delta window",
            delta_window.0,
            "a window around delta = 0 (min < 0 < max)",
        )));
    }
    let n = n.max(2);
    let values: Vec<f64> = (0..n)
        .map(|i| window.0 + (window.1 - window.0) * i as f64 / (n - 1) as f64)
        .collect();
    let rows: Result<Vec<RegionRow>, DiagramError> = values
        .par_iter()
        .map(|&v| {
            let mut spec = DiagramSpec::new(*car, model, Param::Delta).with_window(delta_window);
            match second {
                Param::Speed => spec.speed = v,
                _ => spec.mu = v,
            }
            let b = diagram(&spec)?;
            Ok(row(&b, v))
        })
        .collect();
    Ok(StabilityRegion {
        second,
        delta_window,
        rows: rows?,
    })
}

/// The edges of one branch from straight-ahead.
fn row(b: &Branch, value: f64) -> RegionRow {
    let start = b
        .points
        .iter()
        .position(|p| p.arclength == 0.0 && p.label.is_none())
        .unwrap_or(0);
    let straight_stable = b.points[start].stable;
    let (lower, upper) = if straight_stable {
        // The forward half runs towards increasing δ from the start (the engine's orientation).
        let up = edge(b, start, 1, b.stop_forward.as_ref());
        let down = edge(b, start, -1, b.stop_backward.as_ref());
        (Some(down), Some(up))
    } else {
        (None, None)
    };
    RegionRow {
        value,
        straight_stable,
        lower,
        upper,
        stats: b.stats,
    }
}

/// Walks from `start` in direction `dir` to the first loss of stability.
fn edge(b: &Branch, start: usize, dir: isize, stop: Option<&skidpad_cont::StopReason>) -> Edge {
    let pts = &b.points;
    let mut i = start as isize;
    let mut last_stable: &Point = &pts[start];
    loop {
        let j = i + dir;
        if j < 0 || j as usize >= pts.len() {
            return Edge::End {
                delta: last_stable.param,
                stop: stop.map(|s| s.describe(&b.param_name)).unwrap_or_default(),
            };
        }
        let p = &pts[j as usize];
        if let Some(label) = p.label {
            // A special point: the boundary when the next regular point beyond is unstable.
            let beyond = (1..)
                .map(|k| j + k * dir)
                .take_while(|&k| k >= 0 && (k as usize) < pts.len())
                .map(|k| &pts[k as usize])
                .find(|q| q.label.is_none());
            match beyond {
                Some(q) if !q.stable => {
                    return Edge::Special {
                        delta: p.param,
                        label,
                        state: p.state.clone(),
                    }
                }
                None => {
                    return Edge::Special {
                        delta: p.param,
                        label,
                        state: p.state.clone(),
                    }
                }
                _ => {}
            }
        } else if !p.stable {
            return Edge::Bracketed {
                stable: last_stable.param,
                unstable: p.param,
            };
        } else {
            last_stable = p;
        }
        i = j;
    }
}
