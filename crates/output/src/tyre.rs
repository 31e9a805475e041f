//! Tyre characteristics: a `.tir` tyre's `Fy(α)` at several loads and `Fy(Fz)` at several slip
//! angles (in the file's own sign convention), and a car's two axles at their static loads.

use skidpad_report::{write_csv, Figure, LineStyle, Panel, ReportError, Series, DOUBLE_COLUMN};
use skidpad_tyre::MfLateral;
use skidpad_vehicle::Car;
use std::path::Path;

/// `(α, Fz, Fy)` rows of a tyre on a grid, `Fy` in the file's convention.
pub fn tir_points(model: &MfLateral, fz: &[f64], alpha: &[f64]) -> Vec<[f64; 3]> {
    fz.iter()
        .flat_map(|&z| alpha.iter().map(move |&a| [a, z, model.force(a, z, 1.0)]))
        .collect()
}

/// The tyre's figure: `Fy` against `α` \[deg\] at each load, and against `Fz` at
/// 1°, 2°, 4° and 8°.
pub fn tir_figure(title: &str, model: &MfLateral, fz: &[f64], alpha_max: f64) -> Figure {
    let n = 400;
    let alphas: Vec<f64> = (0..=n)
        .map(|i| -alpha_max + 2.0 * alpha_max * i as f64 / n as f64)
        .collect();
    let mut left = Panel {
        title: "Fy against slip angle".into(),
        x_label: "α [deg]".into(),
        y_label: "F_y [N] (file's sign convention)".into(),
        ..Default::default()
    };
    for (k, &z) in fz.iter().enumerate() {
        left.series.push(Series {
            label: Some(format!("F_z = {z:.0} N")),
            points: alphas
                .iter()
                .map(|&a| (a.to_degrees(), model.force(a, z, 1.0)))
                .collect(),
            style: LineStyle::solid(k),
        });
    }
    let zmax = fz.iter().copied().fold(model.fnomin, f64::max) * 1.25;
    let zs: Vec<f64> = (1..=200).map(|i| zmax * i as f64 / 200.0).collect();
    let mut right = Panel {
        title: "Fy against load".into(),
        x_label: "F_z [N]".into(),
        y_label: "F_y [N]".into(),
        ..Default::default()
    };
    for (k, deg) in [1.0_f64, 2.0, 4.0, 8.0].into_iter().enumerate() {
        right.series.push(Series {
            label: Some(format!("α = {deg}°")),
            points: zs
                .iter()
                .map(|&z| (z, model.force(deg.to_radians(), z, 1.0)))
                .collect(),
            style: LineStyle::solid(k),
        });
    }
    Figure {
        title: title.into(),
        panels: vec![left, right],
        columns: 2,
        size: (DOUBLE_COLUMN, 470),
        key: Vec::new(),
    }
}

/// A car's axle forces against slip angle at the static loads (the model's convention: a
/// positive slip angle gives a positive force), both axles in one panel.
pub fn axle_figure(title: &str, car: &Car, alpha_max: f64) -> Figure {
    let (lf, lr) = car.vehicle.static_axle_loads();
    let n = 400;
    let mut p = Panel {
        title: format!(
            "axle forces at the static loads, μ = {}",
            skidpad_core::validate::short(car.mu)
        ),
        x_label: "α [deg]".into(),
        y_label: "axle force F [N]".into(),
        ..Default::default()
    };
    for (k, (name, tyre, load)) in [("front", car.tyres.front, lf), ("rear", car.tyres.rear, lr)]
        .into_iter()
        .enumerate()
    {
        p.series.push(Series {
            label: Some(format!("{name} axle ({load:.0} N)")),
            points: (0..=n)
                .map(|i| -alpha_max + 2.0 * alpha_max * i as f64 / n as f64)
                .map(|a| (a.to_degrees(), tyre.force(a, car.mu, load)))
                .collect(),
            style: LineStyle::solid(k),
        });
    }
    Figure {
        title: title.into(),
        panels: vec![p],
        columns: 1,
        size: (skidpad_report::SINGLE_COLUMN, 460),
        key: Vec::new(),
    }
}

/// Writes the tyre's grid as CSV (`alpha_rad`, `fz_n`, `fy_n`).
pub fn write_tir_points(path: &Path, rows: &[[f64; 3]]) -> Result<(), ReportError> {
    let rows: Vec<Vec<f64>> = rows.iter().map(|r| r.to_vec()).collect();
    write_csv(path, &["alpha_rad", "fz_n", "fy_n"], &rows)
}
