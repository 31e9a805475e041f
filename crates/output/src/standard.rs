//! Figures and tables of the standard tests: the ISO 7401 step steer and the sine with dwell.

use skidpad_report::{
    write_table, Figure, Key, LineStyle, Marker, MarkerShape, Panel, ReportError, Series, Value,
    DOUBLE_COLUMN,
};
use skidpad_steer::iso7401::StepMetrics;
use skidpad_steer::swd::SineWithDwell;
use skidpad_steer::CarRun;
use std::path::Path;

fn panel(title: &str, x: &str, y: &str) -> Panel {
    Panel {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        ..Default::default()
    }
}

/// A horizontal line at `y` over `[x0, x1]`.
fn level(y: f64, x0: f64, x1: f64, label: Option<String>, style: LineStyle) -> Series {
    Series {
        label,
        points: vec![(x0, y), (x1, y)],
        style,
    }
}

/// The ISO 7401 figure: steering, yaw rate and lateral acceleration against time, with the
/// steady values (dashed), the 90 % response times and the yaw rate's peak marked.
pub fn iso7401_figure(title: &str, run: &CarRun, m: &StepMetrics) -> Figure {
    let s = &run.series;
    let (t0, t1) = (s.t[0], *s.t.last().unwrap_or(&s.t[0]));
    let mut steer = panel("steering", "time t [s]", "road-wheel angle [deg]");
    steer.series.push(Series {
        label: Some("driver δ".into()),
        points: s
            .t
            .iter()
            .zip(&s.delta)
            .map(|(t, d)| (*t, d.to_degrees()))
            .collect(),
        style: LineStyle::dashed(2),
    });
    steer.series.push(Series {
        label: Some("applied δ_f".into()),
        points: s
            .t
            .iter()
            .zip(&s.delta_f)
            .map(|(t, d)| (*t, d.to_degrees()))
            .collect(),
        style: LineStyle::solid(0),
    });
    let mut yaw = panel("yaw rate", "time t [s]", "r [rad/s]");
    yaw.series.push(Series {
        label: None,
        points: s.t.iter().copied().zip(s.r.iter().copied()).collect(),
        style: LineStyle::solid(0),
    });
    yaw.series.push(level(
        m.r_steady,
        t0,
        t1,
        Some("steady value".into()),
        LineStyle::dashed(6),
    ));
    let t90 = m.t0 + m.yaw_rate_response_time;
    yaw.markers
        .push(Marker::new((t90, 0.9 * m.r_steady), "", 1).shape(MarkerShape::Square));
    yaw.keys.push(Key::marker(
        "90 % of the steady value",
        MarkerShape::Square,
        1,
    ));
    if let Some(tp) = m.yaw_rate_peak_time {
        let at = m.t0 + tp;
        let i = s.t.iter().position(|&t| t >= at).unwrap_or(0);
        yaw.markers.push(Marker::new((at, s.r[i]), "", 3));
        yaw.keys.push(Key::marker("peak", MarkerShape::Filled, 3));
    }
    let mut lat = panel("lateral acceleration", "time t [s]", "a_y [m/s²]");
    lat.series.push(Series {
        label: None,
        points: s.t.iter().copied().zip(s.a_y.iter().copied()).collect(),
        style: LineStyle::solid(0),
    });
    lat.series.push(level(
        m.a_y_steady,
        t0,
        t1,
        Some("steady value".into()),
        LineStyle::dashed(6),
    ));
    lat.markers.push(
        Marker::new((m.t0 + m.a_y_response_time, 0.9 * m.a_y_steady), "", 1)
            .shape(MarkerShape::Square),
    );
    lat.keys.push(Key::marker(
        "90 % of the steady value",
        MarkerShape::Square,
        1,
    ));
    // The time origin (50 % of the input) in every panel, and the transient in view.
    let x_end = t1.min(m.t0 + 4.0);
    let mut panels = vec![steer, yaw, lat];
    for p in &mut panels {
        let (lo, hi) = p
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|q| q.1))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                (a.min(y), b.max(y))
            });
        p.series.push(Series {
            label: Some("t₀: 50 % of the input".into()),
            points: vec![(m.t0, lo), (m.t0, hi)],
            style: LineStyle::dashed(5),
        });
        p.x_range = Some((t0, x_end));
    }
    Figure {
        title: title.into(),
        panels,
        columns: 3,
        size: (DOUBLE_COLUMN, 420),
        key: Vec::new(),
    }
}

/// The sine-with-dwell figure: the yaw-rate ratios at 1.0 s and 1.75 s after the completion
/// of steer and the lateral displacement at 1.07 s against the amplitude (in units of `A`),
/// with their limits (a cross where a run spun before the measurement); and the yaw rate of the largest runs against
/// time. Runs to the left (positive first steer) and to the right in two colours.
pub fn swd_figure(title: &str, t: &SineWithDwell) -> Figure {
    let side = |left: bool| move |r: &&skidpad_steer::swd::SwdRun| (r.amplitude > 0.0) == left;
    let kmax = t.runs.iter().map(|r| r.multiple).fold(1.5_f64, f64::max);
    let mut panels = Vec::new();
    for (name, limit, get, from) in [
        (
            "yaw-rate ratio 1.0 s after COS",
            0.35,
            (|r: &skidpad_steer::swd::SwdRun| r.ratio_1_0) as fn(&_) -> Option<f64>,
            1.5,
        ),
        (
            "yaw-rate ratio 1.75 s after COS",
            0.20,
            |r: &skidpad_steer::swd::SwdRun| r.ratio_1_75,
            1.5,
        ),
        (
            "lateral displacement 1.07 s after BOS",
            1.83,
            |r: &skidpad_steer::swd::SwdRun| r.lateral_displacement,
            5.0,
        ),
    ] {
        let ratio = limit < 1.0;
        let mut p = panel(
            name,
            "amplitude [A]",
            if ratio { "ratio [%]" } else { "Y [m]" },
        );
        let scale = if ratio { 100.0 } else { 1.0 };
        // Runs without the measurement (spun before it) as crosses on the limit line.
        for r in t
            .runs
            .iter()
            .filter(|r| get(r).is_none() && r.multiple >= from - 1e-9)
        {
            p.markers
                .push(Marker::new((r.multiple, scale * limit), "", 3).shape(MarkerShape::Cross));
        }
        // The two directions nearly coincide for a symmetric car: the right-hand runs dashed
        // with open markers, drawn over the left-hand ones.
        for (left, color, label) in [(true, 0, "left"), (false, 1, "right")] {
            let pts: Vec<(f64, f64)> = t
                .runs
                .iter()
                .filter(side(left))
                .filter_map(|r| get(r).map(|v| (r.multiple, scale * v)))
                .collect();
            p.series.push(Series {
                label: Some(format!("to the {label}")),
                points: pts.clone(),
                style: if left {
                    LineStyle::solid(color)
                } else {
                    LineStyle::dashed(color)
                },
            });
            for q in pts {
                p.markers.push(if left {
                    Marker::new(q, "", color).sized(0.6)
                } else {
                    Marker::new(q, "", color).shape(MarkerShape::Open)
                });
            }
        }
        p.series.push(level(
            scale * limit,
            from,
            kmax,
            Some(if ratio {
                format!("limit ≤ {} %", (100.0 * limit).round())
            } else {
                format!("limit ≥ {limit} m (from 5A)")
            }),
            LineStyle::dashed(6),
        ));
        p.x_range = Some((1.25, kmax + 0.25));
        panels.push(p);
    }
    let mut yaw = panel(
        "yaw rate of the largest runs",
        "time since BOS [s]",
        "r [rad/s]",
    );
    for (left, color) in [(true, 0), (false, 1)] {
        if let Some(r) = t
            .runs
            .iter()
            .filter(side(left))
            .max_by(|a, b| a.multiple.total_cmp(&b.multiple))
        {
            yaw.series.push(Series {
                label: Some(format!(
                    "{:.2}A to the {} ({})",
                    r.multiple,
                    if left { "left" } else { "right" },
                    r.status.replace('_', " ")
                )),
                points: r.trace.iter().map(|(t, _, y)| (t - 0.5, *y)).collect(),
                style: LineStyle::solid(color),
            });
            for (dt, text) in [(1.0, "COS+1.0"), (1.75, "COS+1.75")] {
                if let Some(&(tt, _, y)) = r
                    .trace
                    .iter()
                    .find(|(tt, ..)| *tt >= r.cos + dt)
                    .filter(|_| r.status == "completed")
                {
                    yaw.markers.push(Marker::new(
                        (tt - 0.5, y),
                        if left { text } else { "" },
                        color,
                    ));
                }
            }
        }
    }
    panels.push(yaw);
    let spun = t.runs.iter().filter(|r| r.status == "spun").count();
    Figure {
        title: format!(
            "{title}, A = {:.2}° of handwheel: {} of {} runs pass FMVSS 126, {spun} spun",
            t.benchmark.a.unwrap_or(f64::NAN).to_degrees(),
            t.runs.iter().filter(|r| r.pass).count(),
            t.runs.len()
        ),
        panels,
        columns: 2,
        size: (DOUBLE_COLUMN, 820),
        key: vec![Key::marker(
            "no measurement (spun before it)",
            MarkerShape::Cross,
            3,
        )],
    }
}

/// Writes the sine-with-dwell runs as CSV: amplitude (handwheel degrees, and in units of `A`),
/// status, the two yaw-rate ratios, the lateral displacement, the peak yaw rate, the FMVSS 126
/// verdict, whether |β| passed the sideslip limit, applied over driver road-wheel angle.
pub fn write_swd(path: &Path, t: &SineWithDwell) -> Result<(), ReportError> {
    let opt = |v: Option<f64>| v.map_or(Value::Missing, Value::Num);
    write_table(
        path,
        &[
            "amplitude_hw_deg",
            "multiple",
            "status",
            "ratio_1_0",
            "ratio_1_75",
            "lateral_displacement",
            "peak_yaw_rate",
            "pass",
            "lost_control",
            "applied_ratio",
        ],
        t.runs.iter().map(|r| {
            vec![
                Value::Num(r.amplitude.to_degrees()),
                Value::Num(r.multiple),
                Value::Text(r.status.clone()),
                opt(r.ratio_1_0),
                opt(r.ratio_1_75),
                opt(r.lateral_displacement),
                r.peak_yaw_rate.map_or(Value::Missing, Value::Num),
                Value::Bool(r.pass),
                Value::Bool(r.lost_control),
                Value::Num(r.applied_ratio),
            ]
        }),
    )
}
