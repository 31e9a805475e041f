//! `skidpad portrait`.

use crate::commands::CarArgs;
use crate::commands::{prepare_out_dir, print_json};
use crate::CliError;
use anyhow::anyhow;
use clap::Args;
use serde_json::json;
use skidpad_cont::System;
use skidpad_report::{render, write_csv, Cell, Figure, LineStyle, Marker, Panel, Series};
use skidpad_steer::portrait::{portrait, EqType, Portrait};
use skidpad_steer::Controller;
use skidpad_vehicle::{Car, ModelKind, VehicleModel};
use std::path::PathBuf;

/// Arguments of `skidpad portrait`.
#[derive(Debug, Args)]
pub struct PortraitArgs {
    /// The car: built-in on a road, or from a file.
    #[command(flatten)]
    pub car: CarArgs,
    /// Steering angle [rad].
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    pub delta: f64,
    /// β window `lo,hi` [rad].
    #[arg(long, default_value = "-0.3,0.3", allow_hyphen_values = true)]
    pub beta: String,
    /// r window `lo,hi` [rad/s].
    #[arg(long, default_value = "-0.6,0.6", allow_hyphen_values = true)]
    pub r: String,
    /// Basin grid cells per axis.
    #[arg(long, default_value_t = 80)]
    pub grid: usize,
    /// Integration time for basin cells and separatrices [s].
    #[arg(long, default_value_t = 20.0)]
    pub t_end: f64,
    /// Controller: only none (the MCS loop is 10-dimensional: no phase plane).
    #[arg(long, default_value = "none")]
    pub controller: Controller,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the portrait as SVG and PNG and its data as CSV into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn window(s: &str, what: &str) -> Result<(f64, f64), CliError> {
    let (lo, hi) = crate::commands::parse_pair(s, what, "`lo,hi` with lo < hi")?;
    if lo < hi {
        Ok((lo, hi))
    } else {
        Err(CliError::usage(anyhow!(
            "--{what} `{s}`: expected `lo,hi` with lo < hi"
        )))
    }
}

/// The portrait figure.
pub fn figure(pt: &Portrait, car: &Car) -> Figure {
    let [(b0, b1), (r0, r1)] = pt.window;
    let n = pt.grid;
    let mut panel = Panel {
        title: format!("δ = {} rad: basin of the stable equilibrium shaded ({:.1} % of the window, area {:.4} rad²/s)", pt.delta, 100.0 * pt.basin_fraction, pt.basin_area),
        x_label: "β [rad]".into(),
        y_label: "r [rad/s]".into(),
        x_range: Some((b0, b1)),
        y_range: Some((r0, r1)),
        ..Default::default()
    };
    let (db, dr) = ((b1 - b0) / n as f64, (r1 - r0) / n as f64);
    for (k, &inb) in pt.basin.iter().enumerate() {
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
    let model = VehicleModel::new(*car, ModelKind::Full);
    let p = [pt.delta, car.vehicle.speed, 1.0];
    let m = 21;
    for i in 0..m {
        for j in 0..m {
            let (b, r) = (
                b0 + (i as f64 + 0.5) * (b1 - b0) / m as f64,
                r0 + (j as f64 + 0.5) * (r1 - r0) / m as f64,
            );
            let mut f = [0.0; 2];
            model.rhs(&[b, r], &p, &mut f);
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
            label: (!labelled[k]).then(|| {
                if s.stable {
                    "stable manifold of the saddle".to_string()
                } else {
                    "unstable manifold of the saddle".to_string()
                }
            }),
            points: s.points.iter().map(|q| (q[0], q[1])).collect(),
            style: LineStyle {
                color: if s.stable { 0 } else { 1 },
                dashed: false,
                width: 3,
            },
        });
        labelled[k] = true;
    }
    for e in &pt.equilibria {
        let name = match e.kind {
            EqType::StableNode => "stable node",
            EqType::StableFocus => "stable focus",
            EqType::Saddle => "saddle",
            EqType::UnstableNode => "unstable node",
            EqType::UnstableFocus => "unstable focus",
            EqType::NonHyperbolic => "non-hyperbolic",
        };
        panel.markers.push(Marker {
            at: (e.state[0], e.state[1]),
            text: format!(" {name}"),
            color: 2,
        });
    }
    Figure {
        title: "Phase portrait of the single-track car (β, r)".into(),
        panels: vec![panel],
        columns: 1,
        size: (1100, 900),
    }
}

/// `skidpad portrait`.
pub fn run_portrait(a: &PortraitArgs) -> Result<(), CliError> {
    if a.controller == Controller::Mcs {
        return Err(CliError::usage(anyhow!("--controller mcs: the MCS closed loop has 7 dynamic states (plant, reference, gains), so it has no (β, r) phase plane; closed-loop portraits are not built")));
    }
    let (car, _) = a.car.load()?;
    let w = [window(&a.beta, "beta")?, window(&a.r, "r")?];
    if !a.delta.is_finite() {
        return Err(CliError::usage(anyhow!(
            "--delta {}: expected a finite angle",
            a.delta
        )));
    }
    if a.grid == 0 || a.grid > 1000 {
        return Err(CliError::usage(anyhow!(
            "--grid {}: expected 1..=1000",
            a.grid
        )));
    }
    if !(a.t_end > 0.0 && a.t_end <= 3600.0) {
        return Err(CliError::usage(anyhow!(
            "--t-end {}: expected a positive time up to 3600 s",
            a.t_end
        )));
    }
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let pt = portrait(&car, a.delta, w, a.grid, a.t_end);
    if a.json {
        print_json(&json!({
            "delta": pt.delta,
            "window": {"beta": [w[0].0, w[0].1], "r": [w[1].0, w[1].1]},
            "equilibria": pt.equilibria.iter().map(|e| json!({"state": {"beta": e.state[0], "r": e.state[1]}, "type": e.kind, "eigenvalues": e.eigenvalues.iter().map(|x| x.pair()).collect::<Vec<_>>()})).collect::<Vec<_>>(),
            "separatrices": pt.separatrices.iter().map(|s| json!({"saddle": s.saddle, "manifold": if s.stable { "stable" } else { "unstable" }, "points": s.points.len(), "end": {"beta": s.points.last().map(|q| q[0]), "r": s.points.last().map(|q| q[1])}})).collect::<Vec<_>>(),
            "basin": {"grid": pt.grid, "fraction": pt.basin_fraction, "area": pt.basin_area},
        }))?;
    } else {
        for e in &pt.equilibria {
            println!(
                "equilibrium β = {:+.6}, r = {:+.6}: {:?}, eigenvalues {:?}",
                e.state[0],
                e.state[1],
                e.kind,
                e.eigenvalues.iter().map(|x| x.pair()).collect::<Vec<_>>()
            );
        }
        println!("basin of the stable equilibrium: {:.2} % of the window, area {:.5} rad²/s ({}×{} cells)", 100.0 * pt.basin_fraction, pt.basin_area, pt.grid, pt.grid);
    }
    if let Some(dir) = &a.out {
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
        write_csv(
            &dir.join("portrait_separatrices.csv"),
            &["separatrix", "stable", "beta", "r"],
            &rows,
        )
        .map_err(CliError::runtime)?;
        render(&figure(&pt, &car), &dir.join("portrait")).map_err(CliError::runtime)?;
    }
    Ok(())
}
