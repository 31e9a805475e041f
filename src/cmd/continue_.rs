//! `skidpad continue`.

use crate::cli::{named, prepare_out_dir, print_json, CarArgs, CliError};
use crate::usage;
use clap::Args;
use serde_json::{json, Value};
use skidpad_analysis::{diagram, DiagramError, DiagramSpec};
use skidpad_cont::{Branch, ContinuationPar};
use skidpad_figures::{diagram_figure, write_branch_csv};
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
    /// Fixed steering angle [rad] when delta is not free.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub delta: f64,
    /// Fixed speed [m/s] when speed is not free (default: the car's).
    #[arg(long, allow_hyphen_values = true)]
    pub speed: Option<f64>,
    /// Fixed friction scale when mu is not free.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub mu: f64,
    /// Initial pseudo-arclength step (default: 1/200 of the window width, at most 1e-3).
    #[arg(long)]
    pub ds: Option<f64>,
    /// Largest pseudo-arclength step (default: 1/40 of the window width, at least 0.05).
    #[arg(long)]
    pub ds_max: Option<f64>,
    /// Point budget per direction.
    #[arg(long, default_value_t = ContinuationPar::default().max_points)]
    pub max_points: usize,
    /// Print one JSON document on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the branch as CSV and the diagram as SVG and PNG into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn diagram_error(e: DiagramError) -> CliError {
    match e {
        DiagramError::Continuation(
            skidpad_cont::ContError::StartNotConverged { .. }
            | skidpad_cont::ContError::StartTangent,
        )
        | DiagramError::Unreachable { .. } => CliError::runtime(e),
        _ => CliError::usage(e),
    }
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
    let branch = diagram(&spec).map_err(diagram_error)?;
    if a.json {
        let doc = branch_json(&branch, &car_name, a.model);
        print_json(&doc)?;
    } else {
        print!(
            "{}",
            special_table(&branch, &format!("{car_name}, model {}", a.model.as_str()))
        );
    }
    eprintln!("skidpad continue: {}", branch.stop_summary());
    if let Some(dir) = &a.out {
        let stem = format!(
            "branch_{}_{}_{}",
            car_stem(&car_name),
            a.model.as_str(),
            a.param.as_str()
        );
        write_branch_csv(&branch, &dir.join(format!("{stem}.csv"))).map_err(CliError::runtime)?;
        let fig = diagram_figure(
            &format!("Equilibria of the {} model ({car_name})", a.model.as_str()),
            &[(&branch, a.model.as_str().to_string())],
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

/// The JSON document of `skidpad continue --json`.
fn branch_json(b: &Branch, car: &str, model: ModelKind) -> Value {
    let pts: Vec<Value> = b
        .points
        .iter()
        .map(|p| {
            json!({
                "param": p.param,
                "state": named(&b.state_names, &p.state),
                "stable": p.stable,
                "eigenvalues": p.eigenvalues.iter().map(|e| e.pair()).collect::<Vec<_>>(),
                "arclength": p.arclength,
                "label": p.label.map(|l| l.as_str()),
            })
        })
        .collect();
    let sps: Vec<Value> = b
        .special_points
        .iter()
        .map(|s| {
            json!({
                "label": s.label.as_str(),
                "param": s.param,
                "state": named(&b.state_names, &s.state),
                "eigenvalues": s.eigenvalues.iter().map(|e| e.pair()).collect::<Vec<_>>(),
                "normal_form": s.normal_form,
                "frequency": s.frequency,
                "residual": s.residual,
                "index": s.index,
                "status": s.status,
            })
        })
        .collect();
    json!({
        "car": car,
        "model": model.as_str(),
        "param_name": b.param_name,
        "state_names": b.state_names,
        "points": pts,
        "special_points": sps,
        "stop_reason": b.stop_summary(),
        "stop_reasons": { "forward": b.stop_forward, "backward": b.stop_backward },
        "stats": b.stats,
    })
}

/// MATCONT-like table of the special points and a summary.
fn special_table(b: &Branch, title: &str) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "Equilibrium branch in `{}` ({title})", b.param_name);
    let _ = write!(s, "{:<5} {:>19}", "label", b.param_name);
    for n in &b.state_names {
        let _ = write!(s, " {n:>19}");
    }
    let _ = writeln!(s, "  {:<44} {:<9} normal form", "eigenvalues", "stability");
    for sp in &b.special_points {
        let _ = write!(s, "{:<5} {:>19.15}", sp.label.as_str(), sp.param);
        for v in &sp.state {
            let _ = write!(s, " {v:>19.15}");
        }
        let ev: Vec<String> = sp
            .eigenvalues
            .iter()
            .map(|e| {
                if e.im == 0.0 {
                    format!("{:.6e}", e.re)
                } else {
                    format!("{:.6e}{:+.6e}i", e.re, e.im)
                }
            })
            .collect();
        let nf = match (sp.normal_form, sp.frequency) {
            (Some(l1), Some(w)) => format!("l1 = {l1:.6e}, omega = {w:.6e}"),
            (Some(a), None) => format!("a = {a:.6e}"),
            (None, Some(w)) => format!("omega = {w:.6e}"),
            _ => String::new(),
        };
        // A special point is non-hyperbolic by definition (a zero or imaginary eigenvalue).
        let stab = "critical";
        let _ = writeln!(s, "  {:<44} {:<9} {nf}", ev.join(", "), stab);
    }
    if b.special_points.is_empty() {
        let _ = writeln!(s, "(no special points)");
    }
    let st = &b.stats;
    let _ = writeln!(
        s,
        "{} points, {} Newton iterations, {} Jacobians, {} RHS and {} second-derivative evaluations, {} rejected steps, {:.3} ms",
        st.points,
        st.newton_iterations,
        st.evals.jacobian_evals,
        st.evals.rhs_evals,
        st.evals.second_derivative_evals,
        st.rejected_steps,
        st.wall_time_s * 1e3
    );
    let _ = writeln!(s, "stop: {}", b.stop_summary());
    s
}
