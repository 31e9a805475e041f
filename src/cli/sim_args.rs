//! The manoeuvre arguments of `simulate` and `sweep`, turned into a [`SimSpec`].

use super::{CarArgs, CliError};
use crate::usage;
use clap::Args;
use skidpad_sim::Method;
pub use skidpad_steer::options::default_control;
use skidpad_steer::options::{self, ManoeuvreOptions, OptionError, YawLimit};
use skidpad_steer::{optimise, AntiWindup, Controller, Plant, Reference, SimSpec};
use skidpad_vehicle::ActuatorModel;
use std::path::PathBuf;

/// Arguments of `skidpad simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The car: built-in on a road, or from a file.
    #[command(flatten)]
    pub car: CarArgs,
    /// Its speed and friction.
    #[command(flatten)]
    pub op: super::OperatingPoint,
    /// Driver's steering: step:A[@T], ramp:A,D[@T], sine:A,F[@T] or file:PATH.csv (A in rad,
    /// degrees with a `deg` suffix, step:2deg, or degrees of handwheel with `hw`, step:30hw,
    /// through the car's steering ratio; s, Hz).
    #[arg(long, allow_hyphen_values = true)]
    pub steer: String,
    /// Controller: none, mcs, pi (yaw-rate feedforward + PI) or lqr (LQR with integral
    /// action); every controller acts through the car's steering actuator.
    #[arg(long, default_value = "none")]
    pub controller: Controller,
    /// PI proportional gain K_p [s] [default: 0.3]. Only with --controller pi.
    #[arg(long, allow_hyphen_values = true)]
    pub kp: Option<f64>,
    /// PI integral gain K_i [1] [default: 3]. Only with --controller pi.
    #[arg(long, allow_hyphen_values = true)]
    pub ki: Option<f64>,
    /// LQR state weights `q_beta,q_r,q_zeta` on the sideslip error [1/rad^2], the yaw-rate
    /// error [1/(rad/s)^2] and its integral [1/rad^2] [default: 2500,400,2500]. Only with
    /// --controller lqr.
    #[arg(long, allow_hyphen_values = true)]
    pub lqr_q: Option<String>,
    /// LQR weight on the steering correction [1/rad^2] [default: 400]. Only with --controller
    /// lqr.
    #[arg(long, allow_hyphen_values = true)]
    pub lqr_r: Option<f64>,
    /// Friction bound of the PI/LQR yaw-rate target, as a fraction in (0, 10] of the design
    /// car's steady limit a_max/V, or `none` [default: 0.85]. Only with --controller pi or lqr.
    #[arg(long, allow_hyphen_values = true)]
    pub yaw_limit: Option<String>,
    /// MCS reference model: linear (the linearised canonical model; the default) or nonlinear
    /// (HFR car). Only with --controller mcs.
    #[arg(long)]
    pub reference: Option<Reference>,
    /// Plant: canonical (Eq. 10), real (Eqs. 1-3) or untransformed (MCS in (beta, r), Fig. 11);
    /// PI and LQR act on the real plant.
    #[arg(long, default_value = "real")]
    pub plant: Plant,
    /// End time [s].
    #[arg(long, default_value_t = 4.0, allow_hyphen_values = true)]
    pub t_end: f64,
    /// Relative tolerance.
    #[arg(long, default_value_t = 1e-8, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Absolute tolerance.
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    pub atol: f64,
    /// Integrator: dop853 or dopri5.
    #[arg(long, default_value = "dop853")]
    pub method: Method,
    /// Budget of integration steps (accepted + rejected); the run fails cleanly past it.
    #[arg(long, default_value_t = 200_000)]
    pub max_steps: u64,
    /// Sampling interval of the series [s] [default: 0.01]. Not with `sweep` (its metrics are
    /// sampled every --metrics-dt).
    #[arg(long, allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// MCS integral weight alpha [default: 1e5]. Only with --controller mcs.
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<f64>,
    /// MCS proportional weight beta_w [default: 6e3]. Only with --controller mcs.
    #[arg(long, allow_hyphen_values = true)]
    pub beta_w: Option<f64>,
    /// MCS leakage sigma (sigma-modification) [default: 0 = off]. Only with --controller mcs.
    #[arg(long, allow_hyphen_values = true)]
    pub sigma: Option<f64>,
    /// Output weights C_e as `c1,c2` (default: [0 1] P; tuned by Nelder-Mead for the
    /// untransformed plant). Only with --controller mcs.
    #[arg(long, allow_hyphen_values = true)]
    pub c_e: Option<String>,
    /// Steering actuator: limited (angle limit, rate limit, servo lag; the car file's
    /// `[actuator]`, defaults 0.5 rad, 0.4 rad/s, 0.02 s) or ideal (no limits). Only with a
    /// controller (mcs, pi, lqr) [default: the car's, limited for the built-in cars].
    #[arg(long)]
    pub actuator: Option<ActuatorModel>,
    /// Road-wheel angle limit of the actuator [rad]. Only with a limited actuator.
    #[arg(long, allow_hyphen_values = true)]
    pub max_steer: Option<f64>,
    /// Rate limit of the actuator [rad/s]. Only with a limited actuator.
    #[arg(long, allow_hyphen_values = true)]
    pub max_steer_rate: Option<f64>,
    /// Servo time constant of the actuator [s]. Only with a limited actuator.
    #[arg(long, allow_hyphen_values = true)]
    pub actuator_lag: Option<f64>,
    /// Integral anti-windup under actuator saturation (MCS's integral gains, PI's and LQR's
    /// integral): conditional (freeze the integral while a limit acts and it pushes into it)
    /// or none. Only with a controller and a limited actuator [default: conditional].
    #[arg(long)]
    pub anti_windup: Option<AntiWindup>,
    /// Loss of control: |beta| beyond this angle [rad] gives the status lost_control
    /// [default: 0.1745 = 10 deg].
    #[arg(long, allow_hyphen_values = true)]
    pub sideslip_limit: Option<f64>,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write into this folder: `simulate`, the series as CSV and the plots as SVG and PNG;
    /// `sweep`, the status figure (SVG, PNG).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn parse_list(s: &str, option: &str, expected: &str) -> Result<Vec<f64>, CliError> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    v.map_err(|_| usage!("--{option} `{s}`: expected {expected}"))
}

/// An option's name as this command line spells it: `max_steer` → `--max-steer`.
pub fn flag(name: &str) -> String {
    format!("--{}", name.replace('_', "-"))
}

/// The library's [`OptionError`] as a usage error in the command line's spelling.
pub fn option_error(e: OptionError) -> CliError {
    CliError::usage(anyhow::anyhow!("{}", e.render(flag)))
}

/// Builds the spec from the arguments (the checks are the library's,
/// [`skidpad_steer::options::build`]).
pub fn spec_from(a: &SimulateArgs) -> Result<SimSpec, CliError> {
    let (mut car, _) = a.car.load()?;
    a.op.apply(&mut car)?;
    let o = ManoeuvreOptions {
        steer: Some(a.steer.clone()),
        steer_table: None,
        controller: a.controller,
        plant: Some(a.plant),
        reference: a.reference,
        t_end: Some(a.t_end),
        rtol: Some(a.rtol),
        atol: Some(a.atol),
        method: Some(a.method),
        max_steps: Some(a.max_steps),
        dt: a.dt,
        alpha: a.alpha,
        beta_w: a.beta_w,
        sigma: a.sigma,
        c_e: a
            .c_e
            .as_deref()
            .map(|c| parse_list(c, "c-e", "two finite numbers `c1,c2`"))
            .transpose()?,
        kp: a.kp,
        ki: a.ki,
        lqr_q: a
            .lqr_q
            .as_deref()
            .map(|q| {
                parse_list(
                    q,
                    "lqr-q",
                    "three finite weights `q_beta,q_r,q_zeta`, each ≥ 0 and q_zeta > 0",
                )
            })
            .transpose()?,
        lqr_r: a.lqr_r,
        yaw_limit: a
            .yaw_limit
            .as_deref()
            .map(|y| match y {
                "none" => Ok(YawLimit::Unbounded),
                v => v.parse::<f64>().map(YawLimit::Fraction).map_err(|_| {
                    usage!(
                        "--yaw-limit `{v}`: expected a fraction of the friction limit in (0, 10] or `none`"
                    )
                }),
            })
            .transpose()?,
        actuator: a.actuator,
        max_steer: a.max_steer,
        max_steer_rate: a.max_steer_rate,
        actuator_lag: a.actuator_lag,
        anti_windup: a.anti_windup,
        sideslip_limit: a.sideslip_limit,
    };
    let (spec, warnings) = options::build(car, &o).map_err(option_error)?;
    for w in warnings {
        super::note(&format!("warning: {}", w.render(flag)));
    }
    Ok(spec)
}

/// Tunes `C_e` for an untransformed-plant spec without one (Fig. 11's procedure) and sets it.
pub fn ensure_c_e(spec: &mut SimSpec) -> Result<Option<optimise::Tuned>, CliError> {
    optimise::ensure_c_e(spec, 100)
        .map_err(|e| CliError::runtime(anyhow::anyhow!("tuning C_e: {e}")))
}
