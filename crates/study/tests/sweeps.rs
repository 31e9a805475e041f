//! Sweeps and the robustness study against direct runs built by hand: grid and Monte-Carlo
//! decoding, the parameter wiring, and a small seeded robustness study row by row.

use skidpad_sim::Output;
use skidpad_steer::{run, Plant, Reference, RunStatus, SimSpec, Steering};
use skidpad_study::sweep::{run_one, Design, RowStatus, SweepParam};
use skidpad_vehicle::{Actuator, Car, Road};

fn step(d: f64) -> Steering {
    Steering::Step {
        amplitude: d,
        at: 0.0,
    }
}

#[test]
fn grids_decode_with_the_last_parameter_fastest() {
    let d = Design::parse("delta=0.01:0.03:3,speed=10:20:2", None, 1).unwrap();
    assert_eq!(d.len(), 6);
    let want = [
        [0.01, 10.0],
        [0.01, 20.0],
        [0.02, 10.0],
        [0.02, 20.0],
        [0.03, 10.0],
        [0.03, 20.0],
    ];
    for (i, w) in want.iter().enumerate() {
        let v = d.values(i as u64);
        assert!(
            (v[0] - w[0]).abs() < 1e-15 && v[1] == w[1],
            "run {i}: {v:?}"
        );
    }
}

#[test]
fn monte_carlo_draws_stay_in_their_ranges_fill_them_and_repeat_with_the_seed() {
    let d = Design::parse("mass=1200:1800,mu=0.7:1.3", Some(2000), 42).unwrap();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut mean = [0.0; 2];
    for i in 0..2000 {
        let v = d.values(i);
        for k in 0..2 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
            mean[k] += v[k] / 2000.0;
        }
    }
    assert!(lo[0] >= 1200.0 && hi[0] < 1800.0 && lo[1] >= 0.7 && hi[1] < 1.3);
    // Uniform: close to both ends and a mean near the middle (5 standard errors).
    assert!(lo[0] < 1210.0 && hi[0] > 1790.0);
    assert!((mean[0] - 1500.0).abs() < 5.0 * 600.0 / (12.0f64 * 2000.0).sqrt());
    assert!((mean[1] - 1.0).abs() < 5.0 * 0.6 / (12.0f64 * 2000.0).sqrt());
    let again = Design::parse("mass=1200:1800,mu=0.7:1.3", Some(2000), 42).unwrap();
    assert_eq!(d.values(17), again.values(17));
    let other = Design::parse("mass=1200:1800,mu=0.7:1.3", Some(2000), 43).unwrap();
    assert_ne!(d.values(17), other.values(17));
}

#[test]
fn every_parameter_reaches_the_field_it_names() {
    let base = SimSpec::new(Road::Low, step(0.03)).controlled(Plant::Real, Reference::Linear);
    type Getter = fn(&SimSpec) -> f64;
    let cases: [(SweepParam, Getter); 9] = [
        (SweepParam::Delta, |s| s.steering.value(1.0)),
        (SweepParam::Speed, |s| s.car.vehicle.speed),
        (SweepParam::Mu, |s| s.car.mu),
        (SweepParam::Mass, |s| s.car.vehicle.mass),
        (SweepParam::YawInertia, |s| s.car.vehicle.yaw_inertia),
        (SweepParam::AF, |s| s.car.vehicle.a_f),
        (SweepParam::AR, |s| s.car.vehicle.a_r),
        (SweepParam::Alpha, |s| s.mcs().unwrap().weights.alpha),
        (SweepParam::BetaW, |s| s.mcs().unwrap().weights.beta_w),
    ];
    for (p, get) in cases {
        let mut s = base.clone();
        p.apply(&mut s, 0.777).unwrap();
        assert_eq!(get(&s), 0.777, "{p:?}");
        // Nothing else changed.
        let mut back = s.clone();
        let mut b2 = base.clone();
        let probe = -1.0;
        p.apply(&mut back, probe).unwrap();
        p.apply(&mut b2, probe).unwrap();
        assert_eq!(back, b2, "{p:?} touched another field");
    }
}

#[test]
fn a_seeded_robustness_study_equals_direct_runs_row_by_row() {
    let nominal = Car::paper(Road::Low);
    let study = skidpad_study::robustness(&nominal, 12, 2003);
    assert_eq!(study.design.params().len(), 4);
    for (i, (open, mcs)) in study.open.iter().zip(&study.mcs).enumerate() {
        let v = study.design.values(i as u64);
        // The car of run i, by hand.
        let mut car = nominal;
        car.vehicle.mass = v[0];
        car.vehicle.yaw_inertia = v[1];
        car.mu = v[2];
        car.vehicle.speed = v[3];
        let mut spec = SimSpec::new(Road::Low, step(0.03));
        spec.car = car;
        spec.t_end = 6.0;
        spec.options.output = Output::Every(0.05);
        let direct_open = run(&spec).unwrap();
        let mut controlled = spec.clone().controlled(Plant::Real, Reference::Linear);
        controlled.car.actuator = Actuator::IDEAL;
        controlled.mcs_mut().unwrap().design_car = Some(nominal);
        let direct_mcs = run(&controlled).unwrap();
        for (row, direct, what) in [(open, &direct_open, "open"), (mcs, &direct_mcs, "mcs")] {
            let want = match direct.status {
                RunStatus::Completed => RowStatus::Completed,
                RunStatus::LostControl { .. } => RowStatus::LostControl,
                RunStatus::Spun { .. } => RowStatus::Spun,
                RunStatus::Failed { .. } => RowStatus::Failed,
            };
            assert_eq!(row.status, want, "{what} run {i}");
            assert_eq!(row.values, v);
            assert_eq!((row.beta, row.r), (direct.final_beta(), direct.final_r()));
            assert_eq!(row.peak_delta_f, direct.peak_delta_f);
        }
    }
    // And run_one is the row of the study.
    let spec = {
        let mut s = SimSpec::new(Road::Low, step(0.03));
        s.car = nominal;
        s.t_end = 6.0;
        s.options.output = Output::Every(0.05);
        s
    };
    assert_eq!(run_one(&spec, &study.design, 3), study.open[3]);
}

/// `run_sweep` on `design` (shard `shard`, skipping `done`): its rows and the runs the progress
/// callback was told of.
fn sweep_rows(
    spec: &SimSpec,
    design: &Design,
    shard: skidpad_study::sweep::Shard,
    done: &std::collections::BTreeSet<u64>,
) -> (Vec<String>, u64) {
    use std::sync::atomic::{AtomicU64, Ordering};
    let reported = AtomicU64::new(0);
    let mut out = Vec::new();
    let n = skidpad_study::sweep::run_sweep(spec, design, shard, done, &mut out, &|k| {
        reported.fetch_add(k, Ordering::Relaxed);
    })
    .unwrap();
    let rows: Vec<String> = String::from_utf8(out)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(rows.len() as u64, n);
    (rows, reported.load(Ordering::Relaxed))
}

/// A sweep longer than the first chunk (256 runs; the next ones grow or shrink with their
/// time), whole, as one shard of three and resumed past done runs on both sides of the first
/// chunk's end: every row is `run_one`'s, in run order, and progress adds up to the rows.
#[test]
fn a_sweep_over_more_than_one_chunk_writes_every_row_in_run_order() {
    use skidpad_study::sweep::{Shard, FIRST_CHUNK};
    // Short open-loop runs, 700 of them: at least two chunks.
    let mut spec = SimSpec::new(Road::Low, step(0.02));
    spec.t_end = 0.2;
    spec.options.output = Output::Every(0.05);
    let design = Design::parse("delta=0.005:0.05:700", None, 1).unwrap();
    let all: Vec<String> = (0..700).map(|i| run_one(&spec, &design, i).csv()).collect();
    assert!(all.len() > FIRST_CHUNK);

    let (rows, reported) = sweep_rows(&spec, &design, Shard::ALL, &Default::default());
    assert_eq!(reported, 700);
    assert_eq!(rows, all);

    // Shard 1 of 3: runs 1, 4, 7, …, 697, in order.
    let shard = Shard { index: 1, count: 3 };
    let (rows, reported) = sweep_rows(&spec, &design, shard, &Default::default());
    let want: Vec<String> = (1..700).step_by(3).map(|i| all[i].clone()).collect();
    assert_eq!(reported, want.len() as u64);
    assert_eq!(rows, want);

    // Resumed: runs done around the first chunk's end (and the first and the last) are
    // skipped, the rest come in order.
    let done: std::collections::BTreeSet<u64> = [0, 250, 255, 256, 257, 300, 699].into();
    let (rows, reported) = sweep_rows(&spec, &design, Shard::ALL, &done);
    let want: Vec<String> = (0..700u64)
        .filter(|i| !done.contains(i))
        .map(|i| all[i as usize].clone())
        .collect();
    assert_eq!(reported, want.len() as u64);
    assert_eq!(rows, want);
}

/// The chunk size doubles while chunks are fast, halves while they are slow, stays in between,
/// and keeps within 64–4096 runs.
#[test]
fn the_chunk_size_follows_the_chunk_time_within_its_bounds() {
    use skidpad_study::sweep::{next_chunk_size, FIRST_CHUNK};
    assert_eq!(next_chunk_size(FIRST_CHUNK, 0.01), 512);
    assert_eq!(next_chunk_size(2048, 0.1), 4096);
    assert_eq!(next_chunk_size(4096, 0.01), 4096);
    assert_eq!(next_chunk_size(3000, 0.01), 4096);
    assert_eq!(next_chunk_size(256, 0.5), 256);
    assert_eq!(next_chunk_size(256, 0.25), 256);
    assert_eq!(next_chunk_size(256, 1.0), 256);
    assert_eq!(next_chunk_size(256, 3.0), 128);
    assert_eq!(next_chunk_size(100, 3.0), 64);
    assert_eq!(next_chunk_size(64, 30.0), 64);
    // From the first chunk, fast chunks reach the cap in four steps and slow ones the floor
    // in two.
    let mut s = FIRST_CHUNK;
    for _ in 0..4 {
        s = next_chunk_size(s, 0.0);
    }
    assert_eq!(s, 4096);
    let mut s = FIRST_CHUNK;
    for _ in 0..2 {
        s = next_chunk_size(s, 5.0);
    }
    assert_eq!(s, 64);
}
