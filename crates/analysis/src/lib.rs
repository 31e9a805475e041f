//! # skidpad-analysis — open-loop analyses of a car
//!
//! What a vehicle-dynamics engineer asks of a car's steady states, as library calls on the
//! models of `skidpad-vehicle`, computed by the continuation engine and the integrator:
//!
//! - [`diagram()`]: the equilibrium branch in `δ`, `V` or `μ`, started from straight-ahead
//!   driving at `δ = 0` (and carried to a fixed `δ` first when another parameter is free);
//! - [`fold_curves`]: the stability map — every limit point of the `δ` diagram continued in a
//!   second parameter;
//! - [`mod@portrait`]: phase portraits of any planar system, and [`portrait::car_portrait`] for the
//!   car's `(β, r)` plane.
//!
//! ```
//! use skidpad_analysis::{diagram, DiagramSpec};
//! use skidpad_cont::Label;
//! use skidpad_vehicle::{Car, ModelKind, Param, Road};
//!
//! let spec = DiagramSpec::new(Car::paper(Road::Low), ModelKind::Full, Param::Delta);
//! let branch = diagram(&spec).unwrap();
//! let folds: Vec<f64> = branch.special(Label::Lp).map(|lp| lp.param).collect();
//! assert_eq!(folds.len(), 2);
//! assert!((folds[1] - 0.015841341802151).abs() < 1e-12);
//! ```

pub mod cycles;
pub mod diagram;
pub mod portrait;

pub mod iso4138;
pub mod region;
pub use cycles::{
    driver_cycles, driver_hopf_curves, simulate_cycle, CycleSimError, CycleSimSpec, DriverCycles,
    DriverStudy, DriverStudyError, SimulatedCycle,
};
pub use diagram::{
    diagram, fold_curves, fold_curves_from, hopf_curves, map_window, step_defaults, switch,
    DiagramError, DiagramSpec, Start,
};
pub use iso4138::{iso4138, steer_gradient_at_folds, Iso4138, SteadyTurn};
pub use portrait::{
    car_portrait, car_portrait_cancellable, car_portrait_with_progress, car_trajectory,
    vector_field, Basin, EqType, Equilibrium, Portrait, PortraitSpec,
};
pub use region::{stability_region, Edge, RegionRow, StabilityRegion};
