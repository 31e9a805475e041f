//! The manoeuvre arguments of `simulate` and `sweep`, turned into a [`SimSpec`].

use super::{CarArgs, CliError};
use crate::usage;
use clap::Args;
use skidpad_core::validate::short;
use skidpad_mcs::McsWeights;
use skidpad_sim::{Method, Output};
use skidpad_steer::baseline::{BaselineConfig, Law, PiGains, DEFAULT_LQR, DEFAULT_PI};
use skidpad_steer::{
    optimise, AntiWindup, Control, Controller, McsConfig, OpenPlant, Plant, Reference, SimSpec,
    SteeringSpec, DEFAULT_WEIGHTS,
};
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
    /// Friction bound of the PI/LQR yaw-rate target, as a fraction of the design car's steady
    /// limit a_max/V, or `none` [default: 0.85]. Only with --controller pi or lqr.
    #[arg(long, allow_hyphen_values = true)]
    pub yaw_limit: Option<String>,
    /// MCS reference model: linear (the linearised canonical model; the default) or nonlinear
    /// (HFR car). Only with --controller mcs.
    #[arg(long)]
    pub reference: Option<Reference>,
    /// Plant: canonical (Eq. 10), real (Eqs. 1-3) or untransformed (MCS in (beta, r), Fig. 11).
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
    /// `[actuator]`, defaults 0.5 rad, 0.4 rad/s, 0.02 s) or ideal (no limits). Only with
    /// --controller mcs [default: the car's, limited for the built-in cars].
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
    /// MCS integral anti-windup under actuator saturation: conditional (freeze the integral
    /// gains while a limit acts and adaptation pushes into it) or none. Only with a limited
    /// actuator [default: conditional].
    #[arg(long)]
    pub anti_windup: Option<AntiWindup>,
    /// Loss of control: |beta| beyond this angle [rad] gives the status lost_control
    /// [default: 0.1745 = 10 deg].
    #[arg(long, allow_hyphen_values = true)]
    pub sideslip_limit: Option<f64>,
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write the series as CSV and the plots as SVG and PNG into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn parse_lqr_q(s: &str) -> Result<[f64; 3], CliError> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if v.len() == 3 && v.iter().all(|x| x.is_finite() && *x >= 0.0) && v[2] > 0.0 => {
            Ok([v[0], v[1], v[2]])
        }
        _ => Err(usage!(
            "--lqr-q `{s}`: expected three finite weights `q_beta,q_r,q_zeta`, each ≥ 0 and q_zeta > 0"
        )),
    }
}

fn parse_yaw_limit(s: &str) -> Result<Option<f64>, CliError> {
    if s == "none" {
        return Ok(None);
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 10.0 => Ok(Some(v)),
        _ => Err(usage!(
            "--yaw-limit `{s}`: expected a fraction of the friction limit in (0, 10] or `none`"
        )),
    }
}

fn parse_c_e(s: &str) -> Result<Vec<f64>, CliError> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if v.len() == 2 && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(usage!("--c-e `{s}`: expected two finite numbers `c1,c2`")),
    }
}

/// The largest road-wheel angle taken without a warning \[rad\] (about 34°, a passenger car's lock).
pub const PLAUSIBLE_WHEEL_ANGLE: f64 = 0.6;

/// Builds the spec from the arguments.
pub fn spec_from(a: &SimulateArgs) -> Result<SimSpec, CliError> {
    let (car, _) = a.car.load()?;
    let steering = SteeringSpec::parse_with_ratio(&a.steer, Some(car.steering_ratio))
        .and_then(SteeringSpec::load)
        .map_err(|e| usage!("--steer: {e}"))?;
    let pos = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(usage!("--{name} = {v}: expected a finite positive number"))
        }
    };
    pos("t-end", a.t_end)?;
    pos("rtol", a.rtol)?;
    pos("atol", a.atol)?;
    let dt = a.dt.unwrap_or(0.01);
    pos("dt", dt)?;
    if dt > a.t_end {
        return Err(usage!(
            "--dt {} is longer than --t-end {}: expected a sampling interval within the run",
            short(dt),
            short(a.t_end)
        ));
    }
    // Looser tolerances give trajectories that are not solutions, reported as if they were.
    if a.rtol > 0.1 || a.atol > 1.0 {
        return Err(usage!(
            "--rtol {} / --atol {}: expected rtol ≤ 0.1 and atol ≤ 1 (looser tolerances do not resolve the car's dynamics)",
            short(a.rtol),
            short(a.atol)
        ));
    }
    // A road-wheel angle past ~34° is beyond the lock of a passenger car: most likely degrees
    // given without their `deg` suffix. A warning, not an error (a test rig may do it).
    let peak = steering.peak(a.t_end);
    if peak >= std::f64::consts::FRAC_PI_2 {
        return Err(usage!(
            "--steer reaches |delta| = {} rad: expected a road-wheel angle below pi/2 (angles are in rad unless suffixed `deg`, e.g. step:2deg)",
            short(peak)
        ));
    }
    if peak > PLAUSIBLE_WHEEL_ANGLE {
        super::note(&format!(
            "warning: --steer reaches |delta| = {} rad ({} deg), beyond a plausible road-wheel angle ({PLAUSIBLE_WHEEL_ANGLE} rad = {:.0} deg); angles are in rad unless suffixed `deg` (e.g. step:2deg)",
            short(peak),
            short(peak.to_degrees()),
            PLAUSIBLE_WHEEL_ANGLE.to_degrees()
        ));
    }
    if a.t_end > 3600.0 {
        return Err(usage!("--t-end {} s: expected at most 3600 s", a.t_end));
    }
    if a.t_end / dt > 1e6 {
        return Err(usage!(
            "--dt {} over --t-end {} gives more than 10^6 samples",
            short(dt),
            a.t_end
        ));
    }
    let mut spec = SimSpec::new(a.car.road, steering);
    spec.car = car;
    a.op.apply(&mut spec.car)?;
    spec.control = control(a)?;
    actuator(a, &mut spec)?;
    if let Some(l) = a.sideslip_limit {
        if !(l.is_finite() && l > 0.0 && l < std::f64::consts::FRAC_PI_2) {
            return Err(usage!(
                "--sideslip-limit {l}: expected an angle in (0, pi/2) rad"
            ));
        }
        spec.sideslip_limit = l;
    }
    spec.t_end = a.t_end;
    spec.options.rtol = a.rtol;
    spec.options.atol = a.atol;
    spec.options.method = a.method;
    spec.options.output = Output::Every(dt);
    if a.max_steps == 0 {
        return Err(usage!("--max-steps 0: expected at least 1"));
    }
    spec.options.max_steps = a.max_steps;
    Ok(spec)
}

/// The actuator settings: they act only through a controller, and the limits only on a limited
/// actuator, so either combination without it is an error (the option would act on nothing).
fn actuator(a: &SimulateArgs, spec: &mut SimSpec) -> Result<(), CliError> {
    let limits = [
        ("max-steer", a.max_steer),
        ("max-steer-rate", a.max_steer_rate),
        ("actuator-lag", a.actuator_lag),
    ];
    let given = |(name, v): &(&'static str, Option<f64>)| v.map(|_| *name);
    if !spec.has_controller() {
        let named = limits
            .iter()
            .find_map(given)
            .or(a.actuator.map(|_| "actuator"))
            .or(a.anti_windup.map(|_| "anti-windup"));
        if let Some(name) = named {
            return Err(usage!(
                "--{name} sets the steering actuator a controller acts through: it needs --controller mcs, pi or lqr (without a controller the driver's steering reaches the wheels as given)"
            ));
        }
        return Ok(());
    }
    let act = &mut spec.car.actuator;
    if let Some(m) = a.actuator {
        act.model = m;
    }
    if !act.limited() {
        let named = limits
            .iter()
            .find_map(given)
            .or(a.anti_windup.map(|_| "anti-windup"));
        if let Some(name) = named {
            return Err(usage!(
                "--{name} acts on a limited actuator, but the actuator is ideal (--actuator limited turns the limits on)"
            ));
        }
    }
    let set = |name: &str, v: Option<f64>, field: &mut f64| -> Result<(), CliError> {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0) {
                return Err(usage!("--{name} {v}: expected a finite positive number"));
            }
            *field = v;
        }
        Ok(())
    };
    set("max-steer", a.max_steer, &mut act.max_angle)?;
    set("max-steer-rate", a.max_steer_rate, &mut act.max_rate)?;
    set("actuator-lag", a.actuator_lag, &mut act.time_constant)?;
    if let Some(aw) = a.anti_windup {
        spec.set_anti_windup(aw);
    }
    Ok(())
}

/// The controller of the arguments; an MCS option without MCS is an error (it would act on
/// nothing), as is the untransformed plant without MCS (it is MCS applied in `(β, r)`), and
/// likewise for the options of the baseline controllers.
fn control(a: &SimulateArgs) -> Result<Control, CliError> {
    let own: [(&str, bool, &[Controller]); 5] = [
        ("kp", a.kp.is_some(), &[Controller::Pi]),
        ("ki", a.ki.is_some(), &[Controller::Pi]),
        ("lqr-q", a.lqr_q.is_some(), &[Controller::Lqr]),
        ("lqr-r", a.lqr_r.is_some(), &[Controller::Lqr]),
        (
            "yaw-limit",
            a.yaw_limit.is_some(),
            &[Controller::Pi, Controller::Lqr],
        ),
    ];
    for (name, given, with) in own {
        if given && !with.contains(&a.controller) {
            let names: Vec<&str> = with.iter().map(|c| c.as_str()).collect();
            return Err(usage!(
                "--{name} is a setting of --controller {}: it does not act with --controller {}",
                names.join(" or "),
                a.controller.as_str()
            ));
        }
    }
    if matches!(a.controller, Controller::Pi | Controller::Lqr) {
        for (name, v, positive) in [
            ("kp", a.kp, false),
            ("ki", a.ki, false),
            ("lqr-r", a.lqr_r, true),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && (v > 0.0 || (!positive && v == 0.0))) {
                    return Err(usage!(
                        "--{name} {v}: expected a finite number {}",
                        if positive { "> 0" } else { "≥ 0" }
                    ));
                }
            }
        }
        let mcs_only = [
            ("reference", a.reference.is_some()),
            ("alpha", a.alpha.is_some()),
            ("beta-w", a.beta_w.is_some()),
            ("sigma", a.sigma.is_some()),
            ("c-e", a.c_e.is_some()),
        ];
        if let Some((name, _)) = mcs_only.iter().find(|(_, given)| *given) {
            return Err(usage!(
                "--{name} is an MCS setting: it does not act with --controller {}",
                a.controller.as_str()
            ));
        }
        if a.plant != Plant::Real {
            return Err(usage!(
                "--plant {}: the PI and LQR controllers act on the real plant in (beta, r) (--plant real)",
                a.plant.as_str()
            ));
        }
        let mut cfg = if a.controller == Controller::Pi {
            let mut c = BaselineConfig::pi();
            c.law = Law::Pi(PiGains {
                kp: a.kp.unwrap_or(DEFAULT_PI.kp),
                ki: a.ki.unwrap_or(DEFAULT_PI.ki),
            });
            c
        } else {
            let mut c = BaselineConfig::lqr();
            let mut w = DEFAULT_LQR;
            if let Some(q) = &a.lqr_q {
                w.q = parse_lqr_q(q)?;
            }
            if let Some(r) = a.lqr_r {
                w.r = r;
            }
            c.law = Law::Lqr(w);
            c
        };
        if let Some(y) = &a.yaw_limit {
            cfg.yaw_limit = parse_yaw_limit(y)?;
        }
        return Ok(Control::Baseline(Box::new(cfg)));
    }
    if a.controller == Controller::None {
        let mcs_only = [
            ("reference", a.reference.is_some()),
            ("alpha", a.alpha.is_some()),
            ("beta-w", a.beta_w.is_some()),
            ("sigma", a.sigma.is_some()),
            ("c-e", a.c_e.is_some()),
        ];
        if let Some((name, _)) = mcs_only.iter().find(|(_, given)| *given) {
            return Err(usage!(
                "--{name} is an MCS setting: it needs --controller mcs"
            ));
        }
        return match a.plant {
            Plant::Canonical => Ok(Control::Open(OpenPlant::Canonical)),
            Plant::Real => Ok(Control::Open(OpenPlant::Real)),
            Plant::Untransformed => Err(usage!(
                "--plant untransformed is MCS applied in (beta, r): it needs --controller mcs (without control it is the real plant)"
            )),
        };
    }
    let mut m = McsConfig::new(a.plant, a.reference.unwrap_or(Reference::Linear));
    m.weights = McsWeights {
        alpha: a.alpha.unwrap_or(DEFAULT_WEIGHTS.alpha),
        beta_w: a.beta_w.unwrap_or(DEFAULT_WEIGHTS.beta_w),
        sigma: a.sigma.unwrap_or(DEFAULT_WEIGHTS.sigma),
    };
    if let Some(c) = &a.c_e {
        m.c_e = Some(parse_c_e(c)?);
    }
    Ok(Control::Mcs(Box::new(m)))
}

/// A controller with its defaults, on the real plant (what the standard tests run): MCS with
/// the linear reference and the default weights, PI or LQR with the default gains and friction
/// bound.
pub fn default_control(c: Controller) -> Control {
    match c {
        Controller::None => Control::Open(OpenPlant::Real),
        Controller::Mcs => Control::Mcs(Box::new(McsConfig::new(Plant::Real, Reference::Linear))),
        Controller::Pi => Control::Baseline(Box::new(BaselineConfig::pi())),
        Controller::Lqr => Control::Baseline(Box::new(BaselineConfig::lqr())),
    }
}

/// Tunes `C_e` for an untransformed-plant spec without one (Fig. 11's procedure) and sets it.
pub fn ensure_c_e(spec: &mut SimSpec) -> Result<Option<optimise::Tuned>, CliError> {
    let tuned = optimise::tune_if_needed(spec, 100)
        .map_err(|e| CliError::runtime(anyhow::anyhow!("tuning C_e: {e}")))?;
    if let (Some(t), Some(m)) = (&tuned, spec.mcs_mut()) {
        m.c_e = Some(t.c_e.clone());
    }
    Ok(tuned)
}
