//! Figures, CSV data and `report.md` from the results of [`crate::compute`].

use crate::{Fig4, Fig7, Paper, PaperError, Shown};
use skidpad_cont::{Branch, FoldCurve, Label};
use skidpad_output::{
    branch_series, diagram_figure, portrait_figure, run_figure, write_branch_csv, write_curves,
    write_run,
};
use skidpad_report::{
    render as draw, write_atomic, write_csv, Figure, Legend, LineStyle, Marker, Panel, Series,
};
use skidpad_steer::steady::SimulatedSteadyState;
use skidpad_steer::{CarRun, Plant, RunStatus, DEFAULT_WEIGHTS};
use skidpad_study::sweep::{header, Design, Row};
use skidpad_study::LoopSummary;
use skidpad_vehicle::{Car, ModelKind, Param, Road, VehicleModel};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Writes every figure (SVG, PNG), its data (CSV) and `report.md` into `out` (which must
/// exist); returns the files written, in order.
pub fn render(paper: &Paper, out: &Path) -> Result<Vec<PathBuf>, PaperError> {
    let mut files = Vec::new();
    // Fig. 2: open-loop diagrams of the real plant on both roads.
    let (lfr, hfr) = (&paper.fig2.lfr, &paper.fig2.hfr);
    for (b, road) in [(lfr, Road::Low), (hfr, Road::High)] {
        let p = out.join(format!("fig2_{}.csv", road.as_str()));
        write_branch_csv(b, &p)?;
        files.push(p);
    }
    let fig2 = diagram_figure(
        "Fig. 2 — open-loop equilibria of the real plant (1)-(3) against the steering angle",
        &[(lfr, "LFR".into()), (hfr, "HFR".into())],
        Some((-0.06, 0.06)),
    );
    files.extend(draw(&fig2, &out.join("fig2"))?);
    // Fig. 4.
    files.extend(fig4(&paper.fig4, out)?);
    // Fig. 5: models (a), (b), (c) on the low-friction road.
    for m in &paper.fig5 {
        let p = out.join(format!("fig5_{}.csv", m.model.as_str()));
        write_branch_csv(&m.branch, &p)?;
        files.push(p);
    }
    let named: Vec<(&Branch, String)> = paper
        .fig5
        .iter()
        .map(|m| (&m.branch, m.model.description().to_string()))
        .collect();
    let fig5 = diagram_figure(
        "Fig. 5 — equilibria of models (a), (b), (c) on the low-friction road",
        &named,
        Some((-0.06, 0.06)),
    );
    files.extend(draw(&fig5, &out.join("fig5"))?);
    let report = out.join("report.md");
    let b5 = &paper.fig5;
    let rows: Vec<(&str, &str, &Branch)> = vec![
        ("LFR", ModelKind::Full.description(), lfr),
        ("HFR", ModelKind::Full.description(), hfr),
        ("LFR", ModelKind::LinearSlip.description(), &b5[1].branch),
        ("LFR", ModelKind::LinearFront.description(), &b5[2].branch),
        ("LFR", ModelKind::Canonical.description(), &paper.canonical),
    ];
    let mut text = report_md(&rows);
    files.extend(closed_loop_figures(paper, out, &mut text)?);
    files.extend(beyond(paper, out, &mut text)?);
    write_atomic(&report, text.as_bytes())?;
    files.push(report);
    Ok(files)
}

/// Fig. 4: Magic Formula characteristics, both roads, front and rear.
fn fig4(f: &Fig4, out: &Path) -> Result<Vec<PathBuf>, PaperError> {
    let mut panels = Vec::new();
    for (k, road) in Road::ALL.into_iter().enumerate() {
        let curve = |axle: usize| -> Vec<(f64, f64)> {
            f.alpha
                .iter()
                .copied()
                .zip(f.force[k][axle].iter().copied())
                .collect()
        };
        panels.push(Panel {
            title: format!("{} ({})", road.long_name(), road.as_str().to_uppercase()),
            x_label: "slip angle α [rad]".into(),
            y_label: "lateral force [N]".into(),
            series: vec![
                Series {
                    label: Some("front F_f".into()),
                    points: curve(0),
                    style: LineStyle::solid(0),
                },
                Series {
                    label: Some("rear F_r".into()),
                    points: curve(1),
                    style: LineStyle::solid(1),
                },
            ],
            y_range: Some((0.0, 7000.0)),
            ..Default::default()
        });
    }
    let rows: Vec<Vec<f64>> = (0..f.alpha.len())
        .map(|i| {
            vec![
                f.alpha[i],
                f.force[0][0][i],
                f.force[0][1][i],
                f.force[1][0][i],
                f.force[1][1][i],
            ]
        })
        .collect();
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
    let mut files = draw(&fig, &out.join("fig4"))?;
    files.push(csv);
    Ok(files)
}

/// Writes `fig4` alone (for `skidpad tire`).
pub fn render_fig4(out: &Path) -> Result<Vec<PathBuf>, PaperError> {
    fig4(&crate::fig4(), out)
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

fn status_text(r: &CarRun) -> String {
    match &r.status {
        RunStatus::Completed => "no".into(),
        RunStatus::LostControl { t } => format!("no (|β| > 10° from t = {t:.3} s)"),
        RunStatus::Spun { t } => format!("**yes, at t = {t:.3} s**"),
        RunStatus::Failed { t, reason } => format!("failed at t = {t:.3} s: {reason}"),
    }
}

fn table(s: &mut String, rows: &[Shown]) {
    let _ = writeln!(s, "| run | spun | t_final [s] | final β [rad] | final r [rad/s] | peak δ_f [rad] | RMS β − β_m [rad] | RMS r − r_m [rad/s] | RHS evals |\n|---|---|---|---|---|---|---|---|---|");
    for sh in rows {
        let r = &sh.run;
        let (b, rr) = (r.final_beta(), r.final_r());
        let (eb, er) = r
            .rms_tracking
            .map(|t| (format!("{:.2e}", t.beta), format!("{:.2e}", t.r)))
            .unwrap_or(("—".into(), "—".into()));
        let _ = writeln!(
            s,
            "| {} | {} | {:.3} | {b:+.5} | {rr:+.5} | {:.5} | {eb} | {er} | {} |",
            sh.label,
            status_text(r),
            r.t_final,
            r.peak_delta_f,
            r.stats.rhs_evals
        );
    }
}

fn save(
    out: &Path,
    stem: &str,
    title: &str,
    rows: &[Shown],
    files: &mut Vec<PathBuf>,
) -> Result<(), PaperError> {
    for (i, sh) in rows.iter().enumerate() {
        files.push(write_run(out, &format!("{stem}_{}", i + 1), &sh.run)?);
    }
    let pairs: Vec<(&CarRun, String)> = rows.iter().map(|s| (&s.run, s.label.clone())).collect();
    let fig = run_figure(title, &pairs, true);
    files.extend(draw(&fig, &out.join(stem))?);
    Ok(())
}

/// Figures 6–11; appends their report section to `report`.
fn closed_loop_figures(
    paper: &Paper,
    out: &Path,
    report: &mut String,
) -> Result<Vec<PathBuf>, PaperError> {
    let mut files = Vec::new();
    let w = DEFAULT_WEIGHTS;
    let _ = writeln!(
        report,
        "\n## Closed loop: MCS active steering (Figs. 6–11)\n"
    );
    let _ = writeln!(report, "MCS weights (the paper gives none): α = {:e}, β_w = {:e}, σ = {} (no leakage), Q = I, initial gains 0. Integrator DOP853, rtol 1e-8, atol 1e-10. All runs start at rest on the straight with the step applied at t = 0. RMS tracking errors compare the physical β, r with the reference model's (for the linear canonical reference mapped back with its linear rear tyre).\n", w.alpha, w.beta_w, w.sigma);

    // Fig. 6: paths at δ = 0.03.
    let rows6 = &paper.fig6.runs;
    for (i, sh) in rows6.iter().enumerate() {
        files.push(write_run(out, &format!("fig6_{}", i + 1), &sh.run)?);
    }
    let mut path = Panel {
        title: "ground-plane paths, step steer δ = 0.03 rad, 6 s".into(),
        x_label: "X [m]".into(),
        y_label: "Y [m]".into(),
        ..Default::default()
    };
    for (i, sh) in rows6.iter().enumerate() {
        let s = &sh.run.series;
        path.series.push(Series {
            label: Some(sh.label.clone()),
            points: s.x.iter().copied().zip(s.y.iter().copied()).collect(),
            style: LineStyle::solid(i),
        });
        if let RunStatus::Spun { .. } = sh.run.status {
            path.markers.push(Marker {
                at: (*s.x.last().unwrap_or(&0.0), *s.y.last().unwrap_or(&0.0)),
                text: " spins".into(),
                color: i,
            });
        }
    }
    files.extend(draw(
        &Figure {
            title: "Fig. 6 — paths of the car at δ = 0.03 rad".into(),
            panels: vec![path],
            columns: 1,
            size: (1000, 800),
        },
        &out.join("fig6"),
    )?);
    let _ = writeln!(
        report,
        "### Fig. 6 — paths at δ = 0.03 rad (`fig6.*`, `fig6_*.csv`)\n"
    );
    table(report, rows6);
    {
        let car = Car::paper(Road::Low);
        let amax = (car.tyres.front.d + car.tyres.rear.d) / car.vehicle.mass;
        let rmax = amax / car.vehicle.speed;
        let r_hfr = rows6[0].run.final_r();
        let r_mcs = rows6[3].run.final_r();
        let _ = writeln!(report, "\nThe uncontrolled low-friction car spins (|β| reaches π/2) at t = {}, so the runs of this figure last 6 s (the paper plots paths without a time axis). With MCS the low-friction car does not spin and holds a steady turn, **but it does not follow the high-friction car's path** as the paper's Fig. 6 suggests: that path needs a yaw rate r = {r_hfr:.4} rad/s, i.e. a lateral acceleration V r = {:.3} m/s², while the low-friction tyres can give at most (D_f + D_r)/m = {amax:.3} m/s² (r ≤ {rmax:.4} rad/s at 20 m/s) — no controller can make up the difference. The controlled car settles at r = {r_mcs:.4} rad/s on a wider circle. This is a physical bound of Table 2's low-friction tyres, not a shortfall of the controller.\n",
            match rows6[1].run.status { RunStatus::Spun { t } => format!("{t:.3} s"), _ => "— (it did not spin in 6 s)".into() },
            r_hfr * car.vehicle.speed);
    }

    // Fig. 7: closed-loop steady states.
    files.extend(fig7(&paper.fig7, out, report)?);

    // Figs. 8, 9: δ = 0.02 / 0.04, linear vs nonlinear reference.
    let mut cmp: Vec<(&CarRun, &CarRun)> = Vec::new();
    for (fig, f) in [(8, &paper.fig8), (9, &paper.fig9)] {
        let (d, rows) = (f.delta, &f.runs);
        save(
            out,
            &format!("fig{fig}"),
            &format!(
                "Fig. {fig} — step steer δ = {d} rad: linear vs nonlinear reference (real plant)"
            ),
            rows,
            &mut files,
        )?;
        let _ = writeln!(report, "### Fig. {fig} — δ = {d} rad, linear vs nonlinear reference, real plant (`fig{fig}.*`)\n");
        table(report, rows);
        let _ = writeln!(report);
        cmp.push((&rows[1].run, &rows[2].run));
    }
    {
        let (l2, n2) = cmp[0];
        let (l4, n4) = cmp[1];
        let rms = |r: &CarRun| {
            r.rms_tracking
                .map(|t| (t.beta, t.r))
                .unwrap_or((f64::NAN, f64::NAN))
        };
        let verdict = |ok: bool| if ok { "agrees" } else { "**differs**" };
        let b_ok = rms(n2).0 < rms(l2).0;
        let r_ok = rms(l2).1 < rms(n2).1;
        let spike_ok = l4.peak_delta_f < n4.peak_delta_f;
        let _ = writeln!(report, "Against the paper's statements: (1) at δ = 0.02 the nonlinear reference tracks β better (RMS {:.2e} vs {:.2e} rad) — {}; (2) the linear reference tracks r better ({:.2e} vs {:.2e} rad/s) — {}; (3) at δ = 0.04 the linear reference gives the smaller δ_f spike ({:.4} vs {:.4} rad) — {}. The weights α, β_w and Q are not given in the paper and set both spike and tracking, which is the likely cause of any difference. The nonlinear reference is the high-friction car itself, and MCS makes the plant's rear slip angle α_r follow that car's; the low-friction rear tyre gives less force at the same slip, hence the lower yaw rate. At δ = 0.04 neither reference's yaw rate can be reached (the rear tyre saturates), so r stays below r_m: the yaw rate is bounded by the tyres' peak forces, as the paper notes.\n",
            rms(n2).0, rms(l2).0, verdict(b_ok), rms(l2).1, rms(n2).1, verdict(r_ok), l4.peak_delta_f, n4.peak_delta_f, verdict(spike_ok));
    }

    // Fig. 10: simplified vs real plant at δ = 0.03.
    let rows10 = &paper.fig10.runs;
    save(
        out,
        "fig10",
        "Fig. 10 — δ = 0.03 rad: MCS designed on (10), simplified vs real plant",
        rows10,
        &mut files,
    )?;
    let _ = writeln!(report, "### Fig. 10 — δ = 0.03 rad, controller designed on (10) on the simplified and on the real plant (`fig10.*`)\n");
    table(report, rows10);
    let _ = writeln!(report, "\nRemoving the ideal mass distribution (J = 3000 instead of m a_f a_r = 2340 kg m²) and the linear front tyre changes the transient little: MCS absorbs the difference, as the paper states.\n");

    // Fig. 11: untransformed plant with tuned C_e.
    let (start, tuned, rows11) = (&paper.fig11.start, &paper.fig11.tuned, &paper.fig11.runs);
    save(
        out,
        "fig11",
        "Fig. 11 — δ = 0.02 rad: canonical MCS vs MCS on the untransformed plant",
        rows11,
        &mut files,
    )?;
    let _ = writeln!(
        report,
        "### Fig. 11 — δ = 0.02 rad, MCS directly on the untransformed plant (`fig11.*`)\n"
    );
    let _ = writeln!(report, "`C_e` tuned by Nelder–Mead (argmin) over its direction at fixed norm ‖[0 1] P‖ = {:.4} of the (β, r) reference (the linearised single-track model with J = m a_f a_r, the twin of the canonical reference), minimising ∫ ((β − β_m)/β_s)² + ((r − r_m)/r_s)² dt over the 4 s δ = 0.02 step: start C_e = [{:.4}, {:.4}], optimum C_e = [{:.4}, {:.4}], cost {:.4}, {} iterations, {} simulations.\n",
        (start[0].hypot(start[1])), start[0], start[1], tuned.c_e[0], tuned.c_e[1], tuned.cost, tuned.iterations, tuned.evaluations);
    table(report, rows11);
    let _ = writeln!(report);
    Ok(files)
}

fn fig7(f7: &Fig7, out: &Path, report: &mut String) -> Result<Vec<PathBuf>, PaperError> {
    let mut files = Vec::new();
    let w = f7.window;
    let open = &f7.open;
    let curves: Vec<(Plant, &Branch, &[SimulatedSteadyState])> = f7
        .closed
        .iter()
        .map(|c| (c.plant, &c.curve, c.simulated.as_slice()))
        .collect();
    for (plant, curve, _) in &curves {
        let p = out.join(format!(
            "fig7_closed_{}.csv",
            if *plant == Plant::Canonical {
                "canonical"
            } else {
                "real"
            }
        ));
        write_branch_csv(curve, &p)?;
        files.push(p);
    }
    let p = out.join("fig7_open.csv");
    write_branch_csv(open, &p)?;
    files.push(p);
    // Physical (β, r) of the canonical curve through the inverse map.
    let can = skidpad_vehicle::Canonical {
        car: Car::paper(Road::Low),
    };
    let mut panels = Vec::new();
    for (k, name, unit) in [(0usize, "β", "β [rad]"), (1, "r", "r [rad/s]")] {
        let mut panel = Panel {
            title: format!("{name} against δ: open loop vs MCS (linear reference)"),
            x_label: "δ [rad]".into(),
            y_label: unit.into(),
            x_range: Some((-w, w)),
            legend: if k == 0 {
                Legend::LowerLeft
            } else {
                Legend::UpperLeft
            },
            ..Default::default()
        };
        let (s, m) = branch_series(open, k, 0, "open loop (LFR)");
        panel.series.extend(s);
        panel.markers.extend(m);
        for (ci, (plant, curve, sims)) in curves.iter().enumerate() {
            let pts: Vec<(f64, f64)> = curve
                .points
                .iter()
                .map(|p| {
                    let (b, r) = if *plant == Plant::Canonical {
                        can.to_single_track(p.state[0], p.state[1], 20.0, 1.0)
                    } else {
                        (p.state[0], p.state[1])
                    };
                    (p.param, if k == 0 { b } else { r })
                })
                .collect();
            let label = format!(
                "closed loop, {} plant",
                if *plant == Plant::Canonical {
                    "canonical"
                } else {
                    "real"
                }
            );
            panel.series.push(Series {
                label: Some(label),
                points: pts,
                style: LineStyle::solid(ci + 1),
            });
            for s in sims.iter().filter(|s| s.stable && s.residual < 1e-5) {
                panel.markers.push(Marker {
                    at: (s.delta, if k == 0 { s.beta } else { s.r }),
                    text: String::new(),
                    color: ci + 1,
                });
            }
        }
        panels.push(panel);
    }
    files.extend(draw(&Figure { title: "Fig. 7 — steady states against δ: open loop and MCS closed loop (markers: simulated, stable)".into(), panels, columns: 2, size: (1400, 560) }, &out.join("fig7"))?);
    let mut rows = Vec::new();
    let _ = writeln!(
        report,
        "### Fig. 7 — closed-loop steady states (`fig7.*`, `fig7_*.csv`)\n"
    );
    let _ = writeln!(report, "Method: the closed-loop equilibria form a manifold (at `y_e = 0` the integral gains stop, and every gain vector with `K_I·x + K_R,I·ρ = δ_f` holds the same plant state), so the steady-state curve is the continuation in δ of the reduced system `F_plant(x; δ_f) = 0`, `C_e (x_m*(δ) − x) = 0` in `(x, δ_f)`, and stability is judged at the gains the loop converges to: a 30 s simulation from rest, then the eigenvalues of the closed-loop Jacobian (plant, reference and gain states) there, of which two are zero along the gain manifold.\n");
    for (plant, curve, sims) in &curves {
        let lps = curve.special(Label::Lp).count();
        let rmax = curve
            .points
            .iter()
            .map(|p| {
                if *plant == Plant::Canonical {
                    can.to_single_track(p.state[0], p.state[1], 20.0, 1.0).1
                } else {
                    p.state[1]
                }
            })
            .fold(0.0_f64, |a, b| a.max(b.abs()));
        let _ = writeln!(report, "- {} plant: continuation over |δ| ≤ {w}: {} points, **{} limit points** ({}); largest |r| on the curve {:.4} rad/s (open loop: the folds sit at |r| = {:.4}).",
            if *plant == Plant::Canonical { "canonical" } else { "real" }, curve.points.len(), lps, curve.stop_summary(), rmax,
            open.special(Label::Lp).map(|s| s.state[1].abs()).fold(0.0, f64::max));
        for s in sims.iter() {
            rows.push((*plant, s.clone()));
        }
    }
    let _ = writeln!(report, "\n| plant | δ [rad] | β [rad] | r [rad/s] | δ_f [rad] | residual ‖F‖ | zero eigenvalues | max Re λ of the others | stable | distance to curve |\n|---|---|---|---|---|---|---|---|---|---|");
    for (plant, s) in &rows {
        let maxre = s
            .eigenvalues
            .iter()
            .filter(|e| e.re.hypot(e.im) >= 1e-6)
            .map(|e| e.re)
            .fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(
            report,
            "| {} | {:+.2} | {:+.5} | {:+.5} | {:+.5} | {:.1e} | {} | {:.4} | {} | {:.1e} |",
            if *plant == Plant::Canonical {
                "canonical"
            } else {
                "real"
            },
            s.delta,
            s.beta,
            s.r,
            s.delta_f,
            s.residual,
            s.zero_eigenvalues,
            maxre,
            if s.residual < 1e-5 {
                if s.stable {
                    "yes"
                } else {
                    "no"
                }
            } else {
                "not settled in 30 s"
            },
            s.curve_distance
        );
    }
    let unsettled: Vec<String> = rows
        .iter()
        .filter(|(_, s)| s.residual >= 1e-5)
        .map(|(p, s)| format!("{:?} plant at δ = {:+.2}", p, s.delta))
        .collect();
    if !unsettled.is_empty() {
        let _ = writeln!(report, "\nNot settled from rest within 30 s: {}. There the driver asks for a reference yaw rate far beyond what the low-friction tyres can give; the integral gains wind up and δ_f grows without bound — the steady state on the curve exists, but the loop started from rest does not reach it. The paper claims stability for all steer angles; with our weights that holds on the canonical plant over |δ| ≤ 0.06 and on the real plant where listed as stable above. σ-modification (`--sigma`) bounds the gains at the price of a tracking offset.", unsettled.join(", "));
    }
    let _ = writeln!(report, "\nNo fold is left in the closed loop; the steady yaw rate grows past the open loop's fold value and then levels off, bounded by the tyres' peak forces.\n");
    Ok(files)
}
/// "Beyond the paper": stability maps (fold curves) in (δ, V) and (δ, μ) for both roads.
fn beyond(paper: &Paper, out: &Path, report: &mut String) -> Result<Vec<PathBuf>, PaperError> {
    let mut files = Vec::new();
    let _ = writeln!(report, "\n## Beyond the paper\n");
    let _ = writeln!(
        report,
        "### Stability maps: fold curves in two parameters (`map_speed.*`, `map_mu.*`)\n"
    );
    let _ = writeln!(report, "Each limit point of the one-parameter diagram at V = 20 m/s, μ = 1 is continued in a second parameter as the branch of the Moore–Spence system (F = 0, F_x v = 0, cᵀv = 1) with exact AD Jacobians; between the ± pair of curves the car has a stable steady state connected to straight-ahead driving, outside it has none. Cusp (CP) and Bogdanov–Takens (BT) points are monitored on each curve.\n");
    for second in [Param::Speed, Param::Mu] {
        let mut all = Vec::new();
        for map in paper.maps.iter().filter(|m| m.second == second) {
            let (road, curves) = (map.road, &map.curves);
            files.extend(write_curves(
                out,
                &format!("map_{}_{}", second.as_str(), road.as_str()),
                curves,
            )?);
            let _ = writeln!(
                report,
                "- {} in (δ, {}): {} curves, {} points, {} CP/BT points; stop: {}.",
                road.long_name(),
                second.as_str(),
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
                let samples: &[f64] = if second == Param::Speed {
                    &[5.0, 10.0, 20.0, 30.0, 40.0, 60.0]
                } else {
                    &[0.2, 0.5, 0.8, 1.0, 1.2, 1.5]
                };
                for &v in samples {
                    let at = skidpad_core::interp::first_at(
                        &c.points,
                        |p| p.params[1],
                        |p| p.params[0],
                        v,
                    );
                    if let Some(d) = at {
                        let _ = write!(rows, " {} = {v}: |δ| < {:.4};", second.as_str(), d.abs());
                    }
                }
            }
            let _ = writeln!(report, "  stable steady states for{rows}");
            all.push((curves, road));
        }
        let named: Vec<(&[FoldCurve], String)> = all
            .iter()
            .map(|(c, r)| (c.as_slice(), r.as_str().to_uppercase()))
            .collect();
        let fig = skidpad_output::map_figure(
            &format!(
                "Stability boundary in (δ, {}), real plant (1)-(3)",
                second.as_str()
            ),
            &named,
            second,
        );
        files.extend(draw(&fig, &out.join(format!("map_{}", second.as_str())))?);
    }
    let _ = writeln!(
        report,
        "\nThe closed loop has no fold (Fig. 7), so it has no such boundary on these windows.\n"
    );
    files.extend(robustness(paper, out, report)?);
    // Phase portrait.
    let car = Car::paper(Road::Low);
    let (pt, delta) = (&paper.portrait.portrait, paper.portrait.delta);
    files.extend(draw(
        &portrait_figure(pt, &VehicleModel::new(car, ModelKind::Full), delta),
        &out.join("portrait"),
    )?);
    let coarse = &paper.portrait.coarse;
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
    let _ = writeln!(report, "\nThe basin of the stable focus is bounded by the stable manifolds (separatrices) of the two saddles; inside the window β ∈ [−0.3, 0.3], r ∈ [−0.6, 0.6] it covers {:.2} % (area {:.5} rad²/s) on an 80 × 80 grid of initial states, {:.2} % on 40 × 40. A car pushed outside it (for instance by a large β at moderate r) does not come back to the steady turn even though the steer is below the fold.\n", 100.0 * pt.basin.fraction, pt.basin.area, 100.0 * coarse.fraction);
    Ok(files)
}

/// Writes sweep rows under their design's header, atomically.
fn write_rows(path: &Path, design: &Design, rows: &[Row]) -> Result<(), PaperError> {
    let mut text = header(design);
    text.push('\n');
    for r in rows {
        text.push_str(&r.csv());
        text.push('\n');
    }
    write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// The robustness study and the brute-force spin map.
fn robustness(paper: &Paper, out: &Path, report: &mut String) -> Result<Vec<PathBuf>, PaperError> {
    let mut files = Vec::new();
    let study = &paper.robustness;
    let n = study.design.len();
    let _ = writeln!(
        report,
        "### Robustness of MCS with fixed weights (`robustness_open.csv`, `robustness_mcs.csv`)\n"
    );
    let _ = writeln!(report, "{n} seeded Monte Carlo cars (seed 2003): mass and yaw inertia ±20 %, friction scale ±30 %, speed 10–40 m/s, each given the δ = 0.03 rad step for 6 s from rest on the low-friction road; the controller (real plant, linear reference, weights α = {:e}, β_w = {:e}) is designed once on the nominal car at 20 m/s and not retuned.\n", skidpad_steer::DEFAULT_WEIGHTS.alpha, skidpad_steer::DEFAULT_WEIGHTS.beta_w);
    let _ = writeln!(report, "| loop | runs | spun | share spun | failed | median spin time [s] |\n|---|---|---|---|---|---|");
    for (name, file, rows) in [
        ("open loop", "open", &study.open),
        ("MCS", "mcs", &study.mcs),
    ] {
        let p = out.join(format!("robustness_{file}.csv"));
        write_rows(&p, &study.design, rows)?;
        files.push(p);
        let sum = LoopSummary::of(rows);
        let median = sum
            .median_spin_time
            .map(|t| format!("{t:.2}"))
            .unwrap_or("—".into());
        let _ = writeln!(
            report,
            "| {name} | {n} | {} | {:.1} % | {} | {median} |",
            sum.spun,
            100.0 * sum.spun as f64 / n as f64,
            sum.failed
        );
    }

    // Brute-force spin map over (δ, V) against the fold curve.
    let map = &paper.spin_map;
    let (nd, nv) = match &map.grid {
        Design::Grid(g) => (g[0].3, g[1].3),
        Design::MonteCarlo { .. } => (0, 0),
    };
    let p = out.join("spin_map.csv");
    write_rows(&p, &map.grid, &map.rows)?;
    files.push(p);
    let c = map.counts;
    let (beyond_spun, beyond_kept, inside_spun, inside_kept) =
        (c.beyond_spun, c.beyond_kept, c.inside_spun, c.inside_kept);
    let mut panel = Panel {
        title: "step steer from rest, 10 s: spun (orange) or not (blue); line: fold curve".into(),
        x_label: "V [m/s]".into(),
        y_label: "δ [rad]".into(),
        ..Default::default()
    };
    for r in &map.rows {
        let (d, v) = (r.values[0], r.values[1]);
        let spun = r.status == skidpad_study::sweep::RowStatus::Spun;
        panel.markers.push(Marker {
            at: (v, d),
            text: String::new(),
            color: if spun { 1 } else { 0 },
        });
    }
    panel.series.push(Series {
        label: Some("fold curve (LP)".into()),
        points: map
            .fold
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
    files.extend(draw(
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
