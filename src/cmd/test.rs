//! `skidpad test`: standard vehicle tests. `iso4138`: steady-state circular driving
//! (constant speed, increasing steer) from the equilibrium branch; `iso7401`: step steer;
//! `sine-dwell`: FMVSS 126 / UN R140.

use crate::cli::{note, out, prepare_out_dir, print_json, CarArgs, CliError, OperatingPoint};
use clap::{Args, Subcommand};
use skidpad_analysis::{iso4138, Iso4138};
use skidpad_report::{render, write_csv, Figure, LineStyle, Panel, Series, DOUBLE_COLUMN};
use skidpad_steer::Controller;
use skidpad_vehicle::{ModelKind, GRAVITY};
use std::path::PathBuf;

/// Arguments of `skidpad test`.
#[derive(Debug, Args)]
pub struct TestArgs {
    /// Which test.
    #[command(subcommand)]
    pub test: Test,
}

/// The standard tests.
#[derive(Debug, Subcommand)]
pub enum Test {
    /// ISO 4138 steady-state circular driving: understeer gradient, characteristic or critical
    /// speed, steering-angle and sideslip gradients, the handling diagram.
    Iso4138(Iso4138Args),
    /// ISO 7401 step steer: steady-state gains, response times to 90 % of the steady yaw rate
    /// and lateral acceleration, yaw-rate peak response time and overshoot.
    Iso7401(Iso7401Args),
    /// Sine with dwell (FMVSS 126 / UN R140) at 80 km/h, open loop or with a controller: the
    /// benchmark handwheel angle at 0.3 g, the amplitude series and each run's yaw-rate ratios
    /// and lateral displacement against their limits.
    SineDwell(SineDwellArgs),
}

/// Arguments of `skidpad test sine-dwell`.
#[derive(Debug, Args)]
pub struct SineDwellArgs {
    /// The car (its `[steering] ratio`, default 16).
    #[command(flatten)]
    pub car: CarArgs,
    /// Friction scale (the test speed is 80 km/h).
    #[arg(long, allow_hyphen_values = true)]
    pub mu: Option<f64>,
    /// Controller: none, mcs, pi or lqr, with its defaults, through the car's actuator.
    #[arg(long, default_value = "none")]
    pub controller: Controller,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
    /// Write `sine_dwell.csv` (one row per run) and the figure (SVG, PNG) into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `skidpad test iso7401`.
#[derive(Debug, Args)]
pub struct Iso7401Args {
    /// The car.
    #[command(flatten)]
    pub car: CarArgs,
    /// Its speed and friction.
    #[command(flatten)]
    pub op: OperatingPoint,
    /// Final road-wheel angle [rad] (`2deg` for degrees). Default: the angle of the steady turn
    /// at a_y = 4 m/s² (ISO 7401's level), or at half the largest stable a_y when the car
    /// cannot reach 4 m/s² in a stable steady turn (stated).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::cli::parse_angle)]
    pub amplitude: Option<f64>,
    /// Duration of the steering ramp [s] (ISO 7401: as fast as possible; 0.1 s default).
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    pub ramp: f64,
    /// Simulated time [s] (the yaw rate must settle to 1e-3 over the last second).
    #[arg(long, default_value_t = 8.0, allow_hyphen_values = true)]
    pub t_end: f64,
    /// Controller: none, mcs, pi or lqr, with its defaults, through the car's actuator.
    #[arg(long, default_value = "none")]
    pub controller: Controller,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
    /// Write the run (`iso7401.csv`: t, beta, r, delta, delta_f, X, Y, a_y, ...) and the figure
    /// (SVG, PNG) into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `skidpad test iso4138`.
#[derive(Debug, Args)]
pub struct Iso4138Args {
    /// The car.
    #[command(flatten)]
    pub car: CarArgs,
    /// Its speed and friction.
    #[command(flatten)]
    pub op: OperatingPoint,
    /// Largest road-wheel angle of the steer sweep [rad, or `deg` suffix] (default: the
    /// actuator's angle limit).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::cli::parse_angle)]
    pub max_steer: Option<f64>,
    /// Print one JSON document.
    #[arg(long)]
    pub json: bool,
    /// Write `iso4138.csv` and the handling diagram (SVG, PNG) into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `skidpad test`.
pub fn run_test(a: &TestArgs) -> Result<(), CliError> {
    match &a.test {
        Test::Iso4138(t) => run_iso4138(t),
        Test::Iso7401(t) => run_iso7401(t),
        Test::SineDwell(t) => run_sine_dwell(t),
    }
}

fn run_iso4138(a: &Iso4138Args) -> Result<(), CliError> {
    let (mut car, name) = a.car.load()?;
    a.op.apply(&mut car)?;
    let w = a.max_steer.unwrap_or(car.actuator.max_angle);
    if !(w.is_finite() && w > 0.0 && w < std::f64::consts::FRAC_PI_2) {
        return Err(crate::usage!(
            "--max-steer {w}: expected a road-wheel angle in (0, pi/2) rad"
        ));
    }
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let r = iso4138(&car, ModelKind::Full, (-w, w)).map_err(CliError::from_diagram)?;
    if a.json {
        print_json(&document(&r, &name))?;
    } else {
        out(&table(&r, &name))?;
    }
    let st = &r.branch.stats;
    note(&format!(
        "skidpad test iso4138: {} branch points, {} Newton iterations, {} Jacobians, {:.3} ms; {}",
        st.points,
        st.newton_iterations,
        st.evals.jacobian_evals,
        st.wall_time_s * 1e3,
        r.branch.stop_summary()
    ));
    if let Some(dir) = &a.out {
        let rows: Vec<Vec<f64>> = r
            .turns
            .iter()
            .map(|t| {
                vec![
                    t.a_y,
                    t.delta,
                    t.beta,
                    t.r,
                    t.steer_gradient,
                    t.understeer,
                    Iso4138::deg_per_g(t.understeer),
                    t.sideslip_gradient,
                ]
            })
            .collect();
        write_csv(
            &dir.join("iso4138.csv"),
            &[
                "a_y_m_s2",
                "delta_rad",
                "beta_rad",
                "r_rad_s",
                "steer_gradient_rad_per_m_s2",
                "understeer_rad_per_m_s2",
                "understeer_deg_per_g",
                "sideslip_gradient_rad_per_m_s2",
            ],
            &rows,
        )
        .map_err(CliError::runtime)?;
        render(&figure(&r, &a.car.short_title()), &dir.join("iso4138"))
            .map_err(CliError::runtime)?;
    }
    Ok(())
}

fn run_iso7401(a: &Iso7401Args) -> Result<(), CliError> {
    use skidpad_steer::SimSpec;
    use skidpad_study::standard::{iso7401, iso7401_amplitude, StandardError};
    let (mut car, name) = a.car.load()?;
    a.op.apply(&mut car)?;
    if !(a.ramp.is_finite() && a.ramp > 0.0 && a.ramp <= 2.0) {
        return Err(crate::usage!(
            "--ramp {}: expected a duration in (0, 2] s",
            a.ramp
        ));
    }
    if !(a.t_end.is_finite() && a.t_end > a.ramp + 2.0 && a.t_end <= 600.0) {
        return Err(crate::usage!(
            "--t-end {}: expected more than --ramp + 2 s and at most 600 s",
            a.t_end
        ));
    }
    let (amplitude, how) = match a.amplitude {
        Some(d) if d.is_finite() && d != 0.0 && d.abs() < 0.6 => (d, "given".to_string()),
        Some(d) => {
            return Err(crate::usage!(
                "--amplitude {d}: expected a non-zero road-wheel angle below 0.6 rad"
            ))
        }
        None => {
            let s = iso7401_amplitude(&car).map_err(|e| match e {
                StandardError::Diagram(d) => CliError::from_diagram(d),
                e => CliError::runtime(e),
            })?;
            (s.delta, s.describe())
        }
    };
    let base = SimSpec::base(car, crate::cli::default_control(a.controller));
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let (r, m) = iso7401(&car, &base, amplitude, a.ramp, a.t_end).map_err(|e| match e {
        StandardError::Steer(e) => steer_error(e),
        e => CliError::runtime(e),
    })?;
    let m = m.map_err(CliError::runtime)?;
    if let Some(dir) = &a.out {
        skidpad_output::write_run(dir, "iso7401", &r).map_err(CliError::runtime)?;
        let fig = skidpad_output::iso7401_figure(
            &format!(
                "ISO 7401 step steer, {name}, V = {} m/s, {}, δ = {:.3}°",
                car.vehicle.speed,
                controller_name(a.controller),
                amplitude.to_degrees()
            ),
            &r,
            &m,
        );
        render(&fig, &dir.join("iso7401")).map_err(CliError::runtime)?;
    }
    note(&format!(
        "skidpad test iso7401: amplitude {} rad: {how}; {} RHS evaluations, {} steps",
        amplitude, r.stats.rhs_evals, r.stats.accepted_steps
    ));
    if a.json {
        print_json(&skidpad_output::json::iso7401(
            &name,
            car.vehicle.speed,
            amplitude,
            &how,
            a.controller,
            a.ramp,
            &m,
            &r,
        ))?;
    } else {
        out(&format!(
            "ISO 7401 step steer, {name}, V = {} m/s, {}, road-wheel angle {:.6} rad ({:.3} deg) over {} s\n\
             time origin (50 % of the input)      {:.4} s\n\
             steady yaw rate / gain               {:.6} rad/s, {:.6} 1/s\n\
             steady lateral acceleration / gain   {:.6} m/s² ({:.4} g), {:.6} m/s²/rad\n\
             response time, yaw rate (90 %)       {:.4} s\n\
             response time, lateral acc. (90 %)   {:.4} s\n\
             peak response time, yaw rate         {}\n\
             yaw-rate overshoot                   {:.2} %\n",
            car.vehicle.speed,
            controller_text(a.controller),
            amplitude,
            amplitude.to_degrees(),
            a.ramp,
            m.t0,
            m.r_steady,
            m.yaw_rate_gain,
            m.a_y_steady,
            m.a_y_steady / GRAVITY,
            m.a_y_gain,
            m.yaw_rate_response_time,
            m.a_y_response_time,
            m.yaw_rate_peak_time
                .map(|t| format!("{t:.4} s"))
                .unwrap_or_else(|| "none (the yaw rate rises monotonically)".into()),
            100.0 * m.yaw_rate_overshoot
        ))?;
    }
    Ok(())
}

fn run_sine_dwell(a: &SineDwellArgs) -> Result<(), CliError> {
    use skidpad_steer::{swd, SimSpec};
    let (mut car, name) = a.car.load()?;
    OperatingPoint {
        speed: None,
        mu: a.mu,
    }
    .apply(&mut car)?;
    let base = SimSpec::base(car, crate::cli::default_control(a.controller));
    if let Some(dir) = &a.out {
        prepare_out_dir(dir)?;
    }
    let t = swd::sine_with_dwell(&car, &base).map_err(steer_error)?;
    if let Some(dir) = &a.out {
        skidpad_output::write_swd(&dir.join("sine_dwell.csv"), &t).map_err(CliError::runtime)?;
        if t.benchmark.a.is_some() {
            let fig = skidpad_output::swd_figure(
                &format!("Sine with dwell, {name}, {}", controller_name(a.controller)),
                &t,
            );
            render(&fig, &dir.join("sine_dwell")).map_err(CliError::runtime)?;
        } else {
            note("skidpad test sine-dwell: no figure: the car cannot reach 0.3 g, so there are no runs (sine_dwell.csv has the header only)");
        }
    }
    if a.json {
        print_json(&skidpad_output::json::sine_with_dwell(
            &name,
            a.controller,
            car.steering_ratio,
            &t,
        ))?;
        return Ok(());
    }
    let mut s = format!(
        "Sine with dwell (FMVSS 126 / UN R140), {name}, 80 km/h (22.22 m/s), {}, steering ratio {}\n",
        controller_text(a.controller),
        car.steering_ratio
    );
    match t.benchmark.a {
        None => {
            s += &format!(
                "the slowly increasing steer reaches {:.3} g at most ({}): the car cannot reach 0.3 g, so the benchmark angle A and the test do not exist for it\n",
                t.benchmark.max_a_y / GRAVITY,
                t.benchmark.status
            );
        }
        Some(aa) => {
            s += &format!(
                "benchmark A = {:.2} deg of handwheel at 0.3 g (regression over 0.1-0.375 g, {} samples)\n",
                aa.to_degrees(),
                t.benchmark.samples
            );
            s += &format!(
                "{:>7} {:>11} {:>12} {:>10} {:>10} {:>12} {:>6}\n",
                "A", "hw [deg]", "status", "r(1.0)/pk", "r(1.75)/pk", "Y(1.07) [m]", "pass"
            );
            let f = |v: Option<f64>, pct: bool| match v {
                Some(x) if pct => format!("{:.1} %", 100.0 * x),
                Some(x) => format!("{x:.3}"),
                None => "-".into(),
            };
            for r in &t.runs {
                s += &format!(
                    "{:>7.2} {:>11.1} {:>12} {:>10} {:>10} {:>12} {:>6}\n",
                    r.multiple * r.amplitude.signum(),
                    r.amplitude.to_degrees(),
                    r.status,
                    f(r.ratio_1_0, true),
                    f(r.ratio_1_75, true),
                    f(r.lateral_displacement, false),
                    if r.pass { "yes" } else { "no" }
                );
            }
            let all = t.runs.iter().all(|r| r.pass);
            s += &format!(
                "limits: yaw-rate ratio at 1.0 s after completion of steer ≤ 35 %, at 1.75 s ≤ 20 %; lateral displacement at 1.07 s ≥ 1.83 m for runs of 5A and more\nresult: {}\n",
                if all { "pass" } else { "fail" }
            );
        }
    }
    out(&s)
}

/// A manoeuvre's error: a controller that cannot be designed for the car, or an invalid car,
/// is bad input (exit 2); anything else a runtime failure.
fn steer_error(e: skidpad_steer::SteerError) -> CliError {
    use skidpad_steer::SteerError as S;
    match e {
        S::Baseline(_) | S::Mcs(_) | S::Vehicle(_) => CliError::usage(e),
        e => CliError::runtime(e),
    }
}

/// How a figure's title names the control: `open loop`, `MCS`, `PI`, `LQR`.
fn controller_name(c: Controller) -> String {
    match c {
        Controller::None => "open loop".into(),
        c => c.as_str().to_uppercase(),
    }
}

/// How a test's header names the control.
fn controller_text(c: Controller) -> String {
    match c {
        Controller::None => controller_name(c),
        c => format!(
            "{} (defaults, through the car's actuator)",
            controller_name(c)
        ),
    }
}

fn speeds(r: &Iso4138) -> String {
    match (r.characteristic_speed, r.critical_speed) {
        (Some(v), _) => format!("characteristic speed {v:.3} m/s ({:.1} km/h)", v * 3.6),
        (_, Some(v)) => format!("critical speed {v:.3} m/s ({:.1} km/h)", v * 3.6),
        _ => "neutral steer (K = 0)".into(),
    }
}

fn table(r: &Iso4138, name: &str) -> String {
    let mut s = format!(
        "ISO 4138 steady-state circular driving, {name}, V = {} m/s (road-wheel angle)\n",
        r.speed
    );
    s += &format!(
        "understeer gradient at a_y -> 0: K = {:.9e} rad/(m/s²) = {:.6} deg/g (linear single-track formula (m/l)(a_r/C_f - a_f/C_r): {:.9e}); {}\n",
        r.k0,
        Iso4138::deg_per_g(r.k0),
        r.k0_linear,
        speeds(r)
    );
    s += &format!(
        "stable steady turns from straight ahead up to a_y = {:.4} m/s² ({:.3} g){}\n",
        r.max_a_y,
        r.max_a_y / GRAVITY,
        if r.ends_at_special_point {
            ", where they end (a fold)"
        } else {
            ": the steer sweep ended at --max-steer before they did"
        }
    );
    s += &format!(
        "{:>10} {:>12} {:>12} {:>14} {:>12} {:>16}  (gradients in rad/(m/s²))\n",
        "a_y [g]", "delta [rad]", "beta [rad]", "K [deg/g]", "ddelta/da_y", "dbeta/da_y"
    );
    // About twelve rows, evenly in a_y.
    let step = (r.max_a_y / 12.0).max(1e-9);
    let mut next = 0.0;
    for t in &r.turns {
        if t.a_y + 1e-12 >= next || std::ptr::eq(t, r.turns.last().unwrap_or(t)) {
            s += &format!(
                "{:>10.4} {:>12.6} {:>12.6} {:>14.6} {:>12.4e} {:>16.4e}\n",
                t.a_y / GRAVITY,
                t.delta,
                t.beta,
                Iso4138::deg_per_g(t.understeer),
                t.steer_gradient,
                t.sideslip_gradient
            );
            next = t.a_y + step;
        }
    }
    s
}

fn document(r: &Iso4138, name: &str) -> serde_json::Value {
    skidpad_output::json::iso4138(r, name)
}

/// The handling diagram (steering angle against lateral acceleration, with the neutral-steer
/// line `l/R = l a_y/V²`) and the understeer gradient against lateral acceleration.
fn figure(r: &Iso4138, name: &str) -> Figure {
    let g = GRAVITY;
    let mut left = Panel {
        title: "steering angle against lateral acceleration".into(),
        x_label: "a_y [g]".into(),
        y_label: "road-wheel angle δ [deg]".into(),
        ..Default::default()
    };
    left.series.push(Series {
        label: Some("steady turns (stable)".into()),
        points: r
            .turns
            .iter()
            .map(|t| (t.a_y / g, t.delta.to_degrees()))
            .collect(),
        style: LineStyle::solid(0),
    });
    let amax = r.max_a_y;
    left.series.push(Series {
        label: Some("neutral steer, l a_y/V²".into()),
        points: vec![
            (0.0, 0.0),
            (
                amax / g,
                (r.wheelbase * amax / (r.speed * r.speed)).to_degrees(),
            ),
        ],
        style: LineStyle::dashed(1),
    });
    let mut right = Panel {
        title: "understeer gradient".into(),
        x_label: "a_y [g]".into(),
        y_label: "K [deg/g]".into(),
        ..Default::default()
    };
    right.series.push(Series {
        label: None,
        points: r
            .turns
            .iter()
            .map(|t| (t.a_y / g, Iso4138::deg_per_g(t.understeer)))
            .collect(),
        style: LineStyle::solid(0),
    });
    Figure {
        title: format!(
            "ISO 4138 steady-state circular driving, {name}, V = {} m/s",
            r.speed
        ),
        panels: vec![left, right],
        columns: 2,
        size: (DOUBLE_COLUMN, 470),
        key: Vec::new(),
    }
}
