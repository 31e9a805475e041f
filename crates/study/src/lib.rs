//! # skidpad-study — many manoeuvres at once
//!
//! - [`sweep`]: grids or seeded Monte Carlo samples of manoeuvres, run in parallel (rayon),
//!   one typed [`sweep::Row`] per run, streamed to CSV in run order, resumable and shardable;
//! - [`mod@robustness`]: controllers with fixed weights on perturbed cars, against open loop;
//! - [`mod@standard`]: the standard tests (ISO 7401 at its level, sine with dwell) of one car;
//! - [`mod@compare`]: open loop, MCS, PI and LQR side by side on the paper's steps, the
//!   standard tests and (with [`mod@robustness`]) the perturbed cars;
//! - [`mod@spin_map`]: brute-force spin/no-spin over `(δ, V)` against the fold curve;
//! - [`mod@bench`]: the standard problems timed with warm-up and repeats.
//!
//! ```
//! use skidpad_study::sweep::{run_one, Design, RowStatus, SweepParam};
//! use skidpad_steer::{SimSpec, Steering};
//! use skidpad_vehicle::Road;
//!
//! let base = SimSpec::new(Road::Low, Steering::Step { amplitude: 0.0, at: 0.0 });
//! let design = Design::parse("delta=0.01:0.09:3", None, 0).unwrap();
//! let rows: Vec<_> = (0..design.len()).map(|i| run_one(&base, &design, i)).collect();
//! // The small step holds a steady turn; the large one spins the low-friction car.
//! assert_eq!(rows[0].status, RowStatus::Completed);
//! assert_eq!(rows[2].status, RowStatus::Spun);
//! ```

pub mod bench;
pub mod compare;
pub mod robustness;
pub mod spin_map;
pub mod standard;
pub mod sweep;

pub use robustness::{robustness, LoopSummary, Robustness};
pub use spin_map::{spin_map, SpinCounts, SpinMap, SpinMapError};
