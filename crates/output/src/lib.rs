//! # skidpad-output — figures, tables and documents of skidpad's results
//!
//! Turns the typed results of the library crates into [`skidpad_report`] figures (SVG + PNG)
//! and CSV tables, with the axis labels, units and line conventions a reader of the field
//! expects (stable branches solid, unstable dashed, special points labelled as MATCONT labels
//! them), into the plain-text tables of the command line ([`text`]) and into JSON documents
//! ([`json`]). Used by the command line, the paper reproduction and any program of a user.
//!
//! ```
//! use skidpad_analysis::{diagram, DiagramSpec};
//! use skidpad_vehicle::{Car, ModelKind, Param, Road};
//!
//! let b = diagram(&DiagramSpec::new(Car::paper(Road::Low), ModelKind::Full, Param::Delta)).unwrap();
//! let fig = skidpad_output::diagram_figure("LFR", &[(&b, "LFR".to_string())], None);
//! assert_eq!(fig.panels.len(), 2); // β(δ) and r(δ)
//! let text = skidpad_output::branch_csv(&b, std::path::Path::new("b.csv")).unwrap();
//! assert!(text.starts_with("delta,beta,r,stable,"));
//! ```

mod branch;
mod cycles;
pub mod json;
mod map;
mod portrait;
mod run;
mod standard;
pub mod text;
mod tyre;

pub use branch::{axis_label, branch_csv, branch_series, diagram_figure, write_branch_csv};
pub use cycles::{
    cycles_csv, cycles_figure, hopf_curves_csv, hopf_map_figure, largest_multiplier, orbits_csv,
    write_cycles,
};
pub use map::{
    closed_loop_map_figure, fold_curve_series, map_figure, region_map_figure,
    write_closed_loop_scan, write_curves, write_region,
};
pub use portrait::{portrait_figure, write_separatrices};
pub use run::{run_figure, write_run};
pub use standard::{iso7401_figure, swd_figure, write_swd};
pub use tyre::{axle_figure, tir_figure, tir_points, write_tir_points};

/// A JSON object of named values (`{"beta": …, "r": …}`).
pub fn named(names: &[String], values: &[f64]) -> serde_json::Value {
    serde_json::Value::Object(
        names
            .iter()
            .zip(values)
            .map(|(n, v)| (n.clone(), serde_json::json!(v)))
            .collect(),
    )
}
