//! `skidpad paper` and `skidpad tire`.

use crate::cli::{prepare_out_dir, CliError};
use std::path::Path;

/// `skidpad paper`: every figure of the paper and the report.
pub fn run_paper(out: &Path) -> Result<(), CliError> {
    prepare_out_dir(out)?;
    let paper = skidpad_paper::compute().map_err(CliError::runtime)?;
    let files = skidpad_paper::render(&paper, out).map_err(CliError::runtime)?;
    for f in files {
        crate::cli::out(&format!("{}\n", f.display()))?;
    }
    Ok(())
}
