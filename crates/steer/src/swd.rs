//! Sine with dwell (FMVSS 126 / UN R140 ESC test), open loop or with a controller, at 80 km/h.
//!
//! 1. Slowly increasing steer: the handwheel ramps at 13.5 °/s from straight ahead; the
//!    handwheel angle `A` at 0.3 g comes from a linear regression of handwheel angle on lateral
//!    acceleration over 0.1–0.375 g. A car that does not reach 0.3 g has no `A` (a result).
//! 2. The sine with dwell: 0.7 Hz, the second peak held for 500 ms, handwheel amplitudes 1.5A,
//!    2A, … in steps of 0.5A up to the greater of 6.5A and 270° (300° if 6.5A exceeds 300°), each
//!    to the left and to the right.
//! 3. Per run: the yaw-rate ratios at 1.0 s and 1.75 s after completion of steer (COS) to the
//!    first peak yaw rate after the steering reversal, against 35 % and 20 %; the lateral
//!    displacement of the centre of gravity 1.07 s after the beginning of steer (BOS), against
//!    1.83 m for runs of 5A and more (vehicles up to 3500 kg).
//!
//! Handwheel angles become road-wheel angles by the car's steering ratio.

use crate::{run, CarRun, Control, RunStatus, SimSpec, SteerError, Steering};
use serde::{Deserialize, Serialize};
use skidpad_vehicle::{Car, GRAVITY};

/// Test speed: 80 km/h.
pub const SPEED: f64 = 80.0 / 3.6;
/// The SIS handwheel rate \[rad/s\] (13.5 °/s).
pub const SIS_RATE: f64 = 13.5 * std::f64::consts::PI / 180.0;
/// Sine frequency \[Hz\].
pub const FREQUENCY: f64 = 0.7;
/// Dwell \[s\].
pub const DWELL: f64 = 0.5;

/// The handwheel angle at 0.3 g from the slowly increasing steer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Benchmark {
    /// `A` \[rad of handwheel\], `None` when the car does not reach 0.3 g.
    pub a: Option<f64>,
    /// The largest lateral acceleration of the ramp \[m/s²\] (before it lost control, if it did).
    pub max_a_y: f64,
    /// How the ramp ended.
    pub status: String,
    /// Samples used in the regression.
    pub samples: usize,
}

/// One sine-with-dwell run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SwdRun {
    /// Handwheel amplitude \[rad\] (negative: to the right).
    pub amplitude: f64,
    /// In units of `A`.
    pub multiple: f64,
    /// Status of the run.
    pub status: String,
    /// `|r(COS + 1.0)| / r_peak` (`None` when the run ended before).
    pub ratio_1_0: Option<f64>,
    /// `|r(COS + 1.75)| / r_peak`.
    pub ratio_1_75: Option<f64>,
    /// Lateral displacement at BOS + 1.07 s, in the direction of the first steer \[m\].
    pub lateral_displacement: Option<f64>,
    /// The first peak yaw rate after the steering reversal \[rad/s\] (`None` when the yaw rate
    /// never reverses: then the ratios do not exist and the run fails).
    pub peak_yaw_rate: Option<f64>,
    /// Passed every criterion of FMVSS 126 that applies (the yaw-rate ratios and, from 5A, the
    /// lateral displacement; a run that spun before a measuring time fails it). Passing the
    /// sideslip limit is not an FMVSS criterion: see `lost_control`.
    pub pass: bool,
    /// `|β|` passed the run's sideslip limit (skidpad's loss of control, reported beside the
    /// FMVSS verdict).
    pub lost_control: bool,
    /// Largest applied road-wheel angle over the driver's largest road-wheel angle: below 1
    /// when an actuator's rate limit cuts the driver's sine.
    pub applied_ratio: f64,
    /// Completion of steer \[s\] (the run's time; the beginning of steer is 0.5 s).
    pub cos: f64,
    /// The run's samples `(t, handwheel angle, r)` every 5 ms, for figures (not in JSON).
    #[serde(skip)]
    pub trace: Vec<(f64, f64, f64)>,
}

/// The whole test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SineWithDwell {
    /// Step 1.
    pub benchmark: Benchmark,
    /// Step 2–3 (empty without `A`).
    pub runs: Vec<SwdRun>,
}

/// The handwheel program of one sine-with-dwell run with amplitude `a` \[rad\], starting at
/// `bos`, sampled every millisecond: `a sin(2πft)` to its second peak (`t = 3/(4f)`), held for
/// the dwell, then back to zero along the sine; the completion of steer is returned too.
pub fn program(a: f64, bos: f64) -> (Vec<(f64, f64)>, f64) {
    let w = 2.0 * std::f64::consts::PI * FREQUENCY;
    let t_peak = 0.75 / FREQUENCY;
    let cos = t_peak + DWELL + 0.25 / FREQUENCY;
    let n = (cos / 1e-3).ceil() as usize;
    let mut rows = vec![(0.0, 0.0)];
    for k in 0..=n {
        let t = (k as f64 * 1e-3).min(cos);
        let v = if t <= t_peak {
            a * (w * t).sin()
        } else if t <= t_peak + DWELL {
            -a
        } else {
            a * (w * (t - DWELL)).sin()
        };
        rows.push((bos + t, v));
    }
    rows.push((bos + cos + 1e-3, 0.0));
    rows.dedup_by(|x, y| x.0 <= y.0);
    (rows, bos + cos)
}

fn spec_for(car: &Car, base: &SimSpec, steering: Steering, t_end: f64) -> SimSpec {
    let mut s = base.clone();
    s.car = *car;
    s.car.vehicle.speed = SPEED;
    s.steering = steering;
    s.t_end = t_end;
    s.options.output = skidpad_sim::Output::Every(0.005);
    s
}

/// Step 1: the slowly increasing steer and the regression for `A`.
pub fn benchmark(car: &Car, base: &SimSpec) -> Result<Benchmark, SteerError> {
    let ratio = car.steering_ratio;
    // The handwheel to 270° at 13.5 °/s (20 s): the ramp of the road-wheel angle.
    let hw_end = 270f64.to_radians();
    let duration = hw_end / SIS_RATE;
    let spec = spec_for(
        car,
        base,
        Steering::Ramp {
            amplitude: hw_end / ratio,
            duration,
            at: 0.0,
        },
        duration,
    );
    let r = run(&spec)?;
    // A numerical failure is not a property of the car: reported, not turned into "cannot
    // reach 0.3 g".
    if let RunStatus::Failed { t, reason } = &r.status {
        return Err(SteerError::RunFailed {
            what: "the slowly increasing steer",
            t: *t,
            reason: reason.to_string(),
        });
    }
    let s = &r.series;
    let (mut sx, mut sy, mut sxx, mut sxy, mut n) = (0.0, 0.0, 0.0, 0.0, 0usize);
    let mut max_a_y: f64 = 0.0;
    for i in 0..s.t.len() {
        let ay = s.a_y[i].abs();
        max_a_y = max_a_y.max(ay);
        let g = ay / GRAVITY;
        if (0.1..=0.375).contains(&g) {
            let hw = s.delta[i] * ratio;
            sx += g;
            sy += hw;
            sxx += g * g;
            sxy += g * hw;
            n += 1;
        }
    }
    let reached = max_a_y >= 0.3 * GRAVITY;
    let a = (reached && n >= 3).then(|| {
        let nf = n as f64;
        let slope = (nf * sxy - sx * sy) / (nf * sxx - sx * sx);
        let icpt = (sy - slope * sx) / nf;
        icpt + slope * 0.3
    });
    Ok(Benchmark {
        a,
        max_a_y,
        status: r.status.as_str().to_string(),
        samples: n,
    })
}

/// The amplitudes of step 2, in units of `A`, capped as FMVSS 126 S7.5.1 caps the final run.
pub fn multiples(a: f64) -> Vec<f64> {
    let final_amp = if 6.5 * a <= 300f64.to_radians() {
        (6.5 * a).max(270f64.to_radians())
    } else {
        300f64.to_radians()
    };
    let mut v = Vec::new();
    let mut k = 1.5;
    while k * a < final_amp - 1e-12 {
        v.push(k);
        k += 0.5;
    }
    v.push(final_amp / a);
    v
}

fn at(r: &CarRun, t: f64, y: &[f64]) -> Option<f64> {
    let s = &r.series;
    let i = s.t.iter().position(|&x| x >= t)?;
    if i == 0 {
        return Some(y[0]);
    }
    let f = (t - s.t[i - 1]) / (s.t[i] - s.t[i - 1]);
    Some(y[i - 1] + f * (y[i] - y[i - 1]))
}

/// One run of step 2 with handwheel amplitude `amp` \[rad\].
pub fn swd_run(car: &Car, base: &SimSpec, amp: f64, multiple: f64) -> Result<SwdRun, SteerError> {
    let bos = 0.5;
    let (rows, cos) = program(amp / car.steering_ratio, bos);
    let spec = spec_for(car, base, Steering::Table(rows), cos + 2.5);
    let r = run(&spec)?;
    if let RunStatus::Failed { t, reason } = &r.status {
        return Err(SteerError::RunFailed {
            what: "a sine-with-dwell run",
            t: *t,
            reason: reason.to_string(),
        });
    }
    let s = &r.series;
    // The first peak of the yaw rate after the reversal: the largest |r| of the dwell's sign.
    let sign = -amp.signum();
    let peak =
        s.t.iter()
            .zip(&s.r)
            .filter(|(t, _)| **t >= bos && **t <= cos + 1.0)
            .map(|(_, r)| sign * r)
            .fold(0.0_f64, f64::max);
    let held = |t: f64| r.t_final >= t - 1e-9;
    let ratio = |dt: f64| {
        (held(cos + dt) && peak > 0.0)
            .then(|| at(&r, cos + dt, &s.r).map(|v| v.abs() / peak))
            .flatten()
    };
    let (r1, r175) = (ratio(1.0), ratio(1.75));
    let y0 = at(&r, bos, &s.y);
    let lat = held(bos + 1.07)
        .then(|| {
            at(&r, bos + 1.07, &s.y)
                .zip(y0)
                .map(|(y, y0)| amp.signum() * (y - y0))
        })
        .flatten();
    let mut pass = r1.is_some_and(|v| v <= 0.35) && r175.is_some_and(|v| v <= 0.20);
    let driver = s.delta.iter().fold(0.0_f64, |m, d| m.max(d.abs()));
    if multiple >= 5.0 - 1e-9 {
        pass &= lat.is_some_and(|d| d >= 1.83);
    }
    let trace =
        s.t.iter()
            .zip(&s.delta)
            .zip(&s.r)
            .map(|((t, d), r)| (*t, d * car.steering_ratio, *r))
            .collect();
    Ok(SwdRun {
        amplitude: amp,
        multiple,
        status: r.status.as_str().to_string(),
        ratio_1_0: r1,
        ratio_1_75: r175,
        lateral_displacement: lat,
        peak_yaw_rate: (peak > 0.0).then_some(peak),
        pass,
        lost_control: r.lost_control_at.is_some(),
        applied_ratio: if driver > 0.0 {
            r.peak_delta_f / driver
        } else {
            1.0
        },
        cos,
        trace,
    })
}

/// The whole test for `car`, with the control of `base` (open loop or a controller).
pub fn sine_with_dwell(car: &Car, base: &SimSpec) -> Result<SineWithDwell, SteerError> {
    let benchmark = benchmark(car, base)?;
    let mut runs = Vec::new();
    if let Some(a) = benchmark.a {
        for k in multiples(a) {
            for dir in [1.0, -1.0] {
                runs.push(swd_run(car, base, dir * k * a, k)?);
            }
        }
    }
    Ok(SineWithDwell { benchmark, runs })
}

/// Whether the control of `base` is open loop (for labels).
pub fn is_open_loop(base: &SimSpec) -> bool {
    matches!(base.control, Control::Open(_))
}
