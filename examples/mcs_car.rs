//! MCS active steering on the paper's low-friction car: a 0.03 rad step steer from rest, without
//! control (the car spins) and with MCS on the real plant (it holds a steady turn).
//!
//! `cargo run --example mcs_car`

use skidpad::steer::{run, Plant, Reference, SimSpec, Steering};
use skidpad::vehicle::Road;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let step = Steering::Step {
        amplitude: 0.03,
        at: 0.0,
    };
    let mut open = SimSpec::new(Road::Low, step);
    open.t_end = 6.0;
    let mcs = open.clone().controlled(Plant::Real, Reference::Linear);
    for (name, spec) in [("no control", &open), ("MCS", &mcs)] {
        let r = run(spec)?;
        println!(
            "{name:>10}: {} at t = {:.3} s, final β = {:+.4} rad, r = {:+.4} rad/s, peak δ_f = {:.4} rad, {} RHS evaluations",
            r.status.as_str(),
            r.t_final,
            r.final_beta(),
            r.final_r(),
            r.peak_delta_f,
            r.stats.rhs_evals
        );
    }
    Ok(())
}
