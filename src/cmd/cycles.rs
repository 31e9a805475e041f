//! `skidpad cycles`.

use crate::cli::{note, out, prepare_out_dir, print_json, CarArgs, CliError};
use crate::usage;
use clap::Args;
use skidpad_analysis::{driver_cycles, driver_hopf_curves, DriverStudy, DriverStudyError};
use skidpad_core::validate::short;
use skidpad_output::{cycles_figure, hopf_curves_csv, hopf_map_figure, json, text, write_cycles};
use skidpad_vehicle::DriverParam;
use std::path::PathBuf;

/// Arguments of `skidpad cycles`.
#[derive(Debug, Args)]
pub struct CyclesArgs {
    /// The car: built-in on a road, or from a file (its `[driver]` section, if any, is the
    /// driver; else the default driver). The driver steers the road wheels directly: the car's
    /// [actuator] (for active steering) is not in this model, and the driver's angle and rate
    /// are not limited.
    #[command(flatten)]
    pub car: CarArgs,
    /// Free parameter: speed, gain, preview, delay, lag, mu or curvature.
    #[arg(long, default_value = "speed")]
    pub param: DriverParam,
    /// Lower end of the window (default: speed 5, gain 1e-4, preview 0.5, delay 0.005,
    /// lag 0.01, mu 0.2, curvature −0.02).
    #[arg(long, allow_hyphen_values = true)]
    pub min: Option<f64>,
    /// Upper end of the window (default: speed 60 or twice the car's, gain 0.5, preview 100,
    /// delay 1, lag 1, mu 1.5, curvature 0.02).
    #[arg(long, allow_hyphen_values = true)]
    pub max: Option<f64>,
    /// Speed [m/s] when it is not free, or the branch's start with --param speed (default:
    /// the car's; `90kph` for km/h).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::cli::parse_speed)]
    pub speed: Option<f64>,
    /// Friction scale when it is not free.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub mu: f64,
    /// Driver gain K [rad of road-wheel angle per m of preview error] (default: the car file's
    /// [driver] section, else 0.02).
    #[arg(long, allow_hyphen_values = true)]
    pub gain: Option<f64>,
    /// Preview distance L [m] (default: the car file's, else 20).
    #[arg(long, allow_hyphen_values = true)]
    pub preview: Option<f64>,
    /// Reaction delay τ [s] (default: the car file's, else 0.2).
    #[arg(long, allow_hyphen_values = true)]
    pub delay: Option<f64>,
    /// Neuromuscular lag T_n [s] (default: the car file's, else 0.1).
    #[arg(long, allow_hyphen_values = true)]
    pub lag: Option<f64>,
    /// Order of the Padé approximant of the delay (0..=5; 0: no delay; default: the car
    /// file's, else 2).
    #[arg(long)]
    pub pade: Option<usize>,
    /// Follow a left-hand circle of this radius [m] instead of a straight line (negative:
    /// right-hand).
    #[arg(long, allow_hyphen_values = true)]
    pub radius: Option<f64>,
    /// Mesh intervals of the collocation (AUTO's NTST, at most 200).
    #[arg(long, default_value_t = 30)]
    pub ntst: usize,
    /// Collocation points per interval (AUTO's NCOL, 2..=7).
    #[arg(long, default_value_t = 4)]
    pub ncol: usize,
    /// First step of a cycle branch: the first cycle's size (L2 norm of the orbit's state).
    #[arg(long, allow_hyphen_values = true, default_value_t = 1e-3)]
    pub ds: f64,
    /// Largest step of a cycle branch.
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.5)]
    pub ds_max: f64,
    /// Orbits per cycle branch (at most 2000).
    #[arg(long, default_value_t = 400)]
    pub max_points: usize,
    /// A cycle branch stops when the period exceeds this many Hopf periods (an orbit near a
    /// homoclinic one).
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    pub period_factor: f64,
    /// Also continue every Hopf point in this second parameter (a map of the critical value).
    #[arg(long)]
    pub map: Option<DriverParam>,
    /// Lower end of the map's second parameter (default as --min for that parameter).
    #[arg(long, allow_hyphen_values = true)]
    pub map_min: Option<f64>,
    /// Upper end of the map's second parameter (default as --max for that parameter).
    #[arg(long, allow_hyphen_values = true)]
    pub map_max: Option<f64>,
    /// Print one JSON document on stdout instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Write CSV tables (equilibria, cycles, sampled orbits, Hopf curves) and figures (SVG and
    /// PNG) into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn study_error(e: DriverStudyError) -> CliError {
    if e.is_invalid_input() {
        CliError::usage(e)
    } else {
        CliError::runtime(e)
    }
}

/// `skidpad cycles`.
pub fn run_cycles(a: &CyclesArgs) -> Result<(), CliError> {
    let (mut car, car_name) = a.car.load()?;
    // --speed is the fixed speed, or with --param speed the branch's start
    if let Some(v) = a.speed {
        if !DriverParam::Speed.accepts(v) {
            return Err(usage!(
                "--speed {v}: expected {}",
                DriverParam::Speed.range_text()
            ));
        }
        car.vehicle.speed = v;
    }
    if a.ntst > 200 {
        return Err(usage!(
            "--ntst {}: expected at most 200 mesh intervals (the cost grows with NTST·n³ per step and every orbit is kept)",
            a.ntst
        ));
    }
    if !(a.mu.is_finite() && a.mu > 0.0 && a.mu <= 10.0) {
        return Err(usage!(
            "--mu {}: expected a friction scale in (0, 10]",
            a.mu
        ));
    }
    if a.param == DriverParam::Mu && a.mu != 1.0 {
        return Err(usage!(
            "--mu fixes the friction scale when another parameter is free; with --param mu use --min/--max"
        ));
    }
    if a.max_points == 0 || a.max_points > 2000 {
        return Err(usage!(
            "--max-points {}: expected 1..=2000 orbits",
            a.max_points
        ));
    }
    let mut driver = car.driver.unwrap_or_default();
    for (flag, given, field, param) in [
        ("gain", a.gain, &mut driver.gain, DriverParam::Gain),
        (
            "preview",
            a.preview,
            &mut driver.preview,
            DriverParam::Preview,
        ),
        ("delay", a.delay, &mut driver.delay, DriverParam::Delay),
        ("lag", a.lag, &mut driver.lag, DriverParam::Lag),
    ] {
        if let Some(v) = given {
            if a.param == param {
                return Err(usage!(
                    "--{flag} fixes the {flag} when another parameter is free; with --param {flag} use --min/--max"
                ));
            }
            *field = v;
        }
    }
    if let Some(q) = a.pade {
        driver.pade_order = q;
    }
    driver.validate().map_err(|e| {
        let flag = e
            .field
            .trim_start_matches("driver.")
            .replace("pade_order", "pade");
        let from_file = match flag.as_str() {
            "gain" => a.gain.is_none(),
            "preview" => a.preview.is_none(),
            "delay" => a.delay.is_none(),
            "lag" => a.lag.is_none(),
            _ => a.pade.is_none(),
        };
        if from_file {
            usage!("[driver] {e}")
        } else {
            usage!("--{flag} {}: expected {}", short(e.value), e.expected)
        }
    })?;
    if (a.param == DriverParam::Delay || a.map == Some(DriverParam::Delay))
        && driver.pade_order == 0
    {
        return Err(usage!(
            "--pade 0 has no delay states: the delay cannot be a parameter (--param/--map delay); give --pade 1..=5"
        ));
    }
    let curvature = match a.radius {
        None => 0.0,
        Some(r) if r.is_finite() && r.abs() >= 5.0 => 1.0 / r,
        Some(r) => {
            return Err(usage!(
                "--radius {r}: expected a circle radius of at least 5 m (negative: a right-hand circle)"
            ))
        }
    };
    if a.param == DriverParam::Curvature && a.radius.is_some() {
        return Err(usage!(
            "--radius fixes the path when the curvature is free; with --param curvature use --min/--max [1/m]"
        ));
    }
    let (dmin, dmax) = a.param.default_window(car.vehicle.speed);
    let window = (a.min.unwrap_or(dmin), a.max.unwrap_or(dmax));
    for (flag, v) in [("--min", window.0), ("--max", window.1)] {
        if !a.param.accepts(v) {
            return Err(usage!("{flag} {v}: expected {}", a.param.range_text()));
        }
    }
    if window.0 >= window.1 {
        return Err(usage!(
            "--min {} and --max {}: expected a non-empty window, --min < --max",
            window.0,
            window.1
        ));
    }
    let mut study = DriverStudy::new(car, a.param, window);
    study.driver = driver;
    study.curvature = curvature;
    study.period_factor = a.period_factor;
    study.cycles.ntst = a.ntst;
    study.cycles.ncol = a.ncol;
    study.cycles.ds = a.ds;
    study.cycles.ds_max = a.ds_max;
    study.cycles.max_points = a.max_points;
    // μ is a parameter of the model (multiplying the car's own); --mu sets its start
    let (_, params) = study.system();
    let p0 = if a.param == DriverParam::Mu {
        1.0
    } else {
        params[a.param.index()]
    };
    if p0 < window.0 || p0 > window.1 {
        return Err(usage!(
            "--min {} / --max {}: the branch starts at {} = {} (the car's or driver's value), outside the window; widen it",
            window.0,
            window.1,
            a.param.as_str(),
            short(p0)
        ));
    }
    if a.mu != 1.0 {
        study.car.mu *= a.mu;
    }
    let map_window = match a.map {
        None => {
            if a.map_min.is_some() || a.map_max.is_some() {
                return Err(usage!(
                    "--map-min/--map-max set the window of --map PARAM; give --map"
                ));
            }
            None
        }
        Some(m) if m == a.param => {
            return Err(usage!(
                "--map {}: expected a second parameter other than --param",
                m.as_str()
            ))
        }
        Some(m) => {
            let (lo, hi) = m.default_window(car.vehicle.speed);
            let w = (a.map_min.unwrap_or(lo), a.map_max.unwrap_or(hi));
            for (flag, v) in [("--map-min", w.0), ("--map-max", w.1)] {
                if !m.accepts(v) {
                    return Err(usage!("{flag} {v}: expected {}", m.range_text()));
                }
            }
            if w.0 >= w.1 {
                return Err(usage!(
                    "--map-min {} and --map-max {}: expected a non-empty window",
                    w.0,
                    w.1
                ));
            }
            Some((m, w))
        }
    };
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let r = driver_cycles(&study).map_err(study_error)?;
    let curves = match map_window {
        None => Vec::new(),
        Some((m, w)) => driver_hopf_curves(&study, &r.equilibria, m, w).map_err(study_error)?,
    };
    let path = if a.param == DriverParam::Curvature {
        "path curvature free".to_string()
    } else if curvature == 0.0 {
        "straight line".to_string()
    } else {
        format!("circle of radius {} m", short(1.0 / curvature))
    };
    let d = &study.driver;
    let fixed = |p: DriverParam, text: String| (a.param != p).then_some(text);
    let parts: Vec<String> = [
        fixed(
            DriverParam::Speed,
            format!("V = {} m/s", short(study.car.vehicle.speed)),
        ),
        fixed(DriverParam::Mu, format!("μ = {}", short(study.car.mu))),
        fixed(DriverParam::Gain, format!("K = {} rad/m", short(d.gain))),
        fixed(DriverParam::Preview, format!("L = {} m", short(d.preview))),
        if d.pade_order == 0 {
            Some("no delay".to_string())
        } else {
            fixed(
                DriverParam::Delay,
                format!("τ = {} s (Padé {})", short(d.delay), d.pade_order),
            )
        },
        fixed(DriverParam::Lag, format!("T_n = {} s", short(d.lag))),
        Some(path),
    ]
    .into_iter()
    .flatten()
    .collect();
    let title = format!("{car_name} with a driver: {}", parts.join(", "));
    if a.json {
        let (sys, _) = study.system();
        let mut doc = json::cycles(
            &r.equilibria,
            &r.cycles,
            &r.failed,
            &car_name,
            &skidpad_core::System::param_names(&sys),
        );
        doc["driver"] = serde_json::to_value(d).map_err(CliError::runtime)?;
        doc["curvature"] = serde_json::json!(curvature);
        if !curves.is_empty() {
            doc["hopf_curves"] = curves.iter().map(json::hopf_curve).collect();
        }
        print_json(&doc)?;
    } else {
        out(&text::special_points(&r.equilibria, &title))?;
        out(&text::cycles(&r.equilibria, &r.cycles, &r.failed))?;
        if !curves.is_empty() {
            out("\n")?;
            out(&text::hopf_curves(&curves))?;
        }
    }
    note(&format!(
        "skidpad cycles: equilibria {}; {} cycle branch(es)",
        r.equilibria.stop_summary(),
        r.cycles.len()
    ));
    if let Some(dir) = &a.out {
        let stem = format!(
            "cycles_{}_{}",
            std::path::Path::new(&car_name)
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_else(|| "car".into()),
            a.param.as_str()
        );
        write_cycles(&r.equilibria, &r.cycles, dir, &stem).map_err(CliError::runtime)?;
        let fig = cycles_figure(
            &format!(
                "Driver in the loop, {}: cycles against {}",
                a.car.short_title(),
                a.param.as_str()
            ),
            &r.equilibria,
            &r.cycles,
            // β and the lateral offset e against the parameter
            &[0, 2],
            (0, 1),
        );
        skidpad_report::render(&fig, &dir.join(&stem)).map_err(CliError::runtime)?;
        if !curves.is_empty() {
            let names = r.equilibria.state_names.clone();
            let p = dir.join(format!("{stem}_hopf_curves.csv"));
            let csv = hopf_curves_csv(&curves, &names, &p).map_err(CliError::runtime)?;
            skidpad_report::write_atomic(&p, csv.as_bytes()).map_err(CliError::runtime)?;
            let fig = hopf_map_figure(
                &format!("Driver in the loop, {}", a.car.short_title()),
                &curves,
            );
            skidpad_report::render(&fig, &dir.join(format!("{stem}_hopf_map")))
                .map_err(CliError::runtime)?;
        }
    }
    Ok(())
}
