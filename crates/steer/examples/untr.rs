use skidpad_steer::*;
fn main() {
    let base = optimise::tuning_spec();
    let d0 = design_for(&base).unwrap();
    println!("A_m {:?} B_m {:?} P-row c_e {:?}", d0.reference.a_m, d0.reference.b_m, d0.c_e);
    let r = run(&base).unwrap();
    println!("default c_e: {:?} rms {:?} pk {}", r.status, r.rms_tracking, r.peak_delta_f);
    let t0 = std::time::Instant::now();
    let tuned = optimise::tune_c_e(&base, &d0.c_e, 100).unwrap();
    println!("tuned {:?} in {:?}", tuned, t0.elapsed());
    let mut s = base.clone(); s.c_e = Some(tuned.c_e.clone());
    let r = run(&s).unwrap();
    println!("tuned: {:?} rms {:?} pk {} final {:?}", r.status, r.rms_tracking, r.peak_delta_f, &r.final_state[..2]);
    let c = run(&SimSpec::new(skidpad_vehicle::Road::Low, Steering::Step{amplitude:0.02, at:0.0}).controlled(Plant::Real, Reference::Linear)).unwrap();
    println!("canonical design on real: rms {:?} pk {} final {:?}", c.rms_tracking, c.peak_delta_f, &c.final_state[..2]);
}
