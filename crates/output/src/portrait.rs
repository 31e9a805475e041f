//! Phase portraits.

use skidpad_analysis::{EqType, Portrait};
use skidpad_core::System;
use skidpad_report::{
    write_csv, Cell, Figure, Key, LineStyle, Marker, MarkerShape, Panel, ReportError, Series,
    SINGLE_COLUMN,
};
use std::path::Path;

/// The portrait figure of the car's `(β, r)` plane at steering `delta`: the vector field of
/// `system` at the portrait's parameters, the basin shaded, separatrices and equilibria;
/// `name` names the car in the title.
pub fn portrait_figure<M: System>(pt: &Portrait, system: &M, delta: f64, name: &str) -> Figure {
    let [(b0, b1), (r0, r1)] = pt.window;
    let n = pt.basin.grid;
    let mut panel = Panel {
        title: match pt.stable_index {
            Some(_) => format!(
                "δ = {delta} rad, V = {} m/s, basin {:.1} %",
                skidpad_core::validate::short(pt.params[1]),
                100.0 * pt.basin.fraction
            ),
            None => format!(
                "δ = {delta} rad, V = {} m/s, no stable equilibrium",
                skidpad_core::validate::short(pt.params[1])
            ),
        },
        x_label: "β [rad]".into(),
        y_label: "r [rad/s]".into(),
        x_range: Some((b0, b1)),
        y_range: Some((r0, r1)),
        ..Default::default()
    };
    let (db, dr) = ((b1 - b0) / n as f64, (r1 - r0) / n as f64);
    for (k, &inb) in pt.basin.cells.iter().enumerate() {
        if inb {
            let (i, j) = (k % n, k / n);
            panel.cells.push(Cell {
                from: (b0 + i as f64 * db, r0 + j as f64 * dr),
                to: (b0 + (i + 1) as f64 * db, r0 + (j + 1) as f64 * dr),
                color: 5,
                alpha: 0.35,
            });
        }
    }
    // vector field on a 21 × 21 grid, arrows of fixed length
    let p = &pt.params;
    let m = 21;
    for i in 0..m {
        for j in 0..m {
            let (b, r) = (
                b0 + (i as f64 + 0.5) * (b1 - b0) / m as f64,
                r0 + (j as f64 + 0.5) * (r1 - r0) / m as f64,
            );
            let mut f = [0.0; 2];
            system.rhs(&[b, r], p, &mut f);
            let (u, v) = (f[0] / (b1 - b0), f[1] / (r1 - r0));
            let l = u.hypot(v);
            if !(l > 0.0 && l.is_finite()) {
                continue;
            }
            // Arrow in normalised window coordinates, then back to data coordinates.
            let len = 0.35 / m as f64;
            let (ux, uy) = (u / l * len, v / l * len);
            let to_data = |dx: f64, dy: f64| (dx * (b1 - b0), dy * (r1 - r0));
            let (tx, ty) = to_data(ux, uy);
            let tip = (b + tx, r + ty);
            let head = |ang: f64| {
                let (c, sn) = (ang.cos(), ang.sin());
                let (hx, hy) = to_data(0.35 * (ux * c - uy * sn), 0.35 * (ux * sn + uy * c));
                (tip.0 - hx, tip.1 - hy)
            };
            let style = LineStyle {
                color: 6,
                dashed: false,
                width: 1,
            };
            panel.series.push(Series {
                label: None,
                points: vec![(b, r), tip],
                style,
            });
            panel.series.push(Series {
                label: None,
                points: vec![head(0.5), tip, head(-0.5)],
                style,
            });
        }
    }
    let mut labelled = [false; 2];
    for s in &pt.separatrices {
        let k = usize::from(s.stable);
        panel.series.push(Series {
            label: None,
            points: s.points.iter().map(|q| (q[0], q[1])).collect(),
            style: LineStyle {
                color: if s.stable { 0 } else { 1 },
                dashed: false,
                width: 3,
            },
        });
        labelled[k] = true;
    }
    let mut key = vec![
        Key::line("stable manifold of a saddle", LineStyle::solid(0)),
        Key::line("unstable manifold", LineStyle::solid(1)),
        Key::marker("basin of the stable equilibrium", MarkerShape::Square, 5),
    ];
    let mut kinds: Vec<&str> = Vec::new();
    for e in &pt.equilibria {
        let name = match e.kind {
            EqType::StableNode => "stable node",
            EqType::StableFocus => "stable focus",
            EqType::Saddle => "saddle",
            EqType::UnstableNode => "unstable node",
            EqType::UnstableFocus => "unstable focus",
            EqType::NonHyperbolic => "non-hyperbolic",
        };
        let (shape, color) = match e.kind {
            EqType::Saddle => (MarkerShape::Cross, 6),
            EqType::StableNode | EqType::StableFocus => (MarkerShape::Filled, 2),
            _ => (MarkerShape::Open, 3),
        };
        panel
            .markers
            .push(Marker::new((e.state[0], e.state[1]), "", color).shape(shape));
        if !kinds.contains(&name) {
            kinds.push(name);
            key.push(Key::marker(name, shape, color));
        }
    }
    Figure {
        title: format!("Phase portrait, {name}"),
        panels: vec![panel],
        columns: 1,
        size: (SINGLE_COLUMN, 560),
        key,
    }
}

/// Writes the separatrices as CSV: separatrix index, stable (1) or unstable (0) manifold, and
/// the two states of each point.
pub fn write_separatrices(pt: &Portrait, path: &Path) -> Result<(), ReportError> {
    let rows: Vec<Vec<f64>> = pt
        .separatrices
        .iter()
        .enumerate()
        .flat_map(|(k, s)| {
            s.points
                .iter()
                .map(move |q| vec![k as f64, f64::from(u8::from(s.stable)), q[0], q[1]])
        })
        .collect();
    write_csv(path, &["separatrix", "stable", "beta", "r"], &rows)
}
