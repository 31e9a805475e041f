use skidpad_steer::*;
use skidpad_vehicle::Road;
fn main() {
    for plant in [Plant::Real, Plant::Canonical] {
    let spec = SimSpec::new(Road::Low, Steering::Step { amplitude: 0.0, at: 0.0 }).controlled(plant, Reference::Linear);
    let curve = steady::steady_curve(&spec, 0.06).unwrap();
    let last = curve.points.last().unwrap();
    println!("{plant:?} curve end {:?} {:?}", last.param, last.state);
    for i in 0..=12 {
        let d = 0.005 * i as f64;
        for t in [10.0, 30.0] {
        let s = steady::simulated_steady_state(&spec, d, t, &curve).unwrap();
        if let Some(s) = s { println!("d={d:.3} T={t}: b={:.4} r={:.4} df={:.4} res={:.1e} zero={} stable={} dist={:.1e} max_re={:.3}", s.beta, s.r, s.delta_f, s.residual, s.zero_eigenvalues, s.stable, s.curve_distance, s.eigenvalues.iter().filter(|e| e.re.hypot(e.im) >= 1e-6).map(|e| e.re).fold(f64::MIN, f64::max)); } else { println!("d={d} spun/failed"); }
        }
    }
    }
}
