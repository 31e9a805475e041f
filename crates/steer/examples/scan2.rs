use skidpad_mcs::McsWeights;
use skidpad_steer::*;
use skidpad_vehicle::Road;
fn main() {
    for alpha in [3e4, 1e5, 3e5] {
        for beta_w in [1e3, 3e3, 6e3, 1e4] {
            let w = McsWeights { alpha, beta_w, sigma: 0.0 };
            let mut line = format!("a={alpha:.0e} b={beta_w:.0e}:");
            for (plant, reference) in [(Plant::Real, Reference::Linear), (Plant::Real, Reference::Nonlinear)] {
                for d in [0.02, 0.03, 0.04] {
                    let mut spec = SimSpec::new(Road::Low, Steering::Step { amplitude: d, at: 0.0 }).controlled(plant, reference);
                    spec.weights = w;
                    let r = run(&spec).unwrap();
                    let (eb, er) = r.rms_tracking.unwrap();
                    line += &format!(" [{} {:.4}/{:.4} pk={:.3} ev={} {:.2}ms]", &r.status.as_str()[..2], eb, er, r.peak_delta_f, r.stats.rhs_evals, r.stats.wall_time_s*1e3);
                }
            }
            println!("{line}");
        }
    }
}
