//! The paper's manoeuvres: spin, control, accuracy, steady states.

use skidpad_cont::Label;
use skidpad_steer::steady::{simulated_steady_state, steady_curve};
use skidpad_steer::{run, Plant, Reference, RunStatus, SimSpec, Steering};
use skidpad_vehicle::Road;

fn step(d: f64) -> Steering {
    Steering::Step {
        amplitude: d,
        at: 0.0,
    }
}

#[test]
fn uncontrolled_low_friction_car_spins_at_0_03() {
    let mut s = SimSpec::new(Road::Low, step(0.03));
    s.t_end = 6.0;
    let r = run(&s).unwrap();
    let RunStatus::Spun { t } = r.status else {
        panic!("{:?}", r.status)
    };
    assert!(t > 3.0 && t < 6.0, "{t}");
    assert!((r.final_state[0].1.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    // The spin time agrees with a much tighter run.
    let mut tight = s.clone();
    tight.options.rtol = 1e-12;
    tight.options.atol = 1e-14;
    let RunStatus::Spun { t: t2 } = run(&tight).unwrap().status else {
        panic!()
    };
    assert!((t - t2).abs() < 1e-6, "{t} vs {t2}");
    // The high-friction car does not spin.
    let mut h = s.clone();
    h.car = skidpad_vehicle::Car::paper(Road::High);
    assert_eq!(run(&h).unwrap().status, RunStatus::Completed);
}

#[test]
fn mcs_keeps_the_real_plant_from_spinning_and_tracks() {
    for reference in [Reference::Linear, Reference::Nonlinear] {
        for d in [0.02, 0.03, 0.04] {
            let mut s = SimSpec::new(Road::Low, step(d)).controlled(Plant::Real, reference);
            s.t_end = 8.0;
            let r = run(&s).unwrap();
            assert_eq!(r.status, RunStatus::Completed, "{reference:?} δ={d}");
            // Tracking in the controller's coordinates (α_r, α_r'): the error at the end is a
            // small fraction of the reference's rear slip angle.
            let e = r.final_tracking_error.unwrap();
            let beta = r.final_state[0].1;
            assert!(
                e[0].abs() < 0.05 * beta.abs().max(0.01) && e[1].abs() < 1e-3,
                "{reference:?} δ={d}: {e:?}"
            );
            // and the physical states stay bounded, the car turning the driver's way
            assert!(r.final_state[1].1 > 0.0 && beta < 0.0);
        }
    }
}

#[test]
fn default_tolerances_agree_with_tight_run() {
    for spec in [
        SimSpec::new(Road::Low, step(0.02)),
        SimSpec::new(Road::Low, step(0.03)).controlled(Plant::Real, Reference::Linear),
        SimSpec::new(Road::Low, step(0.03)).controlled(Plant::Canonical, Reference::Nonlinear),
    ] {
        let a = run(&spec).unwrap();
        let mut t = spec.clone();
        t.options.rtol = 1e-12;
        t.options.atol = 1e-14;
        let b = run(&t).unwrap();
        assert_eq!(a.series.t.len(), b.series.t.len());
        let mut worst: f64 = 0.0;
        for (x, y) in [
            (&a.series.beta, &b.series.beta),
            (&a.series.r, &b.series.r),
            (&a.series.delta_f, &b.series.delta_f),
        ] {
            for (p, q) in x.iter().zip(y.iter()) {
                worst = worst.max((p - q).abs());
            }
        }
        assert!(worst < 1e-6, "worst deviation {worst:e}");
        // DOPRI5 agrees too.
        let mut d5 = spec.clone();
        d5.options.method = skidpad_sim::Method::Dopri5;
        let c = run(&d5).unwrap();
        let w5 = c
            .series
            .r
            .iter()
            .zip(&b.series.r)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(w5 < 1e-6, "dopri5 deviation {w5:e}");
    }
}

#[test]
fn trajectories_are_mirror_symmetric() {
    let a = run(&SimSpec::new(Road::Low, step(0.02))).unwrap();
    let b = run(&SimSpec::new(Road::Low, step(-0.02))).unwrap();
    for (p, q) in a.series.beta.iter().zip(&b.series.beta) {
        assert!((p + q).abs() < 1e-12);
    }
    for (p, q) in a.series.y.iter().zip(&b.series.y) {
        assert!((p + q).abs() < 1e-9);
    }
}

#[test]
fn closed_loop_has_no_fold_and_stable_steady_states() {
    for plant in [Plant::Canonical, Plant::Real] {
        let spec = SimSpec::new(Road::Low, step(0.0)).controlled(plant, Reference::Linear);
        let curve = steady_curve(&spec, 0.06).unwrap();
        assert_eq!(curve.special(Label::Lp).count(), 0, "{plant:?}");
        assert!(
            curve.points.first().unwrap().param == -0.06
                && curve.points.last().unwrap().param == 0.06
        );
        for d in [0.01, 0.03, 0.05] {
            let s = simulated_steady_state(&spec, d, 30.0, &curve).unwrap();
            assert!(
                s.residual < 1e-5,
                "{plant:?} δ={d}: residual {}",
                s.residual
            );
            assert_eq!(
                s.zero_eigenvalues, 2,
                "{plant:?} δ={d}: {:?}",
                s.eigenvalues
            );
            assert!(s.stable, "{plant:?} δ={d}: {:?}", s.eigenvalues);
            // the simulated steady state lies on the continued curve
            assert!(
                s.curve_distance < 1e-3,
                "{plant:?} δ={d}: {}",
                s.curve_distance
            );
        }
    }
}

#[test]
fn bad_requests_are_errors() {
    let mut s = SimSpec::new(Road::Low, step(0.02)).controlled(Plant::Real, Reference::Linear);
    s.mcs_mut().unwrap().weights.alpha = -1.0;
    assert!(run(&s).unwrap_err().to_string().contains("alpha"));
    let mut s = SimSpec::new(Road::Low, step(0.02));
    s.options.rtol = 0.0;
    assert!(run(&s).unwrap_err().to_string().contains("rtol"));
    let mut s =
        SimSpec::new(Road::Low, step(0.02)).controlled(Plant::Untransformed, Reference::Linear);
    s.mcs_mut().unwrap().c_e = Some(vec![f64::NAN, 1.0]);
    assert!(run(&s).unwrap_err().to_string().contains("c_e"));
}
