//! Manoeuvres of fuzzed cars and steering programs, open loop and with MCS, under a step budget:
//! every run ends with a status (completed, spun, failed) or a validation error, never a panic,
//! and everything it reports is finite.
#![no_main]
use libfuzzer_sys::fuzz_target;
use skidpad_steer::{run, Plant, Reference, SimSpec, Steering};
use skidpad_vehicle::{Car, Road};

fuzz_target!(|data: &[u8]| {
    if data.len() < 20 {
        return;
    }
    // Sixteen-bit fractions in [0, 1] from the first bytes, the rest a steering spec.
    let u = |i: usize| f64::from(u16::from_le_bytes([data[2 * i], data[2 * i + 1]])) / 65535.0;
    let mut car = Car::paper(if data[18] & 1 == 0 { Road::Low } else { Road::High });
    car.vehicle.mass = 50.0 + 5000.0 * u(0);
    car.vehicle.yaw_inertia = 1.0 + 10_000.0 * u(1);
    car.vehicle.a_f = 0.05 + 3.0 * u(2);
    car.vehicle.a_r = 0.05 + 3.0 * u(3);
    car.vehicle.speed = 0.5 + 80.0 * u(4);
    car.mu = 0.01 + 2.0 * u(5);
    let text = std::str::from_utf8(&data[20..]).unwrap_or("");
    let steering = Steering::parse(text).unwrap_or(Steering::Step {
        amplitude: 0.5 * (u(6) - 0.5),
        at: u(7),
    });
    let mut spec = SimSpec::new(Road::Low, steering);
    spec.car = car;
    spec.t_end = 0.1 + 1.9 * u(8);
    spec.options.max_steps = 1_000;
    spec.options.output = skidpad_sim::Output::Every(0.05);
    if data[18] & 2 != 0 {
        let plant = [Plant::Canonical, Plant::Real, Plant::Untransformed][usize::from(data[19] % 3)];
        let reference = if data[19] & 4 == 0 {
            Reference::Linear
        } else {
            Reference::Nonlinear
        };
        spec = spec.controlled(plant, reference);
    }
    if let Ok(r) = run(&spec) {
        let s = &r.series;
        for v in s.t.iter().chain(&s.beta).chain(&s.r).chain(&s.delta_f).chain(&s.x).chain(&s.y) {
            assert!(v.is_finite(), "non-finite output in {spec:?}");
        }
        assert!(r.peak_delta_f.is_finite() && r.t_final.is_finite());
    }
});
