//! # skidpad-vehicle — the single-track car of Catino, Santini & di Bernardo (CDC 2003)
//!
//! [`Vehicle`] holds Table 1, [`Car`] adds the tyres of Table 2 and a friction scale, and
//! [`models`] implements the paper's four models of the same car as
//! [`skidpad_core::System`]s, generic over the scalar type so that the continuation engine
//! gets exact Jacobians by automatic differentiation. Cars load from TOML files
//! ([`Car::from_toml_file`]) with every field validated.

pub mod models;
pub mod params;

pub use models::{Canonical, FrontTyre, ModelKind, Param, SingleTrack, Slip, VehicleModel};
pub use params::{Car, Vehicle, VehicleError};
pub use skidpad_tyre::{AxleTyres, MagicFormula, Road};
