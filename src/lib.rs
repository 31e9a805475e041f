//! The skidpad library: one crate that re-exports every skidpad crate under a short name. Its
//! documentation is the README, whose Rust code is compiled and run as a test.
#![doc = include_str!("../README.md")]

pub use skidpad_analysis as analysis;
pub use skidpad_cont as cont;
pub use skidpad_core as base;
pub use skidpad_mcs as mcs;
pub use skidpad_output as output;
pub use skidpad_paper as paper;
pub use skidpad_report as report;
pub use skidpad_serve as serve;
pub use skidpad_sim as sim;
pub use skidpad_steer as steer;
pub use skidpad_study as study;
pub use skidpad_tyre as tyre;
pub use skidpad_vehicle as vehicle;
