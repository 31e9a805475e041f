use skidpad_mcs::McsWeights;
use skidpad_steer::*;
use skidpad_vehicle::Road;
fn main() {
    let args: Vec<f64> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let w = McsWeights { alpha: args.first().copied().unwrap_or(2e4), beta_w: args.get(1).copied().unwrap_or(2e3), sigma: 0.0 };
    let mut spec = SimSpec::new(Road::Low, Steering::Step { amplitude: 0.03, at: 0.0 });
    spec.t_end = 12.0;
    let r = run(&spec).unwrap();
    println!("open LFR 0.03 12s: {:?} final {:?}", r.status, &r.final_state[..2]);
    for i in (0..r.series.t.len()).step_by(100) { print!("({:.1},{:.3}) ", r.series.t[i], r.series.beta[i]); }
    println!();
    for (plant, reference) in [(Plant::Real, Reference::Linear), (Plant::Real, Reference::Nonlinear), (Plant::Canonical, Reference::Linear)] {
        let mut spec = SimSpec::new(Road::Low, Steering::Step { amplitude: 0.02, at: 0.0 }).controlled(plant, reference);
        spec.weights = w;
        let r = run(&spec).unwrap();
        let s = &r.series;
        println!("{plant:?} {reference:?}: {:?}", r.status);
        for i in (0..s.t.len()).step_by(50) {
            println!("  t={:.1} b={:.4} bm={:.4} r={:.4} rm={:.4} df={:.4} k=({:.2},{:.2},{:.2})", s.t[i], s.beta[i], s.beta_ref[i], s.r[i], s.r_ref[i], s.delta_f[i], s.k1[i], s.k2[i], s.k_r[i]);
        }
    }
}
