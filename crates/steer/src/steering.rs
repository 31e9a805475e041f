//! Steering programs `δ(t)` and their small text syntax.
//!
//! | spec | meaning |
//! |---|---|
//! | `step:A` / `step:A@T` | `δ = A` from `t = T` (default 0), 0 before |
//! | `ramp:A,D` / `ramp:A,D@T` | from 0 at `t = T` linearly to `A` at `T + D`, then held |
//! | `sine:A,F` / `sine:A,F@T` | `δ = A sin(2π F (t − T))` for `t ≥ T` (`F` in Hz) |
//! | `file:PATH` | piecewise-linear through the `(t, δ)` rows of a CSV file, held outside |
//!
//! Angles in rad, times in s.

use std::path::{Path, PathBuf};

/// What a steering spec names: a program, or a CSV file that holds one. Parsing does no I/O;
/// [`SteeringSpec::load`] reads the file.
#[derive(Debug, Clone, PartialEq)]
pub enum SteeringSpec {
    /// A program given in the spec itself.
    Program(Steering),
    /// `file:PATH`: the program is the table in this CSV file.
    File(PathBuf),
}

impl SteeringSpec {
    /// Parses a spec such as `step:0.03`, `step:0.03@0.5`, `sine:0.02,0.7`, `file:steer.csv`.
    pub fn parse(spec: &str) -> Result<SteeringSpec, SteeringError> {
        Self::parse_with_ratio(spec, None)
    }

    /// [`SteeringSpec::parse`] with the car's steering ratio, so that amplitudes may be given as
    /// handwheel angles in degrees (`step:30hw`: 30° of handwheel).
    pub fn parse_with_ratio(spec: &str, ratio: Option<f64>) -> Result<SteeringSpec, SteeringError> {
        match spec.split_once(':') {
            Some(("file", path)) => Ok(SteeringSpec::File(PathBuf::from(path))),
            _ => Steering::parse_with_ratio(spec, ratio).map(SteeringSpec::Program),
        }
    }

    /// The program, reading the file of a `file:` spec.
    pub fn load(self) -> Result<Steering, SteeringError> {
        match self {
            SteeringSpec::Program(s) => Ok(s),
            SteeringSpec::File(p) => Steering::from_csv_file(&p),
        }
    }
}

/// A steering program.
#[derive(Debug, Clone, PartialEq)]
pub enum Steering {
    /// Step of `amplitude` at `at`.
    Step {
        /// Amplitude \[rad\].
        amplitude: f64,
        /// Start time \[s\].
        at: f64,
    },
    /// Ramp to `amplitude` over `duration` from `at`.
    Ramp {
        /// Final value \[rad\].
        amplitude: f64,
        /// Ramp duration \[s\].
        duration: f64,
        /// Start time \[s\].
        at: f64,
    },
    /// Sine of `amplitude` and `frequency` from `at`.
    Sine {
        /// Amplitude \[rad\].
        amplitude: f64,
        /// Frequency \[Hz\].
        frequency: f64,
        /// Start time \[s\].
        at: f64,
    },
    /// Piecewise-linear table of `(t, δ)`, strictly increasing in `t`.
    Table(Vec<(f64, f64)>),
}

impl std::fmt::Display for Steering {
    /// For titles and messages: `step δ = 0.06 rad at t = 0 s`, ...
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use skidpad_core::validate::short;
        match self {
            Steering::Step { amplitude, at } => {
                write!(
                    f,
                    "step δ = {} rad at t = {} s",
                    short(*amplitude),
                    short(*at)
                )
            }
            Steering::Ramp {
                amplitude,
                duration,
                at,
            } => write!(
                f,
                "ramp to δ = {} rad over {} s from t = {} s",
                short(*amplitude),
                short(*duration),
                short(*at)
            ),
            Steering::Sine {
                amplitude,
                frequency,
                at,
            } => write!(
                f,
                "sine δ = {} rad at {} Hz from t = {} s",
                short(*amplitude),
                short(*frequency),
                short(*at)
            ),
            Steering::Table(rows) => write!(f, "steering table of {} rows", rows.len()),
        }
    }
}

/// The largest steering file read (16 MiB, some 500 000 rows): a bound on memory for any input.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// A malformed steering spec or file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SteeringError {
    /// The spec string is malformed.
    #[error("steering spec `{spec}`: {message}; expected one of step:A[@T], ramp:A,D[@T], sine:A,F[@T], file:PATH")]
    Spec {
        /// The spec given.
        spec: String,
        /// What is wrong.
        message: String,
    },
    /// The CSV file cannot be read.
    #[error("cannot read steering file `{path}`: {message}")]
    Io {
        /// File path.
        path: String,
        /// OS message.
        message: String,
    },
    /// The file is larger than [`MAX_FILE_BYTES`].
    #[error("steering file `{path}` is larger than {limit} bytes: not a steering table")]
    TooLarge {
        /// File path.
        path: String,
        /// The limit.
        limit: u64,
    },
    /// The CSV file is malformed.
    #[error("{path}:{line}: {message}")]
    File {
        /// File path.
        path: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

fn num(spec: &str, what: &str, s: &str) -> Result<f64, SteeringError> {
    let v: f64 = s.trim().parse().map_err(|_| SteeringError::Spec {
        spec: spec.into(),
        message: format!("{what} `{}` is not a number", s.trim()),
    })?;
    if !v.is_finite() {
        return Err(SteeringError::Spec {
            spec: spec.into(),
            message: format!("{what} must be finite"),
        });
    }
    Ok(v)
}

/// An angle of a spec: radians, degrees with a `deg` suffix (`2deg`), or degrees of handwheel
/// with an `hw` suffix (`30hw`, divided by the steering `ratio`, which must be known).
fn angle(spec: &str, what: &str, s: &str, ratio: Option<f64>) -> Result<f64, SteeringError> {
    let t = s.trim();
    if let Some(d) = t.strip_suffix("hw") {
        let Some(r) = ratio else {
            return Err(SteeringError::Spec {
                spec: spec.into(),
                message: format!(
                    "{what} `{t}`: a handwheel angle (`hw`) needs the car's steering ratio"
                ),
            });
        };
        return num(spec, what, d).map(|v| v.to_radians() / r);
    }
    match t.strip_suffix("deg") {
        Some(d) => num(spec, what, d).map(f64::to_radians),
        None => num(spec, what, t),
    }
}

impl Steering {
    /// Parses a program spec such as `step:0.03`, `step:2deg@0.5`, `sine:0.02,0.7` (angles in
    /// rad, or in degrees with a `deg` suffix; no I/O; a `file:` spec is an error here: see
    /// [`SteeringSpec`]).
    pub fn parse(spec: &str) -> Result<Steering, SteeringError> {
        Self::parse_with_ratio(spec, None)
    }

    /// [`Steering::parse`] with the car's steering ratio for handwheel angles (`30hw`).
    pub fn parse_with_ratio(spec: &str, ratio: Option<f64>) -> Result<Steering, SteeringError> {
        let err = |m: &str| SteeringError::Spec {
            spec: spec.into(),
            message: m.into(),
        };
        let (kind, rest) = spec.split_once(':').ok_or_else(|| err("missing `kind:`"))?;
        if kind == "file" {
            return Err(err("a file spec names a file: parse it with SteeringSpec::parse and read it with SteeringSpec::load"));
        }
        let (args, at) = match rest.split_once('@') {
            Some((a, t)) => (a, num(spec, "start time", t)?),
            None => (rest, 0.0),
        };
        if at < 0.0 {
            return Err(err("start time must be ≥ 0"));
        }
        let parts: Vec<&str> = args.split(',').collect();
        let need = |k: usize| {
            if parts.len() == k {
                Ok(())
            } else {
                Err(err(&format!(
                    "`{kind}` takes {k} comma-separated value(s), got {}",
                    parts.len()
                )))
            }
        };
        match kind {
            "step" => {
                need(1)?;
                Ok(Steering::Step {
                    amplitude: angle(spec, "amplitude", parts[0], ratio)?,
                    at,
                })
            }
            "ramp" => {
                need(2)?;
                let duration = num(spec, "duration", parts[1])?;
                if duration <= 0.0 {
                    return Err(err("ramp duration must be positive"));
                }
                Ok(Steering::Ramp {
                    amplitude: angle(spec, "amplitude", parts[0], ratio)?,
                    duration,
                    at,
                })
            }
            "sine" => {
                need(2)?;
                let frequency = num(spec, "frequency", parts[1])?;
                // Bounded so that 2π F t stays finite over any simulated time (a proptest found
                // F = 1.5e308 giving sin(∞) = NaN).
                if frequency <= 0.0 || frequency > 1e6 {
                    return Err(err("sine frequency must be positive and at most 1e6 Hz"));
                }
                Ok(Steering::Sine {
                    amplitude: angle(spec, "amplitude", parts[0], ratio)?,
                    frequency,
                    at,
                })
            }
            _ => Err(err(&format!("unknown kind `{kind}`"))),
        }
    }

    /// Reads a CSV of `t, δ` rows (an optional header line, `#` comments and blank lines are
    /// skipped); times must increase strictly.
    pub fn from_csv_str(text: &str, path: &str) -> Result<Steering, SteeringError> {
        let mut rows: Vec<(f64, f64)> = Vec::new();
        let ferr = |line: usize, message: String| SteeringError::File {
            path: path.into(),
            line,
            message: skidpad_core::validate::cut_lines(&message, 160),
        };
        for (i, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let cells: Vec<&str> = line.split(',').map(|c| c.trim()).collect();
            if cells.len() != 2 {
                return Err(ferr(
                    i + 1,
                    format!("expected two columns `t,delta`, got {}", cells.len()),
                ));
            }
            let parsed: Result<Vec<f64>, _> = cells.iter().map(|c| c.parse::<f64>()).collect();
            let Ok(v) = parsed else {
                if rows.is_empty()
                    && i == text
                        .lines()
                        .position(|l| !l.trim().is_empty() && !l.trim().starts_with('#'))
                        .unwrap_or(0)
                {
                    continue; // header
                }
                return Err(ferr(i + 1, format!("`{line}` is not two numbers")));
            };
            if !v[0].is_finite() || !v[1].is_finite() {
                return Err(ferr(i + 1, "non-finite value".into()));
            }
            if let Some(&(tp, _)) = rows.last() {
                if v[0] <= tp {
                    return Err(ferr(
                        i + 1,
                        format!("time {} does not increase (previous {tp})", v[0]),
                    ));
                }
            }
            rows.push((v[0], v[1]));
        }
        if rows.is_empty() {
            return Err(ferr(1, "no (t, delta) rows".into()));
        }
        Ok(Steering::Table(rows))
    }

    /// [`Steering::from_csv_str`] on a file.
    pub fn from_csv_file(path: &Path) -> Result<Steering, SteeringError> {
        let p = path.display().to_string();
        let io = |e: std::io::Error| SteeringError::Io {
            path: p.clone(),
            message: e.to_string(),
        };
        let mut text = String::new();
        let file = std::fs::File::open(path).map_err(io)?;
        std::io::Read::read_to_string(
            &mut std::io::Read::take(file, MAX_FILE_BYTES + 1),
            &mut text,
        )
        .map_err(io)?;
        if text.len() as u64 > MAX_FILE_BYTES {
            return Err(SteeringError::TooLarge {
                path: p,
                limit: MAX_FILE_BYTES,
            });
        }
        Steering::from_csv_str(&text, &p)
    }

    /// `δ(t)` (right-continuous at jumps).
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            Steering::Step { amplitude, at } => {
                if t >= at {
                    amplitude
                } else {
                    0.0
                }
            }
            Steering::Ramp {
                amplitude,
                duration,
                at,
            } => amplitude * ((t - at) / duration).clamp(0.0, 1.0),
            Steering::Sine {
                amplitude,
                frequency,
                at,
            } => {
                if t >= at {
                    amplitude * (2.0 * std::f64::consts::PI * frequency * (t - at)).sin()
                } else {
                    0.0
                }
            }
            Steering::Table(ref rows) => {
                let i = rows.partition_point(|r| r.0 <= t);
                if i == 0 {
                    rows[0].1
                } else if i == rows.len() {
                    rows[i - 1].1
                } else {
                    let (t0, d0) = rows[i - 1];
                    let (t1, d1) = rows[i];
                    d0 + (d1 - d0) * (t - t0) / (t1 - t0)
                }
            }
        }
    }

    /// The same program with its amplitude set to `a` (a table is scaled so that its largest
    /// `|δ|` becomes `|a|`, its sign following `a`).
    pub fn with_amplitude(&self, a: f64) -> Steering {
        match self.clone() {
            Steering::Step { at, .. } => Steering::Step { amplitude: a, at },
            Steering::Ramp { duration, at, .. } => Steering::Ramp {
                amplitude: a,
                duration,
                at,
            },
            Steering::Sine { frequency, at, .. } => Steering::Sine {
                amplitude: a,
                frequency,
                at,
            },
            Steering::Table(rows) => {
                let peak = rows.iter().fold(0.0_f64, |m, r| m.max(r.1.abs()));
                let k = if peak > 0.0 { a / peak } else { 0.0 };
                Steering::Table(rows.into_iter().map(|(t, d)| (t, d * k)).collect())
            }
        }
    }

    /// Times where `δ` or its slope jumps.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Steering::Step { at, .. } | Steering::Sine { at, .. } => vec![*at],
            Steering::Ramp { duration, at, .. } => vec![*at, at + duration],
            Steering::Table(rows) => rows.iter().map(|r| r.0).collect(),
        }
    }

    /// The largest `|δ|` the program reaches on `[0, t_end]` (sampled finely).
    pub fn peak(&self, t_end: f64) -> f64 {
        (0..=4000)
            .map(|i| self.value(t_end * i as f64 / 4000.0).abs())
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn handwheel_angles_need_the_steering_ratio() {
        let e = super::Steering::parse("step:30hw").unwrap_err().to_string();
        assert!(e.contains("steering ratio"), "{e}");
        let s = super::Steering::parse_with_ratio("step:30hw", Some(15.0)).unwrap();
        assert_eq!(
            s,
            super::Steering::Step {
                amplitude: 30f64.to_radians() / 15.0,
                at: 0.0
            }
        );
    }

    use super::*;

    #[test]
    fn parses_specs() {
        assert_eq!(
            Steering::parse("step:0.03").unwrap(),
            Steering::Step {
                amplitude: 0.03,
                at: 0.0
            }
        );
        assert_eq!(
            Steering::parse("step:0.03@0.5").unwrap(),
            Steering::Step {
                amplitude: 0.03,
                at: 0.5
            }
        );
        assert_eq!(
            Steering::parse("sine:0.02,0.7").unwrap(),
            Steering::Sine {
                amplitude: 0.02,
                frequency: 0.7,
                at: 0.0
            }
        );
        assert_eq!(
            Steering::parse("ramp:0.05,2@1").unwrap(),
            Steering::Ramp {
                amplitude: 0.05,
                duration: 2.0,
                at: 1.0
            }
        );
        let r = Steering::parse("ramp:0.05,2@1").unwrap();
        assert_eq!(r.value(2.0), 0.025);
        assert_eq!(r.value(5.0), 0.05);
    }

    #[test]
    fn malformed_specs_say_what_was_expected() {
        for bad in [
            "",
            "step",
            "step:",
            "step:abc",
            "step:0.1,2",
            "sine:0.1",
            "sine:0.1,-1",
            "sine:0.1,1e308",
            "ramp:0.1,0",
            "jump:0.1",
            "step:0.1@-1",
            "step:nan",
            "step:0.1@x",
        ] {
            let e = Steering::parse(bad).unwrap_err().to_string();
            assert!(e.contains("expected one of"), "{bad}: {e}");
        }
    }

    #[test]
    fn csv_tables() {
        let s = Steering::from_csv_str("t,delta\n0,0\n1,0.02\n# hold\n2,0.02\n", "s.csv").unwrap();
        assert_eq!(s.value(0.5), 0.01);
        assert_eq!(s.value(10.0), 0.02);
        assert_eq!(s.value(-1.0), 0.0);
        let e = Steering::from_csv_str("0,0\n1,0.02\n1,0.03\n", "s.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.csv:3") && e.contains("increase"), "{e}");
        let e = Steering::from_csv_str("0,0\n1;2\n", "s.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.csv:2"), "{e}");
        let e = Steering::from_csv_str("t,delta\n", "s.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("no (t, delta) rows"), "{e}");
        let e = Steering::from_csv_str("0,0\n1,x\n", "s.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.csv:2"), "{e}");
    }
}
