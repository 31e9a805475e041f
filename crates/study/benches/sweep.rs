//! Sweep benchmarks: MCS step steers on the real low-friction plant, seeded Monte Carlo cars
//! (the robustness design), streamed as CSV rows as `skidpad sweep` does — on 1 thread and on
//! every thread — and the robustness study's rows one by one.
//!
//! `cargo bench -p skidpad-study --bench sweep`. `cargo test --benches` runs each once (CI),
//! so the benches never rot. The README's figure of 10⁴ runs comes from `skidpad bench`.

use divan::black_box;
use skidpad_sim::Output;
use skidpad_steer::{Plant, Reference, SimSpec, Steering};
use skidpad_study::sweep::{run_one, run_sweep, Design, Shard};
use skidpad_vehicle::Road;

fn base() -> SimSpec {
    let mut s = SimSpec::new(
        Road::Low,
        Steering::Step {
            amplitude: 0.03,
            at: 0.0,
        },
    )
    .controlled(Plant::Real, Reference::Linear);
    s.t_end = 4.0;
    s.options.output = Output::Every(0.05);
    s
}

fn design(samples: u64) -> Design {
    Design::parse(
        "mass=1200:1800,yaw_inertia=2400:3600,mu=0.7:1.3,speed=10:40",
        Some(samples),
        2003,
    )
    .expect("design")
}

fn main() {
    divan::main();
}

/// One MCS run of the design (the unit of a sweep).
#[divan::bench]
fn one_mcs_run(b: divan::Bencher) {
    let (s, d) = (base(), design(64));
    let mut i = 0u64;
    b.bench_local(|| {
        i = (i + 1) % 64;
        black_box(run_one(&s, &d, i))
    });
}

/// 64 MCS runs streamed to CSV, on `threads` threads.
#[divan::bench(args = [1, 2], sample_count = 5)]
fn sweep_64_mcs_runs(b: divan::Bencher, threads: usize) {
    let (s, d) = (base(), design(64));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    b.bench_local(|| {
        let mut out = Vec::new();
        pool.install(|| {
            run_sweep(
                &s,
                &d,
                Shard { index: 0, count: 1 },
                &Default::default(),
                &mut out,
                &|_| {},
            )
        })
        .expect("in memory");
        black_box(out)
    });
}
