//! Stability maps: fold curves in two parameters.

use skidpad_cont::FoldCurve;
use skidpad_report::{
    write_csv, Figure, LineStyle, Marker, Panel, ReportError, Series, SINGLE_COLUMN,
};
use skidpad_vehicle::Param;
use std::path::{Path, PathBuf};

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
            panel.series.push(Series {
                label: (k == 0).then(|| name.clone()),
                points: c
                    .points
                    .iter()
                    .map(|p| (p.params[1], p.params[0]))
                    .collect(),
                style: LineStyle::solid(ci),
            });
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
