//! Parameter sweeps: grids or seeded Monte Carlo samples of manoeuvres, run in parallel, one
//! CSV row per run, resumable and shardable.
//!
//! Run `i` of a sweep has parameters that depend only on `(seed, i)` — a Monte Carlo draw uses
//! a counter-based generator (SplitMix64 of `seed` and `i`; written here because its whole point
//! is that run `i` does not depend on which runs came before, so shards and resumed sweeps draw
//! exactly the same values) — and rows are written in run order. So the same seed gives the same
//! rows, shards `i/n` (runs with `index % n == i`) concatenated and sorted by `run` equal the
//! whole sweep, and a sweep resumed from a partial file equals one run straight through.

use rayon::prelude::*;
use skidpad_core::ParseNameError;
use skidpad_mcs::McsWeights;
use skidpad_steer::{run_summary, RunStatus, SimSpec};
use std::io::Write as _;
use std::path::{Path, PathBuf};

skidpad_core::named_enum! {
    /// A parameter a sweep can vary.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum SweepParam: "sweep parameter" {
        /// Steering amplitude \[rad\].
        Delta = "delta",
        /// Speed [m/s].
        Speed = "speed",
        /// Friction scale.
        Mu = "mu",
        /// Mass \[kg\].
        Mass = "mass",
        /// Yaw inertia [kg m²].
        YawInertia = "yaw_inertia",
        /// CoG to front axle \[m\].
        AF = "a_f",
        /// CoG to rear axle \[m\].
        AR = "a_r",
        /// MCS α.
        Alpha = "alpha",
        /// MCS β_w.
        BetaW = "beta_w",
    }
}

/// A sweep spec that cannot be run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("sweep spec `{spec}`: {problem}; expected name=lo:hi:n,... for a grid or name=lo:hi,... with --samples")]
pub struct DesignError {
    /// The spec given.
    pub spec: String,
    /// What is wrong with it.
    pub problem: DesignProblem,
}

/// What is wrong with a sweep spec.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignProblem {
    /// An item has no `=`.
    #[error("`{0}` has no `=`")]
    NoEquals(String),
    /// A parameter is varied twice.
    #[error("`{0}` is varied twice")]
    Duplicate(String),
    /// Unknown parameter name.
    #[error(transparent)]
    Name(#[from] ParseNameError),
    /// A bound is not a finite number.
    #[error("`{0}` is not a finite number")]
    Number(String),
    /// The range is so wide that its width overflows.
    #[error("the range of `{0}` is too wide (its width is not a finite number)")]
    Width(String),
    /// A count is not an integer.
    #[error("`{0}` is not a count")]
    Count(String),
    /// A count is out of range.
    #[error("count {0} must be 1..=100000")]
    CountRange(usize),
    /// An item has the wrong number of `:` fields for the design kind.
    #[error("`{0}` has the wrong number of `:` fields")]
    Fields(String),
    /// `--samples 0`.
    #[error("--samples must be at least 1")]
    NoSamples,
    /// Too many samples.
    #[error("--samples {0}: at most 10^7")]
    TooManySamples(u64),
    /// Too many grid points.
    #[error("the grid has {0} runs, at most 10^7")]
    TooManyRuns(f64),
    /// Nothing to vary.
    #[error("no parameter given")]
    Empty,
    /// A steering angle at or past π/2 (the model ends there; most likely degrees given as
    /// radians).
    #[error("`{0}`: delta must stay below pi/2 rad in magnitude")]
    DeltaRange(String),
}

/// A sweep parameter that does not act on the base manoeuvre (an MCS weight without MCS).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is an MCS weight: the manoeuvre has no MCS controller to apply it to")]
pub struct NotApplicable(pub SweepParam);

/// A malformed `i/n` shard.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("--shard `{0}`: expected i/n with 0 <= i < n")]
pub struct ShardError(pub String);

/// Why a sweep to a file stopped.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The file to resume cannot be read.
    #[error("--resume: cannot read `{path}`: {source}")]
    ResumeRead {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file to resume was written by another sweep.
    #[error("--resume: `{path}` was written by a different sweep (header `{header}`)")]
    ResumeHeader {
        /// The file.
        path: PathBuf,
        /// The header found.
        header: String,
    },
    /// A row of the file to resume is not a row of this sweep.
    #[error("--resume: `{path}` line {line}: {problem}; it was not written by this sweep")]
    ResumeRow {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What does not match.
        problem: String,
    },
    /// The file to resume was written with other settings (manoeuvre, car, controller,
    /// actuator, tolerances, design or shard), or its settings record is missing.
    #[error("--resume: `{path}` was written with other settings than this sweep's ({problem}); start it again without --resume or match the settings")]
    ResumeSettings {
        /// The file.
        path: PathBuf,
        /// What differs.
        problem: String,
    },
    /// Another process is writing the file.
    #[error("`{path}` is being written by another sweep (it is locked); wait for it or choose another file")]
    Locked {
        /// The file.
        path: PathBuf,
    },
    /// The file cannot be opened for writing.
    #[error("cannot open `{path}` for writing: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Writing the file failed.
    #[error("cannot write `{path}`: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl SweepParam {
    /// Name used in specs and CSV headers.
    pub fn name(self) -> &'static str {
        self.as_str()
    }

    /// Sets this parameter in a spec.
    ///
    /// An MCS weight on a spec without MCS is an error: it would act on nothing.
    pub fn apply(self, spec: &mut SimSpec, v: f64) -> Result<(), NotApplicable> {
        fn mcs(spec: &mut SimSpec, p: SweepParam) -> Result<&mut McsWeights, NotApplicable> {
            spec.mcs_mut()
                .map(|m| &mut m.weights)
                .ok_or(NotApplicable(p))
        }
        match self {
            SweepParam::Delta => spec.steering = spec.steering.with_amplitude(v),
            SweepParam::Speed => spec.car.vehicle.speed = v,
            SweepParam::Mu => spec.car.mu = v,
            SweepParam::Mass => spec.car.vehicle.mass = v,
            SweepParam::YawInertia => spec.car.vehicle.yaw_inertia = v,
            SweepParam::AF => spec.car.vehicle.a_f = v,
            SweepParam::AR => spec.car.vehicle.a_r = v,
            SweepParam::Alpha => mcs(spec, self)?.alpha = v,
            SweepParam::BetaW => mcs(spec, self)?.beta_w = v,
        }
        Ok(())
    }
}

/// How the runs are generated.
#[derive(Debug, Clone, PartialEq)]
pub enum Design {
    /// Full factorial grid: each parameter on `n` equally spaced values in `[lo, hi]`.
    Grid(Vec<(SweepParam, f64, f64, usize)>),
    /// `samples` uniform draws of each parameter in `[lo, hi]`, seeded.
    MonteCarlo {
        /// Parameters and ranges.
        ranges: Vec<(SweepParam, f64, f64)>,
        /// Number of runs.
        samples: u64,
        /// Seed.
        seed: u64,
    },
}

impl Design {
    /// Parses `name=lo:hi:n,...` (grid) or, with `samples`, `name=lo:hi,...` (Monte Carlo).
    pub fn parse(spec: &str, samples: Option<u64>, seed: u64) -> Result<Design, DesignError> {
        let err = |problem: DesignProblem| DesignError {
            spec: spec.to_string(),
            problem,
        };
        let mut grid = Vec::new();
        let mut ranges = Vec::new();
        for item in spec.split(',').filter(|s| !s.trim().is_empty()) {
            let (name, range) = item
                .split_once('=')
                .ok_or_else(|| err(DesignProblem::NoEquals(item.to_string())))?;
            let p: SweepParam = name
                .trim()
                .parse()
                .map_err(|e| err(DesignProblem::Name(e)))?;
            if grid
                .iter()
                .any(|g: &(SweepParam, f64, f64, usize)| g.0 == p)
                || ranges.iter().any(|r: &(SweepParam, f64, f64)| r.0 == p)
            {
                return Err(err(DesignProblem::Duplicate(p.name().to_string())));
            }
            let parts: Vec<&str> = range.split(':').collect();
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(DesignProblem::Number(s.to_string())))
            };
            let width_ok = |lo: f64, hi: f64| {
                if (hi - lo).is_finite() {
                    Ok((lo, hi))
                } else {
                    Err(err(DesignProblem::Width(item.to_string())))
                }
            };
            let delta_ok = |lo: f64, hi: f64| {
                if p == SweepParam::Delta
                    && (lo.abs() >= std::f64::consts::FRAC_PI_2
                        || hi.abs() >= std::f64::consts::FRAC_PI_2)
                {
                    Err(err(DesignProblem::DeltaRange(item.to_string())))
                } else {
                    Ok(())
                }
            };
            match (samples.is_some(), parts.len()) {
                (false, 3) => {
                    let n: usize = parts[2]
                        .trim()
                        .parse()
                        .map_err(|_| err(DesignProblem::Count(parts[2].to_string())))?;
                    if n == 0 || n > 100_000 {
                        return Err(err(DesignProblem::CountRange(n)));
                    }
                    let (lo, hi) = width_ok(num(parts[0])?, num(parts[1])?)?;
                    delta_ok(lo, hi)?;
                    grid.push((p, lo, hi, n));
                }
                (true, 2) => {
                    let (lo, hi) = width_ok(num(parts[0])?, num(parts[1])?)?;
                    delta_ok(lo, hi)?;
                    ranges.push((p, lo, hi));
                }
                _ => return Err(err(DesignProblem::Fields(item.to_string()))),
            }
        }
        match samples {
            Some(0) => Err(err(DesignProblem::NoSamples)),
            Some(s) if s > 10_000_000 => Err(err(DesignProblem::TooManySamples(s))),
            Some(s) if !ranges.is_empty() => Ok(Design::MonteCarlo {
                ranges,
                samples: s,
                seed,
            }),
            None if !grid.is_empty() => {
                let total: f64 = grid.iter().map(|g| g.3 as f64).product();
                if total > 1e7 {
                    return Err(err(DesignProblem::TooManyRuns(total)));
                }
                Ok(Design::Grid(grid))
            }
            _ => Err(err(DesignProblem::Empty)),
        }
    }

    /// Number of runs.
    pub fn len(&self) -> u64 {
        match self {
            Design::Grid(g) => g.iter().map(|x| x.3 as u64).product(),
            Design::MonteCarlo { samples, .. } => *samples,
        }
    }

    /// Whether the design has no run.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The varied parameters, in column order.
    pub fn params(&self) -> Vec<SweepParam> {
        match self {
            Design::Grid(g) => g.iter().map(|x| x.0).collect(),
            Design::MonteCarlo { ranges, .. } => ranges.iter().map(|x| x.0).collect(),
        }
    }

    /// Parameter values of run `i`.
    pub fn values(&self, i: u64) -> Vec<f64> {
        match self {
            Design::Grid(g) => {
                let mut rem = i;
                let mut out = vec![0.0; g.len()];
                // last parameter varies fastest
                for (k, &(_, lo, hi, n)) in g.iter().enumerate().rev() {
                    let j = rem % n as u64;
                    rem /= n as u64;
                    out[k] = if n == 1 {
                        lo
                    } else {
                        lo + (hi - lo) * j as f64 / (n - 1) as f64
                    };
                }
                out
            }
            Design::MonteCarlo { ranges, seed, .. } => ranges
                .iter()
                .enumerate()
                .map(|(k, &(_, lo, hi))| lo + (hi - lo) * unit(*seed, i, k as u64))
                .collect(),
        }
    }
}

/// SplitMix64 of `(seed, run, dimension)` mapped to `[0, 1)`.
fn unit(seed: u64, run: u64, dim: u64) -> f64 {
    let mut z =
        seed ^ run.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ dim.wrapping_mul(0xD1B5_4A32_D192_ED03);
    for _ in 0..2 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut x = z;
        x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z = x ^ (x >> 31);
    }
    (z >> 11) as f64 / (1u64 << 53) as f64
}

skidpad_core::named_enum! {
    /// The outcome of one run of a sweep.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum RowStatus: "run status" {
        /// Reached the end time within the sideslip limit.
        Completed = "completed",
        /// Reached the end time, but `|β|` passed the sideslip limit.
        LostControl = "lost_control",
        /// The car spun.
        Spun = "spun",
        /// The integration failed.
        Failed = "failed",
        /// The run's parameters failed validation.
        Invalid = "invalid",
    }
}

/// The result row of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Run index.
    pub run: u64,
    /// Parameter values.
    pub values: Vec<f64>,
    /// The outcome.
    pub status: RowStatus,
    /// Time of the spin.
    pub spin_time: Option<f64>,
    /// First time `|β|` passed the sideslip limit.
    pub lost_control_at: Option<f64>,
    /// Final time.
    pub t_final: f64,
    /// Final β, r.
    pub beta: f64,
    /// Final r.
    pub r: f64,
    /// Peak |δ_f|.
    pub peak_delta_f: f64,
    /// Peak |δ_f'| (see [`skidpad_steer::CarRun::peak_delta_f_rate`]).
    pub peak_delta_f_rate: f64,
    /// Time an actuator limit acted.
    pub saturated_time: f64,
    /// RMS tracking errors (β, r) with MCS.
    pub rms: Option<skidpad_steer::Tracking>,
}

fn fmt(v: f64) -> String {
    if v.is_finite() {
        format!("{v:e}")
    } else {
        String::new()
    }
}

impl Row {
    /// The CSV line (no newline).
    pub fn csv(&self) -> String {
        let mut s = self.run.to_string();
        for v in &self.values {
            s.push(',');
            s.push_str(&fmt(*v));
        }
        s.push_str(&format!(
            ",{},{},{},{},{},{},{},{},{},{},{}",
            self.status,
            self.spin_time.map(fmt).unwrap_or_default(),
            self.lost_control_at.map(fmt).unwrap_or_default(),
            fmt(self.t_final),
            fmt(self.beta),
            fmt(self.r),
            fmt(self.peak_delta_f),
            fmt(self.peak_delta_f_rate),
            fmt(self.saturated_time),
            self.rms.map(|x| fmt(x.beta)).unwrap_or_default(),
            self.rms.map(|x| fmt(x.r)).unwrap_or_default()
        ));
        s
    }
}

/// The CSV header for a design.
pub fn header(design: &Design) -> String {
    let mut h = vec!["run".to_string()];
    h.extend(design.params().iter().map(|p| p.name().to_string()));
    h.extend(
        [
            "status",
            "spin_time",
            "lost_control_at",
            "t_final",
            "beta",
            "r",
            "peak_delta_f",
            "peak_delta_f_rate",
            "saturated_time",
            "rms_beta",
            "rms_r",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    h.join(",")
}

/// Checks that every parameter of `design` acts on `base` (an MCS weight needs MCS).
pub fn check_design(base: &SimSpec, design: &Design) -> Result<(), NotApplicable> {
    let mut spec = base.clone();
    design
        .params()
        .iter()
        .zip(design.values(0))
        .try_for_each(|(p, v)| p.apply(&mut spec, v))
}

/// Runs run `i` of the sweep (a row `invalid` when its parameters do not validate).
pub fn run_one(base: &SimSpec, design: &Design, i: u64) -> Row {
    let values = design.values(i);
    let mut spec = base.clone();
    let applied = design
        .params()
        .iter()
        .zip(&values)
        .try_for_each(|(p, v)| p.apply(&mut spec, *v));
    match applied.ok().map(|()| run_summary(&spec)) {
        Some(Ok(r)) => {
            let (status, spin_time) = match r.status {
                RunStatus::Completed => (RowStatus::Completed, None),
                RunStatus::LostControl { .. } => (RowStatus::LostControl, None),
                RunStatus::Spun { t } => (RowStatus::Spun, Some(t)),
                RunStatus::Failed { .. } => (RowStatus::Failed, None),
            };
            Row {
                run: i,
                values,
                status,
                spin_time,
                lost_control_at: r.lost_control_at,
                t_final: r.t_final,
                beta: r.final_beta(),
                r: r.final_r(),
                peak_delta_f: r.peak_delta_f,
                peak_delta_f_rate: r.peak_delta_f_rate,
                saturated_time: r.saturated_time,
                rms: r.rms_tracking,
            }
        }
        _ => Row {
            run: i,
            values,
            status: RowStatus::Invalid,
            spin_time: None,
            lost_control_at: None,
            t_final: f64::NAN,
            beta: f64::NAN,
            r: f64::NAN,
            peak_delta_f: f64::NAN,
            peak_delta_f_rate: f64::NAN,
            saturated_time: f64::NAN,
            rms: None,
        },
    }
}

/// Which runs this process does: `index % count == shard`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard (0-based).
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// All runs.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `i/n`.
    pub fn parse(s: &str) -> Result<Shard, ShardError> {
        let bad = || ShardError(s.to_string());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (u64, u64) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || i >= n {
            return Err(bad());
        }
        Ok(Shard { index: i, count: n })
    }
}

/// Checks a (possibly torn) sweep CSV against the sweep it claims to continue and returns the
/// run indices it already holds and the byte length of its complete lines (a torn last line is
/// cut off on resume).
///
/// Every complete row must be a row of this sweep: its header, LF line ends, the right number of
/// columns, the shard's runs in order from its first (the sweep writes rows in run order, so an
/// interrupted file holds a prefix), and parameter values equal to
/// those the design gives the run (so a file of another seed, design or shard, or with
/// duplicated, reordered or edited parameters, is refused; the outcome columns are not re-run).
pub fn completed_runs(
    path: &Path,
    design: &Design,
    shard: Shard,
) -> Result<(std::collections::BTreeSet<u64>, u64), SweepError> {
    let expected_header = header(design);
    let text = std::fs::read_to_string(path).map_err(|source| SweepError::ResumeRead {
        path: path.to_path_buf(),
        source,
    })?;
    let mut done = std::collections::BTreeSet::new();
    let mut len = 0u64;
    let cols = expected_header.split(',').count();
    let bad = |line: usize, problem: String| SweepError::ResumeRow {
        path: path.to_path_buf(),
        line,
        problem,
    };
    for (k, line) in text.split_inclusive('\n').enumerate() {
        if !line.ends_with('\n') {
            // A torn last line; a torn header must at least be the start of this header.
            if k == 0 && !expected_header.starts_with(line) {
                return Err(SweepError::ResumeHeader {
                    path: path.to_path_buf(),
                    header: line.chars().take(200).collect(),
                });
            }
            break;
        }
        if line.ends_with("\r\n") {
            return Err(bad(k + 1, "CRLF line end (the sweep writes LF)".into()));
        }
        let l = &line[..line.len() - 1];
        if k == 0 {
            if l != expected_header {
                return Err(SweepError::ResumeHeader {
                    path: path.to_path_buf(),
                    header: l.chars().take(200).collect(),
                });
            }
            len += line.len() as u64;
            continue;
        }
        let cells: Vec<&str> = l.split(',').collect();
        if cells.len() != cols {
            return Err(bad(
                k + 1,
                format!("{} columns, expected {cols}", cells.len()),
            ));
        }
        let i: u64 = cells[0]
            .parse()
            .map_err(|_| bad(k + 1, format!("run index `{}` is not a count", cells[0])))?;
        // Rows are written in run order, so a partial file holds the first runs of the shard.
        let expected = shard.index + done.len() as u64 * shard.count;
        if i != expected || i >= design.len() {
            return Err(bad(
                k + 1,
                format!("run {i} where this sweep and shard write run {expected}"),
            ));
        }
        let want: Vec<String> = design.values(i).iter().map(|v| fmt(*v)).collect();
        if cells[1..=want.len()] != want.iter().map(String::as_str).collect::<Vec<_>>()[..] {
            return Err(bad(
                k + 1,
                format!(
                    "the parameters of run {i} are not the design's ({})",
                    want.join(",")
                ),
            ));
        }
        done.insert(i);
        len += line.len() as u64;
    }
    Ok((done, len))
}

/// Runs in the first chunk of [`run_sweep`].
pub const FIRST_CHUNK: usize = 256;

/// The runs in [`run_sweep`]'s next chunk after one of `size` runs that took `took` seconds
/// (its runs, the writing of its rows and the progress report).
///
/// Between two chunks one thread writes while the others wait for the chunk's last run, so
/// fewer chunks waste less; but the progress report and what an interrupted sweep loses are a
/// chunk (a fixed 256 runs of a manoeuvre that takes a second are two minutes on two threads).
/// So the size doubles (up to 4096
/// runs, about 0.6 MB of rows) while a chunk takes under 0.25 s and halves (down to 64) while
/// one takes over 1 s; in between it stays. After a stretch of fast runs a chunk can hold 4096
/// runs: if the runs then get slower (a grid ordered into harder manoeuvres), that chunk takes
/// as much longer before the size adapts.
pub fn next_chunk_size(size: usize, took: f64) -> usize {
    if took < 0.25 && size < 4096 {
        (size * 2).min(4096)
    } else if took > 1.0 && size > 64 {
        (size / 2).max(64)
    } else {
        size
    }
}

/// Runs the sweep (this shard, skipping `done`), appending rows to `out` in run order, in chunks
/// run in parallel; `progress` is told how many runs finished. Returns the number of runs done.
pub fn run_sweep(
    base: &SimSpec,
    design: &Design,
    shard: Shard,
    done: &std::collections::BTreeSet<u64>,
    out: &mut dyn std::io::Write,
    progress: &(dyn Fn(u64) + Sync),
) -> std::io::Result<u64> {
    let todo: Vec<u64> = (0..design.len())
        .filter(|i| i % shard.count == shard.index && !done.contains(i))
        .collect();
    let mut count = 0;
    // Chunks whose size follows their time (`next_chunk_size`). The rows and their order do
    // not depend on it.
    let (mut size, mut at) = (FIRST_CHUNK, 0usize);
    while at < todo.len() {
        let chunk = &todo[at..(at + size).min(todo.len())];
        let started = std::time::Instant::now();
        // Each row is formatted by the thread that ran it: what is left between two chunks,
        // on one thread, is joining the lines and writing them.
        let lines: Vec<String> = chunk
            .par_iter()
            .map(|&i| {
                let mut line = run_one(base, design, i).csv();
                line.push('\n');
                line
            })
            .collect();
        out.write_all(lines.concat().as_bytes())?;
        out.flush()?;
        count += lines.len() as u64;
        at += chunk.len();
        progress(lines.len() as u64);
        size = next_chunk_size(size, started.elapsed().as_secs_f64());
    }
    Ok(count)
}

/// The settings record of a sweep file: `<file>.settings` beside it.
pub fn settings_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "sweep".into());
    path.with_file_name(format!("{name}.settings"))
}

/// Writes `header` + rows of a fresh sweep into `path` (truncating), or resumes it after
/// checking it (see [`completed_runs`]). The file is locked exclusively while the sweep runs: a
/// second sweep into it fails with [`SweepError::Locked`] and leaves it alone.
pub fn sweep_to_file(
    base: &SimSpec,
    design: &Design,
    shard: Shard,
    path: &Path,
    resume: bool,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<u64, SweepError> {
    let head = header(design);
    let write_err = |source| SweepError::Write {
        path: path.to_path_buf(),
        source,
    };
    // Open without truncating, lock, and only then decide what to keep.
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(|source| SweepError::Open {
            path: path.to_path_buf(),
            source,
        })?;
    match f.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            return Err(SweepError::Locked {
                path: path.to_path_buf(),
            })
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(write_err(e)),
    }
    // A regular file is cut to what is kept; a device or pipe (`/dev/null`) is written as is.
    let regular = f.metadata().map(|m| m.is_file()).unwrap_or(false);
    // Every setting of the sweep, recorded beside a regular file so that --resume continues
    // only the same sweep (the CSV header names the varied parameters, not the rest).
    let record = settings_path(path);
    let settings = format!(
        "skidpad {}\nbase: {base:?}\ndesign: {design:?}\nshard: {shard:?}\n",
        env!("CARGO_PKG_VERSION")
    );
    let (done, keep) = if resume {
        if regular {
            match std::fs::read_to_string(&record) {
                Ok(old) if old == settings => {}
                Ok(_) => {
                    return Err(SweepError::ResumeSettings {
                        path: path.to_path_buf(),
                        problem: format!("`{}` differs", record.display()),
                    })
                }
                Err(_) => {
                    return Err(SweepError::ResumeSettings {
                        path: path.to_path_buf(),
                        problem: format!("no settings record `{}`", record.display()),
                    })
                }
            }
        }
        completed_runs(path, design, shard)?
    } else {
        (Default::default(), 0)
    };
    if regular && !resume {
        let tmp = record.with_file_name(format!(
            ".tmp-{}-{}",
            std::process::id(),
            record
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("settings")
        ));
        std::fs::write(&tmp, &settings)
            .and_then(|()| std::fs::rename(&tmp, &record))
            .map_err(|source| SweepError::Write {
                path: record.clone(),
                source,
            })?;
    }
    if keep > 0 {
        // Cut a torn last line, then append after the complete ones.
        f.set_len(keep).map_err(write_err)?;
        std::io::Seek::seek(&mut f, std::io::SeekFrom::End(0)).map_err(write_err)?;
    } else {
        if regular {
            f.set_len(0).map_err(write_err)?;
            std::io::Seek::seek(&mut f, std::io::SeekFrom::Start(0)).map_err(write_err)?;
        }
        writeln!(f, "{head}").map_err(write_err)?;
    }
    run_sweep(base, design, shard, &done, &mut f, progress).map_err(write_err)
}

/// What a sweep file holds: counts by status, and the parameter values and status of its
/// first [`SUMMARY_POINTS`] rows (for a figure).
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Rows in the file.
    pub runs: u64,
    /// Rows per status, in the order of [`RowStatus::ALL`].
    pub counts: Vec<(RowStatus, u64)>,
    /// Parameter values and status of the first rows.
    pub points: Vec<(Vec<f64>, RowStatus)>,
}

/// The most rows a [`Summary`] keeps for drawing (the counts cover every row).
pub const SUMMARY_POINTS: usize = 100_000;

/// Reads the sweep file `path` of `design` (as [`sweep_to_file`] wrote it) into a [`Summary`].
pub fn summary(path: &Path, design: &Design) -> Result<Summary, SweepError> {
    let text = std::fs::read_to_string(path).map_err(|source| SweepError::ResumeRead {
        path: path.to_path_buf(),
        source,
    })?;
    let np = design.params().len();
    let mut counts: Vec<(RowStatus, u64)> = RowStatus::ALL.iter().map(|s| (*s, 0)).collect();
    let mut points = Vec::new();
    let mut runs = 0;
    for (k, line) in text.lines().enumerate().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let status = cells
            .get(1 + np)
            .and_then(|s| s.parse::<RowStatus>().ok())
            .ok_or_else(|| SweepError::ResumeRow {
                path: path.to_path_buf(),
                line: k + 1,
                problem: "no status column".into(),
            })?;
        runs += 1;
        if let Some(c) = counts.iter_mut().find(|(s, _)| *s == status) {
            c.1 += 1;
        }
        if points.len() < SUMMARY_POINTS {
            let values: Vec<f64> = cells[1..=np]
                .iter()
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect();
            points.push((values, status));
        }
    }
    Ok(Summary {
        runs,
        counts,
        points,
    })
}
