//! One-parameter diagrams.

use skidpad_cont::Branch;
use skidpad_report::{
    csv_text, write_atomic, Figure, Key, LineStyle, Marker, Panel, ReportError, Series, Value,
    DOUBLE_COLUMN,
};
use std::path::Path;

/// The CSV text of a branch: parameter, states, stability, eigenvalues, arclength, label.
pub fn branch_csv(b: &Branch, path: &Path) -> Result<String, ReportError> {
    let mut header = vec![b.param_name.clone()];
    header.extend(b.state_names.iter().cloned());
    header.push("stable".into());
    for i in 0..b.state_names.len() {
        header.push(format!("eig{}_re", i + 1));
        header.push(format!("eig{}_im", i + 1));
    }
    header.push("arclength".into());
    header.push("label".into());
    let rows = b.points.iter().map(|p| {
        let mut row = vec![Value::Num(p.param)];
        row.extend(p.state.iter().map(|&v| Value::Num(v)));
        row.push(Value::Bool(p.stable));
        for e in &p.eigenvalues {
            row.push(Value::Num(e.re));
            row.push(Value::Num(e.im));
        }
        row.push(Value::Num(p.arclength));
        row.push(Value::Text(
            p.label.map(|l| l.as_str()).unwrap_or("").to_string(),
        ));
        row
    });
    csv_text(path, &header, rows)
}

/// Writes a branch as CSV (see [`branch_csv`]), atomically.
pub fn write_branch_csv(b: &Branch, path: &Path) -> Result<(), ReportError> {
    write_atomic(path, branch_csv(b, path)?.as_bytes())
}

/// Lines of one state of a branch against the parameter: solid where stable, dashed where
/// unstable, and markers at special points. Each segment between consecutive points takes the
/// stability of its non-special end (a special point sits on the boundary).
pub fn branch_series(
    b: &Branch,
    state: usize,
    color: usize,
    name: &str,
) -> (Vec<Series>, Vec<Marker>) {
    let mut runs: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    for w in b.points.windows(2) {
        let (p, q) = (&w[0], &w[1]);
        let stable = match (p.label.is_some(), q.label.is_some()) {
            (true, false) => q.stable,
            (false, true) => p.stable,
            _ => p.stable && q.stable,
        };
        let (a, c) = ((p.param, p.state[state]), (q.param, q.state[state]));
        match runs.last_mut() {
            Some((s, pts)) if *s == stable => pts.push(c),
            _ => runs.push((stable, vec![a, c])),
        }
    }
    let mut seen = false;
    let series = runs
        .into_iter()
        .map(|(stable, points)| {
            let label = (!seen && stable).then(|| name.to_string());
            seen |= stable;
            Series {
                label,
                points,
                style: if stable {
                    LineStyle::solid(color)
                } else {
                    LineStyle::dashed(color)
                },
            }
        })
        .collect();
    let markers = b
        .special_points
        .iter()
        .map(|s| Marker::new((s.param, s.state[state]), s.label.to_string(), color))
        .collect();
    (series, markers)
}

/// The axis label with unit of a state or parameter name (`β \[rad\]`, `V [m/s]`, ...); empty
/// for unknown names.
pub fn axis_label(name: &str) -> &'static str {
    match name {
        "beta" => "β [rad]",
        "r" => "r [rad/s]",
        "alpha_r" => "α_r [rad]",
        "alpha_r_dot" => "α_r' [rad/s]",
        "delta_f" => "δ_f [rad]",
        "delta" => "δ [rad]",
        "speed" => "V [m/s]",
        "mu" => "μ [-]",
        "e" => "e [m]",
        "psi" => "ψ [rad]",
        "gain" => "K [rad/m]",
        "preview" => "L [m]",
        "delay" => "τ [s]",
        "lag" => "T_n [s]",
        "curvature" => "κ [1/m]",
        _ => "",
    }
}

/// The largest magnitude of coordinate `k` among a panel's series points (at least 1).
fn scale_of(p: &Panel, k: usize) -> f64 {
    p.series
        .iter()
        .flat_map(|s| s.points.iter())
        .map(|q| if k == 0 { q.0.abs() } else { q.1.abs() })
        .filter(|v| v.is_finite())
        .fold(1.0, f64::max)
}

/// A figure with one panel per state of the given branches, all against their parameter,
/// optionally on a fixed parameter range.
pub fn diagram_figure(
    title: &str,
    branches: &[(&Branch, String)],
    x_range: Option<(f64, f64)>,
) -> Figure {
    let first = branches[0].0;
    let panels = (0..first.state_names.len())
        .map(|k| {
            let name = |n: &str| axis_label(n).split(' ').next().unwrap_or("").to_string();
            let mut p = Panel {
                title: format!(
                    "{} against {}",
                    name(&first.state_names[k]),
                    name(&first.param_name)
                ),
                x_label: axis_label(&first.param_name).to_string(),
                y_label: axis_label(&first.state_names[k]).to_string(),
                x_range,
                keys: vec![Key::line("unstable (dashed)", LineStyle::dashed(6))],
                ..Default::default()
            };
            let many = branches.len() > 1;
            for (i, (b, name)) in branches.iter().enumerate() {
                let (mut s, m) = branch_series(b, k, i, name);
                if many {
                    // Nested widths: curves that coincide stay visible as stripes.
                    let w = LineStyle::nested(i, i, branches.len()).width;
                    s.iter_mut().for_each(|s| s.style.width = w);
                }
                p.series.extend(s);
                for mut mk in m {
                    // A point shared by two branches (where a switched branch starts) is
                    // labelled once.
                    let (sx, sy) = (scale_of(&p, 0), scale_of(&p, 1));
                    if p.markers.iter().any(|q| {
                        q.text == mk.text
                            && (q.at.0 - mk.at.0).abs() <= 1e-9 * sx
                            && (q.at.1 - mk.at.1).abs() <= 1e-9 * sy
                    }) {
                        mk.text.clear();
                    }
                    p.markers.push(mk);
                }
            }
            p
        })
        .collect();
    Figure {
        title: title.to_string(),
        panels,
        columns: 2,
        size: (DOUBLE_COLUMN, 470),
        key: Vec::new(),
    }
}
