//! The scan behind the default gains of the baseline controllers ([`skidpad_steer::baseline`]):
//! PI gains and LQR weight scales on the real low-friction paper car at 20 m/s, limited
//! actuator, friction-bounded target, 7-s step steers from rest. One line per design: status,
//! peak |δ_f| and RMS yaw-rate error of each step.
//!
//! `cargo run --release -p skidpad-steer --example baseline_gains` (about 10 s); set
//! `UNBOUNDED=1` to scan without the friction bound of the target.

use skidpad_steer::baseline::{BaselineConfig, Law, PiGains, DEFAULT_LQR};
use skidpad_steer::{run, SimSpec, Steering};
use skidpad_vehicle::Road;

fn main() {
    let steps = [0.02, 0.03, 0.04, 0.05, 0.07];
    let mut laws: Vec<(String, Law)> = Vec::new();
    for kp in [0.0, 0.05, 0.1, 0.15, 0.3, 0.6] {
        for ki in [0.0, 0.3, 1.0, 3.0, 10.0] {
            laws.push((format!("pi kp={kp} ki={ki}"), Law::Pi(PiGains { kp, ki })));
        }
    }
    for qs in [0.3, 1.0, 3.0] {
        for rs in [0.3, 1.0, 3.0] {
            let mut w = DEFAULT_LQR;
            w.q = w.q.map(|q| q * qs);
            w.r *= rs;
            laws.push((format!("lqr Q×{qs} R×{rs}"), Law::Lqr(w)));
        }
    }
    println!("steps [rad]: {steps:?}");
    for (name, law) in laws {
        let mut line = format!("{name:20}");
        for &d in &steps {
            let mut cfg = BaselineConfig::pi();
            cfg.law = law;
            if std::env::var_os("UNBOUNDED").is_some() {
                cfg.yaw_limit = None;
            }
            let mut spec = SimSpec::new(
                Road::Low,
                Steering::Step {
                    amplitude: d,
                    at: 0.0,
                },
            )
            .with_baseline(cfg);
            spec.t_end = 7.0;
            match run(&spec) {
                Ok(r) => {
                    line += &format!(
                        " | {:>12} {:.3} {:.4}",
                        r.status.as_str(),
                        r.peak_delta_f,
                        r.rms_tracking.map_or(f64::NAN, |t| t.r)
                    )
                }
                Err(e) => line += &format!(" | error: {e}"),
            }
        }
        println!("{line}");
    }
}
