//! The standard problems, timed with warm-up and repeats, with the cost of one bare
//! right-hand-side evaluation measured in the same run.

use crate::sweep::{run_sweep, Design, Shard, SweepParam};
use serde::Serialize;
use skidpad_analysis::{fold_curves, DiagramError};
use skidpad_cont::{continuation, ContError, ContinuationPar, Problem as Continuation};
use skidpad_core::System;
use skidpad_sim::{simulate, Constant, Output, SimError, SimOptions};
use skidpad_steer::{
    initial_state, run, system_for, Plant, Reference, SimSpec, SteerError, Steering,
};
use skidpad_vehicle::{Car, ModelKind, Param, Road, VehicleModel};
use std::hint::black_box;
use std::time::Instant;

/// Timings of one problem.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Median wall time \[s\].
    pub median: f64,
    /// Minimum wall time \[s\].
    pub min: f64,
    /// Repeats timed.
    pub repeats: usize,
}

/// The median of `v` (the upper of the middle two for an even count), by sorting it.
fn median_of(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Times `f` after a warm-up of three calls, repeating until 0.5 s or 2000 repeats (at least 5).
pub fn time<T>(mut f: impl FnMut() -> T) -> Timing {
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
    Timing {
        median: median_of(&mut ts),
        min: ts[0],
        repeats: ts.len(),
    }
}

/// [`time`] with the unit `C` measured right before and right after it ([`calibration_c`]; their
/// mean is returned beside the timing). The machine's speed moves while a bench runs: in one
/// process of the 2-core machine `C` stepped through 77.1, 75.0, 73.1, 69.4 and 67.8 ns in a
/// few seconds (session 13), so each figure is given in units of the `C` of its own moment.
pub fn time_in_c<T>(f: impl FnMut() -> T) -> (Timing, f64) {
    around_c(|| time(f))
}

/// `f()` and the mean of the `C`s measured right before and right after it.
fn around_c<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let before = calibration_c();
    let r = f();
    (r, 0.5 * (before + calibration_c()))
}

/// Cost \[s\] of one `f64` RHS evaluation of `m` over the given states: the median over 201
/// short batches (each one pass over the states, at least 500 evaluations), so a pre-emption
/// spoils one batch, not the figure.
pub fn rhs_cost<M: System>(m: &M, states: &[Vec<f64>], p: &[f64]) -> f64 {
    let mut f = vec![0.0; m.n_states()];
    per_evaluation(states.len(), || {
        for y in states {
            m.rhs(black_box(y), black_box(p), &mut f);
            black_box(&f);
        }
    })
}

/// Cost \[s\] of one `f64` RHS evaluation of `m` in a chain, as an integrator's stages call it:
/// each evaluation's state is the next of `states` plus the previous evaluation's rates times
/// zero (the same value, signed zeros aside, but one that cannot be read before the previous
/// rates exist; the product and the sum stand for the stage's own combination). [`rhs_cost`]
/// lets consecutive evaluations overlap in the processor, which an explicit Runge–Kutta stage
/// never can: its state waits for the stage before. The median over 201 short batches, as
/// there. `None` if a rate is not finite (a non-finite rate times zero would turn the states
/// that follow into NaN, and the figure into the cost of the NaN path).
pub fn rhs_cost_chained<M: System>(m: &M, states: &[Vec<f64>], p: &[f64]) -> Option<f64> {
    let n = m.n_states();
    let mut f = vec![0.0; n];
    let mut y = vec![0.0; n];
    let mut finite = true;
    let cost = per_evaluation(states.len(), || {
        for s in states {
            for ((yi, si), fi) in y.iter_mut().zip(s).zip(&f) {
                *yi = si + fi * 0.0;
            }
            m.rhs(&y, black_box(p), &mut f);
        }
        black_box(&f);
        finite &= f.iter().all(|v| v.is_finite());
    });
    finite.then_some(cost)
}

/// The time of one evaluation: the median over 201 short batches of `pass` (one pass over `per`
/// evaluations, repeated to at least 500 evaluations a batch).
fn per_evaluation(per: usize, mut pass: impl FnMut()) -> f64 {
    let per = per.max(1);
    let passes = 500usize.div_ceil(per);
    let mut ts = Vec::with_capacity(201);
    for _ in 0..201 {
        let t = Instant::now();
        for _ in 0..passes {
            pass();
        }
        ts.push(t.elapsed().as_secs_f64() / (passes * per) as f64);
    }
    median_of(&mut ts)
}

/// The machine-speed unit `C` \[s\]: the median time of one bundle of six `atan` and three
/// `sin`/`cos` from the system libm over 401 batches of 2000, the same arithmetic as
/// `shared/bench/libm_calib.c` (Rust's `f64::sin`, `cos`, `atan` call that libm).
///
/// The C program's accumulator is `volatile`: each bundle reads it, stores it and reads it again
/// (`sink += ...; x = sink * 1e-12`), and those memory round trips lie on the chain from one
/// bundle to the next. They are part of its `C`, so they are here too (volatile reads and
/// writes of a stack slot). Kept in a register instead, as up to session 11, the bundle
/// measured 3.2 % below the C program on the same machine (75.69 ns against 78.16 ns, five
/// alternated runs of each); with them, 1.3 % below (77.14 ns against 78.15 ns). The rest is
/// not pinned down: both fuse `sin` and `cos` into one `sincos` call (objdump), and Rust calls
/// libm through the GOT where gcc's `-O2` goes through the PLT's stubs.
pub fn calibration_c() -> f64 {
    const BATCH: usize = 2000;
    let mut ts = Vec::with_capacity(401);
    let mut sink_slot = 0.0_f64;
    let sink: *mut f64 = &mut sink_slot;
    let mut x = 0.01_f64;
    for _ in 0..401 {
        let t0 = Instant::now();
        for i in 0..BATCH {
            let b = 0.02 + 1e-7 * i as f64;
            let r = 0.1 + x * 1e-3;
            let (s, c) = (black_box(b).sin(), black_box(b).cos());
            let af = 0.03 - ((20.0 * s + 1.2 * r) / (20.0 * c)).atan();
            let ar = -((20.0 * s - 1.3 * r) / (20.0 * c)).atan();
            let ff = (1.56 * (11.0 * af * 3.0 + -2.0 * (11.0 * af).atan()).atan()).sin();
            let fr = (1.56 * (18.0 * ar * 2.8 + -1.8 * (18.0 * ar).atan()).atan()).sin();
            // SAFETY: `sink` points to `sink_slot`, a live, aligned local that nothing else
            // borrows while the loop runs.
            unsafe {
                let v = std::ptr::read_volatile(sink) + (ff + fr + c);
                std::ptr::write_volatile(sink, v);
                x = std::ptr::read_volatile(sink) * 1e-12;
            }
        }
        ts.push(t0.elapsed().as_secs_f64() / BATCH as f64);
    }
    black_box(sink_slot);
    median_of(&mut ts)
}

/// The 1, 5 and 15 minute load averages of the machine (Linux), printed with a run.
pub fn load_average() -> Option<[f64; 3]> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    let v: Vec<f64> = text
        .split_whitespace()
        .take(3)
        .filter_map(|x| x.parse().ok())
        .collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

/// Mean bare RHS cost over the states of the 4 s trajectory from `y0` (sampled every 0.01 s):
/// `atan`/`sin` cost depends on the argument, so a single fixed state would flatter it.
pub fn trajectory_rhs_cost<M: System>(m: &M, y0: &[f64], p: &[f64]) -> Result<f64, SimError> {
    Ok(rhs_cost(m, &trajectory_states(m, y0, p)?, p))
}

/// The states of the 4 s trajectory from `y0`, every 0.01 s (the states [`trajectory_rhs_cost`]
/// times the RHS on).
pub fn trajectory_states<M: System>(
    m: &M,
    y0: &[f64],
    p: &[f64],
) -> Result<Vec<Vec<f64>>, SimError> {
    let o = SimOptions {
        output: Output::Every(0.01),
        ..Default::default()
    };
    Ok(simulate(m, &Constant(p.to_vec()), y0, 0.0, 4.0, &o, &[])?.y)
}

/// One timed problem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Problem {
    /// What it is.
    pub name: &'static str,
    /// Its timings.
    pub timing: Timing,
    /// The unit `C` \[s\] measured around its timing ([`time_in_c`]).
    pub c_s: f64,
    /// RHS evaluations of one solve (a Jacobian counts as `n + 1` dual sweeps).
    pub rhs_evals: Option<u64>,
    /// Cost of one bare RHS evaluation \[s\] ([`rhs_cost`]: consecutive evaluations free to
    /// overlap).
    pub bare_rhs_s: Option<f64>,
    /// Cost of one RHS evaluation in a chain \[s\] ([`rhs_cost_chained`]: each waits for the
    /// last, as an integrator's stages do), for the time-stepping problems.
    pub chained_rhs_s: Option<f64>,
    /// A note (points, ...).
    pub note: String,
}

impl Problem {
    /// Median time over (RHS evaluations × bare RHS cost), when both are known. A ratio below
    /// 1 is impossible (the solve does at least the evaluations), so it means the bare cost was
    /// measured under interference: `None` rather than a wrong figure.
    pub fn overhead_ratio(&self) -> Option<f64> {
        let r = self.timing.median / (self.rhs_evals? as f64 * self.bare_rhs_s?);
        (r >= 1.0).then_some(r)
    }

    /// Median time over (RHS evaluations × chained RHS cost): what the solver adds to the
    /// right-hand side's own latency, the reading of issue 15's overhead target (≤ 1.15) the
    /// README explains. [`Problem::overhead_ratio`] (the wording) is not a solver's
    /// overhead: on the car's model the chain alone, with no solver around it, costs 1.55
    /// times the overlapped evaluations, the right-hand side's own latency against its
    /// throughput.
    ///
    /// It may be a little below 1, unlike [`Problem::overhead_ratio`]: the chain's product and
    /// sum stand for a stage's combination, and a solver whose bookkeeping fits into the waits
    /// of the chain adds nothing to it. Not 5 % below: `None` then, as when the chained cost
    /// came out below the bare one (a chain cannot beat overlapped evaluations) — one of the
    /// two was measured under interference.
    pub fn chained_ratio(&self) -> Option<f64> {
        let chained = self.chained_rhs_s?;
        if self.bare_rhs_s.is_some_and(|bare| chained < bare) {
            return None;
        }
        let r = self.timing.median / (self.rhs_evals? as f64 * chained);
        (r >= 0.95).then_some(r)
    }
}

/// Wall time of the sweep problem on some threads.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepTiming {
    /// Threads.
    pub threads: usize,
    /// Wall time \[s\]: the median of `repeats_s`.
    pub wall_s: f64,
    /// Wall time in units of `C`: the median over the repetitions of each one's wall time over
    /// the `C` measured around it.
    pub wall_c: f64,
    /// The wall time of each repetition \[s\], in the order run (the thread counts alternate
    /// from one repetition to the next, so a slow phase of the machine falls on both).
    pub repeats_s: Vec<f64>,
    /// The `C` \[s\] measured around each repetition (the mean of one before and one after).
    pub repeats_c: Vec<f64>,
}

/// Repetitions of each timed sweep. One sweep's wall time on both vCPUs of a shared machine
/// moved by 30 % from one run of the bench to the next (0.84–1.10 s in session 12, 0.67–0.87 s
/// within one run in session 13); the median of five is what is reported, with all five beside
/// it.
pub const SWEEP_REPEATS: usize = 5;

/// What [`standard_problems`] measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchReport {
    /// The timed problems.
    pub problems: Vec<Problem>,
    /// Runs of the sweep problem.
    pub sweep_runs: u64,
    /// The sweep on one and on all threads.
    pub sweep: Vec<SweepTiming>,
    /// The machine-speed unit `C` \[s\] of the run: the median of the `C`s measured around
    /// each problem and each sweep ([`time_in_c`]); each figure in `C` uses its own.
    pub c: f64,
    /// The load averages before the run.
    pub load: Option<[f64; 3]>,
}

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A continuation failed.
    #[error(transparent)]
    Continuation(#[from] ContError),
    /// The fold curves failed.
    #[error(transparent)]
    Diagram(#[from] DiagramError),
    /// A simulation failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A manoeuvre failed.
    #[error(transparent)]
    Steer(#[from] SteerError),
    /// The thread pool could not start.
    #[error("thread pool: {0}")]
    Pool(String),
    /// The sweep failed.
    #[error("sweep: {0}")]
    Sweep(std::io::Error),
    /// The driver-in-the-loop car had no Hopf point to start the cycle problem from.
    #[error("the driver-in-the-loop car has no Hopf point in speed")]
    NoHopf,
}

/// Times the standard problems: the LFR diagram, the open-loop and MCS 4 s step steers, the
/// (δ, V) fold curves, the branch of limit cycles of the driver-in-the-loop car, and a sweep of `sweep_runs` MCS step steers on 1 and on all threads.
pub fn standard_problems(sweep_runs: u64) -> Result<BenchReport, BenchError> {
    let load = load_average();
    let mut problems = Vec::new();
    let p = [0.03, 20.0, 1.0];
    // 1. The low-friction diagram.
    let car = VehicleModel::new(Car::paper(Road::Low), ModelKind::Full);
    let prob = Continuation::new(car, car.default_params(0.0), Param::Delta.index());
    let par = ContinuationPar {
        p_min: -0.1,
        p_max: 0.1,
        ..Default::default()
    };
    let b = continuation(&prob, &[0.0, 0.0], &par)?;
    let (timing, c_s) = time_in_c(|| continuation(&prob, &[0.0, 0.0], &par));
    let states: Vec<Vec<f64>> = b.points.iter().map(|q| q.state.clone()).collect();
    problems.push(Problem {
        name: "lfr_diagram (delta in [-0.1, 0.1], both folds)",
        timing,
        c_s,
        rhs_evals: Some(b.stats.evals.rhs_evals + b.stats.evals.jacobian_evals * 3),
        bare_rhs_s: Some(rhs_cost(&car, &states, &[0.01, 20.0, 1.0])),
        chained_rhs_s: None,
        note: format!("{} points", b.points.len()),
    });
    // 2. Open-loop step steer (β, r).
    let o = SimOptions {
        output: Output::End,
        ..Default::default()
    };
    let input = Constant(p.to_vec());
    let tr = simulate(&car, &input, &[0.0, 0.0], 0.0, 4.0, &o, &[])?;
    let (timing, c_s) = time_in_c(|| simulate(&car, &input, &[0.0, 0.0], 0.0, 4.0, &o, &[]));
    let ol_states = trajectory_states(&car, &[0.0, 0.0], &p)?;
    problems.push(Problem {
        name: "open_loop_step (LFR, delta 0.03, 4 s, DOP853 1e-8/1e-10)",
        timing,
        c_s,
        rhs_evals: Some(tr.stats.rhs_evals),
        bare_rhs_s: Some(rhs_cost(&car, &ol_states, &p)),
        chained_rhs_s: rhs_cost_chained(&car, &ol_states, &p),
        note: String::new(),
    });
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
    // The ideal actuator, as in the earlier sessions' timings (comparable from run to run).
    spec.car.actuator = skidpad_vehicle::Actuator::IDEAL;
    let r = run(&spec)?;
    let (timing, c_s) = time_in_c(|| run(&spec));
    let sys = system_for(&spec)?;
    let mcs_states = trajectory_states(&sys, &initial_state(&sys), &p)?;
    problems.push(Problem {
        name: "mcs_step (real plant, linear ref., ideal actuator, 0.03, 4 s)",
        timing,
        c_s,
        rhs_evals: Some(r.stats.rhs_evals),
        bare_rhs_s: Some(rhs_cost(&sys, &mcs_states, &p)),
        chained_rhs_s: rhs_cost_chained(&sys, &mcs_states, &p),
        note: String::new(),
    });
    // 4. Fold curves.
    let lfr = Car::paper(Road::Low);
    let folds = || {
        fold_curves(
            &lfr,
            ModelKind::Full,
            Param::Speed,
            (5.0, 60.0),
            (-0.5, 0.5),
        )
    };
    let fc = folds()?;
    let (timing, c_s) = time_in_c(folds);
    problems.push(Problem {
        name: "fold_curves (delta, V), V in [5, 60], both curves",
        timing,
        c_s,
        rhs_evals: Some(fc.iter().map(|c| c.branch.stats.evals.rhs_evals).sum()),
        bare_rhs_s: None,
        chained_rhs_s: None,
        note: format!(
            "{} points",
            fc.iter().map(|c| c.points.len()).sum::<usize>()
        ),
    });
    // 5. Limit cycles: the HFR car with the default driver, the branch of cycles from its Hopf
    // point in speed (60 orbits on 30 intervals of degree 4, the command line's mesh).
    let study = skidpad_analysis::DriverStudy::new(
        Car::paper(Road::High),
        skidpad_vehicle::DriverParam::Speed,
        (5.0, 40.0),
    );
    let (dsys, dparams) = study.system();
    let dprob = Continuation::new(dsys, dparams, skidpad_vehicle::DriverParam::Speed.index());
    let mut dpar = ContinuationPar {
        p_min: 5.0,
        p_max: 40.0,
        ds_max: 35.0 / 200.0,
        ..Default::default()
    };
    dpar.ds = dpar.ds.min(dpar.ds_max);
    let eq = continuation(&dprob, &[0.0; 7], &dpar)?;
    let h = eq
        .special(skidpad_cont::Label::Hopf)
        .next()
        .cloned()
        .ok_or(BenchError::NoHopf)?;
    let mut copts = study.cycles.clone();
    copts.p_min = 5.0;
    copts.p_max = 40.0;
    copts.max_points = 60;
    let cyc = || skidpad_cont::cycles_from_hopf(&dprob, &eq, &h, &copts);
    let cb = cyc()?;
    let (timing, c_s) = time_in_c(cyc);
    let n = 7u64;
    problems.push(Problem {
        name: "driver_cycles (HFR + driver, from its Hopf point, NTST 30, NCOL 4)",
        timing,
        c_s,
        rhs_evals: Some(cb.stats.evals.rhs_evals + cb.stats.evals.jacobian_evals * (n + 1)),
        bare_rhs_s: None,
        chained_rhs_s: None,
        note: format!(
            "{} orbits, {} Newton iterations, {} linear solves",
            cb.points.len(),
            cb.stats.newton_iterations,
            cb.stats.linear_solves
        ),
    });
    // 6. The Brusselator's cycles from its Hopf point to B = 3, with AUTO-07p's settings of
    // benches/auto07p (NTST 40, NCOL 4, DS 0.02, DSMAX 0.1) for a side-by-side comparison.
    let bprob = Continuation::new(Brusselator, vec![1.0, 1.5], 1);
    let bpar = ContinuationPar {
        p_min: 1.5,
        p_max: 3.0,
        ..Default::default()
    };
    let beq = continuation(&bprob, &[1.0, 1.5], &bpar)?;
    let bh = beq
        .special(skidpad_cont::Label::Hopf)
        .next()
        .cloned()
        .ok_or(BenchError::NoHopf)?;
    let bopts = skidpad_cont::CycleOptions {
        ntst: 40,
        ncol: 4,
        ds: 0.02,
        ds_max: 0.1,
        p_min: 1.5,
        p_max: 3.0,
        ..Default::default()
    };
    let bcyc = || skidpad_cont::cycles_from_hopf(&bprob, &beq, &bh, &bopts);
    let bb = bcyc()?;
    let (timing, c_s) = time_in_c(bcyc);
    problems.push(Problem {
        name: "brusselator_cycles (A = 1, Hopf to B = 3, NTST 40, NCOL 4)",
        timing,
        c_s,
        rhs_evals: Some(bb.stats.evals.rhs_evals + bb.stats.evals.jacobian_evals * 3),
        bare_rhs_s: None,
        chained_rhs_s: None,
        note: format!(
            "{} orbits, {} Newton iterations, {} linear solves",
            bb.points.len(),
            bb.stats.newton_iterations,
            bb.stats.linear_solves
        ),
    });
    // 7. Sweep of controlled step steers, exactly as `skidpad sweep` runs by default
    // (metrics on a 0.05 s grid), on 1 thread and on all.
    let design = Design::MonteCarlo {
        ranges: vec![(SweepParam::Delta, 0.01, 0.05), (SweepParam::Mu, 0.8, 1.2)],
        samples: sweep_runs,
        seed: 1,
    };
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let mut sweep_spec = spec.clone();
    sweep_spec.options.output = Output::Every(0.05);
    let counts: Vec<usize> = if cores == 1 { vec![1] } else { vec![1, cores] };
    let pools = counts
        .iter()
        .map(|&t| pool(t))
        .collect::<Result<Vec<_>, _>>()?;
    let mut repeats = vec![(Vec::new(), Vec::new()); counts.len()];
    for _ in 0..SWEEP_REPEATS {
        for (pool, (times, cs)) in pools.iter().zip(&mut repeats) {
            let (wall, c) = around_c(|| sweep_seconds(pool, &sweep_spec, &design));
            times.push(wall?);
            cs.push(c);
        }
    }
    let median = |v: &[f64]| median_of(&mut v.to_vec());
    let sweep: Vec<SweepTiming> = counts
        .iter()
        .zip(repeats)
        .map(|(&threads, (repeats_s, repeats_c))| {
            let in_c: Vec<f64> = repeats_s
                .iter()
                .zip(&repeats_c)
                .map(|(t, c)| t / c)
                .collect();
            SweepTiming {
                threads,
                wall_s: median(&repeats_s),
                wall_c: median(&in_c),
                repeats_s,
                repeats_c,
            }
        })
        .collect();
    // The run's C: the median of every measurement of it.
    let all_c: Vec<f64> = problems
        .iter()
        .map(|p| p.c_s)
        .chain(sweep.iter().flat_map(|t| t.repeats_c.iter().copied()))
        .collect();
    let c = median(&all_c);
    Ok(BenchReport {
        problems,
        sweep_runs,
        sweep,
        c,
        load,
    })
}

/// The Brusselator `x' = A − (B + 1) x + x² y`, `y' = B x − x² y`, parameters `(A, B)`: the
/// periodic-orbit problem timed beside AUTO-07p.
#[derive(Debug, Clone, Copy)]
struct Brusselator;

impl System for Brusselator {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        2
    }
    fn rhs<S: skidpad_core::Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let x2y = x[0] * x[0] * x[1];
        f[0] = p[0] - (p[1] + 1.0) * x[0] + x2y;
        f[1] = p[1] * x[0] - x2y;
    }
}

/// What [`scaling`] measured: the rows, the unit `C` \[s\] and the load averages before the
/// run.
pub type Scaling = (Vec<ScalingRow>, f64, Option<[f64; 3]>);

fn pool(threads: usize) -> Result<rayon::ThreadPool, BenchError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| BenchError::Pool(e.to_string()))
}

/// Wall time \[s\] of the sweep `design` of `spec` on `pool`, rows written to a sink.
fn sweep_seconds(
    pool: &rayon::ThreadPool,
    spec: &SimSpec,
    design: &Design,
) -> Result<f64, BenchError> {
    let mut sink = std::io::sink();
    let t0 = Instant::now();
    pool.install(|| {
        run_sweep(
            spec,
            design,
            Shard::ALL,
            &Default::default(),
            &mut sink,
            &|_| {},
        )
    })
    .map_err(BenchError::Sweep)?;
    Ok(t0.elapsed().as_secs_f64())
}

/// One measurement of [`scaling`]: a problem at one size.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScalingRow {
    /// The problem family (`sweep`, `portrait`, `fold_curves`, `continuation`).
    pub problem: &'static str,
    /// What the size counts (`runs`, `basin cells`, `curve points`, `branch points`).
    pub unit: &'static str,
    /// The size.
    pub size: f64,
    /// Threads used.
    pub threads: usize,
    /// Wall time \[s\] (median of repeats for the fast problems, one run for the slow ones).
    pub seconds: f64,
    /// Time per unit of size \[s\].
    pub per_unit_s: f64,
    /// Extrapolated from the largest measured size (per-unit cost times size), not measured.
    pub extrapolated: bool,
}

/// How the cost grows with the work: sweeps against runs (10², 10³, 10⁴ measured on 1 thread
/// and on all; 10⁵ and 10⁶ extrapolated from 10⁴), the portrait against its basin grid (10² to
/// 80² cells), the fold curves against their points (speed windows 15–25, 10–40 and 5–60
/// m/s, around the car's 20 m/s where they start) and the LFR diagram against its points (δ windows ±0.05 to ±0.4 rad). Linear cost shows
/// as a constant time per unit. Returns the rows, `C` and the load averages before the run.
pub fn scaling() -> Result<Scaling, BenchError> {
    let load = load_average();
    let c = calibration_c();
    let mut rows = Vec::new();
    let row = |problem, unit, size: f64, threads, seconds: f64, extrapolated| ScalingRow {
        problem,
        unit,
        size,
        threads,
        seconds,
        per_unit_s: seconds / size,
        extrapolated,
    };
    // Sweeps, as the standard problem's sweep (MCS, real plant, ideal actuator, 4 s).
    let mut spec = SimSpec::new(
        Road::Low,
        Steering::Step {
            amplitude: 0.03,
            at: 0.0,
        },
    )
    .controlled(Plant::Real, Reference::Linear);
    spec.car.actuator = skidpad_vehicle::Actuator::IDEAL;
    spec.options.output = Output::Every(0.05);
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let mut thread_counts = vec![1];
    if cores > 1 {
        thread_counts.push(cores);
    }
    for &threads in &thread_counts {
        let pool = pool(threads)?;
        let mut last = 0.0;
        for runs in [100u64, 1_000, 10_000] {
            let design = Design::MonteCarlo {
                ranges: vec![(SweepParam::Delta, 0.01, 0.05), (SweepParam::Mu, 0.8, 1.2)],
                samples: runs,
                seed: 1,
            };
            let s = sweep_seconds(&pool, &spec, &design)?;
            rows.push(row("sweep", "runs", runs as f64, threads, s, false));
            last = s / runs as f64;
        }
        for runs in [100_000.0, 1_000_000.0] {
            rows.push(row("sweep", "runs", runs, threads, last * runs, true));
        }
    }
    // Portraits against the basin grid.
    let lfr = Car::paper(Road::Low);
    for grid in [10usize, 20, 40, 80] {
        let spec = skidpad_analysis::PortraitSpec {
            window: [(-0.3, 0.3), (-0.6, 0.6)],
            grid,
            t_end: 20.0,
        };
        let t0 = Instant::now();
        black_box(skidpad_analysis::car_portrait(&lfr, 0.01, &spec));
        let s = t0.elapsed().as_secs_f64();
        rows.push(row(
            "portrait",
            "basin cells",
            (grid * grid) as f64,
            cores,
            s,
            false,
        ));
    }
    // Fold curves against their points.
    for (lo, hi) in [(15.0, 25.0), (10.0, 40.0), (5.0, 60.0)] {
        let f = || fold_curves(&lfr, ModelKind::Full, Param::Speed, (lo, hi), (-0.5, 0.5));
        let n: usize = f()?.iter().map(|c| c.points.len()).sum();
        let t = time(f);
        rows.push(row(
            "fold_curves",
            "curve points",
            n as f64,
            1,
            t.median,
            false,
        ));
    }
    // The diagram against its points.
    let car = VehicleModel::new(lfr, ModelKind::Full);
    let prob = Continuation::new(car, car.default_params(0.0), Param::Delta.index());
    for w in [0.05, 0.1, 0.2, 0.4] {
        let par = ContinuationPar {
            p_min: -w,
            p_max: w,
            ..Default::default()
        };
        let n = continuation(&prob, &[0.0, 0.0], &par)?.points.len();
        let t = time(|| continuation(&prob, &[0.0, 0.0], &par));
        rows.push(row(
            "continuation",
            "branch points",
            n as f64,
            1,
            t.median,
            false,
        ));
    }
    Ok((rows, c, load))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(median: f64, bare: f64, chained: f64) -> Problem {
        Problem {
            name: "p",
            timing: Timing {
                median,
                min: median,
                repeats: 1,
            },
            c_s: 1e-7,
            rhs_evals: Some(100),
            bare_rhs_s: Some(bare),
            chained_rhs_s: Some(chained),
            note: String::new(),
        }
    }

    /// The ratios are time over (evaluations × cost), and a figure that no solve can give is
    /// refused: below 1 over the bare cost, below 0.95 over the chained one, or a chained cost
    /// below the bare one.
    #[test]
    fn ratios_refuse_what_no_solve_can_give() {
        // 100 evaluations, 45 ns overlapped, 70 ns chained, 7.3 µs in all.
        let p = problem(7.3e-6, 45e-9, 70e-9);
        assert!((p.overhead_ratio().unwrap() - 7.3e-6 / 4.5e-6).abs() < 1e-12);
        assert!((p.chained_ratio().unwrap() - 7.3e-6 / 7.0e-6).abs() < 1e-12);
        // A little below 1 over the chain is possible, 5 % is not.
        assert!(problem(6.9e-6, 45e-9, 70e-9).chained_ratio().is_some());
        assert!(problem(6.6e-6, 45e-9, 70e-9).chained_ratio().is_none());
        // Faster than the overlapped evaluations: the bare cost was measured under load.
        assert!(problem(4.0e-6, 45e-9, 70e-9).overhead_ratio().is_none());
        // A chain cheaper than overlapped evaluations: one of the two is wrong.
        assert!(problem(7.3e-6, 80e-9, 70e-9).chained_ratio().is_none());
        // Without the counts there is no ratio.
        let mut q = problem(7.3e-6, 45e-9, 70e-9);
        q.rhs_evals = None;
        assert!(q.overhead_ratio().is_none() && q.chained_ratio().is_none());
    }
}
