//! # skidpad-vehicle — the single-track car of Catino, Santini & di Bernardo (CDC 2003)
//!
//! [`Vehicle`] holds Table 1, [`Car`] adds the tyres of Table 2 and a friction scale, and
//! [`models`] implements the paper's four models of the same car as
//! [`skidpad_core::System`]s, generic over the scalar type so that the continuation engine
//! gets exact Jacobians by automatic differentiation. Cars load from TOML files
//! ([`Car::from_toml_file`]) with every field validated.
//!
//! ```
//! use skidpad_core::System;
//! use skidpad_vehicle::{Car, ModelKind, Param, Road, VehicleModel};
//!
//! let model = VehicleModel::new(Car::paper(Road::Low), ModelKind::Full);
//! let mut f = [0.0; 2];
//! // Straight ahead at δ = 0 is an equilibrium of every model.
//! model.rhs(&[0.0, 0.0], &model.default_params(0.0), &mut f);
//! assert_eq!(f, [0.0, 0.0]);
//! assert_eq!(model.param_names()[Param::Speed.index()], "speed");
//! let e = Car::from_toml_str("[vehicle]\nmass = 1", "car.toml").unwrap_err();
//! assert!(e.to_string().starts_with("car.toml"));
//! ```

pub mod actuator;
pub mod adjust;
pub mod driver;
pub mod models;
pub mod params;

pub use actuator::{Actuator, ActuatorModel, Saturation};
pub use adjust::{Adjust, AdjustError};
pub use driver::{pade_coefficients, Driver, DriverCar, DriverParam};
pub use models::{Canonical, FrontTyre, ModelKind, Param, SingleTrack, Slip, VehicleModel};
pub use params::{read_tir, Car, Vehicle, VehicleError, DEFAULT_STEERING_RATIO, GRAVITY};
pub use skidpad_tyre::{
    AlphaStar, AxleTyre, AxleTyres, MagicFormula, MfLateral, MfVersion, MuScaling, Road, TirAxle,
};
