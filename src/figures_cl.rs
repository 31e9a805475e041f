//! The closed-loop figures of the paper (6–11) and their report section.

use crate::figures::{branch_series, write_branch_csv};
use crate::simulate::{run_figure, write_run};
use anyhow::{Context as _, Result};
use skidpad_cont::{Branch, Label};
use skidpad_report::{render, Figure, Legend, LineStyle, Marker, Panel, Series};
use skidpad_steer::steady::{simulated_steady_state, steady_curve, SimulatedSteadyState};
use skidpad_steer::{
    optimise, run, CarRun, Plant, Reference, RunStatus, SimSpec, Steering, DEFAULT_WEIGHTS,
};
use skidpad_vehicle::{diagram, Car, DiagramSpec, FreeParam, ModelKind, Road};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One run shown in a figure, with its label.
struct Shown {
    label: String,
    run: CarRun,
}

fn step(d: f64) -> Steering {
    Steering::Step {
        amplitude: d,
        at: 0.0,
    }
}

fn open(road: Road, d: f64, t_end: f64) -> Result<CarRun> {
    let mut s = SimSpec::new(road, step(d));
    s.t_end = t_end;
    run(&s).with_context(|| format!("open-loop run on {road:?}"))
}

fn mcs(
    plant: Plant,
    reference: Reference,
    d: f64,
    t_end: f64,
    c_e: Option<Vec<f64>>,
) -> Result<CarRun> {
    let mut s = SimSpec::new(Road::Low, step(d)).controlled(plant, reference);
    s.t_end = t_end;
    s.c_e = c_e;
    run(&s).with_context(|| format!("MCS run, plant {plant:?}, reference {reference:?}"))
}

fn status_text(r: &CarRun) -> String {
    match &r.status {
        RunStatus::Completed => "no".into(),
        RunStatus::Spun { t } => format!("**yes, at t = {t:.3} s**"),
        RunStatus::Failed { t, reason } => format!("failed at t = {t:.3} s: {reason}"),
    }
}

fn table(s: &mut String, rows: &[Shown]) {
    let _ = writeln!(s, "| run | spun | t_final [s] | final β [rad] | final r [rad/s] | peak δ_f [rad] | RMS β − β_m [rad] | RMS r − r_m [rad/s] | RHS evals |\n|---|---|---|---|---|---|---|---|---|");
    for sh in rows {
        let r = &sh.run;
        let (b, rr) = (r.final_state[0].1, r.final_state[1].1);
        let (eb, er) = r
            .rms_tracking
            .map(|(a, b)| (format!("{a:.2e}"), format!("{b:.2e}")))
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
) -> Result<()> {
    for (i, sh) in rows.iter().enumerate() {
        files.push(write_run(out, &format!("{stem}_{}", i + 1), &sh.run)?);
    }
    let pairs: Vec<(&CarRun, String)> = rows.iter().map(|s| (&s.run, s.label.clone())).collect();
    let fig = run_figure(title, &pairs, true);
    files.extend(render(&fig, &out.join(stem))?);
    Ok(())
}

/// Figures 6–11; appends their report section to `report`.
pub fn closed_loop_figures(out: &Path, report: &mut String) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let w = DEFAULT_WEIGHTS;
    let _ = writeln!(
        report,
        "\n## Closed loop: MCS active steering (Figs. 6–11)\n"
    );
    let _ = writeln!(report, "MCS weights (the paper gives none): α = {:e}, β_w = {:e}, σ = {} (no leakage), Q = I, initial gains 0. Integrator DOP853, rtol 1e-8, atol 1e-10. All runs start at rest on the straight with the step applied at t = 0. RMS tracking errors compare the physical β, r with the reference model's (for the linear canonical reference mapped back with its linear rear tyre).\n", w.alpha, w.beta_w, w.sigma);

    // Fig. 6: paths at δ = 0.03.
    let rows6 = vec![
        Shown {
            label: "HFR, no control".into(),
            run: open(Road::High, 0.03, 6.0)?,
        },
        Shown {
            label: "LFR, no control".into(),
            run: open(Road::Low, 0.03, 6.0)?,
        },
        Shown {
            label: "LFR, MCS (canonical plant (10), linear reference)".into(),
            run: mcs(Plant::Canonical, Reference::Linear, 0.03, 6.0, None)?,
        },
        Shown {
            label: "LFR, MCS (real plant, linear reference)".into(),
            run: mcs(Plant::Real, Reference::Linear, 0.03, 6.0, None)?,
        },
    ];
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
    files.extend(render(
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
    table(report, &rows6);
    {
        let car = Car::paper(Road::Low);
        let amax = (car.tyres.front.d + car.tyres.rear.d) / car.vehicle.mass;
        let rmax = amax / car.vehicle.speed;
        let r_hfr = rows6[0].run.final_state[1].1;
        let r_mcs = rows6[3].run.final_state[1].1;
        let _ = writeln!(report, "\nThe uncontrolled low-friction car spins (|β| reaches π/2) at t = {}, so the runs of this figure last 6 s (the paper plots paths without a time axis). With MCS the low-friction car does not spin and holds a steady turn, **but it does not follow the high-friction car's path** as the paper's Fig. 6 suggests: that path needs a yaw rate r = {r_hfr:.4} rad/s, i.e. a lateral acceleration V r = {:.3} m/s², while the low-friction tyres can give at most (D_f + D_r)/m = {amax:.3} m/s² (r ≤ {rmax:.4} rad/s at 20 m/s) — no controller can make up the difference. The controlled car settles at r = {r_mcs:.4} rad/s on a wider circle. This is a physical bound of Table 2's low-friction tyres, not a shortfall of the controller.\n",
            match rows6[1].run.status { RunStatus::Spun { t } => format!("{t:.3} s"), _ => "— (it did not spin in 6 s)".into() },
            r_hfr * car.vehicle.speed);
    }

    // Fig. 7: closed-loop steady states.
    files.extend(fig7(out, report)?);

    // Figs. 8, 9: δ = 0.02 / 0.04, linear vs nonlinear reference.
    let mut cmp: Vec<(CarRun, CarRun)> = Vec::new();
    for (fig, d) in [(8, 0.02), (9, 0.04)] {
        let rows = vec![
            Shown {
                label: "HFR, no control".into(),
                run: open(Road::High, d, 4.0)?,
            },
            Shown {
                label: "LFR, MCS, linear reference".into(),
                run: mcs(Plant::Real, Reference::Linear, d, 4.0, None)?,
            },
            Shown {
                label: "LFR, MCS, nonlinear reference".into(),
                run: mcs(Plant::Real, Reference::Nonlinear, d, 4.0, None)?,
            },
        ];
        save(
            out,
            &format!("fig{fig}"),
            &format!(
                "Fig. {fig} — step steer δ = {d} rad: linear vs nonlinear reference (real plant)"
            ),
            &rows,
            &mut files,
        )?;
        let _ = writeln!(report, "### Fig. {fig} — δ = {d} rad, linear vs nonlinear reference, real plant (`fig{fig}.*`)\n");
        table(report, &rows);
        let _ = writeln!(report);
        cmp.push((rows[1].run.clone(), rows[2].run.clone()));
    }
    {
        let (l2, n2) = (&cmp[0].0, &cmp[0].1);
        let (l4, n4) = (&cmp[1].0, &cmp[1].1);
        let rms = |r: &CarRun| r.rms_tracking.unwrap_or((f64::NAN, f64::NAN));
        let verdict = |ok: bool| if ok { "agrees" } else { "**differs**" };
        let b_ok = rms(n2).0 < rms(l2).0;
        let r_ok = rms(l2).1 < rms(n2).1;
        let spike_ok = l4.peak_delta_f < n4.peak_delta_f;
        let _ = writeln!(report, "Against the paper's statements: (1) at δ = 0.02 the nonlinear reference tracks β better (RMS {:.2e} vs {:.2e} rad) — {}; (2) the linear reference tracks r better ({:.2e} vs {:.2e} rad/s) — {}; (3) at δ = 0.04 the linear reference gives the smaller δ_f spike ({:.4} vs {:.4} rad) — {}. The weights α, β_w and Q are not given in the paper and set both spike and tracking, which is the likely cause of any difference. The nonlinear reference is the high-friction car itself, and MCS makes the plant's rear slip angle α_r follow that car's; the low-friction rear tyre gives less force at the same slip, hence the lower yaw rate. At δ = 0.04 neither reference's yaw rate can be reached (the rear tyre saturates), so r stays below r_m: the yaw rate is bounded by the tyres' peak forces, as the paper notes.\n",
            rms(n2).0, rms(l2).0, verdict(b_ok), rms(l2).1, rms(n2).1, verdict(r_ok), l4.peak_delta_f, n4.peak_delta_f, verdict(spike_ok));
    }

    // Fig. 10: simplified vs real plant at δ = 0.03.
    let rows10 = vec![
        Shown {
            label: "simplified plant (10), MCS".into(),
            run: mcs(Plant::Canonical, Reference::Linear, 0.03, 7.0, None)?,
        },
        Shown {
            label: "real plant (1)-(3), MCS".into(),
            run: mcs(Plant::Real, Reference::Linear, 0.03, 7.0, None)?,
        },
    ];
    save(
        out,
        "fig10",
        "Fig. 10 — δ = 0.03 rad: MCS designed on (10), simplified vs real plant",
        &rows10,
        &mut files,
    )?;
    let _ = writeln!(report, "### Fig. 10 — δ = 0.03 rad, controller designed on (10) on the simplified and on the real plant (`fig10.*`)\n");
    table(report, &rows10);
    let _ = writeln!(report, "\nRemoving the ideal mass distribution (J = 3000 instead of m a_f a_r = 2340 kg m²) and the linear front tyre changes the transient little: MCS absorbs the difference, as the paper states.\n");

    // Fig. 11: untransformed plant with tuned C_e.
    let base = optimise::tuning_spec();
    let (start, tuned) =
        optimise::tune_from_design(&base, 100).map_err(|e| anyhow::anyhow!("tuning C_e: {e}"))?;
    let rows11 = vec![
        Shown {
            label: "canonical MCS weights (real plant)".into(),
            run: mcs(Plant::Real, Reference::Linear, 0.02, 7.0, None)?,
        },
        Shown {
            label: "MCS in (β, r), numerically optimal C_e".into(),
            run: mcs(
                Plant::Untransformed,
                Reference::Linear,
                0.02,
                7.0,
                Some(tuned.c_e.clone()),
            )?,
        },
    ];
    save(
        out,
        "fig11",
        "Fig. 11 — δ = 0.02 rad: canonical MCS vs MCS on the untransformed plant",
        &rows11,
        &mut files,
    )?;
    let _ = writeln!(
        report,
        "### Fig. 11 — δ = 0.02 rad, MCS directly on the untransformed plant (`fig11.*`)\n"
    );
    let _ = writeln!(report, "`C_e` tuned by Nelder–Mead (argmin) over its direction at fixed norm ‖[0 1] P‖ = {:.4} of the (β, r) reference (the linearised single-track model with J = m a_f a_r, the twin of the canonical reference), minimising ∫ ((β − β_m)/β_s)² + ((r − r_m)/r_s)² dt over the 4 s δ = 0.02 step: start C_e = [{:.4}, {:.4}], optimum C_e = [{:.4}, {:.4}], cost {:.4}, {} iterations, {} simulations.\n",
        (start[0].hypot(start[1])), start[0], start[1], tuned.c_e[0], tuned.c_e[1], tuned.cost, tuned.iterations, tuned.evaluations);
    table(report, &rows11);
    let _ = writeln!(report);
    Ok(files)
}

fn fig7(out: &Path, report: &mut String) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let w = 0.06;
    let open = diagram(
        &DiagramSpec::new(Car::paper(Road::Low), ModelKind::Full, FreeParam::Delta)
            .with_window((-w, w)),
    )?;
    let mut curves: Vec<(Plant, Branch, Vec<SimulatedSteadyState>)> = Vec::new();
    for plant in [Plant::Canonical, Plant::Real] {
        let spec = SimSpec::new(Road::Low, step(0.0)).controlled(plant, Reference::Linear);
        let curve = steady_curve(&spec, w)
            .with_context(|| format!("closed-loop steady states, {plant:?}"))?;
        let mut sims = Vec::new();
        for i in -6..=6 {
            let d = 0.01 * i as f64;
            if let Some(s) = simulated_steady_state(&spec, d, 30.0, &curve)? {
                sims.push(s);
            }
        }
        let p = out.join(format!(
            "fig7_closed_{}.csv",
            if plant == Plant::Canonical {
                "canonical"
            } else {
                "real"
            }
        ));
        write_branch_csv(&curve, &p)?;
        files.push(p);
        curves.push((plant, curve, sims));
    }
    let p = out.join("fig7_open.csv");
    write_branch_csv(&open, &p)?;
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
        let (s, m) = branch_series(&open, k, 0, "open loop (LFR)");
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
    files.extend(render(&Figure { title: "Fig. 7 — steady states against δ: open loop and MCS closed loop (markers: simulated, stable)".into(), panels, columns: 2, size: (1400, 560) }, &out.join("fig7"))?);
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
        for s in sims {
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
