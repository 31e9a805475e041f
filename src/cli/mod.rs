//! What every subcommand shares: the error type with its exit code, the car arguments, the
//! manoeuvre arguments, and output helpers (JSON without non-finite numbers, output folders).

mod sim_args;

pub use sim_args::{default_control, ensure_c_e, spec_from, SimulateArgs};

use anyhow::Context as _;
use clap::Args;
use serde_json::Value;
use skidpad_vehicle::{Car, Road};
use std::path::{Path, PathBuf};

/// An error with the exit code it maps to.
#[derive(Debug)]
pub struct CliError {
    /// 2 for usage/validation, 1 for runtime failures.
    pub code: u8,
    /// Message (with context).
    pub error: anyhow::Error,
}

impl CliError {
    /// A usage or validation error (exit code 2).
    pub fn usage(e: impl Into<anyhow::Error>) -> Self {
        Self {
            code: 2,
            error: e.into(),
        }
    }
    /// A runtime failure (exit code 1).
    pub fn runtime(e: impl Into<anyhow::Error>) -> Self {
        Self {
            code: 1,
            error: e.into(),
        }
    }
}

impl CliError {
    /// The one rule for diagrams and maps: a numerical failure at the start (Newton, the
    /// tangent) or an unreachable start is a runtime failure (1); anything else — an option, a
    /// window, a car — is bad input (2).
    pub fn from_diagram(e: skidpad_analysis::DiagramError) -> Self {
        if e.is_invalid_input() {
            CliError::usage(e)
        } else {
            CliError::runtime(e)
        }
    }

    /// The same error with `what` (an option) named in front of its message.
    pub fn context(mut self, what: &str) -> Self {
        self.error = self.error.context(what.to_string());
        self
    }

    /// Exit status of a command whose output pipe was closed (128 + SIGPIPE, as a shell reports
    /// a tool killed by the signal): the reader went away, so nothing is printed.
    pub const BROKEN_PIPE: u8 = 141;
}

/// Writes `text` to stdout. A closed pipe (`skidpad … | head -1`) ends the command quietly with
/// [`CliError::BROKEN_PIPE`]; any other write error (a full disk) is a runtime error.
pub fn out(text: &str) -> Result<(), CliError> {
    use std::io::Write as _;
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(CliError {
            code: CliError::BROKEN_PIPE,
            error: anyhow::anyhow!("broken pipe"),
        }),
        Err(e) => Err(CliError::runtime(anyhow::anyhow!(
            "cannot write to standard output: {e}"
        ))),
    }
}

/// Writes a line to stderr; a closed or full stderr is ignored (it must not stop the work).
pub fn note(text: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// A usage error with a formatted message.
#[macro_export]
macro_rules! usage {
    ($($t:tt)*) => {
        $crate::cli::CliError::usage(anyhow::anyhow!($($t)*))
    };
}

/// Which car: the paper's on a road, or one from a TOML file (shared by every subcommand).
#[derive(Debug, Args)]
pub struct CarArgs {
    /// Road of the built-in car: lfr (low friction) or hfr (high friction).
    #[arg(long, default_value = "lfr")]
    pub road: Road,
    /// Car file (TOML) instead of the built-in car; overrides --road.
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
}

impl CarArgs {
    /// Loads the car and a name for outputs.
    pub fn load(&self) -> Result<(Car, String), CliError> {
        match &self.vehicle {
            Some(p) => {
                let car = Car::from_toml_file(p).map_err(CliError::usage)?;
                warn_tyre_loads(&car);
                Ok((car, p.display().to_string()))
            }
            None => Ok((Car::paper(self.road), self.road.as_str().to_string())),
        }
    }

    /// The car as a narrow figure's title names it, `LFR car` or `car NAME.toml` (the file name
    /// without its folders).
    pub fn short_title(&self) -> String {
        match &self.vehicle {
            Some(p) => format!(
                "car {}",
                p.file_name()
                    .map(|f| f.to_string_lossy().to_string())
                    .unwrap_or_else(|| p.display().to_string())
            ),
            None => self.title(),
        }
    }

    /// The car as a figure title names it, `LFR car` or `car FILE` (no file is read).
    pub fn title(&self) -> String {
        match &self.vehicle {
            Some(p) => format!("car {}", p.display()),
            None => format!("{} car", self.road.as_str().to_uppercase()),
        }
    }
}

/// A warning when a `.tir` axle's static load per tyre lies outside the file's FZMIN..FZMAX:
/// the formula is then extrapolated.
pub fn warn_tyre_loads(car: &Car) {
    let (lf, lr) = car.vehicle.static_axle_loads();
    for (axle, t, load) in [("front", car.tyres.front, lf), ("rear", car.tyres.rear, lr)] {
        if let skidpad_vehicle::AxleTyre::Tir(t) = t {
            let fz = 0.5 * load;
            let (lo, hi) = t.model.fz_range;
            if fz < lo || fz > hi {
                note(&format!(
                    "warning: the {axle} tyres' static load {fz:.0} N lies outside their file's range {lo}..{hi} N (FZMIN, FZMAX): the Magic Formula is extrapolated"
                ));
            }
        }
    }
}

/// The operating point a command analyses the car at: its speed and friction, defaulting to
/// the car's (the car file's `speed`, friction scale 1).
#[derive(Debug, Args)]
pub struct OperatingPoint {
    /// Forward speed V [m/s] instead of the car's (`90kph` for km/h).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_speed)]
    pub speed: Option<f64>,
    /// Friction scale: multiplies the tyres' peak forces D (on top of the car file's `mu`).
    #[arg(long, allow_hyphen_values = true)]
    pub mu: Option<f64>,
}

impl OperatingPoint {
    /// Sets the speed and friction on `car`, each checked (finite, positive, plausible).
    pub fn apply(&self, car: &mut Car) -> Result<(), CliError> {
        // The library's checks and words, shared with the Python package and the explorer.
        skidpad_vehicle::Adjust {
            speed: self.speed,
            mu: self.mu,
            ..Default::default()
        }
        .apply(car)
        .map_err(|e| usage!("--{e}"))
    }
}

/// An angle: rad, or degrees with a `deg` suffix (`2deg`).
pub fn parse_angle(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (num, deg) = match t.strip_suffix("deg") {
        Some(n) => (n.trim(), true),
        None => (t, false),
    };
    num.parse::<f64>()
        .map(|v| if deg { v.to_radians() } else { v })
        .map_err(|_| {
            format!("`{s}`: expected an angle in rad, or in degrees with a `deg` suffix (2deg)")
        })
}

/// A speed: m/s, or km/h with a `kph` suffix (`90kph`).
pub fn parse_speed(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (num, factor) = match t.strip_suffix("kph") {
        Some(n) => (n.trim(), 1.0 / 3.6),
        None => (t, 1.0),
    };
    num.parse::<f64>().map(|v| v * factor).map_err(|_| {
        format!("`{s}`: expected a speed in m/s, or in km/h with a `kph` suffix (90kph)")
    })
}

/// Parses `lo,hi`-style pairs of finite numbers for the option `--what`.
pub fn parse_pair(s: &str, what: &str, expected: &str) -> Result<(f64, f64), CliError> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if v.len() == 2 && v.iter().all(|x| x.is_finite()) => Ok((v[0], v[1])),
        _ => Err(usage!("--{what} `{s}`: expected {expected}")),
    }
}

/// Prints a JSON document, refusing one with a `null` in an array (where serde_json writes a
/// NaN or infinity); `null` object fields are absent values.
pub fn print_json(doc: &Value) -> Result<(), CliError> {
    skidpad_output::json::check_finite(doc).map_err(CliError::runtime)?;
    let mut text = serde_json::to_string_pretty(doc).map_err(CliError::runtime)?;
    text.push('\n');
    out(&text)
}

/// Creates `dir` and checks that it is a writable folder, before any work starts.
pub fn prepare_out_dir(dir: &Path) -> Result<(), CliError> {
    if dir.exists() && !dir.is_dir() {
        return Err(usage!(
            "--out `{}` exists and is not a folder",
            dir.display()
        ));
    }
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--out `{}`: cannot create the folder", dir.display()))
        .map_err(CliError::usage)?;
    let probe = dir.join(format!(".skidpad-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .with_context(|| format!("--out `{}`: the folder is not writable", dir.display()))
        .map_err(CliError::usage)?;
    let _ = std::fs::remove_file(&probe);
    // The temporary files of a killed earlier run into this folder.
    skidpad_report::clean_stale_temps(dir);
    Ok(())
}
