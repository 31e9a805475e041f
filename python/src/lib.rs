//! `skidpad._skidpad`: the Python extension module, thin over the library crates. Every function
//! turns Python arguments into one library call and its result into Python objects: JSON
//! documents from `skidpad_output::json` (the same as the command line prints, so the numbers
//! are equal) and, where a result is large and speed matters (the branch of a diagram), packed
//! `f64` bytes that the Python layer views as NumPy arrays without a copy. No computation lives
//! here that the Rust API lacks. Long calls release the GIL.

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyType};
use skidpad_analysis::{diagram, DiagramError, DiagramSpec, Start};
use skidpad_steer::options::{self, ManoeuvreOptions, OptionError, YawLimit};
use skidpad_steer::{run, Controller, SimSpec};
use skidpad_vehicle::{Car, ModelKind, Param, Road};
use std::str::FromStr;

/// Raises `skidpad.errors.<kind>` with `msg` (the exception classes live in Python so that
/// `InvalidInputError` can derive from both `SkidpadError` and `ValueError`).
fn raise(py: Python<'_>, kind: &str, msg: impl Into<String>) -> PyErr {
    let msg = msg.into();
    match py
        .import("skidpad.errors")
        .and_then(|m| m.getattr(kind))
        .and_then(|t| t.cast_into::<PyType>().map_err(PyErr::from))
    {
        Ok(t) => PyErr::from_type(t, msg),
        Err(_) => PyException::new_err(msg),
    }
}

fn invalid(py: Python<'_>, msg: impl Into<String>) -> PyErr {
    raise(py, "InvalidInputError", msg)
}

fn failure(py: Python<'_>, msg: impl Into<String>) -> PyErr {
    raise(py, "NumericalError", msg)
}

fn diagram_error(py: Python<'_>, e: DiagramError) -> PyErr {
    if e.is_invalid_input() {
        invalid(py, e.to_string())
    } else {
        failure(py, e.to_string())
    }
}

fn steer_error(py: Python<'_>, e: skidpad_steer::SteerError) -> PyErr {
    if e.is_invalid_input() {
        invalid(py, e.to_string())
    } else {
        failure(py, e.to_string())
    }
}

fn option_error(py: Python<'_>, e: OptionError) -> PyErr {
    invalid(py, e.render(|n| n.to_string()))
}

fn parse<T: FromStr>(py: Python<'_>, what: &str, s: &str) -> PyResult<T>
where
    T::Err: std::fmt::Display,
{
    s.parse::<T>()
        .map_err(|e| invalid(py, format!("{what} = {s:?}: {e}")))
}

fn json_text(py: Python<'_>, doc: &serde_json::Value) -> PyResult<String> {
    skidpad_output::json::check_finite(doc).map_err(|e| failure(py, e.to_string()))?;
    Ok(doc.to_string())
}

/// A car: the vehicle, its tyres, friction scale, actuator and steering ratio. Build it with
/// `Car.paper("lfr" | "hfr")`, `Car.from_toml(path)` or `Car(road="lfr", **fields)`, and
/// change it with `car.replace(speed=25.0, mu=0.8, ...)` (fields in SI units: mass [kg],
/// yaw_inertia [kg m²], a_f, a_r [m], speed [m/s], mu [-], steering_ratio [-], max_steer [rad],
/// max_steer_rate [rad/s], actuator_lag [s], actuator "ideal" | "limited", front and rear: the
/// paper's axle formula (B [1/rad], C, D [N], E) or the path of a `.tir` file, two tyres at the
/// static axle load, friction scaling on the force). Immutable.
#[pyclass(name = "Car", module = "skidpad._skidpad", frozen)]
#[derive(Clone)]
struct PyCar {
    car: Car,
    name: String,
}

fn road(py: Python<'_>, s: &str) -> PyResult<Road> {
    match s.to_ascii_lowercase().as_str() {
        "lfr" | "low" => Ok(Road::Low),
        "hfr" | "high" => Ok(Road::High),
        _ => Err(invalid(
            py,
            format!("road = {s:?}: expected \"lfr\" (low friction) or \"hfr\" (high friction)"),
        )),
    }
}

impl PyCar {
    fn with(&self, py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<PyCar> {
        let mut c = self.car;
        let mut name = self.name.clone();
        if let Some(kw) = kwargs {
            for (k, v) in kw.iter() {
                let key: String = k.extract()?;
                let num = |v: &Bound<'_, PyAny>| -> PyResult<f64> {
                    v.extract::<f64>()
                        .map_err(|_| invalid(py, format!("{key}: expected a number")))
                };
                match key.as_str() {
                    "mass" => c.vehicle.mass = num(&v)?,
                    "yaw_inertia" => c.vehicle.yaw_inertia = num(&v)?,
                    "a_f" => c.vehicle.a_f = num(&v)?,
                    "a_r" => c.vehicle.a_r = num(&v)?,
                    "speed" => c.vehicle.speed = num(&v)?,
                    "mu" => c.mu = num(&v)?,
                    "steering_ratio" => c.steering_ratio = num(&v)?,
                    "max_steer" => c.actuator.max_angle = num(&v)?,
                    "max_steer_rate" => c.actuator.max_rate = num(&v)?,
                    "actuator_lag" => c.actuator.time_constant = num(&v)?,
                    "actuator" => {
                        let s: String = v.extract().map_err(|_| {
                            invalid(py, "actuator: expected \"ideal\" or \"limited\"")
                        })?;
                        c.actuator.model = parse(py, "actuator", &s)?;
                    }
                    "front" | "rear" => {
                        // The paper's formula (B, C, D, E) or a .tir file (path, absolute or
                        // relative to the working folder), two tyres at the static load.
                        let tyre = if let Ok((b, cc, d, e)) = v.extract::<(f64, f64, f64, f64)>() {
                            skidpad_tyre::AxleTyre::Formula(skidpad_tyre::MagicFormula::new(
                                b, cc, d, e,
                            ))
                        } else if let Ok(path) = v.extract::<std::path::PathBuf>() {
                            let model = skidpad_vehicle::read_tir(
                                "./car.toml",
                                &path.display().to_string(),
                            )
                            .map_err(|m| invalid(py, format!("{key}: {m}")))?;
                            skidpad_tyre::AxleTyre::Tir(skidpad_tyre::TirAxle {
                                model,
                                scaling: Default::default(),
                            })
                        } else {
                            return Err(invalid(
                                py,
                                format!("{key}: expected the paper's formula (B, C, D, E) or the path of a .tir file"),
                            ));
                        };
                        if key == "front" {
                            c.tyres.front = tyre;
                        } else {
                            c.tyres.rear = tyre;
                        }
                    }
                    "name" => {
                        name = v
                            .extract()
                            .map_err(|_| invalid(py, "name: expected a string"))?
                    }
                    other => {
                        return Err(invalid(
                            py,
                            format!("{other}: not a car field (expected mass, yaw_inertia, a_f, a_r, speed, mu, steering_ratio, max_steer, max_steer_rate, actuator_lag, actuator, front, rear, name)"),
                        ))
                    }
                }
            }
        }
        c.validate().map_err(|e| invalid(py, e.to_string()))?;
        if !(c.vehicle.speed <= 150.0 && c.mu <= 10.0) {
            return Err(invalid(
                py,
                "speed and mu: expected a speed in (0, 150] m/s and a friction scale in (0, 10]",
            ));
        }
        Ok(PyCar { car: c, name })
    }
}

#[pymethods]
impl PyCar {
    #[new]
    #[pyo3(signature = (road="lfr", **kwargs))]
    fn new(py: Python<'_>, road: &str, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        PyCar::paper(py, road)?.with(py, kwargs)
    }

    /// The paper's car (Table 1) on the low-friction ("lfr") or high-friction ("hfr") road.
    #[staticmethod]
    fn paper(py: Python<'_>, road: &str) -> PyResult<Self> {
        let r = self::road(py, road)?;
        Ok(PyCar {
            car: Car::paper(r),
            name: r.as_str().to_string(),
        })
    }

    /// A car file (TOML; tyre files it names are read relative to it).
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Self> {
        let car = Car::from_toml_file(&path).map_err(|e| invalid(py, e.to_string()))?;
        Ok(PyCar {
            car,
            name: path.display().to_string(),
        })
    }

    /// The car from its JSON form (`to_json`).
    #[staticmethod]
    #[pyo3(signature = (text, name="car"))]
    fn from_json(py: Python<'_>, text: &str, name: &str) -> PyResult<Self> {
        let car: Car = serde_json::from_str(text).map_err(|e| invalid(py, e.to_string()))?;
        PyCar {
            car,
            name: name.to_string(),
        }
        .with(py, None)
    }

    /// The whole car as JSON (tyres included; what pickling uses).
    fn to_json(&self) -> String {
        serde_json::to_string(&self.car).expect("a car serialises")
    }

    /// The car as a car file (TOML), or None for a car on `.tir` tyres.
    fn to_toml(&self) -> Option<String> {
        self.car.to_toml_string(&self.name)
    }

    /// A copy with the given fields changed (see the class docs), validated.
    #[pyo3(signature = (**kwargs))]
    fn replace(&self, py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        self.with(py, kwargs)
    }

    /// The car's label ("lfr", "hfr" or its file).
    #[getter]
    fn name(&self) -> String {
        self.name.clone()
    }
    /// Mass [kg].
    #[getter]
    fn mass(&self) -> f64 {
        self.car.vehicle.mass
    }
    /// Yaw inertia [kg m²].
    #[getter]
    fn yaw_inertia(&self) -> f64 {
        self.car.vehicle.yaw_inertia
    }
    /// Distance from the centre of gravity to the front axle [m].
    #[getter]
    fn a_f(&self) -> f64 {
        self.car.vehicle.a_f
    }
    /// Distance from the centre of gravity to the rear axle [m].
    #[getter]
    fn a_r(&self) -> f64 {
        self.car.vehicle.a_r
    }
    /// Speed [m/s].
    #[getter]
    fn speed(&self) -> f64 {
        self.car.vehicle.speed
    }
    /// Friction scale [-].
    #[getter]
    fn mu(&self) -> f64 {
        self.car.mu
    }
    /// Steering ratio, handwheel over road-wheel angle [-].
    #[getter]
    fn steering_ratio(&self) -> f64 {
        self.car.steering_ratio
    }
    /// The actuator: model, max_angle [rad], max_rate [rad/s], time_constant [s].
    #[getter]
    fn actuator<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let a = self.car.actuator;
        d.set_item("model", a.model.as_str())?;
        d.set_item("max_angle", a.max_angle)?;
        d.set_item("max_rate", a.max_rate)?;
        d.set_item("time_constant", a.time_constant)?;
        Ok(d)
    }
    /// Cornering stiffnesses (C_f, C_r) of the axles at straight-ahead driving [N/rad].
    fn cornering_stiffness(&self) -> (f64, f64) {
        (self.car.front_stiffness(), self.car.rear_stiffness())
    }
    fn __repr__(&self) -> String {
        format!(
            "Car({:?}, mass={}, yaw_inertia={}, a_f={}, a_r={}, speed={}, mu={})",
            self.name,
            self.car.vehicle.mass,
            self.car.vehicle.yaw_inertia,
            self.car.vehicle.a_f,
            self.car.vehicle.a_r,
            self.car.vehicle.speed,
            self.car.mu
        )
    }
    /// Two cars are equal when they are the same car (the label does not count).
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyCar>()
            .map(|o| o.get().car == self.car)
            .unwrap_or(false)
    }
    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.to_json().hash(&mut h);
        h.finish()
    }
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        let f = py.get_type::<PyCar>().getattr("from_json")?;
        Ok((f, (self.to_json(), self.name.clone())))
    }
}

fn bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyBytes> {
    let mut b = Vec::with_capacity(v.len() * 8);
    for x in v {
        b.extend_from_slice(&x.to_ne_bytes());
    }
    PyBytes::new(py, &b)
}

/// The branch of equilibria in one parameter (the command line's `continue`): a dict with the
/// points as packed float64 bytes (`param`, `states`, `eig_re`, `eig_im`, `arclength`; `n`
/// points of `k` states), `stable` (bytes of 0/1), `labels`, and JSON texts of the special
/// points, stop reasons and statistics.
#[pyfunction]
#[pyo3(signature = (car, model="full", param="delta", window=None, delta=0.0, speed=None, mu=1.0, start=None, at=None, settle=None, max_points=None, ds=None, ds_max=None))]
#[allow(clippy::too_many_arguments)]
fn continuation<'py>(
    py: Python<'py>,
    car: &PyCar,
    model: &str,
    param: &str,
    window: Option<(f64, f64)>,
    delta: f64,
    speed: Option<f64>,
    mu: f64,
    start: Option<(f64, f64)>,
    at: Option<f64>,
    settle: Option<f64>,
    max_points: Option<usize>,
    ds: Option<f64>,
    ds_max: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let model: ModelKind = parse(py, "model", model)?;
    let param: Param = parse(py, "param", param)?;
    // The fixed value of the free parameter is its start: refused rather than ignored.
    let unused = match param {
        Param::Delta => (delta != 0.0).then_some("delta"),
        Param::Speed => speed.is_some().then_some("speed"),
        Param::Mu => (mu != 1.0).then_some("mu"),
    };
    if let Some(name) = unused {
        return Err(invalid(
            py,
            format!("{name}: it fixes {name} when another parameter is free; with param = {name:?} use window"),
        ));
    }
    let window = window.unwrap_or(param.default_window());
    let mut spec = DiagramSpec::new(car.car, model, param).with_window(window);
    spec.delta = delta;
    spec.speed = speed.unwrap_or(car.car.vehicle.speed);
    spec.mu = mu;
    if let Some(m) = max_points {
        spec.options.max_points = m;
    }
    if let Some(v) = ds {
        spec.options.ds = v;
    }
    if let Some(v) = ds_max {
        spec.options.ds_max = v;
    }
    // As the command line: `at` defaults to where straight-ahead driving starts the branch.
    let at_default = match param {
        Param::Delta => 0.0,
        Param::Speed => spec.speed,
        Param::Mu => 1.0,
    };
    spec.start = match (start, settle) {
        (None, None) if at.is_none() => Start::StraightAhead,
        (None, _) => {
            return Err(invalid(
                py,
                "at/settle: they start the branch from `start` = (beta, r); give start",
            ))
        }
        (Some((b, r)), None) => Start::State {
            state: vec![b, r],
            at: at.unwrap_or(at_default),
        },
        (Some((b, r)), Some(t)) => Start::Settle {
            state: vec![b, r],
            at: at.unwrap_or(at_default),
            time: t,
        },
    };
    spec.validate().map_err(|e| diagram_error(py, e))?;
    let b = py
        .detach(|| diagram(&spec))
        .map_err(|e| diagram_error(py, e))?;
    let n = b.points.len();
    let k = b.state_names.len();
    let mut param_v = Vec::with_capacity(n);
    let mut states = Vec::with_capacity(n * k);
    let mut re = Vec::with_capacity(n * k);
    let mut im = Vec::with_capacity(n * k);
    let mut arc = Vec::with_capacity(n);
    let mut stable = Vec::with_capacity(n);
    let mut labels = Vec::with_capacity(n);
    for p in &b.points {
        param_v.push(p.param);
        states.extend_from_slice(&p.state);
        for e in &p.eigenvalues {
            re.push(e.re);
            im.push(e.im);
        }
        arc.push(p.arclength);
        stable.push(u8::from(p.stable));
        labels.push(p.label.map(|l| l.as_str()));
    }
    let d = PyDict::new(py);
    d.set_item("param_name", &b.param_name)?;
    d.set_item("state_names", &b.state_names)?;
    d.set_item("n", n)?;
    d.set_item("k", k)?;
    d.set_item("param", bytes(py, &param_v))?;
    d.set_item("states", bytes(py, &states))?;
    d.set_item("eig_re", bytes(py, &re))?;
    d.set_item("eig_im", bytes(py, &im))?;
    d.set_item("arclength", bytes(py, &arc))?;
    d.set_item("stable", PyBytes::new(py, &stable))?;
    d.set_item("labels", labels)?;
    let sps = serde_json::Value::Array(skidpad_output::json::special_points(&b));
    d.set_item("special_points", json_text(py, &sps)?)?;
    d.set_item("stop_reason", b.stop_summary())?;
    d.set_item(
        "stop_reasons",
        serde_json::json!({"forward": b.stop_forward, "backward": b.stop_backward}).to_string(),
    )?;
    d.set_item(
        "stats",
        serde_json::to_string(&b.stats).expect("stats serialise"),
    )?;
    Ok(d)
}

/// The document of `skidpad continue --json` for the same branch (for comparisons).
#[pyfunction]
#[pyo3(signature = (car, model="full", param="delta", window=None))]
fn continuation_json(
    py: Python<'_>,
    car: &PyCar,
    model: &str,
    param: &str,
    window: Option<(f64, f64)>,
) -> PyResult<String> {
    let model: ModelKind = parse(py, "model", model)?;
    let param: Param = parse(py, "param", param)?;
    let spec = DiagramSpec::new(car.car, model, param)
        .with_window(window.unwrap_or(param.default_window()));
    spec.validate().map_err(|e| diagram_error(py, e))?;
    let b = py
        .detach(|| diagram(&spec))
        .map_err(|e| diagram_error(py, e))?;
    json_text(py, &skidpad_output::json::branch(&b, &car.name, model))
}

/// Fold curves (stability boundaries) in (delta, second) from every LP of the car's diagram at
/// its own speed and friction, as the JSON of `skidpad map --json`'s `curves`.
#[pyfunction]
#[pyo3(signature = (car, second="speed", window=None, delta_window=None, model="full"))]
fn fold_curves(
    py: Python<'_>,
    car: &PyCar,
    second: &str,
    window: Option<(f64, f64)>,
    delta_window: Option<(f64, f64)>,
    model: &str,
) -> PyResult<String> {
    // As `skidpad map`: delta within the actuator's angle limit by default.
    let m = car.car.actuator.max_angle;
    let delta_window = delta_window.unwrap_or((-m, m));
    let second: Param = parse(py, "second", second)?;
    if second == Param::Delta {
        return Err(invalid(py, "second = \"delta\": expected speed or mu"));
    }
    let model: ModelKind = parse(py, "model", model)?;
    let window = window.unwrap_or(second.default_window());
    let cap = if second == Param::Speed { 150.0 } else { 10.0 };
    if !(window.0.is_finite() && window.1.is_finite() && window.0 < window.1)
        || window.0 <= 0.0
        || window.1 > cap
    {
        return Err(invalid(
            py,
            format!(
                "window = {window:?}: expected (lo, hi) with 0 < lo < hi ≤ {cap} ({})",
                if second == Param::Speed {
                    "m/s"
                } else {
                    "friction scale"
                }
            ),
        ));
    }
    if !(delta_window.0.is_finite()
        && delta_window.1.is_finite()
        && delta_window.0 < delta_window.1)
    {
        return Err(invalid(py, "delta_window: expected (lo, hi) with lo < hi"));
    }
    let c = car.car;
    let curves = py
        .detach(|| skidpad_analysis::fold_curves(&c, model, second, window, delta_window))
        .map_err(|e| diagram_error(py, e))?;
    let doc = serde_json::Value::Array(
        curves
            .iter()
            .map(skidpad_output::json::fold_curve)
            .collect(),
    );
    json_text(py, &doc)
}

/// The limit cycles of the car with a path-following driver (the command line's `cycles`):
/// equilibria in `param` over `window`, the cycles born at their Hopf points; the JSON of
/// `cycles --json`. Driver values default to the car file's `[driver]`, else the default driver.
#[pyfunction]
#[pyo3(signature = (car, param="speed", window=None, gain=None, preview=None, delay=None, lag=None, pade=None, radius=None, ntst=30, ncol=4, max_points=400))]
#[allow(clippy::too_many_arguments)]
fn cycles(
    py: Python<'_>,
    car: &PyCar,
    param: &str,
    window: Option<(f64, f64)>,
    gain: Option<f64>,
    preview: Option<f64>,
    delay: Option<f64>,
    lag: Option<f64>,
    pade: Option<usize>,
    radius: Option<f64>,
    ntst: usize,
    ncol: usize,
    max_points: usize,
) -> PyResult<String> {
    use skidpad_vehicle::DriverParam;
    let param: DriverParam = parse(py, "param", param)?;
    let mut driver = car.car.driver.unwrap_or_default();
    for (v, f) in [
        (gain, &mut driver.gain),
        (preview, &mut driver.preview),
        (delay, &mut driver.delay),
        (lag, &mut driver.lag),
    ] {
        if let Some(v) = v {
            *f = v;
        }
    }
    if let Some(q) = pade {
        driver.pade_order = q;
    }
    let window = window.unwrap_or(param.default_window(car.car.vehicle.speed));
    if !(2..=200).contains(&ntst) {
        return Err(invalid(
            py,
            format!("ntst = {ntst}: expected 2..=200 mesh intervals"),
        ));
    }
    if !(1..=2000).contains(&max_points) {
        return Err(invalid(
            py,
            format!("max_points = {max_points}: expected 1..=2000 orbits"),
        ));
    }
    let curvature = match radius {
        None => 0.0,
        Some(r) if r.is_finite() && r.abs() >= 5.0 => 1.0 / r,
        Some(r) => {
            return Err(invalid(
                py,
                format!("radius = {r}: expected a circle radius of at least 5 m (negative: a right-hand circle)"),
            ))
        }
    };
    let mut study = skidpad_analysis::DriverStudy::new(car.car, param, window);
    study.driver = driver;
    study.curvature = curvature;
    study.cycles.ntst = ntst;
    study.cycles.ncol = ncol;
    study.cycles.max_points = max_points;
    let r = py
        .detach(|| skidpad_analysis::driver_cycles(&study))
        .map_err(|e| {
            if e.is_invalid_input() {
                invalid(py, e.to_string())
            } else {
                failure(py, e.to_string())
            }
        })?;
    let (sys, _) = study.system();
    let mut doc = skidpad_output::json::cycles(
        &r.equilibria,
        &r.cycles,
        &r.failed,
        &car.name,
        &skidpad_core::System::param_names(&sys),
    );
    doc["driver"] = serde_json::to_value(study.driver).map_err(|e| failure(py, e.to_string()))?;
    doc["curvature"] = serde_json::json!(curvature);
    json_text(py, &doc)
}

/// The stability region on a grid of `second` (the command line's `map` region): per grid
/// value, whether straight-ahead driving is stable and the edges (delta and kind: LP, H, BP, BT,
/// bracketed, window_end) of the stable branch from it; the JSON of `map --json`'s `region`.
#[pyfunction]
#[pyo3(signature = (car, second="speed", window=None, delta_window=None, grid=41, model="full"))]
fn stability_region(
    py: Python<'_>,
    car: &PyCar,
    second: &str,
    window: Option<(f64, f64)>,
    delta_window: Option<(f64, f64)>,
    grid: usize,
    model: &str,
) -> PyResult<String> {
    let second: Param = parse(py, "second", second)?;
    if second == Param::Delta {
        return Err(invalid(py, "second = \"delta\": expected speed or mu"));
    }
    let model: ModelKind = parse(py, "model", model)?;
    let window = window.unwrap_or(second.default_window());
    let cap = if second == Param::Speed { 150.0 } else { 10.0 };
    if !(window.0.is_finite() && window.1.is_finite() && window.0 < window.1)
        || window.0 <= 0.0
        || window.1 > cap
    {
        return Err(invalid(
            py,
            format!("window = {window:?}: expected (lo, hi) with 0 < lo < hi ≤ {cap}"),
        ));
    }
    if !(2..=400).contains(&grid) {
        return Err(invalid(
            py,
            format!("grid = {grid}: expected 2 to 400 values"),
        ));
    }
    let m = car.car.actuator.max_angle;
    let dw = delta_window.unwrap_or((-m, m));
    let c = car.car;
    let r = py
        .detach(|| skidpad_analysis::stability_region(&c, model, second, window, dw, grid))
        .map_err(|e| diagram_error(py, e))?;
    json_text(py, &skidpad_output::json::region(&r))
}

/// The phase portrait in (beta, r) at steering `delta` [rad]: equilibria, separatrices and the
/// basin on a `grid × grid` mesh of the window, as the JSON of the portrait itself.
#[pyfunction]
#[pyo3(signature = (car, delta, window=((-0.3, 0.3), (-0.6, 0.6)), grid=80, t_end=20.0))]
fn portrait(
    py: Python<'_>,
    car: &PyCar,
    delta: f64,
    window: ((f64, f64), (f64, f64)),
    grid: usize,
    t_end: f64,
) -> PyResult<String> {
    let w = [window.0, window.1];
    if !delta.is_finite() || delta.abs() >= std::f64::consts::FRAC_PI_2 {
        return Err(invalid(
            py,
            format!("delta = {delta}: expected a road-wheel angle below pi/2"),
        ));
    }
    if w.iter()
        .any(|(a, b)| !(a.is_finite() && b.is_finite() && a < b))
    {
        return Err(invalid(
            py,
            "window: expected ((beta_lo, beta_hi), (r_lo, r_hi)), each lo < hi",
        ));
    }
    if !(2..=400).contains(&grid) {
        return Err(invalid(
            py,
            format!("grid = {grid}: expected 2 to 400 cells per axis"),
        ));
    }
    if !(t_end.is_finite() && t_end > 0.0 && t_end <= 600.0) {
        return Err(invalid(
            py,
            format!("t_end = {t_end}: expected a time in (0, 600] s"),
        ));
    }
    let spec = skidpad_analysis::PortraitSpec {
        window: w,
        grid,
        t_end,
    };
    let c = car.car;
    let pt = py.detach(|| skidpad_analysis::car_portrait(&c, delta, &spec));
    let v = serde_json::to_value(&pt).map_err(|e| failure(py, e.to_string()))?;
    json_text(py, &v)
}

fn options_from(
    py: Python<'_>,
    steer: &Bound<'_, PyAny>,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<ManoeuvreOptions> {
    let mut o = ManoeuvreOptions::default();
    if let Ok(s) = steer.extract::<String>() {
        o.steer = Some(s);
    } else if let Ok(rows) = steer.extract::<Vec<(f64, f64)>>() {
        o.steer_table = Some(rows);
    } else {
        return Err(invalid(
            py,
            "steer: expected a program (\"step:0.03\", \"ramp:A,D\", \"sine:A,F\", \"file:PATH.csv\") or rows of (t, delta)",
        ));
    }
    let Some(kw) = kw else { return Ok(o) };
    for (k, v) in kw.iter() {
        let key: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        let num = |v: &Bound<'_, PyAny>| -> PyResult<f64> {
            v.extract::<f64>()
                .map_err(|_| invalid(py, format!("{key}: expected a number")))
        };
        let text = |v: &Bound<'_, PyAny>| -> PyResult<String> {
            v.extract::<String>()
                .map_err(|_| invalid(py, format!("{key}: expected a string")))
        };
        let list = |v: &Bound<'_, PyAny>| -> PyResult<Vec<f64>> {
            v.extract::<Vec<f64>>()
                .map_err(|_| invalid(py, format!("{key}: expected a sequence of numbers")))
        };
        match key.as_str() {
            "controller" => o.controller = parse(py, "controller", &text(&v)?)?,
            "plant" => o.plant = Some(parse(py, "plant", &text(&v)?)?),
            "reference" => o.reference = Some(parse(py, "reference", &text(&v)?)?),
            "t_end" => o.t_end = Some(num(&v)?),
            "rtol" => o.rtol = Some(num(&v)?),
            "atol" => o.atol = Some(num(&v)?),
            "method" => o.method = Some(parse(py, "method", &text(&v)?)?),
            "max_steps" => {
                o.max_steps = Some(
                    v.extract::<u64>()
                        .map_err(|_| invalid(py, "max_steps: expected a positive integer"))?,
                )
            }
            "dt" => o.dt = Some(num(&v)?),
            "alpha" => o.alpha = Some(num(&v)?),
            "beta_w" => o.beta_w = Some(num(&v)?),
            "sigma" => o.sigma = Some(num(&v)?),
            "c_e" => o.c_e = Some(list(&v)?),
            "kp" => o.kp = Some(num(&v)?),
            "ki" => o.ki = Some(num(&v)?),
            "lqr_q" => o.lqr_q = Some(list(&v)?),
            "lqr_r" => o.lqr_r = Some(num(&v)?),
            "yaw_limit" => {
                o.yaw_limit = Some(match v.extract::<String>() {
                    Ok(s) if s == "none" => YawLimit::Unbounded,
                    _ => YawLimit::Fraction(num(&v)?),
                })
            }
            "actuator" => o.actuator = Some(parse(py, "actuator", &text(&v)?)?),
            "max_steer" => o.max_steer = Some(num(&v)?),
            "max_steer_rate" => o.max_steer_rate = Some(num(&v)?),
            "actuator_lag" => o.actuator_lag = Some(num(&v)?),
            "anti_windup" => o.anti_windup = Some(parse(py, "anti_windup", &text(&v)?)?),
            "sideslip_limit" => o.sideslip_limit = Some(num(&v)?),
            other => {
                return Err(invalid(
                    py,
                    format!("{other}: not an option of a manoeuvre (see help(skidpad.simulate))"),
                ))
            }
        }
    }
    Ok(o)
}

type Tuned = Option<skidpad_steer::optimise::Tuned>;

fn spec_of(
    py: Python<'_>,
    car: &PyCar,
    steer: &Bound<'_, PyAny>,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<(SimSpec, Vec<String>, Tuned)> {
    let o = options_from(py, steer, kw)?;
    let (mut spec, warnings) = options::build(car.car, &o).map_err(|e| option_error(py, e))?;
    let tuned = skidpad_steer::optimise::ensure_c_e(&mut spec, 100)
        .map_err(|e| failure(py, format!("tuning C_e: {e}")))?;
    Ok((
        spec,
        warnings
            .iter()
            .map(|w| w.render(|n| n.to_string()))
            .collect(),
        tuned,
    ))
}

/// One manoeuvre (the command line's `simulate`): the JSON document `simulate --json` prints,
/// and the warnings about the options.
#[pyfunction]
#[pyo3(signature = (car, steer, **kwargs))]
fn simulate(
    py: Python<'_>,
    car: &PyCar,
    steer: &Bound<'_, PyAny>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<(String, Vec<String>)> {
    let (spec, warnings, tuned) = spec_of(py, car, steer, kwargs)?;
    let r = py.detach(|| run(&spec)).map_err(|e| steer_error(py, e))?;
    Ok((
        json_text(py, &skidpad_output::json::run(&spec, &r, tuned.as_ref()))?,
        warnings,
    ))
}

fn controller(py: Python<'_>, c: &str) -> PyResult<Controller> {
    parse(py, "controller", c)
}

/// ISO 4138 steady-state circular driving from the branch: JSON.
#[pyfunction]
#[pyo3(signature = (car, max_steer=None))]
fn iso4138(py: Python<'_>, car: &PyCar, max_steer: Option<f64>) -> PyResult<String> {
    // As `skidpad test iso4138`: the actuator's angle limit by default.
    let max_steer = max_steer.unwrap_or(car.car.actuator.max_angle);
    if !(max_steer.is_finite() && max_steer > 0.0 && max_steer < std::f64::consts::FRAC_PI_2) {
        return Err(invalid(
            py,
            format!("max_steer = {max_steer}: expected an angle in (0, pi/2) rad"),
        ));
    }
    let c = car.car;
    let r = py
        .detach(|| skidpad_analysis::iso4138(&c, ModelKind::Full, (-max_steer, max_steer)))
        .map_err(|e| diagram_error(py, e))?;
    let doc = skidpad_output::json::iso4138(&r, &car.name);
    json_text(py, &doc)
}

fn base(car: &PyCar, c: Controller) -> SimSpec {
    SimSpec::base(car.car, options::default_control(c))
}

/// ISO 7401 step steer with `controller` (defaults, the car's actuator): JSON with the
/// amplitude, its origin, the metrics and the solver statistics.
#[pyfunction]
#[pyo3(signature = (car, controller="none", amplitude=None, ramp=0.1, t_end=8.0))]
fn iso7401(
    py: Python<'_>,
    car: &PyCar,
    controller: &str,
    amplitude: Option<f64>,
    ramp: f64,
    t_end: f64,
) -> PyResult<String> {
    use skidpad_study::standard::{iso7401, iso7401_amplitude, StandardError};
    let c = self::controller(py, controller)?;
    if !(ramp.is_finite() && ramp > 0.0 && ramp <= 2.0) {
        return Err(invalid(
            py,
            format!("ramp = {ramp}: expected a duration in (0, 2] s"),
        ));
    }
    if !(t_end.is_finite() && t_end > ramp + 2.0 && t_end <= 600.0) {
        return Err(invalid(
            py,
            format!("t_end = {t_end}: expected more than ramp + 2 s and at most 600 s"),
        ));
    }
    let std_err = |py: Python<'_>, e: StandardError| match e {
        StandardError::Diagram(d) => diagram_error(py, d),
        StandardError::Steer(s) => steer_error(py, s),
        e => failure(py, e.to_string()),
    };
    let (delta, from) = match amplitude {
        Some(d) if d.is_finite() && d != 0.0 && d.abs() < 0.6 => (d, "given".to_string()),
        Some(d) => {
            return Err(invalid(
                py,
                format!("amplitude = {d}: expected a non-zero road-wheel angle below 0.6 rad"),
            ))
        }
        None => {
            let cc = car.car;
            let a = py
                .detach(|| iso7401_amplitude(&cc))
                .map_err(|e| std_err(py, e))?;
            (a.delta, a.describe())
        }
    };
    let b = base(car, c);
    let cc = car.car;
    let (r, m) = py
        .detach(|| iso7401(&cc, &b, delta, ramp, t_end))
        .map_err(|e| std_err(py, e))?;
    let m = m.map_err(|e| failure(py, e.to_string()))?;
    let doc = skidpad_output::json::iso7401(
        &car.name,
        car.car.vehicle.speed,
        delta,
        &from,
        c,
        ramp,
        &m,
        &r,
    );
    json_text(py, &doc)
}

/// Sine with dwell (FMVSS 126) with `controller`: JSON of the benchmark and the runs.
#[pyfunction]
#[pyo3(signature = (car, controller="none"))]
fn sine_with_dwell(py: Python<'_>, car: &PyCar, controller: &str) -> PyResult<String> {
    let c = self::controller(py, controller)?;
    let b = base(car, c);
    let cc = car.car;
    let t = py
        .detach(|| skidpad_steer::swd::sine_with_dwell(&cc, &b))
        .map_err(|e| steer_error(py, e))?;
    json_text(
        py,
        &skidpad_output::json::sine_with_dwell(&car.name, c, car.car.steering_ratio, &t),
    )
}

/// The rows of a sweep (the command line's `sweep`) for the run indices `indices`, as the CSV
/// lines `sweep --csv` writes, with the header: `(header, lines)`. `vary` is the command
/// line's `name=lo:hi:n,...` (a grid) or, with `samples`, `name=lo:hi,...` (Monte Carlo with
/// `seed`). `design` is "nominal" (one controller designed on `car`) or "per-car".
#[pyfunction]
#[pyo3(signature = (car, steer, vary, indices=None, samples=None, seed=1, metrics_dt=0.05, design="per-car", threads=None, **kwargs))]
#[allow(clippy::too_many_arguments)]
fn sweep_rows(
    py: Python<'_>,
    car: &PyCar,
    steer: &Bound<'_, PyAny>,
    vary: &str,
    indices: Option<Vec<u64>>,
    samples: Option<u64>,
    seed: u64,
    metrics_dt: f64,
    design: &str,
    threads: Option<usize>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<(String, Vec<String>, u64)> {
    use skidpad_study::sweep::{header, run_one, Design};
    if kwargs.is_some_and(|k| k.contains("dt").unwrap_or(false)) {
        return Err(invalid(
            py,
            "dt: a sweep samples each run's metrics every metrics_dt",
        ));
    }
    let (mut spec, _, _) = spec_of(py, car, steer, kwargs)?;
    match design {
        "nominal" => {
            if !spec.has_controller() {
                return Err(invalid(py, "design = \"nominal\": it needs a controller"));
            }
            spec.set_design_car(car.car);
            skidpad_steer::system_for(&spec).map_err(|e| steer_error(py, e))?;
        }
        "per-car" => {}
        d => {
            return Err(invalid(
                py,
                format!("design = {d:?}: expected \"nominal\" or \"per-car\""),
            ))
        }
    }
    if !(metrics_dt.is_finite() && metrics_dt > 0.0) || spec.t_end / metrics_dt > 1e5 {
        return Err(invalid(py, format!("metrics_dt = {metrics_dt}: expected a positive interval giving at most 10^5 samples")));
    }
    spec.options.output = skidpad_sim::Output::Every(metrics_dt);
    let d = Design::parse(vary, samples, seed).map_err(|e| invalid(py, e.to_string()))?;
    skidpad_study::sweep::check_design(&spec, &d).map_err(|e| invalid(py, e.to_string()))?;
    let n = d.len();
    let idx: Vec<u64> = match indices {
        Some(v) => {
            if let Some(i) = v.iter().find(|i| **i >= n) {
                return Err(invalid(
                    py,
                    format!("indices: run {i} is past the design's {n} runs"),
                ));
            }
            v
        }
        None => (0..n).collect(),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| failure(py, format!("threads: {e}")))?;
    let lines = py.detach(|| {
        use rayon::prelude::*;
        pool.install(|| {
            idx.par_iter()
                .map(|&i| run_one(&spec, &d, i).csv())
                .collect::<Vec<_>>()
        })
    });
    Ok((header(&d), lines, n))
}

/// The package's version.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _skidpad(m: &Bound<'_, PyModule>) -> PyResult<()> {
    if let Some(why) = skidpad_core::fmath::unsupported_processor() {
        return Err(pyo3::exceptions::PyImportError::new_err(why));
    }
    m.add_class::<PyCar>()?;
    m.add_function(wrap_pyfunction!(continuation, m)?)?;
    m.add_function(wrap_pyfunction!(continuation_json, m)?)?;
    m.add_function(wrap_pyfunction!(fold_curves, m)?)?;
    m.add_function(wrap_pyfunction!(cycles, m)?)?;
    m.add_function(wrap_pyfunction!(portrait, m)?)?;
    m.add_function(wrap_pyfunction!(stability_region, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(iso4138, m)?)?;
    m.add_function(wrap_pyfunction!(iso7401, m)?)?;
    m.add_function(wrap_pyfunction!(sine_with_dwell, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_rows, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}
