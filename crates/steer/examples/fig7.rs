use skidpad_steer::*;
use skidpad_vehicle::Road;
fn main() {
    let spec = SimSpec::new(Road::Low, Steering::Step { amplitude: 0.0, at: 0.0 }).controlled(Plant::Real, Reference::Linear);
    let curve = steady::steady_curve(&spec, 0.06).unwrap();
    println!("curve: {} pts, specials {:?}, stop {}", curve.points.len(), curve.special_points.iter().map(|s| (s.label, s.param)).collect::<Vec<_>>(), curve.stop_summary());
    for d in [-0.06, -0.03, 0.01, 0.02, 0.04, 0.06] {
        let t0 = std::time::Instant::now();
        let s = steady::simulated_steady_state(&spec, d, 30.0, &curve).unwrap();
        println!("{d}: {:?} {:?}", s.map(|s| (s.beta, s.r, s.delta_f, s.residual, s.zero_eigenvalues, s.stable, s.curve_distance, s.eigenvalues.iter().map(|e| (e.re, e.im)).collect::<Vec<_>>())), t0.elapsed());
    }
}
