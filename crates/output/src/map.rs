//! Stability maps: fold curves in two parameters.

use skidpad_analysis::{RegionRow, StabilityRegion};
use skidpad_cont::{FoldCurve, HopfCurve};
use skidpad_report::{
    write_csv, Figure, LineStyle, Marker, Panel, ReportError, Series, SINGLE_COLUMN,
};
use skidpad_vehicle::Param;
use std::path::{Path, PathBuf};

/// A fold curve as a line with the second parameter on x and δ on y, unlabelled.
pub fn fold_curve_series(c: &FoldCurve, style: LineStyle) -> Series {
    Series {
        label: None,
        points: c
            .points
            .iter()
            .map(|p| (p.params[1], p.params[0]))
            .collect(),
        style,
    }
}

/// The map figure: `δ` at the fold against the second parameter, one colour per set of curves.
pub fn map_figure(title: &str, curves: &[(&[FoldCurve], String)], second: Param) -> Figure {
    let unit = match second {
        Param::Speed => "V [m/s]",
        Param::Mu => "friction scale μ [-]",
        Param::Delta => "δ [rad]",
    };
    let mut panel = Panel {
        title: "stable steady state between each ± pair".into(),
        x_label: unit.into(),
        y_label: "δ at the fold [rad]".into(),
        ..Default::default()
    };
    for (ci, (cs, name)) in curves.iter().enumerate() {
        for (k, c) in cs.iter().enumerate() {
            let mut s = fold_curve_series(c, LineStyle::solid(ci));
            s.label = (k == 0).then(|| name.clone());
            panel.series.push(s);
            for s in &c.special_points {
                panel.markers.push(Marker::new(
                    (s.params[1], s.params[0]),
                    format!("{:?}", s.label).to_uppercase(),
                    ci,
                ));
            }
        }
    }
    Figure {
        title: title.into(),
        panels: vec![panel],
        columns: 1,
        size: (SINGLE_COLUMN, 460),
        key: Vec::new(),
    }
}

/// Writes the curves as CSV files `stem_1.csv`, `stem_2.csv`, … in `dir`: both parameters,
/// the two states, the real parts of the two eigenvalues and the BT test.
pub fn write_curves(
    dir: &Path,
    stem: &str,
    curves: &[FoldCurve],
) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = Vec::new();
    for (i, c) in curves.iter().enumerate() {
        let header = [
            c.param_names[0].as_str(),
            c.param_names[1].as_str(),
            "beta",
            "r",
            "eig1_re",
            "eig2_re",
            "bt_test",
        ];
        let rows: Vec<Vec<f64>> = c
            .points
            .iter()
            .map(|p| {
                vec![
                    p.params[0],
                    p.params[1],
                    p.state[0],
                    p.state[1],
                    p.eigenvalues[0].re,
                    p.eigenvalues.get(1).map(|e| e.re).unwrap_or(0.0),
                    p.bt_test,
                ]
            })
            .collect();
        let path = dir.join(format!("{stem}_{}.csv", i + 1));
        write_csv(&path, &header, &rows)?;
        files.push(path);
    }
    Ok(files)
}

/// Writes the closed-loop scan of `skidpad map --controller mcs` as CSV: the second
/// parameter's value, the δ range the steady-state curve covers, its number of points and the
/// limit points found (count and their δ, space-separated).
pub fn write_closed_loop_scan(
    path: &Path,
    rows: &[skidpad_steer::steady::ClosedLoopSlice],
    second: Param,
) -> Result<(), ReportError> {
    use skidpad_report::Value;
    let table = rows.iter().map(|s| {
        let (lo, hi) = s.delta_range();
        let lps = s.limit_points();
        vec![
            Value::Num(s.value),
            Value::finite_or_missing(lo),
            Value::finite_or_missing(hi),
            Value::Int(s.curve.points.len() as u64),
            Value::Int(lps.len() as u64),
            Value::Text(
                lps.iter()
                    .map(|d| format!("{d:e}"))
                    .collect::<Vec<_>>()
                    .join(" "),
            ),
        ]
    });
    skidpad_report::write_table(
        path,
        &[
            second.as_str(),
            "delta_min",
            "delta_max",
            "points",
            "limit_points",
            "limit_point_deltas",
        ],
        table,
    )
}

/// The closed-loop map: at each value of the second parameter, the δ range over which the MCS
/// loop's steady states were continued (a vertical bar), its limit points (crosses; none means
/// no closed-loop fold there), and the open-loop fold curves for comparison.
pub fn closed_loop_map_figure(
    title: &str,
    rows: &[skidpad_steer::steady::ClosedLoopSlice],
    open: &[FoldCurve],
    second: Param,
) -> Figure {
    use skidpad_report::{Key, MarkerShape};
    let unit = match second {
        Param::Speed => "V [m/s]",
        Param::Mu => "friction scale μ [-]",
        Param::Delta => "δ [rad]",
    };
    let mut panel = Panel {
        x_label: unit.into(),
        y_label: "δ [rad]".into(),
        ..Default::default()
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut any_lp = false;
    for s in rows {
        let (a, b) = s.delta_range();
        lo = lo.min(a);
        hi = hi.max(b);
        panel.series.push(Series {
            label: None,
            points: vec![(s.value, a), (s.value, b)],
            style: LineStyle::solid(2),
        });
        for d in s.limit_points() {
            any_lp = true;
            panel
                .markers
                .push(Marker::new((s.value, d), "", 1).shape(MarkerShape::Cross));
        }
    }
    for c in open {
        panel.series.push(fold_curve_series(c, LineStyle::solid(0)));
    }
    if lo.is_finite() && hi > lo {
        let pad = 0.05 * (hi - lo);
        panel.y_range = Some((lo - pad, hi + pad));
    }
    Figure {
        title: title.into(),
        panels: vec![panel],
        columns: 1,
        size: (SINGLE_COLUMN, 480),
        key: {
            let mut k = vec![Key::line(
                "MCS: δ range of its steady states",
                LineStyle::solid(2),
            )];
            if any_lp {
                k.push(Key::marker("MCS: closed-loop fold", MarkerShape::Cross, 1));
            }
            k.push(Key::line("open loop: fold curve", LineStyle::solid(0)));
            k
        },
    }
}

/// The unit label of a second map parameter.
fn second_unit(second: Param) -> &'static str {
    match second {
        Param::Speed => "V [m/s]",
        Param::Mu => "friction scale μ [-]",
        Param::Delta => "δ [rad]",
    }
}

/// The open-loop stability map of `skidpad map`: the region where the steady turn connected to
/// straight-ahead driving is stable (shaded from the grid of [`StabilityRegion`]: between two
/// grid values only what is stable at both, so the shading never claims more than was computed;
/// grid values where straight-ahead driving itself is unstable shaded grey), the edges marked
/// at the grid values, the fold curves (LP) and Hopf curves (H) over it.
pub fn region_map_figure(
    title: &str,
    region: &StabilityRegion,
    folds: &[FoldCurve],
    hopfs: &[HopfCurve],
) -> Figure {
    use skidpad_report::{Cell, Key, MarkerShape};
    const SHADE: f64 = 0.2;
    const GREY: usize = 6; // black, drawn at 25 % opacity: grey
    let mut panel = Panel {
        x_label: second_unit(region.second).into(),
        y_label: "δ [rad]".into(),
        ..Default::default()
    };
    let rows: Vec<&RegionRow> = region.rows.iter().collect();
    let edges = |r: &RegionRow| match (&r.lower, &r.upper) {
        (Some(a), Some(b)) if r.straight_stable => Some((a.delta(), b.delta())),
        _ => None,
    };
    let w = region.delta_window;
    let mut any_unstable = false;
    for (i, r) in rows.iter().enumerate() {
        // Each grid value owns the interval to the midpoints of its neighbours.
        let left = if i == 0 {
            r.value
        } else {
            0.5 * (rows[i - 1].value + r.value)
        };
        let right = if i + 1 == rows.len() {
            r.value
        } else {
            0.5 * (rows[i + 1].value + r.value)
        };
        match edges(r) {
            Some(e) => {
                // Conservative: towards a neighbour, only what both values have stable.
                for (from, to, nb) in [
                    (left, r.value, i.checked_sub(1).map(|k| rows[k])),
                    (r.value, right, rows.get(i + 1).copied()),
                ] {
                    if to <= from {
                        continue;
                    }
                    let (lo, hi) = match nb.and_then(&edges) {
                        Some(o) => (e.0.max(o.0), e.1.min(o.1)),
                        None => e,
                    };
                    if hi > lo {
                        panel.cells.push(Cell {
                            from: (from, lo),
                            to: (to, hi),
                            color: 0,
                            alpha: SHADE,
                        });
                    }
                }
            }
            None if !r.straight_stable && right > left => {
                any_unstable = true;
                panel.cells.push(Cell {
                    from: (left, w.0),
                    to: (right, w.1),
                    color: GREY,
                    alpha: 0.25,
                });
            }
            None => {}
        }
    }
    let mut kinds: Vec<String> = Vec::new();
    let mut any_end = false;
    let (mut dmin, mut dmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for r in &rows {
        for e in [&r.lower, &r.upper].into_iter().flatten() {
            if !r.straight_stable {
                continue;
            }
            let d = e.delta();
            dmin = dmin.min(d);
            dmax = dmax.max(d);
            if e.kind() == "window_end" {
                any_end = true;
                panel.markers.push(
                    Marker::new((r.value, d), "", 3)
                        .shape(MarkerShape::Square)
                        .sized(0.5),
                );
                continue;
            }
            panel.markers.push(
                Marker::new((r.value, d), "", 3)
                    .shape(MarkerShape::Open)
                    .sized(0.7),
            );
            let k = e.kind().replace('_', " ");
            if !kinds.contains(&k) {
                kinds.push(k);
            }
        }
    }
    // The grid edges as lines where no exact curve draws them (not at folds, not at the
    // window's ends).
    for side in [0, 1] {
        let mut run: Vec<(f64, f64)> = Vec::new();
        let flush = |run: &mut Vec<(f64, f64)>, panel: &mut Panel| {
            if run.len() > 1 {
                panel.series.push(Series {
                    label: None,
                    points: std::mem::take(run),
                    style: LineStyle::dashed(3),
                });
            }
            run.clear();
        };
        for r in &rows {
            let e = if side == 0 { &r.lower } else { &r.upper };
            match e {
                Some(e) if r.straight_stable && e.kind() != "LP" && e.kind() != "window_end" => {
                    run.push((r.value, e.delta()))
                }
                _ => flush(&mut run, &mut panel),
            }
        }
        flush(&mut run, &mut panel);
    }
    for c in folds {
        panel.series.push(fold_curve_series(c, LineStyle::solid(1)));
    }
    for h in hopfs {
        panel.series.push(Series {
            label: None,
            points: h
                .points
                .iter()
                .map(|p| (p.params[1], p.params[0]))
                .collect(),
            style: LineStyle::solid(2),
        });
    }
    if let (Some(f), Some(l)) = (rows.first(), rows.last()) {
        panel.x_range = Some((f.value, l.value));
    }
    // The δ range the edges span (not the whole window, which would squeeze a narrow region).
    if dmin.is_finite() && dmax > dmin {
        let pad = 0.1 * (dmax - dmin);
        panel.y_range = Some(((dmin - pad).max(w.0), (dmax + pad).min(w.1)));
    } else {
        panel.y_range = Some(w);
    }
    let mut key = vec![Key::patch(
        "stable steady turn from straight ahead",
        0,
        SHADE,
    )];
    if any_unstable {
        key.push(Key::patch("straight-ahead driving unstable", GREY, 0.25));
    }
    if !kinds.is_empty() {
        key.push(Key::marker(
            format!("its edge on the grid ({})", kinds.join(", ")),
            MarkerShape::Open,
            3,
        ));
    }
    if any_end {
        key.push(Key::marker(
            "stable up to the δ window's end",
            MarkerShape::Square,
            3,
        ));
    }
    if !folds.is_empty() {
        key.push(Key::line("fold curve (LP)", LineStyle::solid(1)));
    }
    if !hopfs.is_empty() {
        key.push(Key::line("Hopf curve (H)", LineStyle::solid(2)));
    }
    Figure {
        title: title.into(),
        panels: vec![panel],
        columns: 1,
        size: (SINGLE_COLUMN, 500),
        key,
    }
}

/// Writes the region's grid as CSV: the second parameter, whether straight-ahead driving is
/// stable, and each edge's `δ` and kind (`LP`, `H`, `BP`, `BT`, `bracketed`, `window_end`; empty when
/// straight-ahead is unstable).
pub fn write_region(path: &Path, region: &StabilityRegion) -> Result<(), ReportError> {
    use skidpad_report::Value;
    let edge = |e: &Option<skidpad_analysis::Edge>| match e {
        Some(e) => (Value::Num(e.delta()), Value::Text(e.kind().to_string())),
        None => (Value::Missing, Value::Text(String::new())),
    };
    let table = region.rows.iter().map(|r| {
        let (ld, lk) = edge(&r.lower);
        let (ud, uk) = edge(&r.upper);
        vec![
            Value::Num(r.value),
            Value::Bool(r.straight_stable),
            ld,
            lk,
            ud,
            uk,
        ]
    });
    skidpad_report::write_table(
        path,
        &[
            region.second.as_str(),
            "straight_ahead_stable",
            "delta_lower",
            "lower_kind",
            "delta_upper",
            "upper_kind",
        ],
        table,
    )
}
