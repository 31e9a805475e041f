//! Vehicle parameters (Table 1), the car = vehicle + tyres, and loading both from TOML.

use crate::actuator::{Actuator, ActuatorModel};
use serde::{Deserialize, Serialize};
use skidpad_tyre::{
    AxleTyre, AxleTyres, MagicFormula, MfLateral, MuScaling, Road, TirAxle, TyreError,
};
use std::path::Path;

/// The largest car file read (64 KiB; the example files are under 1 KiB): a bound on the memory
/// any input can take.
pub const MAX_FILE_BYTES: u64 = 64 << 10;

/// Errors of vehicle construction and file loading.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VehicleError {
    /// A field is NaN or infinite.
    #[error("{location}field `{field}` = {value} must be a finite number")]
    NotFinite {
        /// Field name (e.g. `vehicle.mass`).
        field: String,
        /// Value given.
        value: f64,
        /// `file:line: ` prefix, empty when not from a file.
        location: String,
    },
    /// A field that must be positive is not.
    #[error("{location}field `{field}` = {value} must be positive")]
    NotPositive {
        /// Field name.
        field: String,
        /// Value given.
        value: f64,
        /// `file:line: ` prefix, empty when not from a file.
        location: String,
    },
    /// A field is outside what it accepts.
    #[error("{location}{invalid}")]
    Invalid {
        /// `file:line: ` prefix, empty when not from a file.
        location: String,
        /// The field, its value and what is accepted.
        invalid: skidpad_core::validate::InvalidValue,
    },
    /// The TOML text is malformed or has unknown or missing keys.
    #[error("{path}: {message}")]
    Parse {
        /// File path.
        path: String,
        /// Parser message (with line and column).
        message: String,
    },
    /// The file is larger than [`MAX_FILE_BYTES`].
    #[error("vehicle file `{path}` is larger than {limit} bytes: not a car file")]
    TooLarge {
        /// File path.
        path: String,
        /// The limit.
        limit: u64,
    },
    /// The file could not be read.
    #[error("cannot read vehicle file `{path}`: {message}")]
    Io {
        /// File path.
        path: String,
        /// OS message.
        message: String,
    },
    /// A tyre file (`.tir`) named by the car file cannot be read or used.
    #[error("{location}tyres.{axle}.file `{file}`: {message}")]
    TyreFile {
        /// `front` or `rear`.
        axle: String,
        /// The path as written (resolved against the car file's folder).
        file: String,
        /// What is wrong (with the `.tir` file's line where there is one).
        message: String,
        /// `car file:line: ` prefix.
        location: String,
    },
}

/// Rigid-body and kinematic parameters of the single-track car (Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Mass `m` \[kg\].
    pub mass: f64,
    /// Yaw moment of inertia `J` [kg m²].
    pub yaw_inertia: f64,
    /// Distance from the centre of gravity to the front axle `a_f` \[m\].
    pub a_f: f64,
    /// Distance from the centre of gravity to the rear axle `a_r` \[m\].
    pub a_r: f64,
    /// Constant forward speed `V` [m/s].
    pub speed: f64,
}

impl Vehicle {
    /// Table 1 of the paper: `m = 1500 kg`, `J = 3000 kg m²`, `a_f = 1.2 m`, `a_r = 1.3 m`,
    /// `V = 20 m/s`.
    pub const PAPER: Vehicle = Vehicle {
        mass: 1500.0,
        yaw_inertia: 3000.0,
        a_f: 1.2,
        a_r: 1.3,
        speed: 20.0,
    };

    /// Static axle loads `(m g a_r/l, m g a_f/l)` \[N\] with `g` = [`GRAVITY`]: the loads a
    /// load-dependent (`.tir`) axle is evaluated at.
    pub fn static_axle_loads(&self) -> (f64, f64) {
        let w = self.mass * GRAVITY / self.wheelbase();
        (w * self.a_r, w * self.a_f)
    }

    /// Wheelbase `l = a_f + a_r`.
    pub fn wheelbase(&self) -> f64 {
        self.a_f + self.a_r
    }

    /// The "ideal mass distribution" inertia `m a_f a_r` of the phase-canonical form.
    pub fn ideal_yaw_inertia(&self) -> f64 {
        self.mass * self.a_f * self.a_r
    }

    fn fields(&self) -> [(&'static str, f64); 5] {
        [
            ("mass", self.mass),
            ("yaw_inertia", self.yaw_inertia),
            ("a_f", self.a_f),
            ("a_r", self.a_r),
            ("speed", self.speed),
        ]
    }

    /// Every field finite and positive.
    pub fn validate(&self) -> Result<(), VehicleError> {
        for (name, v) in self.fields() {
            check_positive(&format!("vehicle.{name}"), v, String::new())?;
        }
        Ok(())
    }
}

fn check_positive(field: &str, v: f64, location: String) -> Result<(), VehicleError> {
    if !v.is_finite() {
        return Err(VehicleError::NotFinite {
            field: field.into(),
            value: v,
            location,
        });
    }
    if v <= 0.0 {
        return Err(VehicleError::NotPositive {
            field: field.into(),
            value: v,
            location,
        });
    }
    Ok(())
}

/// Standard gravity \[m/s²\] for the static axle loads.
pub const GRAVITY: f64 = 9.81;

/// A car: vehicle parameters, the tyres of both axles and the friction scale `μ`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Car {
    /// Vehicle parameters.
    pub vehicle: Vehicle,
    /// Magic Formula coefficients per axle.
    pub tyres: AxleTyres,
    /// Friction scale `μ`, multiplies `D` of both axles (1 = the coefficients as given).
    pub mu: f64,
    /// The front-wheel steering actuator a controller acts through.
    pub actuator: Actuator,
    /// Steering ratio, handwheel angle over road-wheel angle (`[steering] ratio`; default
    /// [`DEFAULT_STEERING_RATIO`]).
    pub steering_ratio: f64,
    /// The driver of the driver-in-the-loop model (`[driver]`; `None` when the file has none:
    /// [`crate::Driver::DEFAULT`] is used then).
    pub driver: Option<crate::Driver>,
}

/// The steering ratio of a car whose file gives none, and of the paper's car (the paper gives
/// none): 16, a typical passenger car's.
pub const DEFAULT_STEERING_RATIO: f64 = 16.0;

/// The TOML layout of a car file. Keys explain themselves; see `examples/vehicles/`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CarFile {
    #[allow(dead_code)]
    name: Option<String>,
    vehicle: Vehicle,
    tyres: TyresFile,
    actuator: Option<ActuatorFile>,
    steering: Option<SteeringFile>,
    driver: Option<DriverFile>,
}

/// `[driver]`: every key optional, defaults of [`crate::Driver::DEFAULT`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DriverFile {
    gain: Option<f64>,
    preview: Option<f64>,
    delay: Option<f64>,
    lag: Option<f64>,
    pade_order: Option<usize>,
}

/// `[steering]`: the steering ratio (handwheel over road-wheel angle).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SteeringFile {
    ratio: Option<f64>,
}

/// `[actuator]`: every key optional, defaults of [`Actuator::DEFAULT`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ActuatorFile {
    model: Option<ActuatorModel>,
    max_angle: Option<f64>,
    max_rate: Option<f64>,
    time_constant: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TyresFile {
    mu: Option<f64>,
    /// How `μ` acts on `.tir` axles (`force`, the default, or `peak`).
    mu_scaling: Option<MuScaling>,
    /// Remove the `.tir` tyres' offsets (PHY, PVY, PEY3): mirror-symmetric axles.
    symmetrise: Option<bool>,
    front: AxleFile,
    rear: AxleFile,
}

/// `[tyres.front]` / `[tyres.rear]`: the four coefficients of Eq. (2), or a `.tir` file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxleFile {
    #[serde(rename = "B")]
    b: Option<f64>,
    #[serde(rename = "C")]
    c: Option<f64>,
    #[serde(rename = "D")]
    d: Option<f64>,
    #[serde(rename = "E")]
    e: Option<f64>,
    /// A `.tir` file, relative to the car file's folder.
    file: Option<String>,
}

/// The largest `.tir` file read (real ones are 10–30 kB).
pub const MAX_TIR_BYTES: u64 = 1 << 20;

/// Reads the `.tir` file `file` (relative to the folder of the car file `car_path`).
pub fn read_tir(car_path: &str, file: &str) -> Result<MfLateral, String> {
    let base = Path::new(car_path).parent().unwrap_or(Path::new(""));
    let p = base.join(file);
    let f = std::fs::File::open(&p).map_err(|e| format!("cannot open `{}`: {e}", p.display()))?;
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut std::io::Read::take(f, MAX_TIR_BYTES + 1), &mut bytes)
        .map_err(|e| format!("cannot read `{}`: {e}", p.display()))?;
    if bytes.len() as u64 > MAX_TIR_BYTES {
        return Err(format!(
            "larger than {MAX_TIR_BYTES} bytes: not a tyre file"
        ));
    }
    // Real files are ASCII, some with Latin-1 comments: those bytes are kept as characters.
    let text: String = match String::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => e.into_bytes().iter().map(|&b| b as char).collect(),
    };
    MfLateral::from_tir_str(&text).map_err(|e| e.to_string())
}

impl Car {
    /// The paper's car (Table 1) on one of the roads of Table 2, `μ = 1`.
    pub const fn paper(road: Road) -> Car {
        Car {
            vehicle: Vehicle::PAPER,
            tyres: road.tyres(),
            mu: 1.0,
            actuator: Actuator::DEFAULT,
            steering_ratio: DEFAULT_STEERING_RATIO,
            driver: None,
        }
    }

    /// Validates every field; errors name the field (`vehicle.mass`, `tyres.front.B`, ...).
    pub fn validate(&self) -> Result<(), VehicleError> {
        self.vehicle.validate()?;
        check_positive("tyres.mu", self.mu, String::new())?;
        check_positive("steering.ratio", self.steering_ratio, String::new())?;
        for (name, v) in self.actuator.fields() {
            check_positive(&format!("actuator.{name}"), v, String::new())?;
        }
        self.tyres
            .validate()
            .map_err(|e| tyre_err(e, String::new()))
    }

    /// Front cornering stiffness `C_f* = B C μD` [N/rad].
    pub fn front_stiffness(&self) -> f64 {
        self.tyres
            .front
            .linear_slope(self.mu, self.vehicle.static_axle_loads().0)
    }

    /// Rear cornering stiffness `C_r* = B C μD` [N/rad].
    pub fn rear_stiffness(&self) -> f64 {
        self.tyres
            .rear
            .linear_slope(self.mu, self.vehicle.static_axle_loads().1)
    }

    /// The largest lateral force of each axle at `μ = 1` \[N\]: `D` of the paper's formula,
    /// or the `.tir` tyres' peak at the static axle load.
    pub fn peak_forces(&self) -> (f64, f64) {
        let (lf, lr) = self.vehicle.static_axle_loads();
        (
            self.tyres.front.peak_force(lf),
            self.tyres.rear.peak_force(lr),
        )
    }

    /// Parses a car from TOML text; `path` names the file in messages and is the folder a
    /// tyre file (`file = "…"`) is read from.
    pub fn from_toml_str(text: &str, path: &str) -> Result<Car, VehicleError> {
        let f: CarFile = toml::from_str(text).map_err(|e| VehicleError::Parse {
            path: path.into(),
            // The parser echoes the offending line: cut, so a huge line stays a short message.
            message: skidpad_core::validate::cut_lines(e.to_string().trim_end(), 160),
        })?;
        let loc = |table: &str, key: &str| match key_line(text, table, key) {
            Some(l) => format!("{path}:{l}: "),
            None => format!("{path}: "),
        };
        let scaling = f.tyres.mu_scaling.unwrap_or_default();
        let symmetrise = f.tyres.symmetrise.unwrap_or(false);
        let axle = |name: &str, a: &AxleFile| -> Result<AxleTyre, VehicleError> {
            let table = format!("tyres.{name}");
            match (&a.file, a.b, a.c, a.d, a.e) {
                (Some(file), None, None, None, None) => {
                    let model = read_tir(path, file).map_err(|message| VehicleError::TyreFile {
                        axle: name.into(),
                        file: file.clone(),
                        message,
                        location: loc(&table, "file"),
                    })?;
                    let model = if symmetrise { model.symmetrised() } else { model };
                    Ok(AxleTyre::Tir(TirAxle { model, scaling }))
                }
                (None, Some(b), Some(c), Some(d), Some(e)) => {
                    Ok(AxleTyre::Formula(MagicFormula::new(b, c, d, e)))
                }
                _ => Err(VehicleError::Parse {
                    path: path.into(),
                    message: format!(
                        "[{table}]: expected either `file = \"TYRE.tir\"` or all four of B, C, D, E (not both)"
                    ),
                }),
            }
        };
        let tyres = AxleTyres {
            front: axle("front", &f.tyres.front)?,
            rear: axle("rear", &f.tyres.rear)?,
        };
        let tir = matches!(tyres.front, AxleTyre::Tir(_)) || matches!(tyres.rear, AxleTyre::Tir(_));
        for (key, given) in [
            ("mu_scaling", f.tyres.mu_scaling.is_some()),
            ("symmetrise", f.tyres.symmetrise.is_some()),
        ] {
            if given && !tir {
                return Err(VehicleError::Parse {
                    path: path.into(),
                    message: format!(
                        "{}tyres.{key} acts on .tir tyres only, and neither axle has a `file`",
                        loc("tyres", key)
                    ),
                });
            }
        }
        let car = Car {
            vehicle: f.vehicle,
            tyres,
            mu: f.tyres.mu.unwrap_or(1.0),
            actuator: match &f.actuator {
                None => Actuator::DEFAULT,
                Some(a) => Actuator {
                    model: a.model.unwrap_or(Actuator::DEFAULT.model),
                    max_angle: a.max_angle.unwrap_or(Actuator::DEFAULT.max_angle),
                    max_rate: a.max_rate.unwrap_or(Actuator::DEFAULT.max_rate),
                    time_constant: a.time_constant.unwrap_or(Actuator::DEFAULT.time_constant),
                },
            },
            steering_ratio: f
                .steering
                .as_ref()
                .and_then(|s| s.ratio)
                .unwrap_or(DEFAULT_STEERING_RATIO),
            driver: f.driver.as_ref().map(|d| {
                let def = crate::Driver::DEFAULT;
                crate::Driver {
                    gain: d.gain.unwrap_or(def.gain),
                    preview: d.preview.unwrap_or(def.preview),
                    delay: d.delay.unwrap_or(def.delay),
                    lag: d.lag.unwrap_or(def.lag),
                    pade_order: d.pade_order.unwrap_or(def.pade_order),
                }
            }),
        };
        if let Some(d) = &car.driver {
            d.validate().map_err(|e| VehicleError::Invalid {
                location: loc("driver", e.field.trim_start_matches("driver.")),
                invalid: e,
            })?;
        }
        check_positive(
            "steering.ratio",
            car.steering_ratio,
            loc("steering", "ratio"),
        )?;
        // Validate with file and line in the message.
        for (name, v) in car.vehicle.fields() {
            check_positive(&format!("vehicle.{name}"), v, loc("vehicle", name))?;
        }
        check_positive("tyres.mu", car.mu, loc("tyres", "mu"))?;
        for (name, v) in car.actuator.fields() {
            check_positive(&format!("actuator.{name}"), v, loc("actuator", name))?;
        }
        for (axle, mf) in [("front", car.tyres.front), ("rear", car.tyres.rear)] {
            mf.validate(&format!("tyres.{axle}")).map_err(|e| {
                let key = match &e {
                    TyreError::NotFinite { field, .. } | TyreError::NotPositive { field, .. } => {
                        field.rsplit('.').next().unwrap_or("").to_string()
                    }
                };
                tyre_err(e, loc(&format!("tyres.{axle}"), &key))
            })?;
        }
        Ok(car)
    }

    /// Loads a car from a TOML file (at most [`MAX_FILE_BYTES`]).
    pub fn from_toml_file(path: &Path) -> Result<Car, VehicleError> {
        let p = path.display().to_string();
        let io = |e: std::io::Error| VehicleError::Io {
            path: p.clone(),
            message: e.to_string(),
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(
            &mut std::io::Read::take(file, MAX_FILE_BYTES + 1),
            &mut bytes,
        )
        .map_err(io)?;
        if bytes.len() as u64 > MAX_FILE_BYTES {
            return Err(VehicleError::TooLarge {
                path: p,
                limit: MAX_FILE_BYTES,
            });
        }
        let text = String::from_utf8(bytes).map_err(|e| VehicleError::Io {
            path: p.clone(),
            message: format!("not UTF-8 text ({e})"),
        })?;
        Car::from_toml_str(&text, &p)
    }

    /// The car as TOML text in the file layout (round-trips through [`Car::from_toml_str`]);
    /// `None` for a car with `.tir` tyres (a car file names its tyre files, which the car does
    /// not keep).
    pub fn to_toml_string(&self, name: &str) -> Option<String> {
        let v = &self.vehicle;
        let (front, rear) = (self.tyres.front.formula()?, self.tyres.rear.formula()?);
        let mf = |m: &MagicFormula| {
            format!(
                "B = {:?}\nC = {:?}\nD = {:?}\nE = {:?}\n",
                m.b, m.c, m.d, m.e
            )
        };
        Some(format!(
            "name = {name:?}\n\n[vehicle]\nmass = {:?}          # m [kg]\nyaw_inertia = {:?}   # J [kg m^2]\na_f = {:?}             # CoG to front axle [m]\na_r = {:?}             # CoG to rear axle [m]\nspeed = {:?}          # V [m/s]\n\n[tyres]\nmu = {:?}              # friction scale, multiplies D of both axles\n\n[tyres.front]          # Magic Formula F = D sin(C atan(B(1-E)a + E atan(B a)))\n{}\n[tyres.rear]\n{}\n[actuator]             # front-wheel steering actuator (used by controllers)\nmodel = {:?}       # limited or ideal (no limits)\nmax_angle = {:?}        # road-wheel angle limit [rad]\nmax_rate = {:?}         # rate limit [rad/s]\ntime_constant = {:?}   # servo lag [s]\n\n[steering]\nratio = {:?}            # handwheel over road-wheel angle\n",
            v.mass, v.yaw_inertia, v.a_f, v.a_r, v.speed, self.mu, mf(front), mf(rear),
            self.actuator.model.as_str(), self.actuator.max_angle, self.actuator.max_rate, self.actuator.time_constant,
            self.steering_ratio
        ))
    }
}

fn tyre_err(e: TyreError, location: String) -> VehicleError {
    match e {
        TyreError::NotFinite { field, value } => VehicleError::NotFinite {
            field: prefixed(field),
            value,
            location,
        },
        TyreError::NotPositive { field, value } => VehicleError::NotPositive {
            field: prefixed(field),
            value,
            location,
        },
    }
}

fn prefixed(field: String) -> String {
    if field.starts_with("tyres.") {
        field
    } else {
        format!("tyres.{field}")
    }
}

/// 1-based line of `key = ...` inside `[table]` of a TOML text, if found.
fn key_line(text: &str, table: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix('[') {
            current = rest.split(']').next().unwrap_or("").trim().to_string();
            continue;
        }
        if current == table {
            if let Some((k, _)) = t.split_once('=') {
                if k.trim() == key {
                    return Some(i + 1);
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_round_trip_and_errors() {
        let car = Car::paper(Road::Low);
        let text = car.to_toml_string("paper LFR").unwrap();
        assert_eq!(Car::from_toml_str(&text, "x.toml").unwrap(), car);

        let bad = text.replace("mass = 1500.0", "mass = -3.0");
        let e = Car::from_toml_str(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("vehicle.mass") && e.contains("x.toml:4"), "{e}");

        let bad = text.replace("B = 18.631", "B = nan");
        let e = Car::from_toml_str(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("tyres.rear.B") && e.contains("finite"), "{e}");

        let bad = text.replace("speed", "sped");
        let e = Car::from_toml_str(&bad, "x.toml").unwrap_err().to_string();
        assert!(e.contains("sped") || e.contains("speed"), "{e}");
        assert!(e.contains("line"), "{e}");

        let e = Car::from_toml_str("", "empty.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing field"), "{e}");
    }
}
