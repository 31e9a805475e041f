//! Simulation benchmarks (issue: MCS and simulation).
//!
//! `cargo bench -p skidpad-steer --bench sim`. Each run's RHS-evaluation count is printed
//! once before the timings. The bare RHS cost is measured on the states of the run's own
//! trajectory (400 samples), since the cost of `atan`/`sin` depends on the argument: a
//! single fixed state flatters it.

use divan::black_box;
use skidpad_cont::System;
use skidpad_sim::{simulate, Constant, Event, Output, SimOptions};
use skidpad_steer::{initial_state, run, system_for, Plant, Reference, SimSpec, Steering};
use skidpad_vehicle::{Car, ModelKind, Road, VehicleModel};

fn open_spec() -> SimSpec {
    let mut s = SimSpec::new(
        Road::Low,
        Steering::Step {
            amplitude: 0.03,
            at: 0.0,
        },
    );
    s.options.output = Output::End;
    s
}

fn mcs_spec() -> SimSpec {
    let mut s = open_spec().controlled(Plant::Real, Reference::Linear);
    s.options.output = Output::End;
    s
}

fn car() -> VehicleModel {
    VehicleModel::new(Car::paper(Road::Low), ModelKind::Full)
}

struct Spin;
impl Event for Spin {
    fn name(&self) -> &str {
        "spun"
    }
    fn value(&self, _t: f64, y: &[f64]) -> f64 {
        std::f64::consts::FRAC_PI_2 - y[0].abs()
    }
}

const P: [f64; 3] = [0.03, 20.0, 1.0];

fn opts(output: Output) -> SimOptions {
    SimOptions {
        output,
        ..SimOptions::default()
    }
}

fn main() {
    let tr = simulate(
        &car(),
        &Constant(P.to_vec()),
        &[0.0, 0.0],
        0.0,
        4.0,
        &opts(Output::End),
        &[&Spin],
    )
    .unwrap();
    eprintln!(
        "(β, r) car: {:?}, {} RHS evaluations, {} accepted / {} rejected steps",
        tr.status, tr.stats.rhs_evals, tr.stats.accepted_steps, tr.stats.rejected_steps
    );
    for (name, spec) in [("car with path", open_spec()), ("MCS loop", mcs_spec())] {
        let r = run(&spec).unwrap();
        eprintln!(
            "{name}: {:?}, {} RHS evaluations, {} accepted / {} rejected steps",
            r.status, r.stats.rhs_evals, r.stats.accepted_steps, r.stats.rejected_steps
        );
    }
    divan::main();
}

/// (i) The uncontrolled low-friction car (β, r), δ = 0.03 step from rest, t ∈ [0, 4], DOP853,
/// rtol 1e-8, atol 1e-10, spin event armed, final point only.
#[divan::bench]
fn open_loop_lfr(bencher: divan::Bencher) {
    let m = car();
    let input = Constant(P.to_vec());
    let o = opts(Output::End);
    bencher.bench(|| simulate(black_box(&m), &input, &[0.0, 0.0], 0.0, 4.0, &o, &[&Spin]).unwrap());
}

/// Bare RHS of the (β, r) car, averaged over the 400 states of its own trajectory.
#[divan::bench]
fn rhs_open_loop_lfr(bencher: divan::Bencher) {
    let m = car();
    let tr = simulate(
        &m,
        &Constant(P.to_vec()),
        &[0.0, 0.0],
        0.0,
        4.0,
        &opts(Output::Every(0.01)),
        &[],
    )
    .unwrap();
    let states = tr.y;
    let mut f = [0.0; 2];
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % states.len();
        m.rhs(black_box(&states[k]), black_box(&P), &mut f);
        f[0]
    });
}

/// The same car with its ground-plane path (5 states), through `skidpad_steer::run`.
#[divan::bench]
fn open_loop_lfr_with_path(bencher: divan::Bencher) {
    let spec = open_spec();
    bencher.bench(|| run(black_box(&spec)).unwrap());
}

/// (ii) MCS-controlled real plant, linear reference, δ = 0.03, 4 s, through `run`.
#[divan::bench]
fn mcs_real_plant(bencher: divan::Bencher) {
    let spec = mcs_spec();
    bencher.bench(|| run(black_box(&spec)).unwrap());
}

/// Bare RHS of the MCS loop (10 states), averaged over the states of its own trajectory.
#[divan::bench]
fn rhs_mcs(bencher: divan::Bencher) {
    let spec = mcs_spec();
    let sys = system_for(&spec).unwrap();
    let tr = simulate(
        &sys,
        &Constant(P.to_vec()),
        &initial_state(&sys),
        0.0,
        4.0,
        &opts(Output::Every(0.01)),
        &[],
    )
    .unwrap();
    let states = tr.y;
    let mut f = vec![0.0; states[0].len()];
    let mut k = 0;
    bencher.bench_local(|| {
        k = (k + 1) % states.len();
        sys.rhs(black_box(&states[k]), black_box(&P), &mut f);
        f[0]
    });
}
