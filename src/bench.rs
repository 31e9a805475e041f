//! `skidpad bench`: the standard problems, timed with warm-up and repeats.

use crate::commands::print_json;
use crate::CliError;
use clap::Args;
use serde_json::json;
use skidpad_cont::{continuation, ContinuationPar, Problem, System};
use skidpad_sim::{simulate, Constant, Output, SimOptions};
use skidpad_steer::sweep::{run_sweep, Design, Shard, SweepParam};
use skidpad_steer::{initial_state, run, system_for, Plant, Reference, SimSpec, Steering};
use skidpad_vehicle::{fold_curves, Car, FreeParam, ModelKind, Road, VehicleModel, DELTA};
use std::hint::black_box;
use std::time::Instant;

/// Arguments of `skidpad bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Print one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
    /// Runs of the sweep problem.
    #[arg(long, default_value_t = 10_000)]
    pub sweep_runs: u64,
}

struct Timing {
    median: f64,
    min: f64,
    repeats: usize,
}

/// Times `f` after a warm-up, repeating until 0.5 s or 2000 repeats (at least 5).
fn time<T>(mut f: impl FnMut() -> T) -> Timing {
    for _ in 0..3 {
        black_box(f());
    }
    let mut ts = Vec::new();
    let start = Instant::now();
    while ts.len() < 5 || (start.elapsed().as_secs_f64() < 0.5 && ts.len() < 2000) {
        let t = Instant::now();
        black_box(f());
        ts.push(t.elapsed().as_secs_f64());
    }
    ts.sort_by(f64::total_cmp);
    Timing {
        median: ts[ts.len() / 2],
        min: ts[0],
        repeats: ts.len(),
    }
}

/// Mean cost of one RHS evaluation over the given states.
fn rhs_cost<M: System>(m: &M, states: &[Vec<f64>], p: &[f64]) -> f64 {
    let mut f = vec![0.0; m.n_states()];
    let reps = (200_000 / states.len().max(1)).max(1);
    let t = Instant::now();
    for _ in 0..reps {
        for y in states {
            m.rhs(black_box(y), black_box(p), &mut f);
            black_box(&f);
        }
    }
    t.elapsed().as_secs_f64() / (reps * states.len()) as f64
}

/// Mean bare RHS cost over the states of the 4 s trajectory from `y0` (sampled every 0.01 s):
/// `atan`/`sin` cost depends on the argument, so a single fixed state would flatter it.
fn trajectory_rhs_cost<M: System>(m: &M, y0: &[f64], p: &[f64]) -> Result<f64, CliError> {
    let o = SimOptions {
        output: Output::Every(0.01),
        ..Default::default()
    };
    let samp =
        simulate(m, &Constant(p.to_vec()), y0, 0.0, 4.0, &o, &[]).map_err(CliError::runtime)?;
    Ok(rhs_cost(m, &samp.y, p))
}

/// `skidpad bench`.
pub fn run_bench(a: &BenchArgs) -> Result<(), CliError> {
    if a.sweep_runs == 0 {
        return Err(CliError::usage(anyhow::anyhow!(
            "--sweep-runs 0: expected at least 1"
        )));
    }
    let mut rows = Vec::new();
    let p = [0.03, 20.0, 1.0];
    // 1. The low-friction diagram.
    let car = VehicleModel::new(Car::paper(Road::Low), ModelKind::Full);
    let prob = Problem::new(car, car.default_params(0.0), DELTA);
    let par = ContinuationPar {
        p_min: -0.1,
        p_max: 0.1,
        ..Default::default()
    };
    let b = continuation(&prob, &[0.0, 0.0], &par).map_err(CliError::runtime)?;
    let t = time(|| continuation(&prob, &[0.0, 0.0], &par));
    let states: Vec<Vec<f64>> = b.points.iter().map(|q| q.state.clone()).collect();
    let rhs = rhs_cost(&car, &states, &[0.01, 20.0, 1.0]);
    let evals = b.stats.evals.rhs_evals + b.stats.evals.jacobian_evals * 3;
    rows.push((
        "lfr_diagram (delta in [-0.1, 0.1], both folds)",
        t,
        Some(evals),
        Some(rhs),
        format!("{} points", b.points.len()),
    ));
    // 2. Open-loop step steer (β, r).
    let o = SimOptions {
        output: Output::End,
        ..Default::default()
    };
    let input = Constant(p.to_vec());
    let tr = simulate(&car, &input, &[0.0, 0.0], 0.0, 4.0, &o, &[]).map_err(CliError::runtime)?;
    let t = time(|| simulate(&car, &input, &[0.0, 0.0], 0.0, 4.0, &o, &[]));
    let rhs = trajectory_rhs_cost(&car, &[0.0, 0.0], &p)?;
    rows.push((
        "open_loop_step (LFR, delta 0.03, 4 s, DOP853 1e-8/1e-10)",
        t,
        Some(tr.stats.rhs_evals),
        Some(rhs),
        String::new(),
    ));
    // 3. MCS step steer.
    let mut spec = SimSpec::new(
        Road::Low,
        Steering::Step {
            amplitude: 0.03,
            at: 0.0,
        },
    )
    .controlled(Plant::Real, Reference::Linear);
    spec.options.output = Output::End;
    let r = run(&spec).map_err(CliError::runtime)?;
    let t = time(|| run(&spec));
    let sys = system_for(&spec).map_err(CliError::runtime)?;
    let rhs = trajectory_rhs_cost(&sys, &initial_state(&sys), &p)?;
    rows.push((
        "mcs_step (real plant, linear reference, delta 0.03, 4 s)",
        t,
        Some(r.stats.rhs_evals),
        Some(rhs),
        String::new(),
    ));
    // 4. Fold curves.
    let lfr = Car::paper(Road::Low);
    let fc = fold_curves(
        &lfr,
        ModelKind::Full,
        FreeParam::Speed,
        (5.0, 60.0),
        (-0.5, 0.5),
    )
    .map_err(CliError::runtime)?;
    let t = time(|| {
        fold_curves(
            &lfr,
            ModelKind::Full,
            FreeParam::Speed,
            (5.0, 60.0),
            (-0.5, 0.5),
        )
    });
    let ev: u64 = fc.iter().map(|c| c.branch.stats.evals.rhs_evals).sum();
    rows.push((
        "fold_curves (delta, V), V in [5, 60], both curves",
        t,
        Some(ev),
        None,
        format!(
            "{} points",
            fc.iter().map(|c| c.points.len()).sum::<usize>()
        ),
    ));
    // 5. Sweep of controlled step steers, 1 thread and all threads.
    let design = Design::MonteCarlo {
        ranges: vec![(SweepParam::Delta, 0.01, 0.05), (SweepParam::Mu, 0.8, 1.2)],
        samples: a.sweep_runs,
        seed: 1,
    };
    let mut sweep_times = Vec::new();
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    // The sweep runs exactly as `skidpad sweep` does by default: metrics on a 0.05 s grid.
    let mut sweep_spec = spec.clone();
    sweep_spec.options.output = Output::Every(0.05);
    for threads in [1, cores] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| CliError::runtime(anyhow::anyhow!("{e}")))?;
        let mut sink = std::io::sink();
        let t0 = Instant::now();
        pool.install(|| {
            run_sweep(
                &sweep_spec,
                &design,
                Shard::ALL,
                &Default::default(),
                &mut sink,
                &|_| {},
            )
        })
        .map_err(CliError::runtime)?;
        sweep_times.push((threads, t0.elapsed().as_secs_f64()));
        if cores == 1 {
            break;
        }
    }
    if a.json {
        let probs: Vec<_> = rows
            .iter()
            .map(|(name, t, ev, rhs, note)| json!({
                "name": name, "median_s": t.median, "min_s": t.min, "repeats": t.repeats,
                "rhs_evals": ev, "bare_rhs_s": rhs,
                "overhead_ratio": match (ev, rhs) { (Some(e), Some(r)) => Some(t.median / (*e as f64 * r)), _ => None },
                "note": note,
            }))
            .collect();
        print_json(&json!({
            "problems": probs,
            "sweep": { "runs": a.sweep_runs, "timings": sweep_times.iter().map(|(n, s)| json!({"threads": n, "wall_s": s})).collect::<Vec<_>>() },
        }))?;
    } else {
        println!(
            "{:<62} {:>12} {:>12} {:>8} {:>10} {:>12} {:>8}",
            "problem", "median", "min", "repeats", "RHS evals", "bare RHS", "ratio"
        );
        for (name, t, ev, rhs, note) in &rows {
            let ratio = match (ev, rhs) {
                (Some(e), Some(r)) => format!("{:.2}", t.median / (*e as f64 * r)),
                _ => "—".into(),
            };
            println!(
                "{name:<62} {:>9.1} µs {:>9.1} µs {:>8} {:>10} {:>12} {:>8} {note}",
                t.median * 1e6,
                t.min * 1e6,
                t.repeats,
                ev.map(|e| e.to_string()).unwrap_or_default(),
                rhs.map(|r| format!("{:.1} ns", r * 1e9))
                    .unwrap_or_default(),
                ratio
            );
        }
        for (n, s) in &sweep_times {
            println!(
                "sweep of {} MCS step steers (4 s each), {n} thread(s): {s:.3} s",
                a.sweep_runs
            );
        }
        if let [(_, t1), (n, tn)] = sweep_times[..] {
            println!("speed-up 1 → {n} threads: {:.2}×", t1 / tn);
        }
        println!("(lfr_diagram counts a Jacobian as 3 RHS-equivalent dual sweeps in its ratio.)");
    }
    Ok(())
}
