//! The metrics a run reports, recomputed from its own series or known in closed form.

use skidpad_steer::{run, run_summary, Plant, Reference, RunStatus, SimSpec, Steering};
use skidpad_vehicle::{Canonical, Car, Road};

#[test]
fn peak_steering_and_rms_tracking_are_what_the_series_say() {
    // Open loop: the peak applied steering is the driver's step, exactly.
    let mut open = SimSpec::new(
        Road::High,
        Steering::Step {
            amplitude: 0.03,
            at: 0.5,
        },
    );
    open.t_end = 2.0;
    let r = run(&open).unwrap();
    assert_eq!(r.peak_delta_f, 0.03);
    assert!(r.rms_tracking.is_none());
    // A ramp: with an ideal actuator the rate's difference quotient is the ramp's slope.
    let mut ramp = SimSpec::new(
        Road::High,
        Steering::Ramp {
            amplitude: 0.02,
            duration: 1.0,
            at: 0.0,
        },
    );
    ramp.t_end = 2.0;
    let r = run(&ramp).unwrap();
    assert!(
        (r.peak_delta_f_rate - 0.02).abs() < 1e-12,
        "{}",
        r.peak_delta_f_rate
    );
    // With MCS: the RMS errors from the series, recomputed here.
    let mut mcs = SimSpec::new(
        Road::Low,
        Steering::Step {
            amplitude: 0.02,
            at: 0.0,
        },
    )
    .controlled(Plant::Real, Reference::Linear);
    mcs.t_end = 3.0;
    let r = run(&mcs).unwrap();
    let s = &r.series;
    let rms = |a: &[f64], b: &[f64]| {
        (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
    };
    let t = r.rms_tracking.unwrap();
    assert!((t.beta - rms(&s.beta, &s.beta_ref)).abs() < 1e-15);
    assert!((t.r - rms(&s.r, &s.r_ref)).abs() < 1e-15);
    let peak = s.delta_f.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
    assert_eq!(r.peak_delta_f, peak);
    // At δ = 0 nothing moves: every metric is zero.
    let mut zero = mcs.clone();
    zero.steering = Steering::Step {
        amplitude: 0.0,
        at: 0.0,
    };
    let r = run(&zero).unwrap();
    let t = r.rms_tracking.unwrap();
    assert_eq!(
        (r.peak_delta_f, t.beta, t.r, r.saturated_time),
        (0.0, 0.0, 0.0, 0.0)
    );
}

#[test]
fn a_summary_run_reports_what_the_full_run_does() {
    // `run_summary` forms its figures sample by sample and stores no trajectory; `run` keeps
    // the series. Every figure must agree to the bit, and the final state must be the series'
    // last sample, over runs that complete, lose control (limited actuator) and spin.
    let step = |d: f64| Steering::Step {
        amplitude: d,
        at: 0.0,
    };
    let mut open = SimSpec::new(Road::Low, step(0.03));
    open.t_end = 3.0;
    let mut mcs = SimSpec::new(Road::Low, step(0.03)).controlled(Plant::Real, Reference::Linear);
    mcs.t_end = 3.0;
    let mut spin = SimSpec::new(Road::Low, step(0.12));
    spin.t_end = 6.0;
    let mut limited =
        SimSpec::new(Road::Low, step(0.08)).controlled(Plant::Real, Reference::Linear);
    limited.t_end = 4.0;
    let mut statuses = Vec::new();
    for spec in [open, mcs, spin, limited] {
        let full = run(&spec).unwrap();
        let summary = run_summary(&spec).unwrap();
        assert!(summary.series.t.is_empty());
        let strip = |r: &skidpad_steer::CarRun| {
            let mut r = r.clone();
            r.series = Default::default();
            r.stats.wall_time_s = 0.0;
            r
        };
        assert_eq!(strip(&full), strip(&summary));
        let s = &full.series;
        assert_eq!(full.t_final, *s.t.last().unwrap());
        assert_eq!(full.final_beta(), *s.beta.last().unwrap());
        assert_eq!(full.final_r(), *s.r.last().unwrap());
        statuses.push(std::mem::discriminant(&full.status));
    }
    // The runs cover the three endings.
    for want in [
        RunStatus::Completed,
        RunStatus::LostControl { t: 0.0 },
        RunStatus::Spun { t: 0.0 },
    ] {
        assert!(
            statuses.contains(&std::mem::discriminant(&want)),
            "{want:?}"
        );
    }
}

#[test]
fn the_canonical_map_and_its_inverse_round_trip() {
    for road in Road::ALL {
        let can = Canonical {
            car: Car::paper(road),
        };
        for (beta, r) in [(0.0_f64, 0.0_f64), (-0.03, 0.1), (0.05, -0.2), (-0.1, 0.35)] {
            for v in [10.0_f64, 20.0, 40.0] {
                let (x1, x2) = can.from_single_track(beta, r, v, 1.0);
                let (b2, r2) = can.to_single_track(x1, x2, v, 1.0);
                assert!(
                    (b2 - beta).abs() < 1e-13 && (r2 - r).abs() < 1e-13,
                    "{road:?} {beta} {r} {v}"
                );
                // α_r = −β + a_r r / V, Eq. (6).
                let ar = -beta + r * can.car.vehicle.a_r / v;
                assert!((x1 - ar).abs() < 1e-15);
            }
        }
    }
}
