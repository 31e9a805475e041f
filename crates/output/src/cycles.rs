//! Branches of limit cycles: CSV tables, the amplitude diagram and the orbits.

use crate::branch::{axis_label, branch_series, write_branch_csv};
use skidpad_cont::{Branch, CycleBranch};
use skidpad_report::{
    csv_text, write_atomic, Figure, Key, LineStyle, Marker, Panel, ReportError, Series, Value,
    DOUBLE_COLUMN,
};
use std::path::Path;

/// The largest modulus of a cycle's non-trivial multipliers.
pub fn largest_multiplier(p: &skidpad_cont::CyclePoint) -> f64 {
    let t = p
        .multipliers
        .iter()
        .enumerate()
        .min_by(|a, b| {
            let d = |m: &skidpad_core::Eigenvalue| (m.re - 1.0).hypot(m.im);
            d(a.1)
                .partial_cmp(&d(b.1))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .map(|(i, _)| i);
    p.multipliers
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != t)
        .map(|(_, m)| m.re.hypot(m.im))
        .fold(0.0, f64::max)
}

/// The CSV text of cycle branches: one row per orbit — branch number, parameter, period,
/// L2 norm, each state's minimum and maximum, stability, the largest non-trivial multiplier's
/// modulus, the trivial multiplier's error, label.
pub fn cycles_csv(branches: &[CycleBranch], path: &Path) -> Result<String, ReportError> {
    let Some(first) = branches.first() else {
        return csv_text(path, &["branch"], std::iter::empty::<Vec<Value>>());
    };
    let mut header = vec![
        "branch".to_string(),
        first.param_name.clone(),
        "period".into(),
        "l2_norm".into(),
    ];
    for n in &first.state_names {
        header.push(format!("{n}_min"));
        header.push(format!("{n}_max"));
    }
    for h in [
        "stable",
        "max_multiplier",
        "trivial_error",
        "multipliers_trusted",
        "label",
    ] {
        header.push(h.into());
    }
    let rows = branches.iter().enumerate().flat_map(|(b, br)| {
        br.points.iter().map(move |p| {
            let mut row = vec![
                Value::Int(b as u64 + 1),
                Value::Num(p.param),
                Value::Num(p.period),
                Value::Num(p.l2_norm),
            ];
            for (lo, hi) in p.min.iter().zip(&p.max) {
                row.push(Value::Num(*lo));
                row.push(Value::Num(*hi));
            }
            row.push(Value::Bool(p.stable));
            row.push(Value::Num(largest_multiplier(p)));
            row.push(Value::Num(p.trivial_error));
            row.push(Value::Bool(p.multipliers_trusted));
            row.push(Value::Text(
                p.label.map(|l| l.as_str()).unwrap_or("").to_string(),
            ));
            row
        })
    });
    csv_text(path, &header, rows)
}

/// The CSV text of sampled orbits: `samples` points per orbit of every `every`-th cycle of
/// each branch (and every special one, the last one and those [`cycles_figure`] draws) —
/// branch, index, parameter, physical time, states.
pub fn orbits_csv(
    branches: &[CycleBranch],
    every: usize,
    samples: usize,
    path: &Path,
) -> Result<String, ReportError> {
    let Some(first) = branches.first() else {
        return csv_text(path, &["branch"], std::iter::empty::<Vec<Value>>());
    };
    let mut header = vec![
        "branch".to_string(),
        "index".into(),
        first.param_name.clone(),
        "t".into(),
    ];
    header.extend(first.state_names.iter().cloned());
    let mut rows = Vec::new();
    for (b, br) in branches.iter().enumerate() {
        let picks = orbit_picks(br.points.len());
        for (i, (p, o)) in br.points.iter().zip(&br.orbits).enumerate() {
            if i % every.max(1) != 0
                && p.label.is_none()
                && i + 1 != br.points.len()
                && !picks.contains(&i)
            {
                continue;
            }
            for (k, x) in o.sample(samples).iter().enumerate() {
                let mut row = vec![
                    Value::Int(b as u64 + 1),
                    Value::Int(i as u64),
                    Value::Num(p.param),
                    Value::Num(o.period * k as f64 / samples.max(2) as f64),
                ];
                row.extend(x.iter().map(|v| Value::Num(*v)));
                rows.push(row);
            }
        }
    }
    csv_text(path, &header, rows)
}

/// Writes `{stem}_equilibria.csv`, `{stem}_cycles.csv` and `{stem}_orbits.csv` into `dir`.
pub fn write_cycles(
    equilibria: &Branch,
    branches: &[CycleBranch],
    dir: &Path,
    stem: &str,
) -> Result<(), ReportError> {
    write_branch_csv(equilibria, &dir.join(format!("{stem}_equilibria.csv")))?;
    let p = dir.join(format!("{stem}_cycles.csv"));
    write_atomic(&p, cycles_csv(branches, &p)?.as_bytes())?;
    let p = dir.join(format!("{stem}_orbits.csv"));
    write_atomic(&p, orbits_csv(branches, 10, 200, &p)?.as_bytes())
}

/// Runs of consecutive points of one stability: `(stable, points)`.
fn runs(
    br: &CycleBranch,
    y: impl Fn(&skidpad_cont::CyclePoint) -> f64,
) -> Vec<(bool, Vec<(f64, f64)>)> {
    let mut out: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    for w in br.points.windows(2) {
        let (p, q) = (&w[0], &w[1]);
        let stable = match (p.label.is_some(), q.label.is_some()) {
            (true, false) => q.stable,
            (false, true) => p.stable,
            _ => p.stable && q.stable,
        };
        let (a, c) = ((p.param, y(p)), (q.param, y(q)));
        match out.last_mut() {
            Some((s, pts)) if *s == stable => pts.push(c),
            _ => out.push((stable, vec![a, c])),
        }
    }
    out
}

/// Indices of the orbits drawn in [`cycles_figure`] (and always written by [`orbits_csv`]):
/// five spread along the branch (five colours free beside the equilibria's, the cycles' and
/// the black of the line-style key).
pub fn orbit_picks(n: usize) -> Vec<usize> {
    if n <= 5 {
        (0..n).collect()
    } else {
        (1..=5).map(|k| (k * (n - 1)) / 5).collect()
    }
}

/// `value` with the unit of the named parameter (`25.3000 m/s`).
fn with_unit(name: &str, value: f64) -> String {
    let unit = axis_label(name)
        .split('[')
        .nth(1)
        .map(|u| u.trim_end_matches(']').to_string())
        .filter(|u| u != "-")
        .unwrap_or_default();
    let v = format!("{value:.4}");
    if unit.is_empty() {
        v
    } else {
        format!("{v} {unit}")
    }
}

fn sym_of(name: &str) -> String {
    let l = axis_label(name);
    if l.is_empty() {
        name.to_string()
    } else {
        l.split(' ').next().unwrap_or(name).to_string()
    }
}

/// The bifurcation diagram with cycles: for each of `states`, the equilibria's value (solid
/// stable, dashed unstable, H marked) and each cycle branch's maximum and minimum against the
/// parameter (the same convention, LPC/PD/NS marked); the cycles' period against the
/// parameter; and the orbits in the plane of states `plane` at up to five parameter values
/// along the first branch.
pub fn cycles_figure(
    title: &str,
    equilibria: &Branch,
    branches: &[CycleBranch],
    states: &[usize],
    plane: (usize, usize),
) -> Figure {
    let names = &equilibria.state_names;
    let label = |k: usize| {
        let l = axis_label(&names[k]);
        if l.is_empty() {
            names[k].clone()
        } else {
            l.to_string()
        }
    };
    let sym = |k: usize| label(k).split(' ').next().unwrap_or("").to_string();
    let param_label = {
        let l = axis_label(&equilibria.param_name);
        if l.is_empty() {
            equilibria.param_name.clone()
        } else {
            l.to_string()
        }
    };
    let mut panels = Vec::new();
    for (si, &state) in states.iter().enumerate() {
        let mut amp = Panel {
            title: format!("{} of equilibria and cycles", sym(state)),
            x_label: param_label.clone(),
            y_label: label(state),
            keys: if si == 0 {
                vec![Key::line("unstable (dashed)", LineStyle::dashed(6))]
            } else {
                Vec::new()
            },
            ..Default::default()
        };
        let (s, m) = branch_series(equilibria, state, 0, "equilibria");
        amp.series.extend(s);
        amp.markers.extend(m);
        for (b, br) in branches.iter().enumerate() {
            let color = 1 + b;
            let mut named = false;
            for (which, f) in [
                (
                    0,
                    &(|p: &skidpad_cont::CyclePoint| p.max[state])
                        as &dyn Fn(&skidpad_cont::CyclePoint) -> f64,
                ),
                (1, &|p: &skidpad_cont::CyclePoint| p.min[state]),
            ] {
                for (stable, points) in runs(br, f) {
                    let lab = (!named && which == 0 && si == 0).then(|| {
                        if branches.len() > 1 {
                            format!("cycles {} (max, min)", b + 1)
                        } else {
                            "cycles (max, min)".to_string()
                        }
                    });
                    named |= lab.is_some();
                    amp.series.push(Series {
                        label: lab,
                        points,
                        style: if stable {
                            LineStyle::solid(color)
                        } else {
                            LineStyle::dashed(color)
                        },
                    });
                }
            }
            for sp in &br.special_points {
                let p = &br.points[sp.index];
                amp.markers.push(Marker::new(
                    (p.param, p.max[state]),
                    sp.label.as_str(),
                    color,
                ));
            }
        }
        if si > 0 {
            // one legend for the figure: the first panel's
            for sr in &mut amp.series {
                sr.label = None;
            }
        }
        // a branch of equilibria on a line (straight running) and no cycles: a readable axis
        let ys = amp
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                (a.min(y), b.max(y))
            });
        if ys.0.is_finite() && ys.1 - ys.0 < 1e-9 {
            amp.y_range = Some((ys.0 - 1.0, ys.0 + 1.0));
        }
        panels.push(amp);
    }
    let span = equilibria
        .points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.param), b.max(p.param))
        });
    let mut per = Panel {
        title: "Period of the cycles".into(),
        x_label: param_label.clone(),
        y_label: "T [s]".into(),
        // the same parameter axis as the panels above
        x_range: (span.0 < span.1).then_some(span),
        ..Default::default()
    };
    for (b, br) in branches.iter().enumerate() {
        for (stable, points) in runs(br, |p| p.period) {
            per.series.push(Series {
                label: None,
                points,
                style: if stable {
                    LineStyle::solid(1 + b)
                } else {
                    LineStyle::dashed(1 + b)
                },
            });
        }
    }
    panels.push(per);
    let mut orb = Panel {
        title: format!("Orbits in the ({}, {}) plane", sym(plane.0), sym(plane.1)),
        x_label: label(plane.0),
        y_label: label(plane.1),
        ..Default::default()
    };
    if let Some(br) = branches.first() {
        // colours after the equilibria's (0) and the cycle branches' (1, 2, …)
        let palette = [2usize, 3, 4, 5, 7];
        for (c, &i) in orbit_picks(br.points.len()).iter().enumerate() {
            let (p, o) = (&br.points[i], &br.orbits[i]);
            let pts = o
                .sample(240)
                .into_iter()
                .map(|x| (x[plane.0], x[plane.1]))
                .collect();
            orb.series.push(Series {
                label: Some(format!(
                    "{} = {}{}",
                    sym_of(&br.param_name),
                    with_unit(&br.param_name, p.param),
                    if p.stable { "" } else { ", unstable" }
                )),
                points: pts,
                style: if p.stable {
                    LineStyle::solid(palette[c % palette.len()])
                } else {
                    LineStyle::dashed(palette[c % palette.len()])
                },
            });
        }
    }
    panels.push(orb);
    let rows = panels.len().div_ceil(2) as u32;
    Figure {
        title: title.to_string(),
        panels,
        columns: 2,
        size: (DOUBLE_COLUMN, 60 + 400 * rows),
        key: Vec::new(),
    }
}

/// The Hopf curves in two parameters: the first parameter (at the Hopf point) against the
/// second, one line per curve.
pub fn hopf_map_figure(title: &str, curves: &[skidpad_cont::HopfCurve]) -> Figure {
    let label = |n: &str| {
        let l = axis_label(n);
        if l.is_empty() {
            n.to_string()
        } else {
            l.to_string()
        }
    };
    let (a, b) = curves
        .first()
        .map(|c| (c.param_names[0].clone(), c.param_names[1].clone()))
        .unwrap_or_default();
    let sym = |n: &str| label(n).split(' ').next().unwrap_or("").to_string();
    let mut panel = Panel {
        title: format!("Hopf curve in ({}, {})", sym(&b), sym(&a)),
        x_label: label(&b),
        y_label: label(&a),
        ..Default::default()
    };
    for (i, c) in curves.iter().enumerate() {
        panel.series.push(Series {
            label: Some(if curves.len() > 1 {
                format!("Hopf curve {}", i + 1)
            } else {
                "Hopf curve".into()
            }),
            points: c
                .points
                .iter()
                .map(|p| (p.params[1], p.params[0]))
                .collect(),
            style: LineStyle::solid(i),
        });
    }
    Figure {
        title: title.to_string(),
        panels: vec![panel],
        columns: 1,
        size: (skidpad_report::SINGLE_COLUMN, 420),
        key: Vec::new(),
    }
}

/// The CSV text of Hopf curves: curve number, both parameters, `ω`, the state.
pub fn hopf_curves_csv(
    curves: &[skidpad_cont::HopfCurve],
    state_names: &[String],
    path: &Path,
) -> Result<String, ReportError> {
    let (a, b) = curves
        .first()
        .map(|c| (c.param_names[0].clone(), c.param_names[1].clone()))
        .unwrap_or(("p_a".into(), "p_b".into()));
    let mut header = vec!["curve".to_string(), a, b, "omega".into()];
    header.extend(state_names.iter().cloned());
    let rows = curves.iter().enumerate().flat_map(|(i, c)| {
        c.points.iter().map(move |p| {
            let mut row = vec![
                Value::Int(i as u64 + 1),
                Value::Num(p.params[0]),
                Value::Num(p.params[1]),
                Value::Num(p.omega),
            ];
            row.extend(p.state.iter().map(|v| Value::Num(*v)));
            row
        })
    });
    csv_text(path, &header, rows)
}
