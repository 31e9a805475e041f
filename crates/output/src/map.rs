//! Stability maps: fold curves in two parameters.

use skidpad_cont::FoldCurve;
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
