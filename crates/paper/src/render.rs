//! Figures, CSV data and `report.md` from the results of [`crate::compute`].

use crate::claims::{claims, rear_axle_yaw_rate_bound, Verdict};
use crate::{Fig4, Fig7, Paper, PaperError, Shown};
use skidpad_cont::{Branch, FoldCurve, Label};
use skidpad_output::{
    branch_series, diagram_figure, portrait_figure, run_figure, write_branch_csv, write_curves,
    write_run,
};
use skidpad_report::ReportError;
use skidpad_report::{
    write_atomic, write_csv, write_table, Figure, Key, LineStyle, Marker, MarkerShape, Panel,
    Series, Value, DOUBLE_COLUMN, SINGLE_COLUMN,
};
use skidpad_steer::steady::SimulatedSteadyState;
use skidpad_steer::{CarRun, Plant, RunStatus, DEFAULT_WEIGHTS};
use skidpad_study::sweep::{header, Design, Row};
use skidpad_study::LoopSummary;
use skidpad_vehicle::Actuator;
use skidpad_vehicle::{Car, ModelKind, Param, Road, VehicleModel};
use std::cell::RefCell;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Writes every figure (SVG, PNG), its data (CSV) and `report.md` into `out` (which must
/// exist); returns the files written, in order.
pub fn render(paper: &Paper, out: &Path) -> Result<Vec<PathBuf>, PaperError> {
    Ok(render_recorded(paper, out)?.0)
}

/// Where figures go: a folder, and the record of every figure drawn into it.
struct Out<'a> {
    dir: &'a Path,
    figures: RefCell<Vec<(PathBuf, Figure)>>,
}

impl std::ops::Deref for Out<'_> {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.dir
    }
}

impl Out<'_> {
    fn draw(&self, fig: &Figure, stem: &Path) -> Result<Vec<PathBuf>, ReportError> {
        let files = skidpad_report::render(fig, stem)?;
        self.figures
            .borrow_mut()
            .push((stem.to_path_buf(), fig.clone()));
        Ok(files)
    }
}

/// [`render`], also returning every figure as drawn with its file stem (to check figures from
/// their own geometry with [`skidpad_report::layout`]).
#[allow(clippy::type_complexity)]
pub fn render_recorded(
    paper: &Paper,
    dir: &Path,
) -> Result<(Vec<PathBuf>, Vec<(PathBuf, Figure)>), PaperError> {
    let out = &Out {
        dir,
        figures: RefCell::new(Vec::new()),
    };
    let files = render_into(paper, out)?;
    Ok((files, out.figures.take()))
}

fn render_into(paper: &Paper, out: &Out<'_>) -> Result<Vec<PathBuf>, PaperError> {
    let mut files = Vec::new();
    // Fig. 2: open-loop diagrams of the real plant on both roads.
    let (lfr, hfr) = (&paper.fig2.lfr, &paper.fig2.hfr);
    for (b, road) in [(lfr, Road::Low), (hfr, Road::High)] {
        let p = out.join(format!("fig2_{}.csv", road.as_str()));
        write_branch_csv(b, &p)?;
        files.push(p);
    }
    let fig2 = diagram_figure(
        "Fig. 2 — paper car, real plant (1)–(3): equilibria against δ, LFR and HFR",
        &[(lfr, "LFR".into()), (hfr, "HFR".into())],
        Some((-0.06, 0.06)),
    );
    files.extend(out.draw(&fig2, &out.join("fig2"))?);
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
    let mut fig5 = diagram_figure(
        "Fig. 5 — LFR car: models (a), (b), (c) near their folds",
        &named,
        None,
    );
    // The paper's zoom: β on δ ∈ [−0.02, 0], r on [0, 0.02], where the folds of the three
    // models can be told apart; each fold labelled with its model's letter.
    for (k, range) in [(0, (-0.02, 0.0)), (1, (0.0, 0.02))] {
        let p = &mut fig5.panels[k];
        p.x_range = Some(range);
        p.markers.clear();
        for (i, m) in paper.fig5.iter().enumerate() {
            let letter = ["(a)", "(b)", "(c)"][i.min(2)];
            // Nested sizes: folds that coincide stay visible as rings.
            let size = [1.7, 1.25, 0.85][i.min(2)];
            for sp in m.branch.special(Label::Lp) {
                p.markers.push(
                    Marker::new((sp.param, sp.state[k]), format!("LP {letter}"), i).sized(size),
                );
            }
        }
    }
    files.extend(out.draw(&fig5, &out.join("fig5"))?);
    let report = out.join("report.md");
    let b5 = &paper.fig5;
    let rows: Vec<(&str, &str, &Branch)> = vec![
        ("LFR", ModelKind::Full.description(), lfr),
        ("HFR", ModelKind::Full.description(), hfr),
        ("LFR", ModelKind::LinearSlip.description(), &b5[1].branch),
        ("LFR", ModelKind::LinearFront.description(), &b5[2].branch),
        ("LFR", ModelKind::Canonical.description(), &paper.canonical),
    ];
    let mut text = report_md(paper, &rows);
    files.extend(closed_loop_figures(paper, out, &mut text)?);
    files.extend(beyond(paper, out, &mut text)?);
    write_atomic(&report, text.as_bytes())?;
    files.push(report);
    Ok(files)
}

/// Fig. 4: Magic Formula characteristics, both roads, front and rear.
fn fig4(f: &Fig4, out: &Out<'_>) -> Result<Vec<PathBuf>, PaperError> {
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
        title: "Fig. 4 — Magic Formula lateral forces of Table 2".into(),
        panels,
        columns: 2,
        size: (DOUBLE_COLUMN, 430),
        key: Vec::new(),
    };
    let mut files = out.draw(&fig, &out.join("fig4"))?;
    files.push(csv);
    Ok(files)
}

/// Writes `fig4` alone (for `skidpad tire`).
pub fn render_fig4(dir: &Path) -> Result<Vec<PathBuf>, PaperError> {
    let out = Out {
        dir,
        figures: RefCell::new(Vec::new()),
    };
    fig4(&crate::fig4(), &out)
}

/// Every figure `skidpad paper` writes: number, files, content.
const FIGURES: &[(&str, &str, &str)] = &[
    ("Fig. 2", "`fig2.*`, `fig2_lfr.csv`, `fig2_hfr.csv`", "open-loop β(δ), r(δ) of the real plant on both roads; dashed unstable, LPs marked"),
    ("Fig. 4", "`fig4.*`, `fig4.csv`", "Magic Formula F_f(α), F_r(α), both roads"),
    ("Fig. 5", "`fig5.*`, `fig5_*.csv`", "models (a), (b), (c) on the low-friction road, zoomed on the folds as in the paper"),
    ("Fig. 6", "`fig6.*`, `fig6_*.csv`", "paths at δ = 0.03 rad: HFR and LFR uncontrolled, MCS on plant (10); added: real plant, ideal and limited actuator"),
    ("Fig. 7", "`fig7.*`, `fig7_open.csv`, `fig7_closed_*.csv`, `fig7_simulated.csv`", "steady states against δ: open loop, MCS closed loop (continued), and simulated from rest with their transverse stability, ideal actuator"),
    ("Fig. 7 (limited)", "`fig7_actuator.*`, `fig7_simulated.csv`", "the same with the limited actuator"),
    ("Fig. 8", "`fig8.*`, `fig8_*.csv`", "δ = 0.02 rad: linear vs nonlinear reference on plant (10); added: on the real plant"),
    ("Fig. 9", "`fig9.*`, `fig9_*.csv`", "δ = 0.04 rad: as Fig. 8"),
    ("Fig. 10", "`fig10.*`, `fig10_*.csv`", "δ = 0.03 rad: MCS designed on (10) on plant (10) and on the real plant; added: limited actuator"),
    ("Fig. 11", "`fig11.*`, `fig11_*.csv`", "δ = 0.02 rad: canonical MCS vs MCS in (β, r) with the tuned C_e; added: limited actuator"),
    ("Fig. 11 (cost)", "`fig11_landscape.*`, `fig11_landscape.csv`", "tuning cost and peak front-wheel angle over the direction of C_e"),
    ("maps", "`map_speed.*`, `map_mu.*`, `map_*_*.csv`", "fold curves in (δ, V) and (δ, μ), both roads"),
    ("robustness", "`robustness_*.csv`", "400 seeded cars, open loop and MCS designed on the nominal car"),
    ("spin map", "`spin_map.*`, `spin_map.csv`", "spun or not over (δ, V) against the fold curve"),
    ("portrait", "`portrait.*`", "phase portrait at δ = 0.01 rad with basin and separatrices"),
];

fn report_md(paper: &Paper, rows: &[(&str, &str, &Branch)]) -> String {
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
    let _ = writeln!(s, "Every figure is sized for print (single column 3.5 in, double column 7.16 in; the smallest font 8.2 pt at that size), as SVG and as PNG at 300 px/in. \"Ideal actuator\" marks the paper's assumption that the wheels take any commanded angle at once; \"limited actuator\" the default of skidpad ({} rad lock, {} rad/s, {} s lag).\n", Actuator::DEFAULT.max_angle, Actuator::DEFAULT.max_rate, Actuator::DEFAULT.time_constant);
    let _ = writeln!(s, "| figure | files | content |\n|---|---|---|");
    for (fig, files, what) in FIGURES {
        let _ = writeln!(s, "| {fig} | {files} | {what} |");
    }
    let _ = writeln!(s, "\n## The paper's claims against skidpad\n");
    let _ = writeln!(
        s,
        "Each verdict is computed from this run's results (`skidpad_paper::claims`).\n"
    );
    let _ = writeln!(
        s,
        "| figure | the paper says | skidpad measured | verdict | why |\n|---|---|---|---|---|"
    );
    for c in claims(paper) {
        let v = match c.verdict {
            Verdict::Agrees => "agrees".to_string(),
            other => format!("**{}**", other.as_str()),
        };
        let cell = |t: &str| t.replace('|', "\\|");
        let _ = writeln!(
            s,
            "| {} | {} | {} | {v} | {} |",
            c.figure,
            cell(&c.paper),
            cell(&c.measured),
            cell(&c.why)
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "## Special points\n");
    let _ = writeln!(s, "Limit points (LP) located by Newton on the minimally augmented fold system; `a` is the fold normal-form coefficient (MATCONT convention, null vector oriented with its largest component positive).\n");
    let _ = writeln!(s, "| road | model | label | δ [rad] | state | eigenvalues | a | stability along the branch | paper |\n|---|---|---|---|---|---|---|---|---|");
    let mut labels = Vec::new();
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
                "| {road} | {model} | {} | {:+.12} | {} | {} | {} | {} | {paper} |",
                sp.label,
                sp.param,
                state.join(", "),
                ev.join(", "),
                sp.normal_form
                    .map(|a| format!("{a:.4}"))
                    .unwrap_or_default(),
                skidpad_output::text::stability_change(b, sp),
            );
            let m = skidpad_output::text::meaning(sp);
            if !labels.iter().any(|(_, x)| *x == m) {
                labels.push((sp.label, m));
            }
        }
    }
    let _ = writeln!(s);
    for (label, m) in labels {
        let _ = writeln!(s, "- **{label}** — {m}.");
    }
    let _ = writeln!(s, "\n## Comparison with the paper\n");
    if let Some((_, _, lfr)) = rows.first() {
        let lp: Vec<f64> = lfr.special(Label::Lp).map(|s| s.param).collect();
        let m = lp.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
        let _ = writeln!(s, "- Low-friction road, real plant: saddle-nodes at δ = {} rad. The paper reports δ ≈ ±0.015 rad; our {m:.5} rounds to {m:.3}, so the two differ by {:.5} rad ({:.1} %) — the paper gives its value from a MATCONT diagram without more digits. The fold pair is mirror-symmetric ({}).",
            lp.iter().map(|p| format!("{p:+.6}")).collect::<Vec<_>>().join(" and "),
            m - 0.015, 100.0 * (m - 0.015) / 0.015,
            match lp.iter().sum::<f64>().abs() { 0.0 => "exactly".to_string(), e => format!("to {e:.1e}") });
    }
    if let Some((_, _, hfr)) = rows.get(1) {
        let lp: Vec<f64> = hfr.special(Label::Lp).map(|s| s.param).collect();
        let _ = writeln!(s, "- High-friction road, real plant: saddle-nodes at δ = {} rad, inside Fig. 2's window ±0.06 as in the paper.",
            lp.iter().map(|p| format!("{p:+.6}")).collect::<Vec<_>>().join(" and "));
    }
    let _ = writeln!(s, "- The canonical model (d) has exactly the equilibria of model (c) (equilibria do not depend on J or on the cos β factor), so its folds coincide with (c)'s.");
    let _ = writeln!(s, "- Between the folds the middle branch — the one through straight-ahead driving — is the stable focus; at each fold it meets a saddle branch (one positive eigenvalue) and both end. Past the fold no stable steady state remains, so the uncontrolled car cannot hold a steady turn and spins.\n");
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
    let _ = writeln!(s, "| run | spun / lost control | t_final [s] | final β [rad] | final r [rad/s] | peak δ_f [rad] | RMS β − β_m [rad] | RMS r − r_m [rad/s] | RHS evals |\n|---|---|---|---|---|---|---|---|---|");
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
    out: &Out<'_>,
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
    files.extend(out.draw(&fig, &out.join(stem))?);
    Ok(())
}

fn plant_name(p: Plant) -> &'static str {
    match p {
        Plant::Canonical => "plant (10)",
        Plant::Real => "real plant",
        Plant::Untransformed => "untransformed plant",
    }
}

/// Figures 6–11; appends their report section to `report`.
fn closed_loop_figures(
    paper: &Paper,
    out: &Out<'_>,
    report: &mut String,
) -> Result<Vec<PathBuf>, PaperError> {
    let mut files = Vec::new();
    let w = DEFAULT_WEIGHTS;
    let act = Actuator::DEFAULT;
    let _ = writeln!(
        report,
        "\n## Closed loop: MCS active steering (Figs. 6–11)\n"
    );
    let _ = writeln!(report, "MCS weights (the paper gives none): α = {:e}, β_w = {:e}, σ = {} (no leakage), Q = I, initial gains 0. Integrator DOP853, rtol 1e-8, atol 1e-10. All runs start at rest on the straight with the step applied at t = 0. RMS tracking errors compare the physical β, r with the reference model's (for the linear canonical reference mapped back with its linear rear tyre).\n", w.alpha, w.beta_w, w.sigma);
    let _ = writeln!(report, "The paper's figures assume an **ideal actuator**: the wheels take any commanded angle at once, and runs labelled so may command angles no car can steer (their peak |δ_f| is listed). Runs labelled **limited actuator** steer through skidpad's default actuator: |δ_f| ≤ {} rad, |δ_f'| ≤ {} rad/s, servo lag {} s, with conditional anti-windup of the MCS integral gains. \"Lost control\" means |β| passed 10°; \"spun\" means |β| reached π/2, where the model ends.\n", act.max_angle, act.max_rate, act.time_constant);

    // Fig. 6: paths at δ = 0.03.
    let rows6 = &paper.fig6.runs;
    for (i, sh) in rows6.iter().enumerate() {
        files.push(write_run(out, &format!("fig6_{}", i + 1), &sh.run)?);
    }
    let mut path = Panel {
        title: String::new(),
        x_label: "X [m]".into(),
        y_label: "Y [m]".into(),
        equal_aspect: true,
        ..Default::default()
    };
    let n6 = rows6.len();
    let mut key = Vec::new();
    for (i, sh) in rows6.iter().enumerate() {
        let s = &sh.run.series;
        // The added variants dashed, so the paths they coincide with show between the dashes.
        let mut style = LineStyle::nested(i, i, n6);
        style.dashed = sh.label.starts_with("added");
        path.series.push(Series {
            label: None,
            points: s.x.iter().copied().zip(s.y.iter().copied()).collect(),
            style,
        });
        key.push(Key::line(sh.label.clone(), style));
        if let RunStatus::Spun { .. } = sh.run.status {
            path.markers.push(
                Marker::new(
                    (*s.x.last().unwrap_or(&0.0), *s.y.last().unwrap_or(&0.0)),
                    "spins",
                    i,
                )
                .shape(MarkerShape::Cross),
            );
        }
    }
    files.extend(out.draw(
        &Figure {
            title: "Fig. 6 — paper car, step δ = 0.03 rad for 6 s: paths".into(),
            panels: vec![path],
            columns: 1,
            size: (DOUBLE_COLUMN, 700),
            key,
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
        let bound = rear_axle_yaw_rate_bound(&car);
        let (pf, pr) = car.peak_forces();
        let loose = (pf + pr) / car.vehicle.mass / car.vehicle.speed;
        let r_hfr = rows6[0].run.final_r();
        let r_mcs = rows6[2].run.final_r();
        let _ = writeln!(report, "\nThe uncontrolled low-friction car spins (|β| reaches π/2) at t = {}, so the runs of this figure last 6 s (the paper plots paths without a time axis). With MCS the low-friction car does not spin and holds a steady turn, **but it does not follow the high-friction car's path** as the paper's Fig. 6 suggests: that path needs r = {r_hfr:.4} rad/s. In a steady turn the yaw balance a_f F_f = a_r F_r and the lateral balance m V r = F_f + F_r give r = F_r l/(m a_f V) ≤ μ D_r l/(m a_f V) = **{bound:.4} rad/s** for the low-friction car — the rear axle binds, for the real plant and for plant (10) alike (the looser bound (D_f + D_r)/(m V) = {loose:.4} rad/s never binds). The controlled car settles at r = {r_mcs:.4} rad/s, {:.1} % below that bound, on a wider circle. This is a physical limit of Table 2's low-friction tyres, not a shortfall of the controller.\n",
            match rows6[1].run.status { RunStatus::Spun { t } => format!("{t:.3} s"), _ => "— (it did not spin in 6 s)".into() },
            100.0 * (1.0 - r_mcs / bound));
    }

    // Fig. 7: closed-loop steady states.
    files.extend(fig7(&paper.fig7, out, report)?);

    // Figs. 8, 9: δ = 0.02 / 0.04, linear vs nonlinear reference.
    for (fig, f) in [(8, &paper.fig8), (9, &paper.fig9)] {
        let (d, rows) = (f.delta, &f.runs);
        save(
            out,
            &format!("fig{fig}"),
            &format!("Fig. {fig} — LFR car, step δ = {d} rad: MCS, linear vs nonlinear reference"),
            rows,
            &mut files,
        )?;
        let _ = writeln!(report, "### Fig. {fig} — δ = {d} rad, linear vs nonlinear reference on plant (10), ideal actuator; added: the real plant (`fig{fig}.*`)\n");
        table(report, rows);
        let _ = writeln!(report);
    }
    let _ = writeln!(report, "The verdicts on Figs. 8 and 9 are in the claims table above. The nonlinear reference is the high-friction car itself, and MCS makes the plant's rear slip angle α_r follow that car's; its canonical state contains the reference's rate α_r,m' = −β_m' + a_r r_m'/V, which jumps with the step, so at t = 0 the output error and with it δ_f start away from zero (δ_f(0) < 0 in Figs. 8 and 9), where the linear reference starts at δ_f = 0; the low-friction rear tyre gives less force at the same slip, hence the lower yaw rate. At δ = 0.04 neither reference's yaw rate can be reached (the rear axle bound of Fig. 6), so r stays below r_m.\n");

    // Fig. 10: simplified vs real plant at δ = 0.03.
    let rows10 = &paper.fig10.runs;
    save(
        out,
        "fig10",
        "Fig. 10 — LFR car, step δ = 0.03 rad: MCS designed on (10), simplified vs real plant",
        rows10,
        &mut files,
    )?;
    let _ = writeln!(report, "### Fig. 10 — δ = 0.03 rad, controller designed on (10) on the simplified and on the real plant (`fig10.*`)\n");
    table(report, rows10);
    {
        let (a, b) = (&rows10[0].run, &rows10[1].run);
        let _ = writeln!(report, "\nRemoving the ideal mass distribution (J = 3000 instead of m a_f a_r = 2340 kg m²) and the linear front tyre changes the steady turn little — final r {:.4} vs {:.4} rad/s ({:.2} %) — but the transient asks more of the steering: peak |δ_f| {:.4} vs {:.4} rad ({:+.0} %).\n",
            a.final_r(), b.final_r(), 100.0 * (a.final_r() - b.final_r()).abs() / a.final_r().abs(),
            a.peak_delta_f, b.peak_delta_f, 100.0 * (b.peak_delta_f / a.peak_delta_f - 1.0));
    }

    // Fig. 11: untransformed plant with tuned C_e.
    let f11 = &paper.fig11;
    let (start, tuned, rows11) = (&f11.start, &f11.tuned, &f11.runs);
    save(
        out,
        "fig11",
        "Fig. 11 — LFR car, step δ = 0.02 rad: MCS on the untransformed plant",
        rows11,
        &mut files,
    )?;
    let _ = writeln!(
        report,
        "### Fig. 11 — δ = 0.02 rad, MCS directly on the untransformed plant (`fig11.*`, `fig11_landscape.*`)\n"
    );
    let _ = writeln!(report, "`C_e` tuned by Nelder–Mead (argmin) over its direction θ at fixed norm ‖[0 1] P‖ = {:.4} of the (β, r) reference (the linearised single-track model with J = m a_f a_r, the twin of the canonical reference), minimising the tracking cost Φ = ∫ ((β − β_m)/β_s)² + ((r − r_m)/r_s)² dt over the 4 s δ = 0.02 step, ideal actuator, with the scales β_s = |β_m(4 s)|, r_s = |r_m(4 s)| the reference's final values (so Φ has the unit of time: seconds of unit relative error), and Φ = 10⁶ s for a run that loses control: start C_e = [{:.4}, {:.4}], optimum C_e = [{:.4}, {:.4}], cost {:.4}, {} iterations, {} simulations.\n",
        (start[0].hypot(start[1])), start[0], start[1], tuned.c_e[0], tuned.c_e[1], tuned.cost, tuned.iterations, tuned.evaluations);
    table(report, rows11);
    files.extend(fig11_landscape(paper, out, report)?);
    let _ = writeln!(report, "\nStability region, checked (\"still enlarges the stability region\"): steps held for 7 s with the tuned C_e.\n");
    let _ = writeln!(report, "| δ [rad] | no control: spun? | MCS (β, r), ideal actuator: spun? | peak \\|δ_f\\| [rad] | MCS (β, r), limited actuator: spun? | peak \\|δ_f\\| [rad] | saturated [s] |\n|---|---|---|---|---|---|---|");
    for g in &f11.region {
        let _ = writeln!(
            report,
            "| {} | {} | {} | {:.4} | {} | {:.4} | {:.2} |",
            g.delta,
            status_text(&g.open),
            status_text(&g.ideal),
            g.ideal.peak_delta_f,
            status_text(&g.limited),
            g.limited.peak_delta_f,
            g.limited.saturated_time
        );
    }
    let _ = writeln!(report);
    Ok(files)
}

fn fig11_landscape(
    paper: &Paper,
    out: &Out<'_>,
    report: &mut String,
) -> Result<Vec<PathBuf>, PaperError> {
    let f11 = &paper.fig11;
    let theta_opt = f11.tuned.c_e[1].atan2(f11.tuned.c_e[0]);
    let deg = |t: f64| (t - theta_opt).to_degrees();
    let rows: Vec<Vec<Value>> = f11
        .landscape
        .iter()
        .map(|q| {
            vec![
                Value::Num(q.theta),
                Value::Num(deg(q.theta)),
                Value::Num(q.c_e[0]),
                Value::Num(q.c_e[1]),
                Value::finite_or_missing(q.cost),
                Value::finite_or_missing(q.peak_delta_f),
                Value::Text(q.status.as_ref().map_or("invalid", |s| s.as_str()).into()),
            ]
        })
        .collect();
    let csv = out.join("fig11_landscape.csv");
    write_table(
        &csv,
        &[
            "theta",
            "theta_from_optimum_deg",
            "c1",
            "c2",
            "cost",
            "peak_delta_f",
            "status",
        ],
        rows,
    )?;
    let lock = Actuator::DEFAULT.max_angle;
    let mut cost = Panel {
        title: "tracking cost".into(),
        x_label: "θ − θ* [deg]".into(),
        y_label: "log_{10}(Φ / 1 s)".into(),
        ..Default::default()
    };
    let mut peak = Panel {
        title: "peak front-wheel angle".into(),
        x_label: "θ − θ* [deg]".into(),
        y_label: "log_{10}(peak |δ_f| / 1 rad)".into(),
        ..Default::default()
    };
    // Three kinds of run: held within the lock, held only beyond it, not held.
    let kind = |q: &skidpad_steer::optimise::LandscapePoint| {
        if q.status != Some(RunStatus::Completed) {
            (MarkerShape::Cross, 1)
        } else if q.peak_delta_f > lock {
            (MarkerShape::Open, 4)
        } else {
            (MarkerShape::Filled, 0)
        }
    };
    let ok: Vec<&skidpad_steer::optimise::LandscapePoint> = f11
        .landscape
        .iter()
        .filter(|q| q.status == Some(RunStatus::Completed))
        .collect();
    let ymax = ok
        .iter()
        .map(|q| q.cost.log10())
        .fold(f64::NEG_INFINITY, f64::max);
    // The cost line runs through consecutive held directions only, never across a failure.
    let mut run: Vec<(f64, f64)> = Vec::new();
    for q in &f11.landscape {
        if q.status == Some(RunStatus::Completed) {
            run.push((deg(q.theta), q.cost.log10()));
        } else if !run.is_empty() {
            cost.series.push(Series {
                label: None,
                points: std::mem::take(&mut run),
                style: LineStyle::solid(0),
            });
        }
    }
    if !run.is_empty() {
        cost.series.push(Series {
            label: None,
            points: run,
            style: LineStyle::solid(0),
        });
    }
    for q in &f11.landscape {
        let (shape, color) = kind(q);
        let y = if shape == MarkerShape::Cross {
            ymax
        } else {
            q.cost.log10()
        };
        if shape != MarkerShape::Filled {
            cost.markers
                .push(Marker::new((deg(q.theta), y), "", color).shape(shape));
        }
        if q.peak_delta_f.is_finite() && q.peak_delta_f > 0.0 {
            peak.markers
                .push(Marker::new((deg(q.theta), q.peak_delta_f.log10()), "", color).shape(shape));
        }
    }
    cost.markers.push(
        Marker::new((0.0, f11.tuned.cost.log10()), "", 2)
            .shape(MarkerShape::Square)
            .sized(1.3),
    );
    peak.series.push(Series {
        label: None,
        points: vec![(-180.0, lock.log10()), (180.0, lock.log10())],
        style: LineStyle::dashed(6),
    });
    let key = vec![
        Key::line("Φ of consecutive held directions", LineStyle::solid(0)),
        Key::marker("held, within the lock", MarkerShape::Filled, 0),
        Key::marker(
            format!("held, beyond the {lock} rad lock"),
            MarkerShape::Open,
            4,
        ),
        Key::marker(
            "lost control or spun (Φ = 10⁶ s: top of the cost panel)",
            MarkerShape::Cross,
            1,
        ),
        Key::marker("optimum θ*", MarkerShape::Square, 2),
        Key::line(format!("actuator lock {lock} rad"), LineStyle::dashed(6)),
    ];
    let fig = Figure {
        title: "Fig. 11 — LFR car, MCS in (β, r): tuning cost over the direction of C_e".into(),
        panels: vec![cost, peak],
        columns: 2,
        size: (DOUBLE_COLUMN, 500),
        key,
    };
    let mut files = out.draw(&fig, &out.join("fig11_landscape"))?;
    files.push(csv);
    let count = |want: MarkerShape| f11.landscape.iter().filter(|q| kind(q).0 == want).count();
    let nearest = ok
        .iter()
        .filter(|q| q.peak_delta_f > lock)
        .map(|q| deg(q.theta).abs())
        .fold(f64::INFINITY, f64::min);
    let _ = writeln!(report, "\nCost landscape over θ at the tuned norm, {} directions 3° apart (`fig11_landscape.*`): {} hold the car within the {lock} rad lock, {} hold it only with front-wheel angles beyond the lock, {} lose control or spin; the nearest direction that needs more than the lock lies {} from the optimum θ* = {:.2}°. The optimum is a tracking optimum of the unlimited loop; the claims table and the stability check below say what it does with a real actuator.\n",
        f11.landscape.len(), count(MarkerShape::Filled), count(MarkerShape::Open), count(MarkerShape::Cross),
        if nearest.is_finite() { format!("{nearest:.0}°") } else { "nowhere on the grid".into() }, theta_opt.to_degrees());
    Ok(files)
}

/// Which marker Fig. 7 draws for a simulated steady state.
fn fig7_marker(s: &SimulatedSteadyState, lock: f64) -> MarkerShape {
    if !s.held() {
        MarkerShape::Cross
    } else if s.peak_delta_f > lock {
        MarkerShape::Open
    } else {
        MarkerShape::Filled
    }
}

/// The name of a Fig. 7 marker shape in `fig7_simulated.csv` (held, held beyond the lock, not held).
pub fn fig7_marker_name(m: MarkerShape) -> &'static str {
    match m {
        MarkerShape::Filled => "held",
        MarkerShape::Open => "held_beyond_lock",
        MarkerShape::Cross => "not_held",
        MarkerShape::Square => "square",
    }
}

/// The two Fig. 7 figures, as drawn: with the ideal actuator (`limited = false`) and with the
/// limited one.
pub fn fig7_figure(f7: &Fig7, limited: bool) -> Figure {
    let w = f7.window;
    let lock = f7.limits.max_angle;
    let mut panels = Vec::new();
    for (k, name, unit) in [(0usize, "β", "β [rad]"), (1, "r", "r [rad/s]")] {
        let mut panel = Panel {
            title: format!("{name} against δ"),
            x_label: "δ [rad]".into(),
            y_label: unit.into(),
            x_range: Some((-w, w)),
            ..Default::default()
        };
        let (s, m) = branch_series(&f7.open, k, 0, "open loop");
        panel.series.extend(s.into_iter().map(|mut s| {
            s.label = None;
            s
        }));
        panel.markers.extend(m);
        let n = f7.closed.len();
        for (ci, c) in f7.closed.iter().enumerate() {
            let pts: Vec<(f64, f64)> = c
                .beta_r()
                .into_iter()
                .map(|(d, b, r)| (d, if k == 0 { b } else { r }))
                .collect();
            panel.series.push(Series {
                label: None,
                points: pts,
                style: LineStyle::nested(ci + 1, ci, n),
            });
            let sims = if limited {
                &c.simulated_limited
            } else {
                &c.simulated
            };
            for s in sims.iter().filter(|s| s.residual.is_finite()) {
                // Plant (10) drawn larger, the real plant on top of it smaller: both visible;
                // a run held only beyond the lock as a wide ring around both.
                let shape = fig7_marker(s, lock);
                let size = match (shape, ci) {
                    (MarkerShape::Open, _) => 2.4,
                    (_, 0) => 1.6,
                    _ => 0.9,
                };
                panel.markers.push(
                    Marker::new((s.delta, if k == 0 { s.beta } else { s.r }), "", ci + 1)
                        .shape(shape)
                        .sized(size),
                );
            }
        }
        panels.push(panel);
    }
    let mut key = vec![Key::line(
        "open loop (dashed: unstable)",
        LineStyle::solid(0),
    )];
    for (ci, c) in f7.closed.iter().enumerate() {
        key.push(Key::line(
            format!("MCS, {}", plant_name(c.plant)),
            LineStyle::solid(ci + 1),
        ));
    }
    key.push(Key::marker("simulated, held", MarkerShape::Filled, 6));
    if !limited {
        key.push(Key::marker(
            format!("held, but |δ_f| > {lock} rad on the way"),
            MarkerShape::Open,
            6,
        ));
    }
    let any_cross = f7.closed.iter().any(|c| {
        let sims = if limited {
            &c.simulated_limited
        } else {
            &c.simulated
        };
        sims.iter()
            .any(|s| s.residual.is_finite() && fig7_marker(s, lock) == MarkerShape::Cross)
    });
    if any_cross {
        key.push(Key::marker(
            "simulated, not held (unstable, unsettled or |β| > 10°)",
            MarkerShape::Cross,
            6,
        ));
    }
    let title = if limited {
        format!(
            "Fig. 7 with the limited actuator ({lock} rad, {} rad/s): LFR car, MCS steady states",
            f7.limits.max_rate
        )
    } else {
        "Fig. 7 — LFR car, MCS (linear reference), ideal actuator: steady states".to_string()
    };
    Figure {
        title,
        panels,
        columns: 2,
        size: (DOUBLE_COLUMN, 520),
        key,
    }
}

fn fig7(f7: &Fig7, out: &Out<'_>, report: &mut String) -> Result<Vec<PathBuf>, PaperError> {
    let mut files = Vec::new();
    let w = f7.window;
    let lock = f7.limits.max_angle;
    let open = &f7.open;
    // The continued curves in physical (β, r) with δ_f: the reduced system's own eigenvalues
    // say nothing about the loop's stability, so none are written here.
    for c in &f7.closed {
        let p = out.join(format!(
            "fig7_closed_{}.csv",
            if c.plant == Plant::Canonical {
                "canonical"
            } else {
                "real"
            }
        ));
        let rows: Vec<Vec<f64>> = c
            .beta_r()
            .into_iter()
            .zip(&c.curve.points)
            .map(|((d, b, r), q)| vec![d, b, r, q.state[2]])
            .collect();
        write_csv(&p, &["delta", "beta", "r", "delta_f"], &rows)?;
        files.push(p);
    }
    let p = out.join("fig7_open.csv");
    write_branch_csv(open, &p)?;
    files.push(p);
    // The simulated steady states with their transverse stability: what the figures draw.
    let mut rows = Vec::new();
    for c in &f7.closed {
        for (limited, sims) in [(false, &c.simulated), (true, &c.simulated_limited)] {
            for s in sims.iter() {
                rows.push((c.plant, limited, s.clone()));
            }
        }
    }
    let csv: Vec<Vec<Value>> = rows
        .iter()
        .map(|(plant, limited, s)| {
            vec![
                Value::Text(
                    if *plant == Plant::Canonical {
                        "canonical"
                    } else {
                        "real"
                    }
                    .into(),
                ),
                Value::Text(if *limited { "limited" } else { "ideal" }.into()),
                Value::Num(s.delta),
                Value::Text(s.status.as_str().into()),
                Value::finite_or_missing(s.beta),
                Value::finite_or_missing(s.r),
                Value::finite_or_missing(s.delta_f),
                Value::Num(s.peak_delta_f),
                Value::Num(s.saturated_time),
                Value::finite_or_missing(s.residual),
                Value::Int(s.zero_eigenvalues as u64),
                Value::finite_or_missing(s.max_transverse_re()),
                Value::Bool(s.stable),
                Value::Bool(s.held()),
                Value::Text(fig7_marker_name(fig7_marker(s, lock)).into()),
                Value::Text(
                    s.eigenvalues
                        .iter()
                        .map(|e| format!("{:.6e}{:+.6e}i", e.re, e.im))
                        .collect::<Vec<_>>()
                        .join(" "),
                ),
            ]
        })
        .collect();
    let p = out.join("fig7_simulated.csv");
    write_table(
        &p,
        &[
            "plant",
            "actuator",
            "delta",
            "status",
            "beta",
            "r",
            "delta_f",
            "peak_delta_f",
            "saturated_time",
            "residual",
            "zero_eigenvalues",
            "max_re_transverse",
            "stable",
            "held",
            "marker",
            "eigenvalues",
        ],
        csv,
    )?;
    files.push(p);
    files.extend(out.draw(&fig7_figure(f7, false), &out.join("fig7"))?);
    files.extend(out.draw(&fig7_figure(f7, true), &out.join("fig7_actuator"))?);
    let _ = writeln!(
        report,
        "### Fig. 7 — closed-loop steady states (`fig7.*`, `fig7_actuator.*`, `fig7_*.csv`)\n"
    );
    let _ = writeln!(report, "Method: the closed-loop equilibria form a manifold (at `y_e = 0` the integral gains stop, and every gain vector with `K_I·x + K_R,I·ρ = δ_f` holds the same plant state), so the steady-state curve is the continuation in δ of the reduced system `F_plant(x; δ_f) = 0`, `C_e (x_m*(δ) − x) = 0` in `(x, δ_f)` — its points carry no stability, since the reduced system's eigenvalues are not the loop's. Stability is judged at the gains the loop converges to: a 30 s simulation from rest, then the eigenvalues of the closed-loop Jacobian (plant, reference, gain and, when limited, actuator states) there, of which two are zero along the gain manifold; the others are *transverse*. A marker is drawn filled (**held**) when the run settled (‖F‖ < 1e-5), every transverse eigenvalue has negative real part and |β| stayed below 10°; open when held but the transient needed |δ_f| beyond the {lock} rad lock; a cross otherwise. `fig7_simulated.csv` holds every number below and the marker drawn.\n");
    for c in &f7.closed {
        let lps = c.curve.special(Label::Lp).count();
        let _ = writeln!(
            report,
            "- {}: continuation over |δ| ≤ {w}: {} points, **{} limit points** ({}).",
            plant_name(c.plant),
            c.curve.points.len(),
            lps,
            c.curve.stop_summary()
        );
    }
    let _ = writeln!(report, "\n| plant | actuator | δ [rad] | status | β [rad] | r [rad/s] | δ_f [rad] | peak \\|δ_f\\| [rad] | saturated [s] | residual ‖F‖ | zero eigenvalues | max Re λ transverse | marker |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (plant, limited, s) in &rows {
        let fin = |v: f64, p: usize| {
            if v.is_finite() {
                format!("{v:+.p$}")
            } else {
                "—".into()
            }
        };
        let _ = writeln!(
            report,
            "| {} | {} | {:+.2} | {} | {} | {} | {} | {:.4} | {:.2} | {} | {} | {} | {} |",
            plant_name(*plant),
            if *limited { "limited" } else { "ideal" },
            s.delta,
            s.status.as_str(),
            fin(s.beta, 5),
            fin(s.r, 5),
            fin(s.delta_f, 5),
            s.peak_delta_f,
            s.saturated_time,
            if s.residual.is_finite() {
                format!("{:.1e}", s.residual)
            } else {
                "—".into()
            },
            s.zero_eigenvalues,
            fin(s.max_transverse_re(), 4),
            fig7_marker_name(fig7_marker(s, lock)),
        );
    }
    let peak = f7.closed[1]
        .curve
        .points
        .iter()
        .max_by(|a, b| a.state[1].abs().total_cmp(&b.state[1].abs()));
    if let Some(q) = peak {
        let _ = writeln!(report, "\nNo fold is left in the closed loop; the steady yaw rate grows past the open loop's fold value, peaks at |r| = {:.4} rad/s at |δ| = {:.4} rad on the real plant — the rear-axle bound of Fig. 6 — and falls slightly beyond. What MCS gains with a real actuator is the count of held markers in `fig7_actuator.*` (claims table).\n", q.state[1].abs(), q.param.abs());
    }
    Ok(files)
}
/// "Beyond the paper": stability maps (fold curves) in (δ, V) and (δ, μ) for both roads.
fn beyond(paper: &Paper, out: &Out<'_>, report: &mut String) -> Result<Vec<PathBuf>, PaperError> {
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
                "Stability boundary in (δ, {}), paper car, real plant",
                if second == Param::Speed { "V" } else { "μ" }
            ),
            &named,
            second,
        );
        files.extend(out.draw(&fig, &out.join(format!("map_{}", second.as_str())))?);
    }
    let _ = writeln!(
        report,
        "\nThe closed loop has no fold (Fig. 7), so it has no such boundary on these windows.\n"
    );
    files.extend(robustness(paper, out, report)?);
    files.extend(comparison(paper, out, report)?);
    // Phase portrait.
    let car = Car::paper(Road::Low);
    let (pt, delta) = (&paper.portrait.portrait, paper.portrait.delta);
    files.extend(out.draw(
        &portrait_figure(
            pt,
            &VehicleModel::new(car, ModelKind::Full),
            delta,
            "LFR car",
        ),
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
fn outcome_text(s: &RunStatus) -> String {
    match s {
        RunStatus::Completed => "held".into(),
        RunStatus::LostControl { t } => format!("lost control at {t:.2} s"),
        RunStatus::Spun { t } => format!("**spun at {t:.2} s**"),
        RunStatus::Failed { t, reason } => format!("failed at {t:.2} s: {reason}"),
    }
}

/// "Beyond the paper": open loop, MCS, PI and LQR side by side.
fn comparison(
    paper: &Paper,
    out: &Out<'_>,
    report: &mut String,
) -> Result<Vec<PathBuf>, PaperError> {
    use skidpad_core::validate::short;
    use skidpad_steer::baseline::{DEFAULT_LQR, DEFAULT_PI, DEFAULT_YAW_LIMIT};
    use skidpad_study::compare::ISO7401_T_END;
    let c = &paper.comparison;
    let act = Actuator::DEFAULT;
    let mut files = Vec::new();
    let _ = writeln!(report, "### Controllers compared: open loop, MCS, PI, LQR (`comparison.csv`, `comparison_iso7401.csv`, `comparison_swd.csv`)\n");
    let _ = writeln!(report, "Every controller acts through the same steering actuator (road-wheel angle ≤ {} rad, rate ≤ {} rad/s, servo lag {} s; conditional integration against windup) and is designed on the car it drives, at its speed: **MCS** as in the paper's Sections 4–5 (real plant, linear reference, α = {:e}, β_w = {:e}); **PI** yaw-rate tracking, the driver's angle as feedforward plus K_p = {} s, K_i = {} on the yaw-rate error; **LQR** with integral action on the linear single-track model (Bryson weights q_β = {}, q_r = {}, q_ζ = {}, R = {}). PI and LQR track the car's own linear model, with the yaw-rate target bounded at {} of the friction limit a_max/V (the design car's a_max at its μ, V the current speed) as production yaw controllers bound it; MCS as published has no such bound, so its target can lie beyond what the tyres give.\n",
        act.max_angle, act.max_rate, act.time_constant,
        DEFAULT_WEIGHTS.alpha, DEFAULT_WEIGHTS.beta_w,
        DEFAULT_PI.kp, DEFAULT_PI.ki,
        short(DEFAULT_LQR.q[0]), short(DEFAULT_LQR.q[1]), short(DEFAULT_LQR.q[2]), short(DEFAULT_LQR.r),
        DEFAULT_YAW_LIMIT);
    let _ = writeln!(report, "**The inputs are not the same for all.** The driver's steering reaches the wheels through the actuator (steer-by-wire), so with a controller the actuator's {} rad/s rate limit also acts on the driver's own steering, while the open-loop car gets the driver's program as given: on the steps below the first {:.2} s of every controlled run are the driver's step being slewed (the peak-rate and saturated columns mostly measure that), and in the sine with dwell the controlled cars receive a cut-down sine (the applied/driver column). A superposition actuator (active front steering, limiting only the controller's correction) is not modelled.\n", act.max_rate, 0.05 / act.max_rate);
    let _ = writeln!(report, "**The paper's step steers** (7 s from rest; the LFR car's fold is at δ = {:.5} rad; for a run that spun, β and r at the spin are not shown):\n", paper.fig2.lfr.special_points.iter().find(|p| p.label == Label::Lp).map_or(f64::NAN, |p| p.param.abs()));
    let _ = writeln!(report, "| manoeuvre | controller | outcome | peak abs β [rad] | final r [rad/s] | final r target [rad/s] | peak abs δ_f [rad] | peak δ_f rate [rad/s] | saturated [s] | RHS evals |\n|---|---|---|---|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    let all = c.steps.iter().chain(c.iso7401.iter().map(|t| &t.outcome));
    for o in all.clone() {
        let spun = matches!(o.status, RunStatus::Spun { .. });
        rows.push(vec![
            Value::Text(o.manoeuvre.clone()),
            Value::Text(o.controller.to_string()),
            Value::Text(o.status.as_str().to_string()),
            match o.status {
                RunStatus::Spun { t } | RunStatus::LostControl { t } => Value::Num(t),
                _ => Value::Missing,
            },
            if spun {
                Value::Missing
            } else {
                Value::Num(o.peak_beta)
            },
            if spun {
                Value::Missing
            } else {
                Value::Num(o.final_r)
            },
            o.final_r_target.map_or(Value::Missing, Value::Num),
            Value::Num(o.peak_delta_f),
            Value::Num(o.peak_delta_f_rate),
            Value::Num(o.saturated_time),
            Value::Int(o.rhs_evals),
        ]);
    }
    for o in &c.steps {
        // Without a controller there is no actuator: the driver's step reaches the wheels.
        let (rate, sat) = if o.controller == "open loop" {
            ("—".to_string(), "—".to_string())
        } else {
            (
                format!("{:.3}", o.peak_delta_f_rate),
                format!("{:.2}", o.saturated_time),
            )
        };
        let spun = matches!(o.status, RunStatus::Spun { .. });
        let (b, r) = if spun {
            ("—".to_string(), "—".to_string())
        } else {
            (format!("{:.4}", o.peak_beta), format!("{:+.4}", o.final_r))
        };
        let target = o
            .final_r_target
            .map_or("—".to_string(), |t| format!("{t:+.4}"));
        let _ = writeln!(
            report,
            "| {} | {} | {} | {b} | {r} | {target} | {:.4} | {rate} | {sat} | {} |",
            o.manoeuvre,
            o.controller,
            outcome_text(&o.status),
            o.peak_delta_f,
            o.rhs_evals
        );
    }
    let p = out.join("comparison.csv");
    write_table(
        &p,
        &[
            "manoeuvre",
            "controller",
            "status",
            "t_event",
            "peak_abs_beta",
            "final_r",
            "final_r_target",
            "peak_abs_delta_f",
            "peak_delta_f_rate",
            "saturated_time",
            "rhs_evals",
        ],
        rows,
    )?;
    files.push(p);
    let beyond: Vec<String> = c
        .steps
        .iter()
        .filter(|o| o.controller == "MCS" && o.manoeuvre.starts_with("LFR"))
        .filter(|o| o.final_r_target.is_some_and(|t| t > 1.1 * o.final_r.abs()))
        .map(|o| o.manoeuvre.trim_start_matches("LFR step ").to_string())
        .collect();
    if !beyond.is_empty() {
        let _ = writeln!(report, "\nMCS holds the low-friction car past its fold with a target it cannot reach on the steps of {}: the final yaw-rate target is more than 10 % above the yaw rate the car settles to, the rear axle's limit, and the car drifts there under the feedback; PI and LQR stop at their bound.\n", beyond.join(", "));
    }
    let _ = writeln!(report, "**ISO 7401 step steer** (road-wheel ramp over 0.1 s from t = 0.5 s to the open-loop steady turn at a_y = 4 m/s², or at half the car's largest stable a_y when it cannot reach 4 m/s²; {ISO7401_T_END} s, sampled every 1 ms; at the paper cars' 20 m/s, not the standard's nominal 80 km/h):\n");
    let _ = writeln!(report, "| car | controller | δ [rad] (open-loop a_y [m/s²]) | outcome | r response time [s] | a_y response time [s] | r peak time [s] | r overshoot | r gain [1/s] |\n|---|---|---|---|---|---|---|---|---|");
    let mut iso_rows = Vec::new();
    for t in &c.iso7401 {
        let m = match &t.metrics {
            Ok(m) => {
                iso_rows.push(vec![
                    Value::Text(t.car.clone()),
                    Value::Text(t.controller.to_string()),
                    Value::Num(t.amplitude.0),
                    Value::Num(t.amplitude.1),
                    Value::Num(m.yaw_rate_response_time),
                    Value::Num(m.a_y_response_time),
                    m.yaw_rate_peak_time.map_or(Value::Missing, Value::Num),
                    Value::Num(m.yaw_rate_overshoot),
                    Value::Num(m.yaw_rate_gain),
                    Value::Num(m.a_y_gain),
                ]);
                format!(
                    "{:.3} | {:.3} | {} | {:.1} % | {:.3}",
                    m.yaw_rate_response_time,
                    m.a_y_response_time,
                    m.yaw_rate_peak_time
                        .map_or("none".into(), |x| format!("{x:.3}")),
                    100.0 * m.yaw_rate_overshoot,
                    m.yaw_rate_gain
                )
            }
            Err(skidpad_steer::iso7401::StepError::NotSettled(x)) => format!(
                "not settled at {ISO7401_T_END} s: r still changed by {:.2} % over the last second | — | — | — | —",
                100.0 * x
            ),
            Err(e) => format!("{e} | — | — | — | —"),
        };
        let _ = writeln!(
            report,
            "| {} | {} | {:.5} ({:.3}) | {} | {m} |",
            t.car,
            t.controller,
            t.amplitude.0,
            t.amplitude.1,
            outcome_text(&t.outcome.status)
        );
    }
    let p = out.join("comparison_iso7401.csv");
    write_table(
        &p,
        &[
            "car",
            "controller",
            "delta",
            "a_y_open_loop",
            "yaw_rate_response_time",
            "a_y_response_time",
            "yaw_rate_peak_time",
            "yaw_rate_overshoot",
            "yaw_rate_gain",
            "a_y_gain",
        ],
        iso_rows,
    )?;
    files.push(p);
    let _ = writeln!(report, "\n**Sine with dwell** (FMVSS 126 at 80 km/h, steering ratio 16). FMVSS 126's criteria: yaw-rate ratios ≤ 35 % at 1.0 s and ≤ 20 % at 1.75 s after the completion of steer, lateral displacement ≥ 1.83 m at 1.07 s after its beginning for runs from 5A; a run that spun before a measuring time fails. Passing 10° of sideslip is skidpad's loss of control, reported beside the verdict, not part of it. Runs to the left and to the right count separately (for these mirror-symmetric cars they pair up); the test is passed only if every run passes.\n");
    let _ = writeln!(report, "| car | controller | A [deg handwheel] | runs passing FMVSS 126 | verdict | runs past 10° sideslip | runs spun | largest ratio at 1.0 s (measured runs) | largest ratio at 1.75 s | smallest displacement from 5A [m] | applied / driver angle, largest run |\n|---|---|---|---|---|---|---|---|---|---|---|");
    let mut swd_rows = Vec::new();
    for d in &c.swd {
        let t = &d.test;
        match t.benchmark.a {
            None => {
                let _ = writeln!(report, "| {} | {} | none: cannot reach 0.3 g (largest a_y {:.3} m/s² = {:.3} g) | — | no test | — | — | — | — | — | — |", d.car, d.controller, t.benchmark.max_a_y, t.benchmark.max_a_y / skidpad_vehicle::GRAVITY);
            }
            Some(a) => {
                let worst = |f: fn(&skidpad_steer::swd::SwdRun) -> Option<f64>| {
                    t.runs
                        .iter()
                        .filter_map(f)
                        .max_by(f64::total_cmp)
                        .map_or("—".to_string(), |v| format!("{:.1} %", 100.0 * v))
                };
                let lat = t
                    .runs
                    .iter()
                    .filter(|r| r.multiple >= 5.0 - 1e-9)
                    .filter_map(|r| r.lateral_displacement)
                    .min_by(f64::total_cmp)
                    .map_or("—".to_string(), |v| format!("{v:.3}"));
                let passed = t.runs.iter().filter(|r| r.pass).count();
                let spun = t.runs.iter().filter(|r| r.status == "spun").count();
                let lost = t.runs.iter().filter(|r| r.lost_control).count();
                let applied = t
                    .runs
                    .iter()
                    .max_by(|x, y| x.multiple.total_cmp(&y.multiple))
                    .map_or(1.0, |r| r.applied_ratio);
                let _ = writeln!(
                    report,
                    "| {} | {} | {:.2} | {passed} of {} | {} | {lost} | {spun} | {} | {} | {lat} | {:.2} |",
                    d.car,
                    d.controller,
                    a.to_degrees(),
                    t.runs.len(),
                    if passed == t.runs.len() { "pass" } else { "**fail**" },
                    worst(|r| r.ratio_1_0),
                    worst(|r| r.ratio_1_75),
                    applied
                );
                for r in &t.runs {
                    swd_rows.push(vec![
                        Value::Text(d.car.clone()),
                        Value::Text(d.controller.to_string()),
                        Value::Num(r.amplitude.to_degrees()),
                        Value::Num(r.multiple),
                        Value::Text(r.status.clone()),
                        r.ratio_1_0.map_or(Value::Missing, Value::Num),
                        r.ratio_1_75.map_or(Value::Missing, Value::Num),
                        r.lateral_displacement.map_or(Value::Missing, Value::Num),
                        Value::Bool(r.pass),
                        Value::Bool(r.lost_control),
                        Value::Num(r.applied_ratio),
                    ]);
                }
            }
        }
    }
    let p = out.join("comparison_swd.csv");
    write_table(
        &p,
        &[
            "car",
            "controller",
            "amplitude_hw_deg",
            "multiple",
            "status",
            "ratio_1_0",
            "ratio_1_75",
            "lateral_displacement",
            "pass_fmvss126",
            "lost_control",
            "applied_ratio",
        ],
        swd_rows,
    )?;
    files.push(p);
    let controlled: Vec<_> = all.filter(|o| o.controller != "open loop").collect();
    let peak = controlled
        .iter()
        .map(|o| o.peak_delta_f)
        .fold(0.0_f64, f64::max);
    let rate = controlled
        .iter()
        .map(|o| o.peak_delta_f_rate)
        .fold(0.0_f64, f64::max);
    let _ = writeln!(report, "\nWithin the actuator: over every controlled step and ISO 7401 run above the largest road-wheel angle is {peak:.4} rad (limit {}) and the largest rate {rate:.4} rad/s (limit {}); the sine-with-dwell runs use the same actuator model. The robustness table above has the PI and LQR rows for the perturbed cars.\n", act.max_angle, act.max_rate);
    Ok(files)
}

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
fn robustness(
    paper: &Paper,
    out: &Out<'_>,
    report: &mut String,
) -> Result<Vec<PathBuf>, PaperError> {
    let mut files = Vec::new();
    let study = &paper.robustness;
    let n = study.design.len();
    let _ = writeln!(
        report,
        "### Robustness of MCS and the baselines with fixed weights (`robustness_open.csv`, `robustness_mcs.csv`, `robustness_mcs_limited.csv`, `robustness_pi_limited.csv`, `robustness_lqr_limited.csv`)\n"
    );
    let _ = writeln!(report, "{n} seeded Monte Carlo cars (seed 2003): mass and yaw inertia ±20 %, friction scale ±30 %, speed 10–40 m/s, each given the δ = 0.03 rad step for 6 s from rest on the low-friction road; the MCS controller (real plant, linear reference, weights α = {:e}, β_w = {:e}) is designed once on the nominal car at 20 m/s — reference model, P, C_e and measurement map — and not retuned, and so are the PI and LQR baselines (gains, linear model and friction bound of the nominal car; see the comparison below) (`skidpad sweep --design nominal` runs the same study for any car).\n", skidpad_steer::DEFAULT_WEIGHTS.alpha, skidpad_steer::DEFAULT_WEIGHTS.beta_w);
    let _ = writeln!(report, "| loop | runs | spun | share spun | lost control (not spun) | failed | median spin time [s] |\n|---|---|---|---|---|---|---|");
    let mut notes = Vec::new();
    for (name, file, rows) in [
        ("open loop", "open", &study.open),
        ("MCS, ideal actuator", "mcs", &study.mcs),
        ("MCS, limited actuator", "mcs_limited", &study.mcs_limited),
        ("PI, limited actuator", "pi_limited", &study.pi_limited),
        ("LQR, limited actuator", "lqr_limited", &study.lqr_limited),
    ] {
        let p = out.join(format!("robustness_{file}.csv"));
        write_rows(&p, &study.design, rows)?;
        files.push(p);
        let sum = LoopSummary::of(rows);
        if file.ends_with("_limited") && file != "mcs_limited" {
            // Where the baselines lose control: the friction of those cars.
            let mu = |r: &Row| r.values[2];
            let lost: Vec<&Row> = rows
                .iter()
                .filter(|r| r.status != skidpad_study::sweep::RowStatus::Completed)
                .collect();
            if let Some(hi) = lost.iter().map(|r| mu(r)).max_by(f64::total_cmp) {
                let lo = lost.iter().map(|r| mu(r)).fold(f64::INFINITY, f64::min);
                let below = rows.iter().filter(|r| mu(r) <= hi).count();
                let steer = lost.iter().map(|r| r.peak_delta_f).fold(0.0_f64, f64::max);
                let sat = lost
                    .iter()
                    .map(|r| r.saturated_time)
                    .fold(0.0_f64, f64::max);
                notes.push(format!("{name}: the {} runs not held are cars with μ = {lo:.4}–{hi:.4} ({} of the {below} cars with μ ≤ {hi:.4}). The friction bound of the target comes from the nominal μ = 1, so on a slipperier road the target asks more than the tyres give, and the integral winds the steering up against saturated tyres (peak |δ_f| up to {steer:.3} rad) while the actuator's limits act for at most {sat:.2} s: conditional integration stops windup against the actuator, not against the tyres.", lost.len(), lost.len()));
            }
        }
        let median = sum
            .median_spin_time
            .map(|t| format!("{t:.2}"))
            .unwrap_or("—".into());
        let _ = writeln!(
            report,
            "| {name} | {n} | {} | {:.1} % | {} | {} | {median} |",
            sum.spun,
            100.0 * sum.spun as f64 / n as f64,
            sum.lost_control,
            sum.failed
        );
    }
    if !notes.is_empty() {
        let _ = writeln!(report);
    }
    for n in notes {
        let _ = writeln!(report, "{n}\n");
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
        title: String::new(),
        x_label: "V [m/s]".into(),
        y_label: "δ [rad]".into(),
        ..Default::default()
    };
    for r in &map.rows {
        let (d, v) = (r.values[0], r.values[1]);
        let spun = r.status == skidpad_study::sweep::RowStatus::Spun;
        panel.markers.push(if spun {
            Marker::new((v, d), "", 1).shape(MarkerShape::Cross)
        } else {
            Marker::new((v, d), "", 0)
        });
    }
    panel.series.push(Series {
        label: None,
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
    files.extend(out.draw(
        &Figure {
            title: "Spin map: LFR car, no control, 10 s".into(),
            panels: vec![panel],
            columns: 1,
            size: (SINGLE_COLUMN, 500),
            key: vec![
                Key::marker("spun", MarkerShape::Cross, 1),
                Key::marker("did not spin", MarkerShape::Filled, 0),
                Key::line("fold curve (LP)", LineStyle::solid(6)),
            ],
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
