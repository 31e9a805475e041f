//! The plain-text tables of skidpad's results, as the command line prints them.

use skidpad_analysis::Portrait;
use skidpad_cont::{Branch, FoldCurve, Label};
use skidpad_steer::steady::ClosedLoopSlice;
use skidpad_steer::{CarRun, RunStatus};
use skidpad_study::bench::BenchReport;
use skidpad_vehicle::Param;
use std::fmt::Write as _;

/// MATCONT-like table of a branch's special points and a summary of the work.
pub fn special_points(b: &Branch, title: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Equilibrium branch in `{}` ({title})", b.param_name);
    let _ = write!(s, "{:<5} {:>19}", "label", b.param_name);
    for n in &b.state_names {
        let _ = write!(s, " {n:>19}");
    }
    let fmt_ev = |sp: &skidpad_cont::SpecialPoint| -> String {
        sp.eigenvalues
            .iter()
            .map(|e| {
                if e.im == 0.0 {
                    format!("{:.6e}", e.re)
                } else {
                    format!("{:.6e}{:+.6e}i", e.re, e.im)
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let ew = b
        .special_points
        .iter()
        .map(|sp| fmt_ev(sp).chars().count())
        .fold(44, usize::max);
    let _ = writeln!(
        s,
        "  {:<ew$} {:<21} normal form",
        "eigenvalues", "stability change"
    );
    for sp in &b.special_points {
        let _ = write!(s, "{:<5} {:>19.15}", shown_label(sp), sp.param);
        for v in &sp.state {
            let _ = write!(s, " {v:>19.15}");
        }
        let ev = fmt_ev(sp);
        let nf = match (sp.normal_form, sp.frequency) {
            (Some(l1), Some(w)) => format!("l1 = {l1:.6e}, omega = {w:.6e}"),
            (Some(a), None) => format!("a = {a:.6e}"),
            (None, Some(w)) => format!("omega = {w:.6e}"),
            _ => String::new(),
        };
        // A special point is non-hyperbolic by definition (a zero or imaginary eigenvalue): what
        // the table states is the stability on either side of it along the branch.
        let stab = stability_change(b, sp);
        let _ = writeln!(s, "  {ev:<ew$} {stab:<21} {nf}");
    }
    if b.special_points.is_empty() {
        let _ = writeln!(s, "(no special points)");
    } else {
        let mut seen = Vec::new();
        let _ = writeln!(s, "what the points mean for the car:");
        for sp in &b.special_points {
            let m = meaning(sp);
            if !seen.contains(&m) {
                let _ = writeln!(s, "  {:<4} {}", shown_label(sp), wrap(m, 100, 7));
                seen.push(m);
            }
        }
    }
    let st = &b.stats;
    let _ = writeln!(
        s,
        "{} points, {} Newton iterations, {} Jacobians, {} RHS and {} second-derivative evaluations, {} rejected steps, {:.3} ms",
        st.points,
        st.newton_iterations,
        st.evals.jacobian_evals,
        st.evals.rhs_evals,
        st.evals.second_derivative_evals,
        st.rejected_steps,
        st.wall_time_s * 1e3
    );
    let _ = writeln!(s, "stop: {}", b.stop_summary());
    s
}

/// One line per Hopf curve: points, stop reasons and work.
pub fn hopf_curves(curves: &[skidpad_cont::HopfCurve]) -> String {
    let mut s = String::new();
    for (i, c) in curves.iter().enumerate() {
        let st = &c.branch.stats;
        let _ = writeln!(
            s,
            "Hopf curve {} in ({}, {}): {} points; {}; {} Newton iterations, {:.3} ms",
            i + 1,
            c.param_names[0],
            c.param_names[1],
            c.points.len(),
            c.branch.stop_summary(),
            st.newton_iterations,
            st.wall_time_s * 1e3
        );
    }
    s
}

/// The stability region's grid as a table: per value of the second parameter, whether
/// straight-ahead driving is stable and where (and at what kind of point) the stable steady turn
/// ends on either side; a closing line says what bounds it, or why the map is empty.
pub fn region(r: &skidpad_analysis::StabilityRegion) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "stability region of the steady turn from straight ahead, in (delta, {}):",
        r.second.as_str()
    );
    let _ = writeln!(
        s,
        "{:>10}  {:<8} {:>19} {:<9} {:>19} {:<9}",
        r.second.as_str(),
        "straight",
        "delta lower",
        "kind",
        "delta upper",
        "kind"
    );
    for row in &r.rows {
        let e = |e: &Option<skidpad_analysis::Edge>| match e {
            Some(e) => (format!("{:.15}", e.delta()), e.kind().to_string()),
            None => ("-".into(), "-".into()),
        };
        let (ld, lk) = e(&row.lower);
        let (ud, uk) = e(&row.upper);
        let _ = writeln!(
            s,
            "{:>10.4}  {:<8} {ld:>19} {lk:<9} {ud:>19} {uk:<9}",
            row.value,
            if row.straight_stable {
                "stable"
            } else {
                "unstable"
            },
        );
    }
    let labels = r.boundary_labels();
    if r.is_empty() {
        let _ = writeln!(
            s,
            "empty: straight-ahead driving is unstable at every {} of the grid, so no steady turn connected to it is stable",
            r.second.as_str()
        );
    } else if labels.is_empty() {
        let _ = writeln!(
            s,
            "no boundary inside the delta window {}..{}: the steady turn stays stable up to its ends",
            r.delta_window.0, r.delta_window.1
        );
    } else {
        let names: Vec<&str> = labels.iter().map(|l| l.as_str()).collect();
        let _ = writeln!(s, "bounded by: {}", names.join(", "));
        if labels.contains(&Label::Bt) {
            let _ = writeln!(
                s,
                "at a BT where a second family of steady turns crosses, the stability can pass to that family (one axle past its peak) instead of being lost: `skidpad continue --switch N` follows it"
            );
        }
    }
    let (pts, newton, wall) = r.rows.iter().fold((0, 0, 0.0), |a, row| {
        (
            a.0 + row.stats.points,
            a.1 + row.stats.newton_iterations,
            a.2 + row.stats.wall_time_s,
        )
    });
    let _ = writeln!(
        s,
        "{} branches, {pts} points, {newton} Newton iterations, {:.3} ms of engine time",
        r.rows.len(),
        wall * 1e3
    );
    s
}

/// `text` wrapped at `width` columns, continuation lines indented by `indent` spaces.
fn wrap(text: &str, width: usize, indent: usize) -> String {
    let mut out = String::new();
    let mut col = indent;
    for w in text.split(' ') {
        if col > indent && col + 1 + w.chars().count() > width {
            out.push('\n');
            out.push_str(&" ".repeat(indent));
            col = indent;
        } else if col > indent {
            out.push(' ');
            col += 1;
        }
        out.push_str(w);
        col += w.chars().count();
    }
    out
}

/// The label as the table shows it: `BP?` for a BP whose second branch was not found.
fn shown_label(sp: &skidpad_cont::SpecialPoint) -> &'static str {
    if sp.label == Label::Bp && sp.second_tangent.is_none() {
        "BP?"
    } else {
        sp.label.as_str()
    }
}

/// The stability on either side of `sp` along `b`, e.g. `stable → saddle`.
pub fn stability_change(b: &Branch, sp: &skidpad_cont::SpecialPoint) -> String {
    let (before, after) = b.sides(sp);
    format!("{} → {}", side(before), side(after))
}

/// Stability of a regular point next to a special point: `stable`, `saddle` (one unstable
/// direction), `unstable (k)`, or `(end)` when the special point ends the branch.
fn side(p: Option<&skidpad_cont::Point>) -> String {
    match p.map(|p| p.unstable_dim()) {
        None => "(end)".into(),
        Some(0) => "stable".into(),
        Some(1) => "saddle".into(),
        Some(k) => format!("unstable ({k})"),
    }
}

/// One line on what a special point of a car's branch means for the car, in the words of a
/// vehicle engineer (the table under `skidpad continue`, the report, the JSON `meaning`).
pub fn meaning(sp: &skidpad_cont::SpecialPoint) -> &'static str {
    match (sp.label, sp.second_tangent.is_some()) {
        (Label::Lp, _) => {
            "limit point (fold, saddle-node): the family of steady turns folds back here; past this value no steady turn lies nearby, so a car taken beyond it leaves the turn (it spins or drifts out)"
        }
        (Label::Hopf, _) => {
            "Hopf point: the steady turn changes stability through an oscillation; a yaw–sideslip oscillation (limit cycle) is born or ends here"
        }
        (Label::Bp, true) => {
            "branch point: two families of steady states cross here (straight-ahead driving at the critical speed, where a pair of turning states is born); the stability change column says how stability passes; `skidpad continue --switch N` follows the other family"
        }
        (Label::Bp, false) => {
            "unconfirmed branch point: the branch-point test changed sign but no second branch was found there; treat with care"
        }
        (Label::Bt, true) => {
            "double zero eigenvalue (Bogdanov–Takens type), in the single-track car both axles at their peak lateral force in the same steady turn: the steady turn changes stability here without a fold, and a second family of steady turns (one axle past its peak, the other below it) crosses and can take the stability over (`--switch` follows it)"
        }
        (Label::Bt, false) => {
            "double zero eigenvalue (Bogdanov–Takens type), in the single-track car both axles at their peak lateral force in the same steady turn: the steady turn changes stability here without a fold"
        }
    }
}

/// Summary of a manoeuvre: status, final state, metrics, solver statistics.
pub fn run_summary(r: &CarRun) -> String {
    let mut s = format!("status: {}", r.status.as_str());
    if let RunStatus::Spun { t } | RunStatus::LostControl { t } = r.status {
        s += &format!(" at t = {t:.4} s");
    }
    if let RunStatus::Failed { t, reason } = &r.status {
        s += &format!(" at t = {t:.4} s ({reason})");
    }
    s += &format!("\nt_final = {:.4} s\n", r.t_final);
    for (k, v) in &r.final_state {
        s += &format!("  {k:<14} = {v:+.6e}\n");
    }
    if let (Some(t), RunStatus::Spun { .. }) = (r.lost_control_at, &r.status) {
        s += &format!("lost control (|beta| past the sideslip limit) at t = {t:.4} s\n");
    }
    s += &format!("peak |delta_f| = {:.6} rad\n", r.peak_delta_f);
    s += &format!("peak |delta_f rate| = {:.6} rad/s\n", r.peak_delta_f_rate);
    s += &format!("actuator saturated for {:.4} s\n", r.saturated_time);
    if let Some(t) = r.rms_tracking {
        s += &format!(
            "RMS tracking error: beta {:.3e} rad, r {:.3e} rad/s\n",
            t.beta, t.r
        );
    }
    if let Some(c) = &r.c_e {
        s += &format!("C_e = [{:.6e}, {:.6e}]\n", c[0], c[1]);
    }
    if let Some(b) = &r.baseline {
        s += &format!(
            "feedback gains k_beta = {:.6e} rad/rad, k_r = {:.6e} s, k_zeta = {:.6e}; yaw-rate target bound {}\n",
            b.k[0],
            b.k[1],
            b.k[2],
            b.a_y_bound
                .map_or("none".to_string(), |a| format!("{a:.6} m/s² over V"))
        );
    }
    s += &format!(
        "{} RHS evaluations, {} accepted and {} rejected steps, {:.3} ms\n",
        r.stats.rhs_evals,
        r.stats.accepted_steps,
        r.stats.rejected_steps,
        r.stats.wall_time_s * 1e3
    );
    s
}

/// The fold curves of a stability map, with their CP/BT points and statistics.
pub fn fold_curves(curves: &[FoldCurve]) -> String {
    let mut s = String::new();
    for (i, c) in curves.iter().enumerate() {
        let _ = writeln!(
            s,
            "fold curve {} in ({}, {}): {} points; {}",
            i + 1,
            c.param_names[0],
            c.param_names[1],
            c.points.len(),
            c.branch.stop_summary()
        );
        for sp in &c.special_points {
            let _ = writeln!(
                s,
                "  {:?} at {} = {:.9}, {} = {:.9}",
                sp.label, c.param_names[0], sp.params[0], c.param_names[1], sp.params[1]
            );
        }
        let st = &c.branch.stats;
        let _ = writeln!(
            s,
            "  {} Newton iterations, {} Jacobians, {} RHS evaluations, {:.3} ms",
            st.newton_iterations,
            st.evals.jacobian_evals,
            st.evals.rhs_evals,
            st.wall_time_s * 1e3
        );
    }
    s
}

/// The equilibria of a car portrait and its basin.
pub fn portrait(pt: &Portrait) -> String {
    let mut s = String::new();
    for e in &pt.equilibria {
        let _ = writeln!(
            s,
            "equilibrium β = {:+.6}, r = {:+.6}: {:?}, eigenvalues {:?}",
            e.state[0],
            e.state[1],
            e.kind,
            e.eigenvalues.iter().map(|x| x.pair()).collect::<Vec<_>>()
        );
    }
    let b = &pt.basin;
    if pt.equilibria.is_empty() {
        let _ = writeln!(s, "no equilibrium in the window");
    }
    match pt.stable_index {
        None => {
            let _ = writeln!(
                s,
                "no stable equilibrium in the window: there is no basin to draw"
            );
        }
        Some(_) => {
            let _ = writeln!(
                s,
                "basin of the stable equilibrium: {:.2} % of the window, area {:.5} rad²/s ({}×{} cells)",
                100.0 * b.fraction,
                b.area,
                b.grid,
                b.grid
            );
        }
    }
    if pt.separatrices.is_empty() {
        let _ = writeln!(s, "no saddle in the window: no separatrices");
    }
    s
}

/// The table of `skidpad bench`.
pub fn bench(report: &BenchReport) -> String {
    let mut s = String::new();
    let c = report.c;
    let cs = report.problems.iter().map(|p| p.c_s).chain(
        report
            .sweep
            .iter()
            .flat_map(|t| t.repeats_c.iter().copied()),
    );
    let c_range = cs.fold((f64::INFINITY, 0.0_f64), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    let _ = writeln!(
        s,
        "C = {:.1} ns (libm bundle of six atan and three sin/cos, median of 401 batches; the \
         median of its measurements around each problem, {:.1}–{:.1} ns: each figure in C uses \
         its own){}",
        c * 1e9,
        c_range.0 * 1e9,
        c_range.1 * 1e9,
        report
            .load
            .map(|l| format!("; load averages {:.2} {:.2} {:.2}", l[0], l[1], l[2]))
            .unwrap_or_default()
    );
    let _ = writeln!(
        s,
        "{:<62} {:>12} {:>9} {:>12} {:>8} {:>10} {:>12} {:>8} {:>12} {:>8}",
        "problem",
        "median",
        "[C]",
        "min",
        "repeats",
        "RHS evals",
        "bare RHS",
        "ratio",
        "chained RHS",
        "ratio"
    );
    for p in &report.problems {
        let ratio = p
            .overhead_ratio()
            .map(|r| format!("{r:.2}"))
            // No ratio, or one below 1 (measured under interference): not shown.
            .unwrap_or("—".into());
        let chained_ratio = p
            .chained_ratio()
            .map(|r| format!("{r:.2}"))
            .unwrap_or("—".into());
        let _ = writeln!(
            s,
            "{:<62} {:>9.1} µs {:>9.0} {:>9.1} µs {:>8} {:>10} {:>12} {:>8} {:>12} {:>8} {}",
            p.name,
            p.timing.median * 1e6,
            p.timing.median / p.c_s,
            p.timing.min * 1e6,
            p.timing.repeats,
            p.rhs_evals.map(|e| e.to_string()).unwrap_or_default(),
            p.bare_rhs_s
                .map(|r| format!("{:.1} ns", r * 1e9))
                .unwrap_or_default(),
            ratio,
            p.chained_rhs_s
                .map(|r| format!("{:.1} ns", r * 1e9))
                .unwrap_or_default(),
            chained_ratio,
            p.note
        );
    }
    for t in &report.sweep {
        let each: Vec<String> = t.repeats_s.iter().map(|w| format!("{w:.3}")).collect();
        let _ = writeln!(
            s,
            "sweep of {} MCS step steers (4 s each), {} thread(s): {:.3} s = {:.3e} C \
             (median of {} runs: {} s)",
            report.sweep_runs,
            t.threads,
            t.wall_s,
            t.wall_c,
            t.repeats_s.len(),
            each.join(", ")
        );
    }
    if let [one, all] = &report.sweep[..] {
        let _ = writeln!(
            s,
            "speed-up 1 → {} threads: {:.2}×",
            all.threads,
            one.wall_s / all.wall_s
        );
    }
    let _ = writeln!(
        s,
        "(lfr_diagram counts a Jacobian as 3 RHS-equivalent dual sweeps in its ratio. \
         bare RHS: consecutive evaluations free to overlap; chained RHS: each waits for the \
         last, as a Runge-Kutta stage waits for the one before, the cost a solver's overhead \
         is measured against.)"
    );
    s
}

/// The closed loop's steady states per value of the second parameter, over `|δ| ≤ w`.
pub fn closed_loop_scan(rows: &[ClosedLoopSlice], second: Param, w: f64) -> String {
    let mut s = format!("MCS closed loop (real plant, linear reference): steady states continued in delta over [-{w}, {w}] (existence and folds; their stability at the converged gains is what Fig. 7 of `skidpad paper` checks)\n");
    for r in rows {
        let (lo, hi) = r.delta_range();
        let _ = writeln!(
            s,
            "  {} = {:.4}: {} limit points; steady states for delta in [{lo:+.4}, {hi:+.4}]",
            second.as_str(),
            r.value,
            r.limit_points().len()
        );
    }
    s
}

/// The scaling table of `skidpad bench --scaling`: per problem and size the time, in seconds
/// and in units of `C`, the time per unit of work, and that per-unit time over the smallest
/// size's (1 for a cost linear in the work).
pub fn scaling(rows: &[skidpad_study::bench::ScalingRow], c: f64) -> String {
    let mut s = format!(
        "C = {:.1} ns (libm calibration, this run)\n{:<13} {:>14} {:>10} {:>7} {:>12} {:>14} {:>14} {:>10}\n",
        c * 1e9,
        "problem",
        "unit",
        "size",
        "threads",
        "time [s]",
        "time [C]",
        "per unit [µs]",
        "vs first"
    );
    let mut first: std::collections::HashMap<(&str, usize), f64> = Default::default();
    for r in rows {
        let f = *first.entry((r.problem, r.threads)).or_insert(r.per_unit_s);
        let _ = writeln!(
            s,
            "{:<13} {:>14} {:>10} {:>7} {:>12.6} {:>14.3e} {:>14.3} {:>10.3}{}",
            r.problem,
            r.unit,
            r.size,
            r.threads,
            r.seconds,
            r.seconds / c,
            r.per_unit_s * 1e6,
            r.per_unit_s / f,
            if r.extrapolated {
                "  (extrapolated)"
            } else {
                ""
            }
        );
    }
    s
}

/// The cycle branches of `skidpad cycles`: for each, its Hopf origin (with `l₁` and what it
/// means), its bifurcations of cycles, a sample of its orbits, why it stopped and its work.
pub fn cycles(
    equilibria: &Branch,
    branches: &[skidpad_cont::CycleBranch],
    failed: &[(f64, String)],
) -> String {
    let mut s = String::new();
    for (i, b) in branches.iter().enumerate() {
        let p = &b.param_name;
        match &b.hopf {
            Some(h) => {
                // whether the equilibrium is stable on either side of the Hopf point: only then
                // do the cycles say something about its basin
                let stable_side = equilibria
                    .special_points
                    .iter()
                    .find(|sp| sp.param == h.param && sp.label == skidpad_cont::Label::Hopf)
                    .map(|sp| {
                        let (a, c) = equilibria.sides(sp);
                        a.is_some_and(|x| x.stable) || c.is_some_and(|x| x.stable)
                    })
                    .unwrap_or(false);
                let crit = match (h.l1, stable_side) {
                    (Some(l), true) if l < 0.0 => {
                        "supercritical: stable cycles where the equilibrium is unstable"
                    }
                    (Some(l), true) if l > 0.0 => {
                        "subcritical: unstable cycles where the equilibrium is stable — they bound its basin"
                    }
                    (Some(l), false) if l < 0.0 => {
                        "supercritical in the critical pair; the equilibrium is unstable on both sides"
                    }
                    (Some(l), false) if l > 0.0 => {
                        "subcritical in the critical pair; the equilibrium is unstable on both sides"
                    }
                    _ => "degenerate or unknown criticality",
                };
                let _ = writeln!(
                    s,
                    "\nCycles {} from H at {p} = {:.12}: T = {:.6}, l1 = {}, d Re λ/d{p} = {} ({crit})",
                    i + 1,
                    h.param,
                    2.0 * std::f64::consts::PI / h.omega,
                    h.l1.map_or("n/a".into(), |v| format!("{v:.6e}")),
                    h.transversality.map_or("n/a".into(), |v| format!("{v:.6e}")),
                );
            }
            None => {
                let _ = writeln!(s, "\nCycles {}:", i + 1);
            }
        }
        let names = &b.state_names;
        let show = names.len().min(5);
        let n = b.points.len();
        let step = (n / 12).max(1);
        let _ = writeln!(
            s,
            "every {step}th of {n} orbits and the special ones; amplitude = (max − min)/2 of each state (units of the state; all orbits and extrema in --json or --out); Floquet = largest |multiplier| but the trivial one"
        );
        let _ = write!(s, "{:<5} {:>14} {:>12}", "label", p, "period [s]");
        for n in &names[..show] {
            let _ = write!(s, " {:>12}", format!("amp {n}"));
        }
        let _ = writeln!(s, " {:>12} {:>8}", "Floquet", "stable");
        for (k, pt) in b.points.iter().enumerate() {
            if pt.label.is_none() && k % step != 0 && k + 1 != n {
                continue;
            }
            let _ = write!(
                s,
                "{:<5} {:>14.9} {:>12.6}",
                pt.label.map(|l| l.as_str()).unwrap_or(""),
                pt.param,
                pt.period
            );
            for (lo, hi) in pt.min[..show].iter().zip(&pt.max[..show]) {
                let _ = write!(s, " {:>12.6}", 0.5 * (hi - lo));
            }
            let trusted = if pt.multipliers_trusted { "" } else { "?" };
            let _ = writeln!(
                s,
                " {:>12.5e} {:>8}",
                crate::largest_multiplier(pt),
                format!("{}{trusted}", if pt.stable { "yes" } else { "no" })
            );
        }
        for sp in &b.special_points {
            let what = match sp.label {
                skidpad_cont::CycleLabel::Lpc => {
                    "fold of cycles: a stable and an unstable cycle meet and vanish"
                }
                skidpad_cont::CycleLabel::Pd => {
                    "period doubling: a cycle of twice the period branches off"
                }
                skidpad_cont::CycleLabel::Ns => {
                    "Neimark–Sacker: a torus (quasi-periodic motion) branches off"
                }
            };
            let _ = writeln!(
                s,
                "  {} at {p} = {:.12} (T = {:.6}, {:?}): {what}",
                sp.label.as_str(),
                sp.param,
                sp.period,
                sp.status
            );
        }
        if b.points.iter().any(|p| !p.multipliers_trusted) {
            let _ = writeln!(
                s,
                "  ?: multipliers inaccurate there (the trivial one off by more than 1e-5: some are huge); no bifurcation is detected on those orbits"
            );
        }
        let st = &b.stats;
        let _ = writeln!(
            s,
            "  stopped: {}\n  {} orbits, {} Newton iterations, {} linear solves, {} rejected steps, {} Jacobians, {:.1} ms",
            b.stop.describe(p),
            st.points,
            st.newton_iterations,
            st.linear_solves,
            st.rejected_steps,
            st.evals.jacobian_evals,
            st.wall_time_s * 1e3
        );
    }
    for (p, e) in failed {
        let _ = writeln!(s, "\nno cycles from the H point at {p}: {e}");
    }
    if branches.is_empty() && failed.is_empty() {
        let stable = equilibria.points.iter().filter(|p| p.stable).count();
        let all = equilibria.points.len();
        let state = if stable == all {
            "every equilibrium on it is stable".to_string()
        } else if stable == 0 {
            "every equilibrium on it is unstable".to_string()
        } else {
            format!("{stable} of its {all} equilibria are stable")
        };
        let _ = writeln!(
            s,
            "\n(no Hopf point on the branch, so no cycles born there; {state})"
        );
    }
    let delta = equilibria.state_names.iter().position(|n| n == "delta");
    if let Some(k) = delta {
        let worst = branches
            .iter()
            .flat_map(|b| b.points.iter())
            .map(|p| p.max[k].abs().max(p.min[k].abs()))
            .fold(0.0, f64::max);
        if worst > 0.0 {
            let _ = writeln!(
                s,
                "largest road-wheel angle on the cycles: {worst:.4} rad (the driver's steering is not limited in this model; real cars stop near 0.6 rad)"
            );
        }
    }
    s
}
