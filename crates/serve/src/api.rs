//! The explorer's JSON API: one function per route, each a request type in, the library's
//! call, and the library's JSON document out (the same documents as `skidpad … --json`).
//! The HTTP layer ([`crate::server`]) only routes bodies here; everything a request may get
//! wrong is checked here, with a message naming the field.
//!
//! Every request is a JSON object; unknown fields are refused (an option either acts or is
//! rejected). Every route takes the car as `"car": {...}` ([`CarInput`]).

use crate::Cancel;
use serde::Deserialize;
use serde_json::{json, Value};
use skidpad_analysis::{
    car_portrait_cancellable, car_trajectory, diagram, fold_curves, map_window, vector_field,
    DiagramSpec, PortraitSpec,
};
use skidpad_core::validate::short;
use skidpad_output::json as docs;
use skidpad_steer::options::{self, ManoeuvreOptions};
use skidpad_steer::Controller;
use skidpad_vehicle::{
    ActuatorModel, Adjust, AxleTyre, Car, MfLateral, ModelKind, Param, Road, TirAxle, VehicleModel,
};
use std::time::Instant;

/// The largest basin grid a portrait request may ask for (cells per axis): 200² = 40 000
/// simulations, a few seconds on two cores. Larger is refused (the command line allows 400).
pub const MAX_GRID: usize = 200;
/// The longest manoeuvre, trajectory or portrait integration a request may ask for \[s\].
pub const MAX_T_END: f64 = 120.0;
/// The wall time a portrait may take \[s\] before it is stopped (a 200 × 200 basin of the paper
/// car takes about 2 s on two cores).
pub const PORTRAIT_BUDGET_S: f64 = 30.0;
/// The largest |δ| of a portrait or trajectory \[rad\] (as `simulate`: below π/2).
pub const MAX_DELTA: f64 = 1.5;

/// What went wrong with a request: an HTTP status and a message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ApiError {
    /// HTTP status: 400 malformed, 404 no such route, 405 wrong method, 408 too slow, 409
    /// superseded by a newer request, 411 chunked body, 413 body too large, 422 invalid value,
    /// 431 head too large, 500 numerical failure (or a caught bug), 503 too many connections.
    pub status: u16,
    /// `malformed`, `not_found`, `method`, `timeout`, `cancelled`, `too_large`,
    /// `invalid_input`, `numerical`, `internal`, `busy`.
    pub kind: &'static str,
    /// The message, naming the field.
    pub message: String,
}

impl ApiError {
    /// A value out of range or of the wrong kind (422).
    pub fn invalid(message: impl Into<String>) -> Self {
        Self {
            status: 422,
            kind: "invalid_input",
            message: message.into(),
        }
    }
    /// A body that is not the JSON expected (400).
    pub fn malformed(message: impl Into<String>) -> Self {
        Self {
            status: 400,
            kind: "malformed",
            message: message.into(),
        }
    }
    /// A computation that failed numerically (500, a reported outcome).
    pub fn numerical(message: impl Into<String>) -> Self {
        Self {
            status: 500,
            kind: "numerical",
            message: message.into(),
        }
    }
    /// The JSON body of the error response.
    pub fn body(&self) -> Value {
        json!({"error": self.message, "kind": self.kind, "status": self.status})
    }
}

/// The car of a request: a paper car or an uploaded car file, with slider changes on top.
/// (The changes repeat [`Adjust`]'s fields rather than flattening it: serde's `flatten` cannot
/// be combined with `deny_unknown_fields`, and an unknown field must be refused.)
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarInput {
    /// `lfr` or `hfr`: the paper's car on that road (the default, `lfr`).
    pub road: Option<String>,
    /// A car file's text (TOML), instead of `road`. Tyre files it names cannot be read by the
    /// server (there is no folder): upload a `.tir` with `tir` instead.
    pub toml: Option<String>,
    /// A `.tir` file's text: its tyre on both axles of the car (two tyres per axle at the
    /// static load), in place of the car's own tyres.
    pub tir: Option<String>,
    /// The name shown for an uploaded car (its file's name; at most 200 characters).
    pub name: Option<String>,
    /// Speed \[m/s\] (the changes below are checked by [`Adjust::apply`], with the command
    /// line's words).
    pub speed: Option<f64>,
    /// Friction scale (multiplies the car's own).
    pub mu: Option<f64>,
    /// Mass \[kg\].
    pub mass: Option<f64>,
    /// Yaw inertia [kg m²].
    pub yaw_inertia: Option<f64>,
    /// Centre of gravity to front axle \[m\] (wheelbase kept).
    pub a_f: Option<f64>,
    /// Tyre peak-force scale.
    pub tyre_peak: Option<f64>,
    /// Tyre cornering-stiffness scale.
    pub tyre_stiffness: Option<f64>,
}

impl CarInput {
    /// The car and its name, every field checked.
    pub fn build(&self) -> Result<(Car, String), ApiError> {
        let (mut car, mut name) = match (&self.road, &self.toml) {
            (Some(_), Some(_)) => {
                return Err(ApiError::invalid(
                    "car: give either road (a paper car) or toml (a car file), not both",
                ))
            }
            (_, Some(text)) => {
                let car = Car::from_toml_str(text, "uploaded car file").map_err(|e| {
                    let m = printable(&e.to_string());
                    if m.contains("cannot open") {
                        ApiError::invalid(format!("{m} (the server reads no files: upload the .tir itself, it goes on both axles)"))
                    } else {
                        ApiError::invalid(m)
                    }
                })?;
                (car, "uploaded car".to_string())
            }
            (road, None) => {
                let r = match road.as_deref().unwrap_or("lfr") {
                    "lfr" => Road::Low,
                    "hfr" => Road::High,
                    other => {
                        return Err(ApiError::invalid(format!(
                            "car.road {:?}: expected \"lfr\" or \"hfr\"",
                            clip(other)
                        )))
                    }
                };
                (Car::paper(r), r.as_str().to_string())
            }
        };
        if let Some(text) = &self.tir {
            let model = MfLateral::from_tir_str(text).map_err(|e| {
                ApiError::invalid(format!("car.tir: {}", printable(&e.to_string())))
            })?;
            let axle = AxleTyre::Tir(TirAxle {
                model,
                scaling: Default::default(),
            });
            car.tyres.front = axle;
            car.tyres.rear = axle;
            name.push_str(" on the uploaded .tir tyre");
        }
        if let Some(n) = &self.name {
            if n.chars().count() > 200 {
                return Err(ApiError::invalid(
                    "car.name: expected at most 200 characters",
                ));
            }
            name = printable(n);
        }
        Adjust {
            speed: self.speed,
            mu: self.mu,
            mass: self.mass,
            yaw_inertia: self.yaw_inertia,
            a_f: self.a_f,
            tyre_peak: self.tyre_peak,
            tyre_stiffness: self.tyre_stiffness,
        }
        .apply(&mut car)
        .map_err(|e| ApiError::invalid(format!("car.{e}")))?;
        car.validate()
            .map_err(|e| ApiError::invalid(format!("car: {e}")))?;
        Ok((car, name))
    }
}

/// An echoed input string cut at 60 characters.
fn clip(s: &str) -> String {
    if s.chars().count() > 60 {
        format!("{}…", s.chars().take(60).collect::<String>())
    } else {
        s.to_string()
    }
}

/// A message with control characters (from a binary file's text, say) shown as `�`, and cut
/// at 2000 characters.
fn printable(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| {
            if c.is_control() && c != '\n' {
                '\u{fffd}'
            } else {
                c
            }
        })
        .take(2000)
        .collect();
    if s.chars().count() > 2000 {
        out.push('…');
    }
    out
}

fn parse<'a, T: Deserialize<'a>>(body: &'a [u8]) -> Result<T, ApiError> {
    let first = body.iter().find(|b| !b.is_ascii_whitespace());
    if first.is_some_and(|&b| b != b'{') {
        return Err(ApiError::invalid(
            "request body: expected a JSON object {…}",
        ));
    }
    serde_json::from_slice(body).map_err(|e| {
        // A syntax error is malformed; a well-formed body with a wrong field is invalid input.
        if e.is_syntax() || e.is_eof() {
            ApiError::malformed(format!("request body: not valid JSON ({e})"))
        } else {
            ApiError::invalid(format!("request body: {e}"))
        }
    })
}

fn window(w: Option<[f64; 2]>, default: (f64, f64), what: &str) -> Result<(f64, f64), ApiError> {
    let (lo, hi) = w.map(|[a, b]| (a, b)).unwrap_or(default);
    if lo.is_finite() && hi.is_finite() && lo < hi {
        Ok((lo, hi))
    } else {
        Err(ApiError::invalid(format!(
            "{what} [{}, {}]: expected a finite window [lo, hi] with lo < hi",
            short(lo),
            short(hi)
        )))
    }
}

fn angle(d: f64) -> Result<f64, ApiError> {
    if d.is_finite() && d.abs() <= MAX_DELTA {
        Ok(d)
    } else {
        Err(ApiError::invalid(format!(
            "delta {}: expected a road-wheel angle within ±{MAX_DELTA} rad",
            short(d)
        )))
    }
}

fn finite(v: f64, what: &str) -> Result<f64, ApiError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ApiError::invalid(format!(
            "{what} {}: expected a finite number",
            short(v)
        )))
    }
}

fn checked(doc: Value) -> Result<Value, ApiError> {
    docs::check_finite(&doc).map_err(|e| ApiError::numerical(e.to_string()))?;
    Ok(doc)
}

fn with_time(mut doc: Value, t0: Instant) -> Value {
    if let Some(m) = doc.as_object_mut() {
        m.insert("elapsed_s".into(), json!(t0.elapsed().as_secs_f64()));
    }
    doc
}

/// `POST /api/car`: the car's values, for the sliders' starting points.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarRequest {
    /// The car.
    #[serde(default)]
    pub car: CarInput,
}

/// `POST /api/car`.
pub fn car(body: &[u8]) -> Result<Value, ApiError> {
    let req: CarRequest = parse(body)?;
    let (car, name) = req.car.build()?;
    let (lf, lr) = car.vehicle.static_axle_loads();
    let kind = |t: &AxleTyre| match t {
        AxleTyre::Formula(_) => "formula",
        AxleTyre::Tir(_) => "tir",
    };
    let (pf, pr) = car.peak_forces();
    checked(json!({
        "name": name,
        "speed": car.vehicle.speed,
        "mu": car.mu,
        "mass": car.vehicle.mass,
        "yaw_inertia": car.vehicle.yaw_inertia,
        "a_f": car.vehicle.a_f,
        "a_r": car.vehicle.a_r,
        "wheelbase": car.vehicle.wheelbase(),
        "steering_ratio": car.steering_ratio,
        "tyres": {"front": kind(&car.tyres.front), "rear": kind(&car.tyres.rear)},
        "axle_loads": [lf, lr],
        "peak_forces": [pf, pr],
        "cornering_stiffness": [car.front_stiffness(), car.rear_stiffness()],
        "actuator": {
            "model": car.actuator.model.to_string(),
            "max_angle": car.actuator.max_angle,
            "max_rate": car.actuator.max_rate,
            "time_constant": car.actuator.time_constant,
        },
    }))
}

/// `POST /api/diagram`: the equilibrium branch in `δ` (`skidpad continue --json`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagramRequest {
    /// The car.
    #[serde(default)]
    pub car: CarInput,
    /// The `δ` window \[rad\] (default `[-0.1, 0.1]`, as `skidpad continue`).
    pub window: Option<[f64; 2]>,
}

/// `POST /api/diagram`.
pub fn diagram_route(body: &[u8]) -> Result<Value, ApiError> {
    let t0 = Instant::now();
    let req: DiagramRequest = parse(body)?;
    let (car, name) = req.car.build()?;
    let w = window(req.window, Param::Delta.default_window(), "window")?;
    if !(w.0 < 0.0 && w.1 > 0.0) {
        return Err(ApiError::invalid(format!(
            "window [{}, {}]: expected a window around delta = 0 (the branch starts at straight-ahead driving)",
            w.0, w.1
        )));
    }
    let spec = DiagramSpec::new(car, ModelKind::Full, Param::Delta).with_window(w);
    spec.validate().map_err(diagram_error)?;
    let b = diagram(&spec).map_err(diagram_error)?;
    checked(with_time(docs::branch(&b, &name, ModelKind::Full), t0))
}

fn diagram_error(e: skidpad_analysis::DiagramError) -> ApiError {
    if e.is_invalid_input() {
        ApiError::invalid(e.to_string())
    } else {
        ApiError::numerical(e.to_string())
    }
}

/// `POST /api/map`: the fold curves in `(δ, V)` or `(δ, μ)` (`skidpad map --json`'s curves).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapRequest {
    /// The car.
    #[serde(default)]
    pub car: CarInput,
    /// `speed` or `mu`.
    pub second: String,
    /// The second parameter's window (default as `skidpad map`).
    pub window: Option<[f64; 2]>,
    /// The `δ` window (default: the actuator's angle limit, as `skidpad map`).
    pub delta_window: Option<[f64; 2]>,
}

/// `POST /api/map`.
pub fn map(body: &[u8]) -> Result<Value, ApiError> {
    let t0 = Instant::now();
    let req: MapRequest = parse(body)?;
    let (car, _) = req.car.build()?;
    let second = match req.second.as_str() {
        "speed" => Param::Speed,
        "mu" => Param::Mu,
        other => {
            return Err(ApiError::invalid(format!(
                "second {:?}: expected \"speed\" or \"mu\"",
                clip(other)
            )))
        }
    };
    let half = car.actuator.max_angle;
    let dw = window(req.delta_window, (-half, half), "delta_window")?;
    if !(dw.0 < 0.0 && dw.1 > 0.0) {
        return Err(ApiError::invalid(format!(
            "delta_window [{}, {}]: expected a window around delta = 0",
            dw.0, dw.1
        )));
    }
    let sw = window(req.window, map_window(&car, second), "window")?;
    let cap = if second == Param::Speed { 150.0 } else { 10.0 };
    if sw.0 <= 0.0 || sw.1 > cap {
        return Err(ApiError::invalid(format!(
            "window [{}, {}]: expected a window in (0, {cap}] of {}",
            sw.0,
            sw.1,
            second.as_str()
        )));
    }
    // From the car's own value first; a car with no fold in the δ window there (its folds
    // beyond the window at its speed, say) is searched from eight other values of the window.
    let own = match second {
        Param::Speed => car.vehicle.speed,
        _ => 1.0,
    };
    let mut curves = Vec::new();
    let mut start = own;
    let starts =
        std::iter::once(own).chain((1..=8).map(|k| sw.0 + (sw.1 - sw.0) * (k as f64 - 0.5) / 8.0));
    for s0 in starts {
        let c = if s0 == own {
            fold_curves(&car, ModelKind::Full, second, sw, dw)
        } else {
            skidpad_analysis::fold_curves_from(&car, ModelKind::Full, second, sw, dw, s0)
        };
        // A start value with no straight-ahead branch or no fold: try the next.
        match c {
            Ok(c) if !c.is_empty() => {
                curves = c;
                start = s0;
                break;
            }
            Ok(_) => {}
            Err(e) if e.is_invalid_input() => return Err(diagram_error(e)),
            Err(_) => {}
        }
    }
    checked(with_time(
        json!({
            "second": second.as_str(),
            "window": [sw.0, sw.1],
            "delta_window": [dw.0, dw.1],
            "started_at": start,
            "curves": curves.iter().map(docs::fold_curve).collect::<Vec<_>>(),
        }),
        t0,
    ))
}

/// How a request can be superseded: a newer request with the same `key` and a larger `seq`
/// cancels it (the client's next slider move).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CancelKey {
    /// The client's name for this stream of requests (`tab-42/portrait`), at most 100 bytes.
    pub key: String,
    /// The request's number in the stream (larger is newer).
    pub seq: u64,
}

/// `POST /api/portrait`: the phase portrait at `δ` (`skidpad portrait --json` with the
/// separatrices' points, the basin's cells and the vector field).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PortraitRequest {
    /// The car.
    #[serde(default)]
    pub car: CarInput,
    /// Road-wheel angle \[rad\].
    pub delta: f64,
    /// β window \[rad\] (default `[-0.3, 0.3]`).
    pub beta: Option<[f64; 2]>,
    /// r window \[rad/s\] (default `[-0.6, 0.6]`).
    pub r: Option<[f64; 2]>,
    /// Basin cells per axis, 1..=[`MAX_GRID`] (default 40).
    pub grid: Option<usize>,
    /// Integration time of basin cells and separatrices \[s\] (default 20).
    pub t_end: Option<f64>,
    /// Arrows per axis of the vector field, 0..=40 (default 16).
    pub arrows: Option<usize>,
    /// Lets a newer request cancel this one.
    pub cancel: Option<CancelKey>,
}

/// `POST /api/portrait`.
pub fn portrait(body: &[u8], cancel: &Cancel) -> Result<Value, ApiError> {
    let t0 = Instant::now();
    let req: PortraitRequest = parse(body)?;
    let (car, _) = req.car.build()?;
    let delta = angle(req.delta)?;
    let w = [
        window(req.beta, (-0.3, 0.3), "beta")?,
        window(req.r, (-0.6, 0.6), "r")?,
    ];
    // The car spins at |β| = π/2; yaw rates beyond 20 rad/s are no car's.
    for (name, (lo, hi), cap, what) in [
        ("beta", w[0], 1.6, "±1.6 rad (the car spins at |β| = π/2)"),
        ("r", w[1], 20.0, "±20 rad/s"),
    ] {
        if lo.abs().max(hi.abs()) > cap {
            return Err(ApiError::invalid(format!(
                "{name} [{}, {}]: expected a window within {what}",
                short(lo),
                short(hi)
            )));
        }
    }
    let grid = req.grid.unwrap_or(40);
    if grid == 0 || grid > MAX_GRID {
        return Err(ApiError::invalid(format!(
            "grid {grid}: expected 1..={MAX_GRID} cells per axis"
        )));
    }
    let arrows = req.arrows.unwrap_or(16);
    if arrows > 40 {
        return Err(ApiError::invalid(format!(
            "arrows {arrows}: expected 0..=40 per axis"
        )));
    }
    let t_end = req.t_end.unwrap_or(20.0);
    if !(0.1..=MAX_T_END).contains(&t_end) {
        return Err(ApiError::invalid(format!(
            "t_end {}: expected a time in [0.1, {MAX_T_END}] s",
            short(t_end)
        )));
    }
    let token = match &req.cancel {
        Some(c) => Some(cancel.register(&c.key, c.seq)?),
        None => None,
    };
    let spec = PortraitSpec {
        window: w,
        grid,
        t_end,
    };
    // A portrait past its time budget stops as a cancelled one does (one client cannot hold
    // the cores for minutes).
    let over_budget = || t0.elapsed().as_secs_f64() > PORTRAIT_BUDGET_S;
    let superseded = || token.as_ref().is_some_and(|t| cancel.superseded(t)) || over_budget();
    let pt = car_portrait_cancellable(&car, delta, &spec, &|_| {}, &superseded).ok_or_else(|| {
        if over_budget() {
            ApiError::invalid(format!(
                "portrait: more than {PORTRAIT_BUDGET_S} s of work; ask for a smaller grid, window or t_end"
            ))
        } else {
            cancelled()
        }
    })?;
    let model = VehicleModel::new(car, ModelKind::Full);
    let field = vector_field(&model, &model.default_params(delta), w, arrows);
    let mut doc = docs::portrait_data(&pt, delta);
    if let Some(m) = doc.as_object_mut() {
        m.insert("field".into(), json!(field));
    }
    checked(with_time(doc, t0))
}

/// `POST /api/cancel` `{key, seq}`: cancels the requests of stream `key` numbered below `seq`
/// (a client's next move, before it asks for new work).
pub fn cancel_route(body: &[u8], cancel: &Cancel) -> Result<Value, ApiError> {
    let req: CancelKey = parse(body)?;
    cancel.register(&req.key, req.seq)?;
    Ok(json!({"cancelled_below": req.seq, "key": req.key}))
}

fn cancelled() -> ApiError {
    ApiError {
        status: 409,
        kind: "cancelled",
        message: "cancelled: a newer request with the same cancel key arrived".into(),
    }
}

/// `POST /api/trajectory`: the open-loop car at fixed `δ` from a state of the plane.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryRequest {
    /// The car.
    #[serde(default)]
    pub car: CarInput,
    /// Road-wheel angle \[rad\].
    pub delta: f64,
    /// Initial `[β, r]` [rad, rad/s].
    pub state: [f64; 2],
    /// Duration \[s\] (default 10, at most [`MAX_T_END`]).
    pub t_end: Option<f64>,
}

/// `POST /api/trajectory`.
pub fn trajectory(body: &[u8]) -> Result<Value, ApiError> {
    let t0 = Instant::now();
    let req: TrajectoryRequest = parse(body)?;
    let (car, _) = req.car.build()?;
    let delta = angle(req.delta)?;
    let state = [
        finite(req.state[0], "state[0]")?,
        finite(req.state[1], "state[1]")?,
    ];
    if state[0].abs() > 1.6 || state[1].abs() > 20.0 {
        return Err(ApiError::invalid(format!(
            "state [{}, {}]: expected |β| ≤ 1.6 rad and |r| ≤ 20 rad/s",
            short(state[0]),
            short(state[1])
        )));
    }
    let t_end = req.t_end.unwrap_or(10.0);
    if !(t_end > 0.0 && t_end <= MAX_T_END) {
        return Err(ApiError::invalid(format!(
            "t_end {}: expected a positive time up to {MAX_T_END} s",
            short(t_end)
        )));
    }
    let tr = car_trajectory(&car, delta, state, t_end, 0.02)
        .map_err(|e| ApiError::invalid(e.to_string()))?;
    let (status, spin, failure) = match &tr.status {
        skidpad_sim::Status::Completed => ("completed", None, None),
        skidpad_sim::Status::Event { t, .. } => ("spun", Some(*t), None),
        skidpad_sim::Status::Failed { reason, .. } => ("failed", None, Some(reason.to_string())),
    };
    checked(with_time(
        json!({
            "delta": delta,
            "t": tr.t,
            "beta": tr.y.iter().map(|y| y[0]).collect::<Vec<_>>(),
            "r": tr.y.iter().map(|y| y[1]).collect::<Vec<_>>(),
            "status": status,
            "spin_time": spin,
            "failure": failure,
            "stats": tr.stats,
        }),
        t0,
    ))
}

/// `POST /api/simulate`: one manoeuvre (`skidpad simulate --json`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateRequest {
    /// The car.
    #[serde(default)]
    pub car: CarInput,
    /// The driver's steering: `step:A[@T]`, `ramp:A,D[@T]`, `sine:A,F[@T]` (as `skidpad
    /// simulate --steer`, angles of the road wheel in rad), or `dwell:A`: the sine-with-dwell
    /// program (0.7 Hz, 500 ms dwell) of road-wheel amplitude `A` \[rad\]. No `file:`.
    pub steer: String,
    /// `none`, `mcs`, `pi` or `lqr` (default none).
    pub controller: Option<String>,
    /// End time \[s\] (default 4, at most [`MAX_T_END`]).
    pub t_end: Option<f64>,
    /// Actuator: `ideal` or `limited` (default the car's).
    pub actuator: Option<String>,
    /// Actuator angle limit \[rad\].
    pub max_steer: Option<f64>,
    /// Actuator rate limit \[rad/s\].
    pub max_steer_rate: Option<f64>,
    /// Actuator lag \[s\].
    pub actuator_lag: Option<f64>,
}

/// `POST /api/simulate`.
pub fn simulate(body: &[u8]) -> Result<Value, ApiError> {
    let t0 = Instant::now();
    let req: SimulateRequest = parse(body)?;
    let (car, _) = req.car.build()?;
    let mut o = ManoeuvreOptions::default();
    if let Some(a) = req.steer.strip_prefix("dwell:") {
        let amp: f64 = a.trim().parse().map_err(|_| {
            ApiError::invalid(format!(
                "steer {:?}: expected dwell:A with A the road-wheel amplitude in rad",
                req.steer
            ))
        })?;
        if !(amp.is_finite() && amp > 0.0 && amp <= 0.6) {
            return Err(ApiError::invalid(format!(
                "steer {:?}: expected an amplitude in (0, 0.6] rad",
                req.steer
            )));
        }
        let (table, _) = skidpad_steer::swd::program(amp, 0.0);
        o.steer_table = Some(table);
    } else if req.steer.starts_with("file:") {
        return Err(ApiError::invalid(
            "steer \"file:…\": the server reads no files; give step:, ramp:, sine: or dwell:",
        ));
    } else {
        o.steer = Some(req.steer.clone());
    }
    let c = req.controller.as_deref().unwrap_or("none");
    o.controller = c
        .parse::<Controller>()
        .map_err(|e| ApiError::invalid(format!("controller {c:?}: {e}")))?;
    let t_end = req.t_end.unwrap_or(4.0);
    if !(t_end > 0.0 && t_end <= MAX_T_END) {
        return Err(ApiError::invalid(format!(
            "t_end {}: expected a positive time up to {MAX_T_END} s",
            short(t_end)
        )));
    }
    o.t_end = Some(t_end);
    o.actuator = req
        .actuator
        .as_deref()
        .map(|s| {
            s.parse::<ActuatorModel>()
                .map_err(|e| ApiError::invalid(format!("actuator {s:?}: {e}")))
        })
        .transpose()?;
    o.max_steer = req.max_steer;
    o.max_steer_rate = req.max_steer_rate;
    o.actuator_lag = req.actuator_lag;
    let (mut spec, warnings) =
        options::build(car, &o).map_err(|e| ApiError::invalid(e.render(|n| n.to_string())))?;
    let tuned = skidpad_steer::optimise::ensure_c_e(&mut spec, 100)
        .map_err(|e| ApiError::numerical(format!("tuning C_e: {e}")))?;
    let r = skidpad_steer::run(&spec).map_err(|e| {
        if e.is_invalid_input() {
            ApiError::invalid(e.to_string())
        } else {
            ApiError::numerical(e.to_string())
        }
    })?;
    let mut doc = docs::run(&spec, &r, tuned.as_ref());
    if let Some(m) = doc.as_object_mut() {
        m.insert(
            "warnings".into(),
            json!(warnings
                .iter()
                .map(|w| w.render(|n| n.to_string()))
                .collect::<Vec<_>>()),
        );
        m.insert(
            "car_geometry".into(),
            json!({"a_f": car.vehicle.a_f, "a_r": car.vehicle.a_r}),
        );
    }
    checked(with_time(doc, t0))
}

/// `GET /api`: the routes and their fields.
pub fn describe() -> Value {
    json!({
        "name": "skidpad explorer API",
        "version": env!("CARGO_PKG_VERSION"),
        "conventions": "POST a JSON object; unknown fields are refused. Errors: {error, kind, status} with 400 (malformed JSON), 404, 405, 409 (cancelled by a newer request with the same cancel key), 408 (head or body not received within 10 s), 413 (body over 1 MiB), 422 (invalid value, the message names the field), 500 (numerical failure). Every computed result carries elapsed_s, the server's compute time.",
        "car": "every route takes car: {road: lfr|hfr | toml: car-file text, tir: .tir text (on both axles), speed, mu (scale), mass, yaw_inertia, a_f (wheelbase kept), tyre_peak, tyre_stiffness}",
        "routes": [
            {"path": "/api/car", "fields": ["car"], "returns": "the car's values"},
            {"path": "/api/diagram", "fields": ["car", "window"], "returns": "the branch in delta, as `skidpad continue --json`"},
            {"path": "/api/map", "fields": ["car", "second (speed|mu)", "window", "delta_window"], "returns": "fold curves, as `skidpad map --json`"},
            {"path": "/api/portrait", "fields": ["car", "delta", "beta", "r", "grid (<= 200)", "t_end", "arrows", "cancel {key, seq}"], "returns": "equilibria, separatrices, basin cells, vector field"},
            {"path": "/api/trajectory", "fields": ["car", "delta", "state [beta, r]", "t_end"], "returns": "t, beta, r, status"},
            {"path": "/api/cancel", "fields": ["key", "seq"], "returns": "cancels the requests of that key numbered below seq"},
            {"path": "/api/simulate", "fields": ["car", "steer (step:|ramp:|sine:|dwell:)", "controller", "t_end", "actuator", "max_steer", "max_steer_rate", "actuator_lag"], "returns": "the run, as `skidpad simulate --json`"},
        ],
    })
}
