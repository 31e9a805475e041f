//! One manoeuvre from plain options, as the command line, the Python package and the explorer
//! give them: every option checked, every option either acting or rejected, and the
//! [`SimSpec`] built. The clients only turn their own input syntax into [`ManoeuvreOptions`] and
//! an [`OptionError`] into their own message style.
//!
//! **Option names in messages.** An [`OptionError`] names its option (`kp`, `max_steer`) and
//! writes every other option it mentions as `<name>` ([`OptionError::render`] turns them into
//! `--max-steer` for a command line or `max_steer` for Python).

use crate::baseline::{BaselineConfig, Law, LqrWeights, PiGains, DEFAULT_LQR, DEFAULT_PI};
use crate::{
    AntiWindup, Control, Controller, McsConfig, OpenPlant, Plant, Reference, SimSpec, Steering,
    SteeringSpec, DEFAULT_WEIGHTS,
};
use skidpad_core::validate::short;
use skidpad_mcs::McsWeights;
use skidpad_sim::{Method, Output};
use skidpad_vehicle::{ActuatorModel, Car};

/// The largest road-wheel angle taken without a warning \[rad\] (about 34°, a passenger car's
/// lock).
pub const PLAUSIBLE_WHEEL_ANGLE: f64 = 0.6;

/// The yaw-rate target bound of a baseline controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum YawLimit {
    /// A fraction of the design car's friction limit.
    Fraction(f64),
    /// No bound.
    Unbounded,
}

/// The options of one manoeuvre. `None` means "the default" (stated on each field).
#[derive(Debug, Clone, PartialEq)]
pub struct ManoeuvreOptions {
    /// The driver's steering: `step:A[@T]`, `ramp:A,D[@T]`, `sine:A,F[@T]`, `file:PATH.csv`.
    pub steer: Option<String>,
    /// The driver's steering as a table `(t, δ)` instead of `steer`.
    pub steer_table: Option<Vec<(f64, f64)>>,
    /// Controller.
    pub controller: Controller,
    /// Plant (default real).
    pub plant: Option<Plant>,
    /// MCS reference (default linear).
    pub reference: Option<Reference>,
    /// End time \[s\] (default 4).
    pub t_end: Option<f64>,
    /// Relative tolerance (default 1e-8).
    pub rtol: Option<f64>,
    /// Absolute tolerance (default 1e-10).
    pub atol: Option<f64>,
    /// Integrator (default DOP853).
    pub method: Option<Method>,
    /// Step budget (default 200 000).
    pub max_steps: Option<u64>,
    /// Sampling interval \[s\] (default 0.01).
    pub dt: Option<f64>,
    /// MCS `α`.
    pub alpha: Option<f64>,
    /// MCS `β_w`.
    pub beta_w: Option<f64>,
    /// MCS `σ`.
    pub sigma: Option<f64>,
    /// MCS `C_e` (two numbers).
    pub c_e: Option<Vec<f64>>,
    /// PI `K_p` \[s\].
    pub kp: Option<f64>,
    /// PI `K_i`.
    pub ki: Option<f64>,
    /// LQR `(q_β, q_r, q_ζ)`.
    pub lqr_q: Option<Vec<f64>>,
    /// LQR `R`.
    pub lqr_r: Option<f64>,
    /// Baseline target bound (default 0.85 of the limit).
    pub yaw_limit: Option<YawLimit>,
    /// Actuator model (default the car's).
    pub actuator: Option<ActuatorModel>,
    /// Actuator angle limit \[rad\].
    pub max_steer: Option<f64>,
    /// Actuator rate limit [rad/s].
    pub max_steer_rate: Option<f64>,
    /// Actuator servo lag \[s\].
    pub actuator_lag: Option<f64>,
    /// Anti-windup (default conditional).
    pub anti_windup: Option<AntiWindup>,
    /// Loss-of-control sideslip \[rad\] (default 10°).
    pub sideslip_limit: Option<f64>,
}

impl Default for ManoeuvreOptions {
    fn default() -> Self {
        Self {
            steer: None,
            steer_table: None,
            controller: Controller::None,
            plant: None,
            reference: None,
            t_end: None,
            rtol: None,
            atol: None,
            method: None,
            max_steps: None,
            dt: None,
            alpha: None,
            beta_w: None,
            sigma: None,
            c_e: None,
            kp: None,
            ki: None,
            lqr_q: None,
            lqr_r: None,
            yaw_limit: None,
            actuator: None,
            max_steer: None,
            max_steer_rate: None,
            actuator_lag: None,
            anti_windup: None,
            sideslip_limit: None,
        }
    }
}

/// A rejected option: which one, and what is wrong (other options written `<name>`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.render(|o| o.to_string()))]
pub struct OptionError {
    /// The option, as named in [`ManoeuvreOptions`].
    pub option: &'static str,
    /// The message after the option's name (its value, what was expected).
    pub message: String,
}

impl OptionError {
    fn new(option: &'static str, message: impl Into<String>) -> Self {
        Self {
            option,
            message: message.into(),
        }
    }

    /// The message with every option name spelled by `name` (the command line's `--max-steer`,
    /// Python's `max_steer`): `"{name(option)} {message}"` with `<x>` replaced by `name(x)`.
    pub fn render(&self, name: impl Fn(&str) -> String) -> String {
        let mut out = name(self.option);
        if !self.message.starts_with(':') {
            out.push(' ');
        }
        let mut rest = self.message.as_str();
        while let Some(i) = rest.find('<') {
            let Some(j) = rest[i..].find('>') else { break };
            out.push_str(&rest[..i]);
            out.push_str(&name(&rest[i + 1..i + j]));
            rest = &rest[i + j + 1..];
        }
        out.push_str(rest);
        out
    }
}

fn positive(option: &'static str, v: f64) -> Result<(), OptionError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(OptionError::new(
            option,
            format!("{v}: expected a finite positive number"),
        ))
    }
}

/// The spec of `o` on `car` and the warnings to show (implausible wheel angles; render them
/// like errors).
pub fn build(car: Car, o: &ManoeuvreOptions) -> Result<(SimSpec, Vec<OptionError>), OptionError> {
    let steering = match (&o.steer, &o.steer_table) {
        (Some(s), None) => SteeringSpec::parse_with_ratio(s, Some(car.steering_ratio))
            .and_then(SteeringSpec::load)
            .map_err(|e| OptionError::new("steer", format!(": {e}")))?,
        (None, Some(rows)) => {
            if rows.is_empty()
                || rows.iter().any(|(t, d)| !t.is_finite() || !d.is_finite())
                || rows.windows(2).any(|w| w[1].0 <= w[0].0)
            {
                return Err(OptionError::new(
                    "steer",
                    ": expected a table of finite (t, delta) rows with increasing t",
                ));
            }
            Steering::Table(rows.clone())
        }
        (Some(_), Some(_)) => {
            return Err(OptionError::new(
                "steer",
                ": give a program or a table, not both",
            ))
        }
        (None, None) => {
            return Err(OptionError::new(
                "steer",
                ": expected the driver's steering (step:A, ramp:A,D, sine:A,F, file:PATH.csv)",
            ))
        }
    };
    let t_end = o.t_end.unwrap_or(4.0);
    let rtol = o.rtol.unwrap_or(1e-8);
    let atol = o.atol.unwrap_or(1e-10);
    positive("t_end", t_end)?;
    positive("rtol", rtol)?;
    positive("atol", atol)?;
    let dt = o.dt.unwrap_or(0.01);
    positive("dt", dt)?;
    if dt > t_end {
        return Err(OptionError::new(
            "dt",
            format!(
                "{} is longer than <t_end> {}: expected a sampling interval within the run",
                short(dt),
                short(t_end)
            ),
        ));
    }
    // Looser tolerances give trajectories that are not solutions, reported as if they were.
    if rtol > 0.1 || atol > 1.0 {
        return Err(OptionError::new(
            "rtol",
            format!(
                "{} / <atol> {}: expected rtol ≤ 0.1 and atol ≤ 1 (looser tolerances do not resolve the car's dynamics)",
                short(rtol),
                short(atol)
            ),
        ));
    }
    let mut warnings = Vec::new();
    // A road-wheel angle past ~34° is beyond the lock of a passenger car: most likely degrees
    // given without their `deg` suffix. A warning, not an error (a test rig may do it).
    let peak = steering.peak(t_end);
    if peak >= std::f64::consts::FRAC_PI_2 {
        return Err(OptionError::new(
            "steer",
            format!(
                "reaches |delta| = {} rad: expected a road-wheel angle below pi/2 (angles are in rad unless suffixed `deg`, e.g. step:2deg)",
                short(peak)
            ),
        ));
    }
    if peak > PLAUSIBLE_WHEEL_ANGLE {
        warnings.push(OptionError::new("steer", format!(
            "reaches |delta| = {} rad ({} deg), beyond a plausible road-wheel angle ({PLAUSIBLE_WHEEL_ANGLE} rad = {:.0} deg); angles are in rad unless suffixed `deg` (e.g. step:2deg)",
            short(peak),
            short(peak.to_degrees()),
            PLAUSIBLE_WHEEL_ANGLE.to_degrees()
        )));
    }
    if t_end > 3600.0 {
        return Err(OptionError::new(
            "t_end",
            format!("{t_end} s: expected at most 3600 s"),
        ));
    }
    if t_end / dt > 1e6 {
        return Err(OptionError::new(
            "dt",
            format!(
                "{} over <t_end> {} gives more than 10^6 samples",
                short(dt),
                t_end
            ),
        ));
    }
    let mut spec = SimSpec::new(skidpad_vehicle::Road::Low, steering);
    spec.car = car;
    spec.control = control(o)?;
    actuator(o, &mut spec)?;
    if let Some(l) = o.sideslip_limit {
        if !(l.is_finite() && l > 0.0 && l < std::f64::consts::FRAC_PI_2) {
            return Err(OptionError::new(
                "sideslip_limit",
                format!("{l}: expected an angle in (0, pi/2) rad"),
            ));
        }
        spec.sideslip_limit = l;
    }
    spec.t_end = t_end;
    spec.options.rtol = rtol;
    spec.options.atol = atol;
    spec.options.method = o.method.unwrap_or(Method::Dop853);
    spec.options.output = Output::Every(dt);
    let max_steps = o.max_steps.unwrap_or(200_000);
    if max_steps == 0 {
        return Err(OptionError::new("max_steps", "0: expected at least 1"));
    }
    spec.options.max_steps = max_steps;
    Ok((spec, warnings))
}

/// The actuator settings: they act only through a controller, and the limits only on a limited
/// actuator, so either combination without it is an error (the option would act on nothing).
fn actuator(o: &ManoeuvreOptions, spec: &mut SimSpec) -> Result<(), OptionError> {
    let limits = [
        ("max_steer", o.max_steer),
        ("max_steer_rate", o.max_steer_rate),
        ("actuator_lag", o.actuator_lag),
    ];
    let given = |(name, v): &(&'static str, Option<f64>)| v.map(|_| *name);
    if !spec.has_controller() {
        let named = limits
            .iter()
            .find_map(given)
            .or(o.actuator.map(|_| "actuator"))
            .or(o.anti_windup.map(|_| "anti_windup"));
        if let Some(name) = named {
            return Err(OptionError::new(
                name,
                "sets the steering actuator a controller acts through: it needs <controller> mcs, pi or lqr (without a controller the driver's steering reaches the wheels as given)",
            ));
        }
        return Ok(());
    }
    let act = &mut spec.car.actuator;
    if let Some(m) = o.actuator {
        act.model = m;
    }
    if !act.limited() {
        let named = limits
            .iter()
            .find_map(given)
            .or(o.anti_windup.map(|_| "anti_windup"));
        if let Some(name) = named {
            return Err(OptionError::new(
                name,
                "acts on a limited actuator, but the actuator is ideal (<actuator> limited turns the limits on)",
            ));
        }
    }
    for (name, v) in limits {
        if let Some(v) = v {
            positive(name, v)?;
        }
    }
    if let Some(v) = o.max_steer {
        act.max_angle = v;
    }
    if let Some(v) = o.max_steer_rate {
        act.max_rate = v;
    }
    if let Some(v) = o.actuator_lag {
        act.time_constant = v;
    }
    if let Some(aw) = o.anti_windup {
        spec.set_anti_windup(aw);
    }
    Ok(())
}

/// The controller of the options; an option of another controller is an error (it would act
/// on nothing), as is the untransformed plant without MCS (it is MCS applied in `(β, r)`).
fn control(o: &ManoeuvreOptions) -> Result<Control, OptionError> {
    let c = o.controller;
    let own: [(&'static str, bool, &[Controller]); 5] = [
        ("kp", o.kp.is_some(), &[Controller::Pi]),
        ("ki", o.ki.is_some(), &[Controller::Pi]),
        ("lqr_q", o.lqr_q.is_some(), &[Controller::Lqr]),
        ("lqr_r", o.lqr_r.is_some(), &[Controller::Lqr]),
        (
            "yaw_limit",
            o.yaw_limit.is_some(),
            &[Controller::Pi, Controller::Lqr],
        ),
    ];
    for (name, given, with) in own {
        if given && !with.contains(&c) {
            let names: Vec<&str> = with.iter().map(|c| c.as_str()).collect();
            return Err(OptionError::new(
                name,
                format!(
                    "is a setting of <controller> {}: it does not act with <controller> {}",
                    names.join(" or "),
                    c.as_str()
                ),
            ));
        }
    }
    let mcs_only = [
        ("reference", o.reference.is_some()),
        ("alpha", o.alpha.is_some()),
        ("beta_w", o.beta_w.is_some()),
        ("sigma", o.sigma.is_some()),
        ("c_e", o.c_e.is_some()),
    ];
    let plant = o.plant.unwrap_or(Plant::Real);
    match c {
        Controller::Pi | Controller::Lqr => {
            if let Some((name, _)) = mcs_only.iter().find(|(_, given)| *given) {
                return Err(OptionError::new(
                    name,
                    format!(
                        "is an MCS setting: it does not act with <controller> {}",
                        c.as_str()
                    ),
                ));
            }
            if plant != Plant::Real {
                return Err(OptionError::new(
                    "plant",
                    format!(
                        "{}: the PI and LQR controllers act on the real plant in (beta, r) (<plant> real)",
                        plant.as_str()
                    ),
                ));
            }
            for (name, v, pos) in [
                ("kp", o.kp, false),
                ("ki", o.ki, false),
                ("lqr_r", o.lqr_r, true),
            ] {
                if let Some(v) = v {
                    if !(v.is_finite() && (v > 0.0 || (!pos && v == 0.0))) {
                        return Err(OptionError::new(
                            name,
                            format!(
                                "{v}: expected a finite number {}",
                                if pos { "> 0" } else { "≥ 0" }
                            ),
                        ));
                    }
                }
            }
            let mut cfg = if c == Controller::Pi {
                let mut b = BaselineConfig::pi();
                b.law = Law::Pi(PiGains {
                    kp: o.kp.unwrap_or(DEFAULT_PI.kp),
                    ki: o.ki.unwrap_or(DEFAULT_PI.ki),
                });
                b
            } else {
                let mut b = BaselineConfig::lqr();
                let mut w: LqrWeights = DEFAULT_LQR;
                if let Some(q) = &o.lqr_q {
                    match q.as_slice() {
                        [a, b, z]
                            if [*a, *b, *z].iter().all(|x| x.is_finite() && *x >= 0.0)
                                && *z > 0.0 =>
                        {
                            w.q = [*a, *b, *z]
                        }
                        _ => {
                            return Err(OptionError::new(
                                "lqr_q",
                                format!(
                                    "{q:?}: expected three finite weights q_beta,q_r,q_zeta, each ≥ 0 and q_zeta > 0"
                                ),
                            ))
                        }
                    }
                }
                if let Some(r) = o.lqr_r {
                    w.r = r;
                }
                b.law = Law::Lqr(w);
                b
            };
            match o.yaw_limit {
                Some(YawLimit::Fraction(v)) if !(v.is_finite() && v > 0.0 && v <= 10.0) => {
                    return Err(OptionError::new(
                        "yaw_limit",
                        format!(
                            "{v}: expected a fraction of the friction limit in (0, 10] or `none`"
                        ),
                    ))
                }
                Some(YawLimit::Fraction(v)) => cfg.yaw_limit = Some(v),
                Some(YawLimit::Unbounded) => cfg.yaw_limit = None,
                None => {}
            }
            Ok(Control::Baseline(Box::new(cfg)))
        }
        Controller::None => {
            if let Some((name, _)) = mcs_only.iter().find(|(_, given)| *given) {
                return Err(OptionError::new(
                    name,
                    "is an MCS setting: it needs <controller> mcs",
                ));
            }
            match plant {
                Plant::Canonical => Ok(Control::Open(OpenPlant::Canonical)),
                Plant::Real => Ok(Control::Open(OpenPlant::Real)),
                Plant::Untransformed => Err(OptionError::new(
                    "plant",
                    "untransformed is MCS applied in (beta, r): it needs <controller> mcs (without control it is the real plant)",
                )),
            }
        }
        Controller::Mcs => {
            let mut m = McsConfig::new(plant, o.reference.unwrap_or(Reference::Linear));
            m.weights = McsWeights {
                alpha: o.alpha.unwrap_or(DEFAULT_WEIGHTS.alpha),
                beta_w: o.beta_w.unwrap_or(DEFAULT_WEIGHTS.beta_w),
                sigma: o.sigma.unwrap_or(DEFAULT_WEIGHTS.sigma),
            };
            if let Some(c) = &o.c_e {
                if c.len() != 2 || !c.iter().all(|x| x.is_finite()) {
                    return Err(OptionError::new(
                        "c_e",
                        format!("{c:?}: expected two finite numbers `c1,c2`"),
                    ));
                }
                m.c_e = Some(c.clone());
            }
            Ok(Control::Mcs(Box::new(m)))
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use skidpad_vehicle::Road;

    #[test]
    fn messages_name_options_in_each_clients_style() {
        let o = ManoeuvreOptions {
            steer: Some("step:0.02".into()),
            kp: Some(1.0),
            ..Default::default()
        };
        let e = build(Car::paper(Road::Low), &o).unwrap_err();
        assert_eq!(e.option, "kp");
        let cli = e.render(|n| format!("--{}", n.replace('_', "-")));
        assert_eq!(
            cli,
            "--kp is a setting of --controller pi: it does not act with --controller none"
        );
        assert!(e
            .to_string()
            .starts_with("kp is a setting of controller pi"));
    }
}
