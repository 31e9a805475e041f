//! What every subcommand shares: the error type with its exit code, the car arguments, the
//! manoeuvre arguments, and output helpers (JSON without non-finite numbers, output folders).

mod sim_args;

pub use sim_args::{ensure_c_e, spec_from, SimulateArgs};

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
            Some(p) => Car::from_toml_file(p)
                .map(|c| (c, p.display().to_string()))
                .map_err(CliError::usage),
            None => Ok((Car::paper(self.road), self.road.as_str().to_string())),
        }
    }
}

/// Parses `lo,hi`-style pairs of finite numbers for the option `--what`.
pub fn parse_pair(s: &str, what: &str, expected: &str) -> Result<(f64, f64), CliError> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if v.len() == 2 && v.iter().all(|x| x.is_finite()) => Ok((v[0], v[1])),
        _ => Err(usage!("--{what} `{s}`: expected {expected}")),
    }
}

/// Prints a JSON document, refusing one that holds a non-finite number: no output ever
/// carries NaN or infinity.
pub fn print_json(doc: &Value) -> Result<(), CliError> {
    skidpad_output::json::check_finite(doc).map_err(CliError::runtime)?;
    println!(
        "{}",
        serde_json::to_string_pretty(doc).map_err(CliError::runtime)?
    );
    Ok(())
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
    Ok(())
}
