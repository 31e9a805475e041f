//! Parameter sweeps: grids or seeded Monte Carlo samples of manoeuvres, run in parallel, one
//! CSV row per run, resumable and shardable.
//!
//! Run `i` of a sweep has parameters that depend only on `(seed, i)` — a Monte Carlo draw uses
//! a counter-based generator (SplitMix64 of `seed` and `i`; written here because its whole point
//! is that run `i` does not depend on which runs came before, so shards and resumed sweeps draw
//! exactly the same values) — and rows are written in run order. So the same seed gives the same
//! rows, shards `i/n` (runs with `index % n == i`) concatenated and sorted by `run` equal the
//! whole sweep, and a sweep resumed from a partial file equals one run straight through.

use crate::{run, RunStatus, SimSpec};
use rayon::prelude::*;
use std::io::Write as _;
use std::path::Path;

/// A parameter a sweep can vary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SweepParam {
    /// Steering amplitude [rad].
    Delta,
    /// Speed [m/s].
    Speed,
    /// Friction scale.
    Mu,
    /// Mass [kg].
    Mass,
    /// Yaw inertia [kg m²].
    YawInertia,
    /// CoG to front axle [m].
    AF,
    /// CoG to rear axle [m].
    AR,
    /// MCS α.
    Alpha,
    /// MCS β_w.
    BetaW,
}

impl SweepParam {
    /// All, in CSV column order.
    pub const ALL: [SweepParam; 9] = [
        SweepParam::Delta,
        SweepParam::Speed,
        SweepParam::Mu,
        SweepParam::Mass,
        SweepParam::YawInertia,
        SweepParam::AF,
        SweepParam::AR,
        SweepParam::Alpha,
        SweepParam::BetaW,
    ];

    /// Name used in specs and CSV headers.
    pub fn name(self) -> &'static str {
        match self {
            SweepParam::Delta => "delta",
            SweepParam::Speed => "speed",
            SweepParam::Mu => "mu",
            SweepParam::Mass => "mass",
            SweepParam::YawInertia => "yaw_inertia",
            SweepParam::AF => "a_f",
            SweepParam::AR => "a_r",
            SweepParam::Alpha => "alpha",
            SweepParam::BetaW => "beta_w",
        }
    }

    fn parse(s: &str) -> Result<Self, String> {
        SweepParam::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| format!("unknown sweep parameter `{s}`: expected one of delta, speed, mu, mass, yaw_inertia, a_f, a_r, alpha, beta_w"))
    }

    /// Sets this parameter in a spec.
    pub fn apply(self, spec: &mut SimSpec, v: f64) {
        match self {
            SweepParam::Delta => spec.steering = spec.steering.with_amplitude(v),
            SweepParam::Speed => spec.car.vehicle.speed = v,
            SweepParam::Mu => spec.car.mu = v,
            SweepParam::Mass => spec.car.vehicle.mass = v,
            SweepParam::YawInertia => spec.car.vehicle.yaw_inertia = v,
            SweepParam::AF => spec.car.vehicle.a_f = v,
            SweepParam::AR => spec.car.vehicle.a_r = v,
            SweepParam::Alpha => spec.weights.alpha = v,
            SweepParam::BetaW => spec.weights.beta_w = v,
        }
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
    pub fn parse(spec: &str, samples: Option<u64>, seed: u64) -> Result<Design, String> {
        let err = |m: String| {
            format!("sweep spec `{spec}`: {m}; expected name=lo:hi:n,... for a grid or name=lo:hi,... with --samples")
        };
        let mut grid = Vec::new();
        let mut ranges = Vec::new();
        for item in spec.split(',').filter(|s| !s.trim().is_empty()) {
            let (name, range) = item
                .split_once('=')
                .ok_or_else(|| err(format!("`{item}` has no `=`")))?;
            let p = SweepParam::parse(name.trim()).map_err(err)?;
            let parts: Vec<&str> = range.split(':').collect();
            let num = |s: &str| {
                s.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(format!("`{s}` is not a finite number")))
            };
            match (samples.is_some(), parts.len()) {
                (false, 3) => {
                    let n: usize = parts[2]
                        .trim()
                        .parse()
                        .map_err(|_| err(format!("`{}` is not a count", parts[2])))?;
                    if n == 0 || n > 100_000 {
                        return Err(err(format!("count {n} must be 1..=100000")));
                    }
                    grid.push((p, num(parts[0])?, num(parts[1])?, n));
                }
                (true, 2) => ranges.push((p, num(parts[0])?, num(parts[1])?)),
                _ => return Err(err(format!("`{item}` has the wrong number of `:` fields"))),
            }
        }
        match samples {
            Some(0) => Err(err("--samples must be at least 1".into())),
            Some(s) if s > 10_000_000 => Err(err(format!("--samples {s}: at most 10^7"))),
            Some(s) if !ranges.is_empty() => Ok(Design::MonteCarlo {
                ranges,
                samples: s,
                seed,
            }),
            None if !grid.is_empty() => {
                let total: f64 = grid.iter().map(|g| g.3 as f64).product();
                if total > 1e7 {
                    return Err(err(format!("the grid has {total} runs, at most 10^7")));
                }
                Ok(Design::Grid(grid))
            }
            _ => Err(err("no parameter given".into())),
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

/// The result row of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Run index.
    pub run: u64,
    /// Parameter values.
    pub values: Vec<f64>,
    /// `completed`, `spun`, `failed` or `invalid` (the parameters failed validation).
    pub status: String,
    /// Time of the spin.
    pub spin_time: Option<f64>,
    /// Final time.
    pub t_final: f64,
    /// Final β, r.
    pub beta: f64,
    /// Final r.
    pub r: f64,
    /// Peak |δ_f|.
    pub peak_delta_f: f64,
    /// RMS tracking errors (β, r) with MCS.
    pub rms: Option<(f64, f64)>,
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
            ",{},{},{},{},{},{},{},{}",
            self.status,
            self.spin_time.map(fmt).unwrap_or_default(),
            fmt(self.t_final),
            fmt(self.beta),
            fmt(self.r),
            fmt(self.peak_delta_f),
            self.rms.map(|x| fmt(x.0)).unwrap_or_default(),
            self.rms.map(|x| fmt(x.1)).unwrap_or_default()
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
            "t_final",
            "beta",
            "r",
            "peak_delta_f",
            "rms_beta",
            "rms_r",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    h.join(",")
}

/// Runs run `i` of the sweep.
pub fn run_one(base: &SimSpec, design: &Design, i: u64) -> Row {
    let values = design.values(i);
    let mut spec = base.clone();
    for (p, v) in design.params().iter().zip(&values) {
        p.apply(&mut spec, *v);
    }
    match run(&spec) {
        Ok(r) => {
            let (status, spin_time) = match r.status {
                RunStatus::Completed => ("completed", None),
                RunStatus::Spun { t } => ("spun", Some(t)),
                RunStatus::Failed { .. } => ("failed", None),
            };
            Row {
                run: i,
                values,
                status: status.into(),
                spin_time,
                t_final: r.t_final,
                beta: r.final_state[0].1,
                r: r.final_state[1].1,
                peak_delta_f: r.peak_delta_f,
                rms: r.rms_tracking,
            }
        }
        Err(_) => Row {
            run: i,
            values,
            status: "invalid".into(),
            spin_time: None,
            t_final: f64::NAN,
            beta: f64::NAN,
            r: f64::NAN,
            peak_delta_f: f64::NAN,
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
    pub fn parse(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard `{s}`: expected i/n with 0 <= i < n");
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

/// Reads the run indices already in a (possibly torn) sweep CSV, and the byte length of its
/// complete lines (a torn last line is cut off on resume).
pub fn completed_runs(
    path: &Path,
    expected_header: &str,
) -> Result<(std::collections::BTreeSet<u64>, u64), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("--resume: cannot read `{}`: {e}", path.display()))?;
    let mut done = std::collections::BTreeSet::new();
    let mut len = 0u64;
    let cols = expected_header.split(',').count();
    for (k, line) in text.split_inclusive('\n').enumerate() {
        if !line.ends_with('\n') {
            break; // torn last line
        }
        let l = line.trim_end();
        if k == 0 {
            if l != expected_header {
                return Err(format!(
                    "--resume: `{}` was written by a different sweep (header `{l}`)",
                    path.display()
                ));
            }
        } else {
            if l.split(',').count() != cols {
                break;
            }
            if let Ok(i) = l.split(',').next().unwrap_or("").parse::<u64>() {
                done.insert(i);
            }
        }
        len += line.len() as u64;
    }
    Ok((done, len))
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
    for chunk in todo.chunks(256) {
        let rows: Vec<Row> = chunk
            .par_iter()
            .map(|&i| run_one(base, design, i))
            .collect();
        let mut buf = String::new();
        for r in &rows {
            buf.push_str(&r.csv());
            buf.push('\n');
        }
        out.write_all(buf.as_bytes())?;
        out.flush()?;
        count += rows.len() as u64;
        progress(rows.len() as u64);
    }
    Ok(count)
}

/// Writes `header` + rows of a fresh sweep into `path` (truncating), or resumes it.
pub fn sweep_to_file(
    base: &SimSpec,
    design: &Design,
    shard: Shard,
    path: &Path,
    resume: bool,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<u64, String> {
    let head = header(design);
    let (done, keep) = if resume && path.exists() {
        completed_runs(path, &head)?
    } else {
        (Default::default(), 0)
    };
    let mut f = if keep > 0 {
        // Cut a torn last line, then append after the complete ones.
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| e.to_string())?;
        f.set_len(keep).map_err(|e| e.to_string())?;
        std::io::Seek::seek(&mut f, std::io::SeekFrom::End(0)).map_err(|e| e.to_string())?;
        f
    } else {
        let mut f = std::fs::File::create(path)
            .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
        writeln!(f, "{head}").map_err(|e| e.to_string())?;
        f
    };
    run_sweep(base, design, shard, &done, &mut f, progress).map_err(|e| e.to_string())
}
