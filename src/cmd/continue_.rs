//! `skidpad continue`.

use crate::cli::{note, out, prepare_out_dir, print_json, CarArgs, CliError};
use crate::usage;
use clap::Args;
use skidpad_analysis::{diagram, DiagramSpec, Start};
use skidpad_cont::ContinuationPar;
use skidpad_core::validate::short;
use skidpad_output::{diagram_figure, json, text, write_branch_csv};
use skidpad_vehicle::{ModelKind, Param};
use std::path::{Path, PathBuf};

/// Arguments of `skidpad continue`.
#[derive(Debug, Args)]
pub struct ContinueArgs {
    /// The car: built-in on a road, or from a file.
    #[command(flatten)]
    pub car: CarArgs,
    /// Model: full, linear-slip, linear-front or canonical.
    #[arg(long, default_value = "full")]
    pub model: ModelKind,
    /// Free parameter: delta, speed or mu.
    #[arg(long, default_value = "delta")]
    pub param: Param,
    /// Lower end of the parameter window (default: delta -0.1, speed 5, mu 0.2).
    #[arg(long, allow_hyphen_values = true)]
    pub min: Option<f64>,
    /// Upper end of the parameter window (default: delta 0.1, speed 60, mu 1.5).
    #[arg(long, allow_hyphen_values = true)]
    pub max: Option<f64>,
    /// Fixed road-wheel steering angle [rad] when delta is not free (`2deg` for degrees).
    #[arg(long, default_value = "0", allow_hyphen_values = true, value_parser = crate::cli::parse_angle)]
    pub delta: f64,
    /// Fixed speed [m/s] when speed is not free (default: the car's; `90kph` for km/h).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::cli::parse_speed)]
    pub speed: Option<f64>,
    /// Fixed friction scale when mu is not free.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub mu: f64,
    /// Initial pseudo-arclength step (default: 1/200 of the window width, at most 1e-3).
    #[arg(long, allow_hyphen_values = true)]
    pub ds: Option<f64>,
    /// Largest pseudo-arclength step (default: 1/40 of the window width, at least 0.05).
    #[arg(long, allow_hyphen_values = true)]
    pub ds_max: Option<f64>,
    /// Point budget per direction (at most 10^6).
    #[arg(long, default_value_t = ContinuationPar::default().max_points, allow_hyphen_values = true)]
    pub max_points: usize,
    /// Start from this state guess `beta,r` [rad, rad/s] instead of straight-ahead driving
    /// (Newton's method first): any equilibrium, on any branch.
    #[arg(long, allow_hyphen_values = true)]
    pub start: Option<String>,
    /// The free parameter's value at --start (default: delta 0, the car's speed, mu 1).
    #[arg(long, allow_hyphen_values = true)]
    pub at: Option<f64>,
    /// With --start: simulate the open-loop car this many seconds from it first and start from
    /// where it settles [s].
    #[arg(long, allow_hyphen_values = true)]
    pub settle: Option<f64>,
    /// Branch switching: follow the second branch through special point N of the table
    /// (1-based; a BP, or a BT where a branch crosses); both branches are written.
    #[arg(long)]
    pub switch: Option<usize>,
    /// Print one JSON document on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the branch as CSV and the diagram as SVG and PNG into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `skidpad continue`.
pub fn run_continue(a: &ContinueArgs) -> Result<(), CliError> {
    let (car, car_name) = a.car.load()?;
    let (dmin, dmax) = a.param.default_window();
    let window = (a.min.unwrap_or(dmin), a.max.unwrap_or(dmax));
    if !(window.0.is_finite() && window.1.is_finite()) || window.0 >= window.1 {
        return Err(usage!(
            "--min {} and --max {}: expected a non-empty parameter window, finite with --min < --max",
            window.0,
            window.1
        ));
    }
    // The fixed value of the free parameter is its start: rejected rather than ignored.
    let unused = match a.param {
        Param::Delta => (a.delta != 0.0).then_some("delta"),
        Param::Speed => a.speed.is_some().then_some("speed"),
        Param::Mu => (a.mu != 1.0).then_some("mu"),
    };
    if let Some(name) = unused {
        return Err(usage!(
            "--{name} fixes {name} when another parameter is free; with --param {name} use --min/--max"
        ));
    }
    if a.max_points > 1_000_000 {
        return Err(usage!(
            "--max-points {}: expected at most 10^6",
            a.max_points
        ));
    }
    // The same plausible ranges as every other command's --speed and --mu.
    if let Some(v) = a.speed {
        if !(v.is_finite() && v > 0.0 && v <= 150.0) {
            return Err(usage!("--speed {v}: expected a speed in (0, 150] m/s"));
        }
    }
    if !(a.mu.is_finite() && a.mu > 0.0 && a.mu <= 10.0) {
        return Err(usage!(
            "--mu {}: expected a friction scale in (0, 10]",
            a.mu
        ));
    }
    let (cap, what) = match a.param {
        Param::Speed => (150.0, "speed in (0, 150] m/s"),
        Param::Mu => (10.0, "friction scale in (0, 10]"),
        Param::Delta => (f64::INFINITY, ""),
    };
    if a.param != Param::Delta && (window.0 <= 0.0 || window.1 > cap) {
        return Err(usage!(
            "--min {} / --max {}: expected a window of {what}",
            window.0,
            window.1
        ));
    }
    if a.start.is_none() {
        let p0 = match a.param {
            Param::Delta => 0.0,
            Param::Speed => a.speed.unwrap_or(car.vehicle.speed),
            Param::Mu => 1.0,
        };
        if p0 < window.0 || p0 > window.1 {
            return Err(usage!(
                "--min {} / --max {}: the branch starts at {} = {} (straight-ahead driving{}), outside the window; widen it, or start elsewhere with --start BETA,R --at VALUE",
                window.0,
                window.1,
                a.param.as_str(),
                p0,
                if a.param == Param::Delta { "" } else { ", the car's value" }
            ));
        }
    }
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let mut spec = DiagramSpec::new(car, a.model, a.param).with_window(window);
    spec.delta = a.delta;
    spec.speed = a.speed.unwrap_or(car.vehicle.speed);
    spec.mu = a.mu;
    spec.options.max_points = a.max_points;
    if let Some(ds) = a.ds {
        spec.options.ds = ds;
    }
    if let Some(ds_max) = a.ds_max {
        spec.options.ds_max = ds_max;
    }
    match (&a.start, a.at, a.settle) {
        (None, Some(_), _) => return Err(usage!("--at gives the free parameter's value at --start; without --start the branch starts at straight-ahead driving")),
        (None, _, Some(_)) => return Err(usage!("--settle simulates from the --start state; give --start beta,r")),
        (Some(st), at, settle) => {
            let (beta, r) = crate::cli::parse_pair(st, "start", "beta,r: two finite numbers [rad, rad/s]")?;
            let at = at.unwrap_or(match a.param {
                Param::Delta => 0.0,
                Param::Speed => spec.speed,
                Param::Mu => 1.0,
            });
            if !at.is_finite() || at < window.0 || at > window.1 {
                return Err(usage!(
                    "--at {at}: expected a value of {} inside the window {}..{}",
                    a.param.as_str(),
                    window.0,
                    window.1
                ));
            }
            spec.start = match settle {
                None => Start::State { state: vec![beta, r], at },
                Some(t) if t.is_finite() && t > 0.0 && t <= 1e4 => Start::Settle {
                    state: vec![beta, r],
                    at,
                    time: t,
                },
                Some(t) => return Err(usage!("--settle {t}: expected a positive time of at most 10^4 s")),
            };
        }
        (None, None, None) => {}
    }
    let branch = diagram(&spec).map_err(|e| {
        let e = CliError::from_diagram(e);
        match (&a.start, a.settle) {
            (None, _) => e,
            (Some(_), None) => e.context("--start"),
            (Some(_), Some(_)) => e.context("--start/--settle"),
        }
    })?;
    if a.start.is_some() {
        if let Some(p0) = branch.points.iter().find(|p| p.arclength == 0.0) {
            note(&format!(
                "skidpad continue: started at the equilibrium beta = {}, r = {} ({} = {})",
                p0.state[0],
                p0.state[1],
                a.param.as_str(),
                p0.param
            ));
        }
    }
    let fixed = match a.param {
        Param::Delta => format!(
            "V = {} m/s, μ = {}",
            short(spec.speed),
            short(spec.mu * car.mu)
        ),
        Param::Speed => format!(
            "δ = {} rad, μ = {}",
            short(spec.delta),
            short(spec.mu * car.mu)
        ),
        Param::Mu => format!(
            "δ = {} rad, V = {} m/s",
            short(spec.delta),
            short(spec.speed)
        ),
    };
    let title = format!("{car_name}, model {}, {fixed}", a.model.as_str());
    let second = match a.switch {
        None => None,
        Some(k) if k == 0 || k > branch.special_points.len() => {
            return Err(usage!(
                "--switch {k}: expected the number of a special point of the table, 1..={}",
                branch.special_points.len()
            ))
        }
        Some(k) => Some(
            skidpad_analysis::switch(&spec, &branch, k)
                .map_err(|e| CliError::from_diagram(e).context(&format!("--switch {k}")))?,
        ),
    };
    if a.json {
        let mut doc = json::branch(&branch, &car_name, a.model);
        doc["fixed"] = serde_json::json!({
            "delta": (a.param != Param::Delta).then_some(spec.delta),
            "speed": (a.param != Param::Speed).then_some(spec.speed),
            "mu": (a.param != Param::Mu).then_some(spec.mu),
        });
        doc["switched_at"] = serde_json::json!(a.switch);
        if let Some(b2) = &second {
            doc["switched"] = json::branch(b2, &car_name, a.model);
        }
        print_json(&doc)?;
    } else {
        out(&text::special_points(&branch, &title))?;
        if let Some(b2) = &second {
            out(&format!(
                "\nsecond branch, switched at special point {}:\n",
                a.switch.unwrap_or(0)
            ))?;
            out(&text::special_points(b2, &title))?;
        }
    }
    note(&format!("skidpad continue: {}", branch.stop_summary()));
    if let Some(b2) = &second {
        note(&format!(
            "skidpad continue: second branch: {}",
            b2.stop_summary()
        ));
    }
    if let Some(dir) = &a.out {
        let stem = format!(
            "branch_{}_{}_{}",
            car_stem(&car_name),
            a.model.as_str(),
            a.param.as_str()
        );
        write_branch_csv(&branch, &dir.join(format!("{stem}.csv"))).map_err(CliError::runtime)?;
        if let Some(b2) = &second {
            write_branch_csv(b2, &dir.join(format!("{stem}_switched.csv")))
                .map_err(CliError::runtime)?;
        }
        let car = a.car.title();
        let fig = diagram_figure(
            &format!(
                "Equilibria against {}, {car}",
                match a.param {
                    Param::Delta => "δ",
                    Param::Speed => "V",
                    Param::Mu => "μ",
                }
            ),
            &match &second {
                None => vec![(&branch, a.model.description().to_string())],
                Some(b2) => vec![
                    (&branch, a.model.description().to_string()),
                    (
                        b2,
                        format!("second branch (switched at {})", a.switch.unwrap_or(0)),
                    ),
                ],
            },
            None,
        );
        skidpad_report::render(&fig, &dir.join(&stem)).map_err(CliError::runtime)?;
    }
    Ok(())
}

fn car_stem(name: &str) -> String {
    Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "car".into())
}
