//! Manoeuvres: time series and paths.

use skidpad_report::{write_csv, Figure, Legend, LineStyle, Panel, ReportError, Series};
use skidpad_steer::CarRun;
use std::path::{Path, PathBuf};

/// Writes a run's series as CSV `dir/stem.csv`: time, β, r, δ, δ_f, X, Y, and with MCS the
/// reference and the effective gains.
pub fn write_run(dir: &Path, stem: &str, r: &CarRun) -> Result<PathBuf, ReportError> {
    let s = &r.series;
    let controlled = !s.k1.is_empty();
    let mut header = vec!["t", "beta", "r", "delta", "delta_f", "X", "Y"];
    if controlled {
        header.extend(["beta_ref", "r_ref", "k1", "k2", "k_r"]);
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
            ];
            if controlled {
                v.extend([s.beta_ref[i], s.r_ref[i], s.k1[i], s.k2[i], s.k_r[i]]);
            }
            v
        })
        .collect();
    let p = dir.join(format!("{stem}.csv"));
    write_csv(&p, &header, &rows)?;
    Ok(p)
}

/// β(t), r(t), δ_f(t) and the path of several runs.
pub fn run_figure(title: &str, runs: &[(&CarRun, String)], with_reference: bool) -> Figure {
    let mut panels = vec![
        Panel {
            title: "sideslip β(t)".into(),
            x_label: "time [s]".into(),
            y_label: "β [rad]".into(),
            ..Default::default()
        },
        Panel {
            title: "yaw rate r(t)".into(),
            x_label: "time [s]".into(),
            y_label: "r [rad/s]".into(),
            ..Default::default()
        },
        Panel {
            title: "applied steering δ_f(t)".into(),
            x_label: "time [s]".into(),
            y_label: "δ_f [rad]".into(),
            ..Default::default()
        },
        Panel {
            title: "path".into(),
            x_label: "X [m]".into(),
            y_label: "Y [m]".into(),
            ..Default::default()
        },
    ];
    for (i, (r, name)) in runs.iter().enumerate() {
        let s = &r.series;
        let zip =
            |a: &[f64], b: &[f64]| a.iter().copied().zip(b.iter().copied()).collect::<Vec<_>>();
        let mk = |pts, dashed: bool, label: Option<String>| Series {
            label,
            points: pts,
            style: if dashed {
                LineStyle::dashed(i)
            } else {
                LineStyle::solid(i)
            },
        };
        panels[0]
            .series
            .push(mk(zip(&s.t, &s.beta), false, Some(name.clone())));
        panels[1]
            .series
            .push(mk(zip(&s.t, &s.r), false, Some(name.clone())));
        panels[2]
            .series
            .push(mk(zip(&s.t, &s.delta_f), false, Some(name.clone())));
        panels[3]
            .series
            .push(mk(zip(&s.x, &s.y), false, Some(name.clone())));
        if with_reference && !s.beta_ref.is_empty() {
            panels[0].series.push(mk(
                zip(&s.t, &s.beta_ref),
                true,
                Some(format!("{name}: reference")),
            ));
            panels[1].series.push(mk(
                zip(&s.t, &s.r_ref),
                true,
                Some(format!("{name}: reference")),
            ));
        }
    }
    // β settles negative and r positive after a left step: the opposite corners are free.
    panels[0].legend = Legend::UpperRight;
    panels[1].legend = Legend::LowerRight;
    Figure {
        title: title.into(),
        panels,
        columns: 2,
        size: (1400, 1000),
    }
}
