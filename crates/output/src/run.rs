//! Manoeuvres: time series and paths.

use skidpad_report::{
    write_csv, Figure, Key, LineStyle, Panel, ReportError, Series, DOUBLE_COLUMN,
};
use skidpad_steer::CarRun;
use std::path::{Path, PathBuf};

/// Writes a run's series as CSV `dir/stem.csv`: time, β, r, δ, δ_f, X, Y, a_y, with a
/// controller the reference (target) `β_ref, r_ref`, and with MCS the effective gains.
pub fn write_run(dir: &Path, stem: &str, r: &CarRun) -> Result<PathBuf, ReportError> {
    let s = &r.series;
    let reference = !s.beta_ref.is_empty();
    let gains = !s.k1.is_empty();
    let mut header = vec!["t", "beta", "r", "delta", "delta_f", "X", "Y", "a_y"];
    if reference {
        header.extend(["beta_ref", "r_ref"]);
    }
    if gains {
        header.extend(["k1", "k2", "k_r"]);
    }
    let rows: Vec<Vec<f64>> = (0..s.t.len())
        .map(|i| {
            let mut v = vec![
                s.t[i],
                s.beta[i],
                s.r[i],
                s.delta[i],
                s.delta_f[i],
                s.x[i],
                s.y[i],
                s.a_y.get(i).copied().unwrap_or(0.0),
            ];
            if reference {
                v.extend([s.beta_ref[i], s.r_ref[i]]);
            }
            if gains {
                v.extend([s.k1[i], s.k2[i], s.k_r[i]]);
            }
            v
        })
        .collect();
    let p = dir.join(format!("{stem}.csv"));
    write_csv(&p, &header, &rows)?;
    Ok(p)
}

/// β(t), r(t), δ_f(t) and the path of several runs, with one legend for the figure below the
/// panels; dashed: the reference model (with MCS); in the δ_f panel, dotted black: the
/// driver's δ. The path is drawn at equal scales.
pub fn run_figure(title: &str, runs: &[(&CarRun, String)], with_reference: bool) -> Figure {
    let panel = |title: &str, x: &str, y: &str| Panel {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        ..Default::default()
    };
    let mut panels = vec![
        panel("sideslip", "time t [s]", "β [rad]"),
        panel("yaw rate", "time t [s]", "r [rad/s]"),
        panel("front-wheel angle", "time t [s]", "δ_f [rad]"),
        panel("path", "X [m]", "Y [m]"),
    ];
    panels[3].equal_aspect = true;
    let mut key = Vec::new();
    let n = runs.len();
    let mut any_ref = false;
    for (i, (r, name)) in runs.iter().enumerate() {
        let s = &r.series;
        let zip =
            |a: &[f64], b: &[f64]| a.iter().copied().zip(b.iter().copied()).collect::<Vec<_>>();
        // Nested widths: runs that coincide stay visible as stripes.
        let width = LineStyle::nested(i, i, n).width;
        let mk = |pts, dashed: bool| Series {
            label: None,
            points: pts,
            style: LineStyle {
                color: i,
                dashed,
                width: if dashed { 2 } else { width },
            },
        };
        panels[0].series.push(mk(zip(&s.t, &s.beta), false));
        panels[1].series.push(mk(zip(&s.t, &s.r), false));
        panels[2].series.push(mk(zip(&s.t, &s.delta_f), false));
        panels[3].series.push(mk(zip(&s.x, &s.y), false));
        if with_reference && !s.beta_ref.is_empty() {
            any_ref = true;
            panels[0].series.push(mk(zip(&s.t, &s.beta_ref), true));
            panels[1].series.push(mk(zip(&s.t, &s.r_ref), true));
        }
        key.push(Key::line(name.clone(), LineStyle::solid(i)));
    }
    // The driver's steering, once per distinct program.
    let mut drawn: Vec<&[f64]> = Vec::new();
    for (r, _) in runs {
        let s = &r.series;
        if drawn.contains(&s.delta.as_slice()) {
            continue;
        }
        drawn.push(&s.delta);
        panels[2].series.push(Series {
            label: None,
            points: s.t.iter().copied().zip(s.delta.iter().copied()).collect(),
            style: LineStyle::dashed(6),
        });
    }
    if any_ref {
        key.push(Key::line("reference model (dashed)", LineStyle::dashed(6)));
    }
    key.push(Key::line(
        "driver's δ (dashed, δ_f panel)",
        LineStyle::dashed(6),
    ));
    Figure {
        title: title.into(),
        panels,
        columns: 2,
        size: (DOUBLE_COLUMN, 820),
        key,
    }
}
