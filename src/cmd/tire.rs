//! `skidpad tire`: tyre characteristics — a `.tir` file's pure lateral force on a grid (the
//! check against other tools), a car's axles at their static loads, or the paper's Fig. 4.

use crate::cli::{note, out, prepare_out_dir, print_json, CarArgs, CliError};
use crate::usage;
use clap::Args;
use serde_json::json;
use skidpad_output::{axle_figure, tir_figure, tir_points, write_tir_points};
use skidpad_report::render;
use skidpad_vehicle::{AlphaStar, MfLateral};
use std::path::PathBuf;

/// Arguments of `skidpad tire`.
#[derive(Debug, Args)]
pub struct TireArgs {
    /// A tyre property file (.tir: MF 5.2/PAC2002, MF 6.1, MF 6.2) to evaluate.
    #[arg(long, conflicts_with = "vehicle")]
    pub tir: Option<PathBuf>,
    /// A car file: draw its two axles at their static loads.
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Loads Fz [N] for --tir, comma-separated (default: 0.5, 1 and 1.5 times FNOMIN).
    #[arg(long, allow_hyphen_values = true)]
    pub fz: Option<String>,
    /// Slip angles for --tir, comma-separated, in rad or with a `deg` suffix (`5deg`)
    /// (default: -15deg to 15deg in steps of 1deg).
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<String>,
    /// Use alpha* = tan(alpha) in the formula instead of alpha (MFeval's useMode 121).
    #[arg(long)]
    pub tan: bool,
    /// Remove the tyre's offsets (PHY, PVY, PEY3): a mirror-symmetric tyre.
    #[arg(long)]
    pub symmetrise: bool,
    /// Print {"points": [{"alpha", "fz", "fy"}]} (rad, N, N; the file's sign convention).
    #[arg(long)]
    pub json: bool,
    /// Output folder for the CSV and the figure (with --tir or --vehicle: written only when
    /// given; without either: the paper's Fig. 4, default out/tire).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Parses one angle: radians, or degrees with a `deg` suffix.
pub fn angle(s: &str, what: &str) -> Result<f64, CliError> {
    let t = s.trim();
    let (num, deg) = match t.strip_suffix("deg") {
        Some(n) => (n.trim(), true),
        None => (t, false),
    };
    match num.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(if deg { v.to_radians() } else { v }),
        _ => Err(usage!(
            "--{what} `{s}`: expected an angle in rad, or in degrees with a `deg` suffix (`5deg`)"
        )),
    }
}

fn list(
    s: &str,
    what: &str,
    one: impl Fn(&str) -> Result<f64, CliError>,
) -> Result<Vec<f64>, CliError> {
    let v: Vec<f64> = s.split(',').map(one).collect::<Result<_, _>>()?;
    if v.is_empty() || v.len() > 10_000 {
        return Err(usage!("--{what}: expected 1 to 10000 values"));
    }
    Ok(v)
}

/// `skidpad tire`.
pub fn run_tire(a: &TireArgs) -> Result<(), CliError> {
    if let Some(path) = &a.tir {
        return run_tir(a, path);
    }
    for (flag, given) in [
        ("--fz", a.fz.is_some()),
        ("--alpha", a.alpha.is_some()),
        ("--tan", a.tan),
        ("--symmetrise", a.symmetrise),
        ("--json", a.json),
    ] {
        if given {
            return Err(usage!("{flag} evaluates a .tir file: give --tir FILE"));
        }
    }
    if a.vehicle.is_some() {
        let (car, _) = CarArgs {
            road: skidpad_vehicle::Road::Low,
            vehicle: a.vehicle.clone(),
        }
        .load()?;
        let name = a
            .vehicle
            .as_ref()
            .and_then(|p| p.file_name())
            .map(|f| f.to_string_lossy().to_string())
            .unwrap_or_default();
        let (lf, lr) = car.vehicle.static_axle_loads();
        // The curves at the car's friction (its mu and mu_scaling): their largest value.
        let n = 2000;
        let alphas: Vec<f64> = (0..=n).map(|i| -0.5 + i as f64 / n as f64).collect();
        let peak = |t: &skidpad_vehicle::AxleTyre, load: f64| {
            alphas
                .iter()
                .map(|&x| t.force(x, car.mu, load).abs())
                .fold(0.0, f64::max)
        };
        out(&format!(
            "static axle loads: front {lf:.1} N, rear {lr:.1} N (g = 9.81 m/s²)\ncornering stiffness at the static loads, mu = {}: front {:.1} N/rad, rear {:.1} N/rad\nlargest axle force over |alpha| <= 0.5 rad, mu = {}: front {:.1} N, rear {:.1} N\n",
            car.mu,
            car.tyres.front.linear_slope(car.mu, lf),
            car.tyres.rear.linear_slope(car.mu, lr),
            car.mu,
            peak(&car.tyres.front, lf),
            peak(&car.tyres.rear, lr),
        ))?;
        if let Some(dir) = &a.out {
            prepare_out_dir(dir)?;
            let fig = axle_figure(&format!("Axle forces, car {name}"), &car, 0.35);
            render(&fig, &dir.join("axles")).map_err(CliError::runtime)?;
            let rows: Vec<Vec<f64>> = alphas
                .iter()
                .map(|&x| {
                    vec![
                        x,
                        car.tyres.front.force(x, car.mu, lf),
                        car.tyres.rear.force(x, car.mu, lr),
                    ]
                })
                .collect();
            skidpad_report::write_csv(
                &dir.join("axles.csv"),
                &["alpha_rad", "front_axle_force_n", "rear_axle_force_n"],
                &rows,
            )
            .map_err(CliError::runtime)?;
            note(&format!("skidpad tire: wrote axles to {}", dir.display()));
        }
        return Ok(());
    }
    let dir = a.out.clone().unwrap_or_else(|| PathBuf::from("out/tire"));
    prepare_out_dir(&dir)?;
    skidpad_paper::render_fig4(&dir).map_err(CliError::runtime)?;
    note(&format!("skidpad tire: wrote fig4 to {}", dir.display()));
    Ok(())
}

fn run_tir(a: &TireArgs, path: &std::path::Path) -> Result<(), CliError> {
    let p = path.display().to_string();
    let mut model = skidpad_vehicle::read_tir("", &p).map_err(|m| usage!("--tir `{p}`: {m}"))?;
    if a.tan {
        model = model.with_alpha_star(AlphaStar::Tan);
    }
    if a.symmetrise {
        model = model.symmetrised();
    }
    let fz = match &a.fz {
        Some(s) => list(s, "fz", |x| match x.trim().parse::<f64>() {
            Ok(v) if v.is_finite() && v > 0.0 && v <= 1e6 => Ok(v),
            _ => Err(usage!(
                "--fz `{x}`: expected a positive load in N (at most 10^6)"
            )),
        })?,
        None => vec![0.5 * model.fnomin, model.fnomin, 1.5 * model.fnomin],
    };
    let alpha = match &a.alpha {
        Some(s) => list(s, "alpha", |x| {
            let v = angle(x, "alpha")?;
            if v.abs() >= std::f64::consts::FRAC_PI_2 {
                return Err(usage!("--alpha `{x}`: expected |alpha| < pi/2"));
            }
            Ok(v)
        })?,
        None => (-15..=15).map(|d| (d as f64).to_radians()).collect(),
    };
    for &z in &fz {
        if z < model.fz_range.0 || z > model.fz_range.1 {
            note(&format!(
                "skidpad tire: Fz = {z} N lies outside the file's range {}..{} N (FZMIN, FZMAX): the formula is extrapolated",
                model.fz_range.0, model.fz_range.1
            ));
        }
    }
    let rows = tir_points(&model, &fz, &alpha);
    note(&describe(&model, &p));
    if a.json {
        print_json(&json!({
            "file": p,
            "version": model.version.name(),
            "convention": if model.iso_w() { "ISO-W (PKY1 < 0: positive alpha, negative Fy)" } else { "PKY1 > 0: positive alpha, positive Fy" },
            "alpha_star": if a.tan { "tan(alpha)" } else { "alpha" },
            "symmetrised": a.symmetrise,
            "pressure_pa": model.pressure,
            "points": rows.iter().map(|r| json!({"alpha": r[0], "fz": r[1], "fy": r[2]})).collect::<Vec<_>>(),
        }))?;
    } else {
        let mut s = format!("{:>14} {:>12} {:>16}\n", "alpha [rad]", "Fz [N]", "Fy [N]");
        for r in &rows {
            s += &format!("{:>14.6} {:>12.1} {:>16.6}\n", r[0], r[1], r[2]);
        }
        out(&s)?;
    }
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
        write_tir_points(&dir.join("tir_points.csv"), &rows).map_err(CliError::runtime)?;
        let name = path
            .file_name()
            .map(|f| f.to_string_lossy().to_string())
            .unwrap_or_default();
        let amax = alpha.iter().fold(0.0_f64, |m, v| m.max(v.abs())).max(0.05);
        let fig = tir_figure(
            &format!("{name} ({})", model.version.name()),
            &model,
            &fz,
            amax,
        );
        render(&fig, &dir.join("tir")).map_err(CliError::runtime)?;
    }
    Ok(())
}

/// One line on what the model uses.
fn describe(m: &MfLateral, path: &str) -> String {
    let pressure = if m.nompres > 0.0 {
        format!(
            "pressure {} Pa{}",
            m.pressure,
            if m.pressure != m.nompres {
                " (INFLPRES, not NOMPRES)"
            } else {
                " (nominal)"
            }
        )
    } else {
        "pressure effects off (no NOMPRES, or MF 5.2)".to_string()
    };
    format!(
        "skidpad tire: {path}: {}, FNOMIN {} N, {pressure}, {}, camber 0, no turn slip",
        m.version.name(),
        m.fnomin,
        if m.iso_w() {
            "ISO-W convention"
        } else {
            "PKY1 > 0 convention"
        }
    )
}
