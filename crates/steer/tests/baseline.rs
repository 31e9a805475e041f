//! The baseline controllers (PI yaw-rate tracking, LQR with integral action) against
//! independent references: the linear single-track formula of the steady yaw rate, the
//! optimality of the LQR gain on its cost computed through Lyapunov equations, and the
//! actuator's limits.

use skidpad_steer::baseline::{self, BaselineConfig, Law, LqrWeights, DEFAULT_LQR};
use skidpad_steer::{closed_loop, run, AntiWindup, RunStatus, SimSpec, Steering};
use skidpad_vehicle::{Actuator, Car, Road};

fn step(d: f64) -> Steering {
    Steering::Step {
        amplitude: d,
        at: 0.0,
    }
}

/// With integral action, the car's steady yaw rate is the target's exactly; in the linear
/// range the target is the linear single-track model's `r = V δ / (l + K V²)` with
/// `K = m/l (a_r/C_f − a_f/C_r)`, written out here from the Magic Formula's slope `B C D`.
#[test]
fn steady_yaw_rate_is_the_linear_models() {
    for (cfg, name) in [(BaselineConfig::pi(), "pi"), (BaselineConfig::lqr(), "lqr")] {
        for road in [Road::High, Road::Low] {
            let car = Car::paper(road);
            let d = 0.004;
            let mut spec = SimSpec::new(road, step(d)).with_baseline(cfg.clone());
            spec.t_end = 30.0;
            let r = run(&spec).unwrap();
            assert_eq!(r.status, RunStatus::Completed, "{name} {road:?}");
            let [f, rr] = road.formulas();
            let (cf, cr) = (f.b * f.c * f.d * car.mu, rr.b * rr.c * rr.d * car.mu);
            let v = &car.vehicle;
            let l = v.a_f + v.a_r;
            let k = v.mass / l * (v.a_r / cf - v.a_f / cr);
            let r_lin = v.speed * d / (l + k * v.speed * v.speed);
            let rel = (r.final_r() - r_lin).abs() / r_lin;
            // The nonlinear car itself would settle elsewhere: the controller removes that.
            assert!(
                rel < 1e-6,
                "{name} {road:?}: {} vs {r_lin} ({rel:e})",
                r.final_r()
            );
        }
    }
}

/// Every controller's applied steering stays within the actuator's angle and rate limits.
#[test]
fn within_actuator_limits() {
    for cfg in [BaselineConfig::pi(), BaselineConfig::lqr()] {
        for d in [0.02, 0.05, 0.1, 0.3] {
            let mut spec = SimSpec::new(Road::Low, step(d)).with_baseline(cfg.clone());
            spec.t_end = 6.0;
            spec.car.actuator = Actuator {
                max_angle: 0.08,
                ..Actuator::DEFAULT
            };
            let r = run(&spec).unwrap();
            assert!(r.peak_delta_f <= 0.08 + 1e-12, "{}", r.peak_delta_f);
            assert!(r.peak_delta_f_rate <= 0.4 + 1e-9, "{}", r.peak_delta_f_rate);
            assert!(r.series.delta_f.iter().all(|x| x.abs() <= 0.08 + 1e-12));
        }
    }
}

/// The friction bound of the target is what keeps a tracking controller from steering the
/// low-friction car into a spin past its fold (δ = 0.0158 rad).
#[test]
fn friction_bound_keeps_the_car() {
    for cfg in [BaselineConfig::pi(), BaselineConfig::lqr()] {
        let mut spec = SimSpec::new(Road::Low, step(0.04)).with_baseline(cfg.clone());
        spec.t_end = 7.0;
        let held = run(&spec).unwrap();
        assert_eq!(held.status, RunStatus::Completed);
        // The steady yaw rate is the bound itself.
        let d = baseline::design(&spec.car, &cfg).unwrap();
        let bound = d.a_y_bound.unwrap() / spec.car.vehicle.speed;
        assert!(
            (held.final_r() - bound).abs() < 1e-4 * bound,
            "{}",
            held.final_r()
        );
        let mut free = cfg.clone();
        free.yaw_limit = None;
        let spec = spec.clone().with_baseline(free);
        assert!(matches!(run(&spec).unwrap().status, RunStatus::Spun { .. }));
    }
}

/// The LQR gain minimises its cost: with `J(K) = tr P(K)`, `P(K)` from
/// `(A − BK)ᵀP + P(A − BK) + Q + KᵀRK = 0` (the cost of unit initial errors, by Lyapunov solves,
/// not by the Riccati solver), any perturbation of `K` raises `J`.
#[test]
fn lqr_gain_is_optimal() {
    let car = Car::paper(Road::Low);
    let w = DEFAULT_LQR;
    let mut cfg = BaselineConfig::lqr();
    cfg.law = Law::Lqr(w);
    let d = baseline::design(&car, &cfg).unwrap();
    let (a, b) = closed_loop::linearise(&car);
    let aa = [a[0], a[1], 0.0, a[2], a[3], 0.0, 0.0, 1.0, 0.0];
    let ba = [b[0], b[1], 0.0];
    let cost = |k: [f64; 3]| {
        let mut acl = aa;
        for i in 0..3 {
            for j in 0..3 {
                acl[i * 3 + j] -= ba[i] * k[j];
            }
        }
        let mut q = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                q[i * 3 + j] = w.r * k[i] * k[j] + if i == j { w.q[i] } else { 0.0 };
            }
        }
        // P A + Aᵀ P = −Q by the MCS crate's Lyapunov solver.
        let (p, _) = skidpad_mcs::lyapunov(&acl, &q, 3).unwrap();
        p[0] + p[4] + p[8]
    };
    let j0 = cost(d.k);
    for i in 0..3 {
        for s in [-1.0, 1.0] {
            let mut k = d.k;
            k[i] += s * 1e-3 * d.k[i].abs().max(1e-2);
            assert!(cost(k) > j0, "k[{i}] {s}: {} vs {j0}", cost(k));
        }
    }
}

#[test]
fn bad_gains_name_the_field() {
    let car = Car::paper(Road::High);
    let mut cfg = BaselineConfig::pi();
    cfg.law = Law::Pi(baseline::PiGains {
        kp: f64::NAN,
        ki: 1.0,
    });
    let e = baseline::design(&car, &cfg).unwrap_err().to_string();
    assert!(e.starts_with("kp = NaN"), "{e}");
    cfg.law = Law::Lqr(LqrWeights {
        q: [1.0, 1.0, 1.0],
        r: 0.0,
    });
    let e = baseline::design(&car, &cfg).unwrap_err().to_string();
    assert!(e.starts_with("r = 0"), "{e}");
    cfg.law = Law::Lqr(LqrWeights {
        q: [1.0, 1.0, 0.0],
        r: 1.0,
    });
    let e = baseline::design(&car, &cfg).unwrap_err().to_string();
    assert!(e.starts_with("q_zeta = 0"), "{e}");
    // A proportional gain of the wrong sign destabilises the design model.
    cfg.law = Law::Pi(baseline::PiGains { kp: 0.0, ki: -1.0 });
    assert!(baseline::design(&car, &cfg).is_err());
}

/// Conditional integration keeps the integral bounded while the lock holds the wheels; without
/// it the integral winds up.
#[test]
fn anti_windup_freezes_the_integral() {
    let mut cfg = BaselineConfig::pi();
    cfg.yaw_limit = None;
    let zeta = |aw: AntiWindup| {
        let mut c = cfg.clone();
        c.anti_windup = aw;
        let mut spec = SimSpec::new(Road::High, step(0.1)).with_baseline(c);
        spec.car.actuator.max_angle = 0.02;
        spec.t_end = 3.0;
        let r = run(&spec).unwrap();
        r.final_state
            .iter()
            .find(|(n, _)| n == "zeta")
            .map(|(_, v)| v.abs())
            .unwrap()
    };
    let (frozen, wound) = (zeta(AntiWindup::Conditional), zeta(AntiWindup::None));
    assert!(wound > 3.0 * frozen, "{wound} vs {frozen}");
}
