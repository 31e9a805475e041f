//! # skidpad-figures — figures and tables of skidpad's results
//!
//! Turns the typed results of the library crates into [`skidpad_report`] figures (SVG + PNG)
//! and CSV tables, with the axis labels, units and line conventions a reader of the field
//! expects: stable branches solid, unstable dashed, special points labelled as MATCONT labels
//! them. Used by the command line, the paper reproduction and any program of a user.
//!
//! ```
//! use skidpad_analysis::{diagram, DiagramSpec};
//! use skidpad_vehicle::{Car, ModelKind, Param, Road};
//!
//! let b = diagram(&DiagramSpec::new(Car::paper(Road::Low), ModelKind::Full, Param::Delta)).unwrap();
//! let fig = skidpad_figures::diagram_figure("LFR", &[(&b, "LFR".to_string())], None);
//! assert_eq!(fig.panels.len(), 2); // β(δ) and r(δ)
//! let text = skidpad_figures::branch_csv(&b, std::path::Path::new("b.csv")).unwrap();
//! assert!(text.starts_with("delta,beta,r,stable,"));
//! ```

mod branch;
mod map;
mod portrait;
mod run;

pub use branch::{axis_label, branch_csv, branch_series, diagram_figure, write_branch_csv};
pub use map::{map_figure, write_curves};
pub use portrait::{portrait_figure, write_separatrices};
pub use run::{run_figure, write_run};
