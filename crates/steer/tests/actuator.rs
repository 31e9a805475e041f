//! The steering actuator, anti-windup and the loss-of-control criterion, checked against
//! independent references: the ideal loop as the limit of a fast unlimited actuator, the
//! limits themselves, and a finely sampled run for the crossing time.

use skidpad_sim::Output;
use skidpad_steer::{run, AntiWindup, Plant, Reference, RunStatus, SimSpec, Steering};
use skidpad_vehicle::{Actuator, ActuatorModel, Road};

fn step(d: f64) -> Steering {
    Steering::Step {
        amplitude: d,
        at: 0.0,
    }
}

fn mcs(d: f64, t_end: f64) -> SimSpec {
    let mut s = SimSpec::new(Road::Low, step(d)).controlled(Plant::Real, Reference::Linear);
    s.t_end = t_end;
    s
}

#[test]
fn a_fast_unlimited_actuator_converges_to_the_ideal_loop() {
    let mut ideal = mcs(0.02, 3.0);
    ideal.car.actuator = Actuator::IDEAL;
    let a = run(&ideal).unwrap();
    let mut errs = Vec::new();
    for tau in [1e-3, 1e-4] {
        let mut fast = mcs(0.02, 3.0);
        fast.car.actuator = Actuator {
            model: ActuatorModel::Limited,
            max_angle: 1e3,
            max_rate: 1e6,
            time_constant: tau,
        };
        let b = run(&fast).unwrap();
        assert_eq!(b.status, RunStatus::Completed);
        assert_eq!(b.saturated_time, 0.0);
        let e = a
            .series
            .r
            .iter()
            .zip(&b.series.r)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        errs.push(e);
    }
    // First order in the lag: ten times faster, about ten times closer.
    assert!(errs[1] < 2e-3 && errs[1] < errs[0] / 5.0, "{errs:?}");
}

#[test]
fn the_default_actuator_keeps_its_limits_and_reports_saturation() {
    let r = run(&mcs(0.06, 7.0)).unwrap();
    let lim = Actuator::DEFAULT;
    assert!(
        r.peak_delta_f <= lim.max_angle * (1.0 + 1e-5),
        "{}",
        r.peak_delta_f
    );
    assert!(r.peak_delta_f_rate <= lim.max_rate * (1.0 + 1e-9));
    // The slew limit acts right after the step: 0.06 rad at 0.4 rad/s takes 0.15 s.
    assert!(r.saturated_time >= 0.15, "{}", r.saturated_time);
    // Every sampled angle within the lock, every sampled rate within the slew limit.
    for w in r.series.delta_f.windows(2) {
        assert!(w[1].abs() <= lim.max_angle * (1.0 + 1e-5));
        assert!((w[1] - w[0]).abs() / 0.01 <= lim.max_rate * (1.0 + 1e-6));
    }
    // The ideal actuator needs physically impossible angles for the same manoeuvre.
    let mut ideal = mcs(0.06, 7.0);
    ideal.car.actuator = Actuator::IDEAL;
    let i = run(&ideal).unwrap();
    assert!(i.peak_delta_f > 1.0, "{}", i.peak_delta_f);
    assert_eq!(i.saturated_time, 0.0);
}

#[test]
fn conditional_anti_windup_keeps_control_where_plain_integration_spins() {
    let with = run(&mcs(0.06, 7.0)).unwrap();
    assert_eq!(with.status, RunStatus::Completed, "{:?}", with.status);
    let mut plain = mcs(0.06, 7.0);
    plain.mcs_mut().unwrap().anti_windup = AntiWindup::None;
    let without = run(&plain).unwrap();
    assert!(
        matches!(without.status, RunStatus::Spun { .. }),
        "{:?}",
        without.status
    );
    // Windup drives the command into the angle limit; with anti-windup it stays well inside.
    assert!(without.peak_delta_f > 0.49 && with.peak_delta_f < 0.2);
}

#[test]
fn lost_control_time_agrees_with_a_finely_sampled_run() {
    let mut s = SimSpec::new(Road::Low, step(0.03));
    s.t_end = 6.0;
    let r = run(&s).unwrap();
    // The car spins; it passed the 10° limit well before.
    let (RunStatus::Spun { t: spin }, Some(lost)) = (r.status.clone(), r.lost_control_at) else {
        panic!("{:?}", r.status)
    };
    assert!(lost > 1.5 && lost < 1.9 && lost < spin, "{lost} {spin}");
    // Reference: the first sample past the limit on a 1e-4 s grid brackets the crossing.
    let mut fine = s.clone();
    fine.options.output = Output::Every(1e-4);
    let f = run(&fine).unwrap();
    let k = f
        .series
        .beta
        .iter()
        .position(|b| b.abs() > skidpad_steer::DEFAULT_SIDESLIP_LIMIT)
        .unwrap();
    assert!(f.series.t[k - 1] <= lost && lost <= f.series.t[k], "{lost}");
    // Within the limit throughout: completed.
    let mut h = s.clone();
    h.car = skidpad_vehicle::Car::paper(Road::High);
    let hr = run(&h).unwrap();
    assert_eq!(hr.status, RunStatus::Completed);
    assert_eq!(hr.lost_control_at, None);
    // A smaller limit is passed by the high-friction car: lost control, not spun.
    h.sideslip_limit = 0.005;
    assert!(matches!(
        run(&h).unwrap().status,
        RunStatus::LostControl { .. }
    ));
}

#[test]
fn actuator_section_of_a_car_file() {
    let base = skidpad_vehicle::Car::paper(Road::Low);
    let text = base.to_toml_string("x").unwrap();
    assert!(text.contains("[actuator]"));
    assert_eq!(
        skidpad_vehicle::Car::from_toml_str(&text, "x.toml").unwrap(),
        base
    );
    let ideal = text.replace("model = \"limited\"", "model = \"ideal\"");
    let c = skidpad_vehicle::Car::from_toml_str(&ideal, "x.toml").unwrap();
    assert_eq!(c.actuator.model, ActuatorModel::Ideal);
    let bad = text.replace("max_rate = 0.4", "max_rate = -1.0");
    let e = skidpad_vehicle::Car::from_toml_str(&bad, "x.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("actuator.max_rate") && e.contains("x.toml:"),
        "{e}"
    );
    // Without the section: the defaults.
    let cut = &text[..text.find("[actuator]").unwrap()];
    let d = skidpad_vehicle::Car::from_toml_str(cut, "x.toml").unwrap();
    assert_eq!(d.actuator, Actuator::DEFAULT);
}
