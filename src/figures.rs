//! The paper's figures (2, 4, 5), their CSV data and the report.

use anyhow::{bail, Context as _, Result};
use skidpad_cont::{Branch, Label};
use skidpad_report::{
    render, write_atomic, write_csv, Figure, Legend, LineStyle, Marker, Panel, Series,
};
use skidpad_vehicle::{diagram, Car, DiagramSpec, FreeParam, ModelKind, Road, VehicleModel};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Writes a branch as CSV: parameter, states, stability, eigenvalues, arclength, label.
pub fn write_branch_csv(b: &Branch, path: &Path) -> Result<()> {
    let n = b.state_names.len();
    let mut s = String::new();
    let mut header = vec![b.param_name.clone()];
    header.extend(b.state_names.iter().cloned());
    header.push("stable".into());
    for i in 0..n {
        header.push(format!("eig{}_re", i + 1));
        header.push(format!("eig{}_im", i + 1));
    }
    header.push("arclength".into());
    header.push("label".into());
    s.push_str(&header.join(","));
    s.push('\n');
    for p in &b.points {
        let mut vals = vec![p.param];
        vals.extend(&p.state);
        for e in &p.eigenvalues {
            vals.push(e.re);
            vals.push(e.im);
        }
        vals.push(p.arclength);
        if vals.iter().any(|v| !v.is_finite()) {
            bail!(
                "refusing to write `{}`: a non-finite value on the branch",
                path.display()
            );
        }
        let _ = write!(s, "{:e}", p.param);
        for v in &p.state {
            let _ = write!(s, ",{v:e}");
        }
        let _ = write!(s, ",{}", u8::from(p.stable));
        for e in &p.eigenvalues {
            let _ = write!(s, ",{:e},{:e}", e.re, e.im);
        }
        let _ = writeln!(
            s,
            ",{:e},{}",
            p.arclength,
            p.label.map(|l| l.as_str()).unwrap_or("")
        );
    }
    write_atomic(path, s.as_bytes())?;
    Ok(())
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
        .map(|s| Marker {
            at: (s.param, s.state[state]),
            text: format!(" {}", s.label),
            color,
        })
        .collect();
    (series, markers)
}

fn unit(name: &str) -> &'static str {
    match name {
        "beta" => "β [rad]",
        "r" => "r [rad/s]",
        "alpha_r" => "α_r [rad]",
        "alpha_r_dot" => "α_r' [rad/s]",
        "delta" => "δ [rad]",
        "speed" => "V [m/s]",
        "mu" => "μ [-]",
        _ => "",
    }
}

/// A figure with one panel per state of the given branches, all against their parameter.
pub fn diagram_figure(title: &str, branches: &[(&Branch, String)]) -> Figure {
    diagram_figure_window(title, branches, None)
}

fn diagram_figure_window(
    title: &str,
    branches: &[(&Branch, String)],
    x_range: Option<(f64, f64)>,
) -> Figure {
    let first = branches[0].0;
    let panels = (0..first.state_names.len())
        .map(|k| {
            let mut p = Panel {
                title: format!(
                    "{} against {} (solid: stable, dashed: unstable)",
                    unit(&first.state_names[k]).split(' ').next().unwrap_or(""),
                    unit(&first.param_name).split(' ').next().unwrap_or("")
                ),
                legend: if k == 0 {
                    Legend::LowerRight
                } else {
                    Legend::UpperLeft
                },
                x_label: unit(&first.param_name).to_string(),
                y_label: unit(&first.state_names[k]).to_string(),
                x_range,
                ..Default::default()
            };
            for (i, (b, name)) in branches.iter().enumerate() {
                let (mut s, m) = branch_series(b, k, i, name);
                if i == 0 && branches.len() > 2 {
                    // The first model is drawn widest so that near-identical ones on top of it
                    // leave it visible.
                    s.iter_mut().for_each(|s| s.style.width = 5);
                }
                p.series.extend(s);
                p.markers.extend(m);
            }
            p
        })
        .collect();
    Figure {
        title: title.to_string(),
        panels,
        columns: 2,
        size: (1400, 560),
    }
}

/// Fig. 4: Magic Formula characteristics, both roads, front and rear, α ∈ [0, 0.5] rad.
pub fn fig4(out: &Path) -> Result<Vec<PathBuf>> {
    let alphas: Vec<f64> = (0..=500).map(|i| i as f64 * 1e-3).collect();
    let mut rows = Vec::new();
    let mut panels = Vec::new();
    for road in Road::ALL {
        let t = road.tyres();
        let ff: Vec<(f64, f64)> = alphas.iter().map(|&a| (a, t.front.force(a, 1.0))).collect();
        let fr: Vec<(f64, f64)> = alphas.iter().map(|&a| (a, t.rear.force(a, 1.0))).collect();
        panels.push(Panel {
            title: format!(
                "{} ({})",
                road.long_name(),
                road.short_name().to_uppercase()
            ),
            x_label: "slip angle α [rad]".into(),
            y_label: "lateral force [N]".into(),
            series: vec![
                Series {
                    label: Some("front F_f".into()),
                    points: ff,
                    style: LineStyle::solid(0),
                },
                Series {
                    label: Some("rear F_r".into()),
                    points: fr,
                    style: LineStyle::solid(1),
                },
            ],
            y_range: Some((0.0, 7000.0)),
            ..Default::default()
        });
    }
    for &a in &alphas {
        let (l, h) = (Road::Low.tyres(), Road::High.tyres());
        rows.push(vec![
            a,
            l.front.force(a, 1.0),
            l.rear.force(a, 1.0),
            h.front.force(a, 1.0),
            h.rear.force(a, 1.0),
        ]);
    }
    let csv = out.join("fig4.csv");
    write_csv(
        &csv,
        &["alpha", "lfr_front", "lfr_rear", "hfr_front", "hfr_rear"],
        &rows,
    )?;
    let fig = Figure {
        title: "Fig. 4 — Magic Formula lateral force characteristics (Table 2)".into(),
        panels,
        columns: 2,
        size: (1400, 560),
    };
    let mut files = render(&fig, &out.join("fig4"))?;
    files.push(csv);
    Ok(files)
}

/// One branch in δ on `[−w, w]` for the built-in car.
fn delta_branch(road: Road, model: ModelKind, w: f64) -> Result<Branch> {
    let spec = DiagramSpec::new(Car::paper(road), model, FreeParam::Delta).with_window((-w, w));
    diagram(&spec).with_context(|| format!("continuation of {model:?} on {road:?}"))
}

/// Everything `skidpad paper` writes; returns the file list.
pub fn paper(out: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    // Fig. 2: open-loop diagrams of the real plant on both roads.
    let lfr = delta_branch(Road::Low, ModelKind::Full, 0.06)?;
    let hfr = delta_branch(Road::High, ModelKind::Full, 0.06)?;
    for (b, road) in [(&lfr, Road::Low), (&hfr, Road::High)] {
        let p = out.join(format!("fig2_{}.csv", road.short_name()));
        write_branch_csv(b, &p)?;
        files.push(p);
    }
    let fig2 = diagram_figure_window(
        "Fig. 2 — open-loop equilibria of the real plant (1)-(3) against the steering angle",
        &[(&lfr, "LFR".into()), (&hfr, "HFR".into())],
        Some((-0.06, 0.06)),
    );
    files.extend(render(&fig2, &out.join("fig2"))?);
    // Fig. 4.
    files.extend(fig4(out)?);
    // Fig. 5: models (a), (b), (c) on the low-friction road.
    let kinds = [
        ModelKind::Full,
        ModelKind::LinearSlip,
        ModelKind::LinearFront,
    ];
    let mut b5 = Vec::new();
    for k in kinds {
        let b = delta_branch(Road::Low, k, 0.06)?;
        let p = out.join(format!("fig5_{}.csv", k.cli_name()));
        write_branch_csv(&b, &p)?;
        files.push(p);
        b5.push((b, k));
    }
    let named: Vec<(&Branch, String)> = b5
        .iter()
        .map(|(b, k)| (b, k.description().to_string()))
        .collect();
    let fig5 = diagram_figure_window(
        "Fig. 5 — equilibria of models (a), (b), (c) on the low-friction road",
        &named,
        Some((-0.06, 0.06)),
    );
    files.extend(render(&fig5, &out.join("fig5"))?);
    // Canonical model (d) for the report's table (same equilibria as (c)).
    let d = delta_branch(Road::Low, ModelKind::Canonical, 0.06)?;
    let report = out.join("report.md");
    let rows: Vec<(&str, &str, &Branch)> = vec![
        ("LFR", ModelKind::Full.description(), &lfr),
        ("HFR", ModelKind::Full.description(), &hfr),
        ("LFR", ModelKind::LinearSlip.description(), &b5[1].0),
        ("LFR", ModelKind::LinearFront.description(), &b5[2].0),
        ("LFR", ModelKind::Canonical.description(), &d),
    ];
    let mut text = report_md(&rows);
    files.extend(crate::figures_cl::closed_loop_figures(out, &mut text)?);
    files.extend(beyond(out, &mut text)?);
    write_atomic(&report, text.as_bytes())?;
    files.push(report);
    Ok(files)
}

fn report_md(rows: &[(&str, &str, &Branch)]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# skidpad — reproduction of Catino, Santini & di Bernardo (CDC 2003)\n"
    );
    let _ = writeln!(
        s,
        "Generated by `skidpad paper` (skidpad {}). Every number below is computed by this run.\n",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(s, "## Figures\n");
    let _ = writeln!(s, "| figure | files | content |\n|---|---|---|");
    let _ = writeln!(s, "| Fig. 2 | `fig2.svg`, `fig2.png`, `fig2_lfr.csv`, `fig2_hfr.csv` | open-loop β(δ), r(δ) of the real plant on both roads; solid stable, dashed unstable, LPs marked |");
    let _ = writeln!(s, "| Fig. 4 | `fig4.svg`, `fig4.png`, `fig4.csv` | Magic Formula F_f(α), F_r(α), both roads |");
    let _ = writeln!(s, "| Fig. 5 | `fig5.svg`, `fig5.png`, `fig5_*.csv` | models (a), (b), (c) on the low-friction road |\n");
    let _ = writeln!(s, "## Special points\n");
    let _ = writeln!(s, "Limit points (LP) located by Newton on the minimally augmented fold system; `a` is the fold normal-form coefficient (MATCONT convention, null vector oriented with its largest component positive).\n");
    let _ = writeln!(s, "| road | model | label | δ [rad] | state | eigenvalues | a | paper |\n|---|---|---|---|---|---|---|---|");
    for (road, model, b) in rows {
        for sp in &b.special_points {
            let state: Vec<String> = b
                .state_names
                .iter()
                .zip(&sp.state)
                .map(|(n, v)| format!("{n} = {v:.6}"))
                .collect();
            let ev: Vec<String> = sp
                .eigenvalues
                .iter()
                .map(|e| format!("{:.4}", e.re))
                .collect();
            let paper = match (*road, model.starts_with("(a)")) {
                ("LFR", true) => "δ ≈ ±0.015",
                ("HFR", true) => "further out than LFR (Fig. 2 spans ±0.06)",
                _ => "Fig. 5: close to (a)",
            };
            let _ = writeln!(
                s,
                "| {road} | {model} | {} | {:+.12} | {} | {} | {} | {paper} |",
                sp.label,
                sp.param,
                state.join(", "),
                ev.join(", "),
                sp.normal_form
                    .map(|a| format!("{a:.4}"))
                    .unwrap_or_default()
            );
        }
    }
    let _ = writeln!(s, "\n## Comparison with the paper\n");
    if let Some((_, _, lfr)) = rows.first() {
        let lp: Vec<f64> = lfr.special(Label::Lp).map(|s| s.param).collect();
        let _ = writeln!(s, "- Low-friction road, real plant: saddle-nodes at δ = {} rad; the paper reports δ ≈ ±0.015 rad (read off MATCONT's diagram, two significant digits). The fold pair is mirror-symmetric to {:.1e}.",
            lp.iter().map(|p| format!("{p:+.6}")).collect::<Vec<_>>().join(" and "),
            lp.iter().sum::<f64>().abs());
    }
    if let Some((_, _, hfr)) = rows.get(1) {
        let lp: Vec<f64> = hfr.special(Label::Lp).map(|s| s.param).collect();
        let _ = writeln!(s, "- High-friction road, real plant: saddle-nodes at δ = {} rad, inside Fig. 2's window ±0.06 as in the paper.",
            lp.iter().map(|p| format!("{p:+.6}")).collect::<Vec<_>>().join(" and "));
    }
    let _ = writeln!(s, "- The canonical model (d) has exactly the equilibria of model (c) (equilibria do not depend on J or on the cos β factor), so its folds coincide with (c)'s.");
    let _ = writeln!(s, "- Past each fold no stable equilibrium exists on the branch: the middle branch is a saddle (one positive eigenvalue), so the uncontrolled car cannot hold a steady turn there and spins.\n");
    let _ = writeln!(s, "## Solver statistics\n");
    let _ = writeln!(s, "Work counts of each continuation (engine wall times vary from run to run and are reported by `skidpad continue --json` and `cargo bench`).\n");
    let _ = writeln!(s, "| road | model | points | Newton iterations | Jacobians | 2nd-derivative sweeps | rejected steps | stop |\n|---|---|---|---|---|---|---|---|");
    for (road, model, b) in rows {
        let st = &b.stats;
        let _ = writeln!(
            s,
            "| {road} | {model} | {} | {} | {} | {} | {} | {} |",
            st.points,
            st.newton_iterations,
            st.evals.jacobian_evals,
            st.evals.second_derivative_evals,
            st.rejected_steps,
            b.stop_summary()
        );
    }
    s
}

/// "Beyond the paper": stability maps (fold curves) in (δ, V) and (δ, μ) for both roads.
fn beyond(out: &Path, report: &mut String) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let _ = writeln!(report, "\n## Beyond the paper\n");
    let _ = writeln!(
        report,
        "### Stability maps: fold curves in two parameters (`map_speed.*`, `map_mu.*`)\n"
    );
    let _ = writeln!(report, "Each limit point of the one-parameter diagram at V = 20 m/s, μ = 1 is continued in a second parameter as the branch of the Moore–Spence system (F = 0, F_x v = 0, cᵀv = 1) with exact AD Jacobians; between the ± pair of curves the car has a stable steady state connected to straight-ahead driving, outside it has none. Cusp (CP) and Bogdanov–Takens (BT) points are monitored on each curve.\n");
    for (second, window) in [(FreeParam::Speed, (5.0, 60.0)), (FreeParam::Mu, (0.2, 1.5))] {
        let mut all = Vec::new();
        for road in Road::ALL {
            let curves = skidpad_vehicle::fold_curves(
                &Car::paper(road),
                ModelKind::Full,
                second,
                window,
                (-0.5, 0.5),
            )
            .with_context(|| format!("fold curves in (delta, {})", second.name()))?;
            files.extend(crate::map::write_curves(
                out,
                &format!("map_{}_{}", second.name(), road.short_name()),
                &curves,
            )?);
            let _ = writeln!(
                report,
                "- {} in (δ, {}): {} curves, {} points, {} CP/BT points; stop: {}.",
                road.long_name(),
                second.name(),
                curves.len(),
                curves.iter().map(|c| c.points.len()).sum::<usize>(),
                curves.iter().map(|c| c.special_points.len()).sum::<usize>(),
                curves
                    .first()
                    .map(|c| c.branch.stop_summary())
                    .unwrap_or_default()
            );
            let mut rows = String::new();
            if let Some(c) = curves
                .iter()
                .find(|c| c.points.iter().any(|p| p.params[0] > 0.0))
            {
                let samples: &[f64] = if second == FreeParam::Speed {
                    &[5.0, 10.0, 20.0, 30.0, 40.0, 60.0]
                } else {
                    &[0.2, 0.5, 0.8, 1.0, 1.2, 1.5]
                };
                for &v in samples {
                    if let Some(w) = c.points.windows(2).find(|w| {
                        (w[0].params[1] - v) * (w[1].params[1] - v) <= 0.0
                            && w[0].params[1] != w[1].params[1]
                    }) {
                        let s = (v - w[0].params[1]) / (w[1].params[1] - w[0].params[1]);
                        let d = w[0].params[0] + s * (w[1].params[0] - w[0].params[0]);
                        let _ = write!(rows, " {} = {v}: |δ| < {:.4};", second.name(), d.abs());
                    }
                }
            }
            let _ = writeln!(report, "  stable steady states for{rows}");
            all.push((curves, road));
        }
        let named: Vec<(&[skidpad_cont::FoldCurve], String)> = all
            .iter()
            .map(|(c, r)| (c.as_slice(), r.short_name().to_uppercase()))
            .collect();
        let fig = crate::map::map_figure(
            &format!(
                "Stability boundary in (δ, {}), real plant (1)-(3)",
                second.name()
            ),
            &named,
            second,
        );
        files.extend(render(&fig, &out.join(format!("map_{}", second.name())))?);
    }
    let _ = writeln!(
        report,
        "\nThe closed loop has no fold (Fig. 7), so it has no such boundary on these windows.\n"
    );
    files.extend(robustness(out, report)?);
    // Phase portrait.
    let car = Car::paper(Road::Low);
    let w = [(-0.3, 0.3), (-0.6, 0.6)];
    let pt = skidpad_steer::portrait::portrait(&car, 0.01, w, 80, 20.0);
    files.extend(render(
        &crate::portrait::figure(&pt, &car),
        &out.join("portrait"),
    )?);
    let coarse = skidpad_steer::portrait::basin_grid(
        &VehicleModel::new(car, ModelKind::Full),
        &[0.01, 20.0, 1.0],
        w,
        40,
        20.0,
        pt.stable_index.map(|i| pt.equilibria[i].state),
    );
    let _ = writeln!(
        report,
        "### Phase portrait at δ = 0.01 rad, low-friction road (`portrait.*`)\n"
    );
    for e in &pt.equilibria {
        let _ = writeln!(
            report,
            "- equilibrium β = {:+.5} rad, r = {:+.5} rad/s: {:?}, eigenvalues {}",
            e.state[0],
            e.state[1],
            e.kind,
            e.eigenvalues
                .iter()
                .map(|x| if x.im == 0.0 {
                    format!("{:.4}", x.re)
                } else {
                    format!("{:.4}{:+.4}i", x.re, x.im)
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let _ = writeln!(report, "\nThe basin of the stable focus is bounded by the stable manifolds (separatrices) of the two saddles; inside the window β ∈ [−0.3, 0.3], r ∈ [−0.6, 0.6] it covers {:.2} % (area {:.5} rad²/s) on an 80 × 80 grid of initial states, {:.2} % on 40 × 40. A car pushed outside it (for instance by a large β at moderate r) does not come back to the steady turn even though the steer is below the fold.\n", 100.0 * pt.basin_fraction, pt.basin_area, 100.0 * coarse.2);
    Ok(files)
}

/// Writes sweep rows under their design's header, atomically.
fn write_rows(
    path: &Path,
    design: &skidpad_steer::sweep::Design,
    rows: &[skidpad_steer::sweep::Row],
) -> Result<()> {
    let mut text = skidpad_steer::sweep::header(design);
    text.push('\n');
    for r in rows {
        text.push_str(&r.csv());
        text.push('\n');
    }
    write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// The robustness study and the brute-force spin map.
fn robustness(out: &Path, report: &mut String) -> Result<Vec<PathBuf>> {
    use skidpad_steer::sweep::{run_one, Design, SweepParam};
    use skidpad_steer::{Plant, Reference, SimSpec, Steering};
    let mut files = Vec::new();
    let nominal = Car::paper(Road::Low);
    let n = 400u64;
    let ranges = vec![
        (
            SweepParam::Mass,
            0.8 * nominal.vehicle.mass,
            1.2 * nominal.vehicle.mass,
        ),
        (
            SweepParam::YawInertia,
            0.8 * nominal.vehicle.yaw_inertia,
            1.2 * nominal.vehicle.yaw_inertia,
        ),
        (SweepParam::Mu, 0.7, 1.3),
        (SweepParam::Speed, 10.0, 40.0),
    ];
    let design = Design::MonteCarlo {
        ranges,
        samples: n,
        seed: 2003,
    };
    let _ = writeln!(
        report,
        "### Robustness of MCS with fixed weights (`robustness_open.csv`, `robustness_mcs.csv`)\n"
    );
    let _ = writeln!(report, "{n} seeded Monte Carlo cars (seed 2003): mass and yaw inertia ±20 %, friction scale ±30 %, speed 10–40 m/s, each given the δ = 0.03 rad step for 6 s from rest on the low-friction road; the controller (real plant, linear reference, weights α = {:e}, β_w = {:e}) is designed once on the nominal car at 20 m/s and not retuned.\n", skidpad_steer::DEFAULT_WEIGHTS.alpha, skidpad_steer::DEFAULT_WEIGHTS.beta_w);
    let _ = writeln!(report, "| loop | runs | spun | share spun | failed | median spin time [s] |\n|---|---|---|---|---|---|");
    for (name, controlled) in [("open loop", false), ("MCS", true)] {
        let mut base = SimSpec::new(
            Road::Low,
            Steering::Step {
                amplitude: 0.03,
                at: 0.0,
            },
        );
        base.t_end = 6.0;
        base.options.output = skidpad_sim::Output::Every(0.05);
        if controlled {
            base = base.controlled(Plant::Real, Reference::Linear);
            base.design_car = Some(nominal);
        }
        use rayon::prelude::*;
        let rows: Vec<_> = (0..n)
            .into_par_iter()
            .map(|i| run_one(&base, &design, i))
            .collect();
        let p = out.join(format!(
            "robustness_{}.csv",
            if controlled { "mcs" } else { "open" }
        ));
        write_rows(&p, &design, &rows)?;
        files.push(p);
        let spun: Vec<f64> = rows.iter().filter_map(|r| r.spin_time).collect();
        let failed = rows
            .iter()
            .filter(|r| r.status == "failed" || r.status == "invalid")
            .count();
        let mut sorted = spun.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted
            .get(sorted.len() / 2)
            .map(|t| format!("{t:.2}"))
            .unwrap_or("—".into());
        let _ = writeln!(
            report,
            "| {name} | {n} | {} | {:.1} % | {failed} | {median} |",
            spun.len(),
            100.0 * spun.len() as f64 / n as f64
        );
    }

    // Brute-force spin map over (δ, V) against the fold curve.
    let (nd, nv) = (24usize, 15usize);
    let grid = Design::Grid(vec![
        (SweepParam::Delta, 0.004, 0.096, nd),
        (SweepParam::Speed, 6.0, 40.0, nv),
    ]);
    let mut base = SimSpec::new(
        Road::Low,
        Steering::Step {
            amplitude: 0.03,
            at: 0.0,
        },
    );
    base.t_end = 10.0;
    base.options.output = skidpad_sim::Output::End;
    use rayon::prelude::*;
    let rows: Vec<_> = (0..grid.len())
        .into_par_iter()
        .map(|i| run_one(&base, &grid, i))
        .collect();
    let p = out.join("spin_map.csv");
    write_rows(&p, &grid, &rows)?;
    files.push(p);
    let curves = skidpad_vehicle::fold_curves(
        &nominal,
        ModelKind::Full,
        FreeParam::Speed,
        (5.0, 60.0),
        (-0.5, 0.5),
    )?;
    let upper = curves
        .iter()
        .find(|c| c.points.iter().any(|q| q.params[0] > 0.0))
        .context("positive fold curve")?;
    let fold_at = |v: f64| -> Option<f64> {
        upper
            .points
            .windows(2)
            .find(|w| {
                (w[0].params[1] - v) * (w[1].params[1] - v) <= 0.0
                    && w[0].params[1] != w[1].params[1]
            })
            .map(|w| {
                let s = (v - w[0].params[1]) / (w[1].params[1] - w[0].params[1]);
                w[0].params[0] + s * (w[1].params[0] - w[0].params[0])
            })
    };
    let (mut beyond_spun, mut beyond_kept, mut inside_spun, mut inside_kept) = (0, 0, 0, 0);
    let mut panel = Panel {
        title: "step steer from rest, 10 s: spun (orange) or not (blue); line: fold curve".into(),
        x_label: "V [m/s]".into(),
        y_label: "δ [rad]".into(),
        ..Default::default()
    };
    for r in &rows {
        let (d, v) = (r.values[0], r.values[1]);
        let spun = r.status == "spun";
        let beyond = fold_at(v).is_some_and(|f| d > f);
        match (beyond, spun) {
            (true, true) => beyond_spun += 1,
            (true, false) => beyond_kept += 1,
            (false, true) => inside_spun += 1,
            (false, false) => inside_kept += 1,
        }
        panel.markers.push(Marker {
            at: (v, d),
            text: String::new(),
            color: if spun { 1 } else { 0 },
        });
    }
    panel.series.push(Series {
        label: Some("fold curve (LP)".into()),
        points: upper
            .points
            .iter()
            .filter(|q| q.params[0] <= 0.1)
            .map(|q| (q.params[1], q.params[0]))
            .collect(),
        style: LineStyle::solid(6),
    });
    panel.x_range = Some((5.0, 41.0));
    panel.y_range = Some((0.0, 0.1));
    panel.legend = Legend::UpperRight;
    files.extend(render(
        &Figure {
            title: "Spin map of the uncontrolled low-friction car against its fold curve".into(),
            panels: vec![panel],
            columns: 1,
            size: (1000, 700),
        },
        &out.join("spin_map"),
    )?);
    let _ = writeln!(
        report,
        "\n### Spin map against the fold curve (`spin_map.*`)\n"
    );
    let _ = writeln!(report, "A {nd} × {nv} grid of step steers δ ∈ [0.004, 0.096] rad, V ∈ [6, 40] m/s, uncontrolled low-friction car from rest, 10 s:\n");
    let _ = writeln!(report, "| | spun | did not spin |\n|---|---|---|\n| beyond the fold (no stable steady state) | {beyond_spun} | {beyond_kept} |\n| inside the fold (a stable steady state exists) | {inside_spun} | {inside_kept} |\n");
    let _ = writeln!(report, "The fold curve answers whether a stable steady state *exists*; a simulation answers whether the car starting from rest *reaches* it, i.e. whether the rest state lies in its basin of attraction. Inside the fold a run can still spin when the transient overshoots out of the basin (a step is violent: the front tyre first sees the whole δ); beyond the fold every trajectory must leave eventually, but the drift is slow close to the fold (the ghost of the saddle-node), so a finite run may not have spun yet. On this grid: {beyond_kept} cell(s) beyond the fold had not spun after 10 s (slow passage near the fold), and {inside_spun} cell(s) inside the fold spun (the rest state outside the basin of the stable steady state).\n");
    Ok(files)
}
