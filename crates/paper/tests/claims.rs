//! The paper's claims, and what the report states of them, asserted on the typed results of
//! `skidpad_paper::compute` (one run shared by every test). Where the paper gives a number, it
//! is read off a figure to about two digits, so the bounds here are that wide; exactness is
//! tested against direct solves in the crates below (`skidpad-analysis/tests/models.rs`).

use skidpad_cont::{Branch, Label};
use skidpad_paper::{compute, Paper};
use skidpad_steer::{Plant, RunStatus};
use std::sync::OnceLock;

fn paper() -> &'static Paper {
    static P: OnceLock<Paper> = OnceLock::new();
    P.get_or_init(|| compute().expect("the reproduction runs"))
}

fn folds(b: &Branch) -> Vec<f64> {
    b.special(Label::Lp).map(|s| s.param).collect()
}

#[test]
fn fig2_low_friction_folds_at_plus_minus_0_015_and_high_friction_further_out() {
    let p = paper();
    let lfr = folds(&p.fig2.lfr);
    let hfr = folds(&p.fig2.hfr);
    assert_eq!(lfr.len(), 2, "{lfr:?}");
    assert_eq!(hfr.len(), 2, "{hfr:?}");
    // Paper: δ ≈ ±0.015 rad, read off MATCONT's diagram.
    for d in &lfr {
        assert!((d.abs() - 0.015).abs() < 0.0015, "LFR fold at {d}");
    }
    assert!((lfr[0] + lfr[1]).abs() < 1e-12, "mirror-symmetric: {lfr:?}");
    // Fig. 2 spans ±0.06 and shows the HFR folds inside it, beyond the LFR ones.
    for d in &hfr {
        assert!(
            d.abs() > 2.0 * lfr[1].abs() && d.abs() < 0.06,
            "HFR fold at {d}"
        );
    }
}

#[test]
fn the_middle_branch_is_the_stable_focus_and_past_each_fold_a_saddle() {
    // The middle branch, through straight-ahead driving at δ = 0, is stable between the folds;
    // past each fold the branch continues as a saddle with exactly one positive eigenvalue (so
    // no stable steady turn is connected to straight-ahead driving beyond them).
    let b = &paper().fig2.lfr;
    let lp: Vec<usize> = b.special(Label::Lp).map(|s| s.index).collect();
    let outer: Vec<_> = b
        .points
        .iter()
        .enumerate()
        .filter(|(i, p)| p.label.is_none() && (*i < lp[0] || *i > lp[1]))
        .collect();
    let inner: Vec<_> = b
        .points
        .iter()
        .enumerate()
        .filter(|(i, p)| p.label.is_none() && *i > lp[0] && *i < lp[1])
        .collect();
    assert!(!outer.is_empty() && !inner.is_empty());
    // The branch through δ = 0 (straight-ahead, stable) lies between the folds in index …
    let straight = b
        .points
        .iter()
        .position(|p| p.param == 0.0 && p.state[0] == 0.0);
    let straight = straight.expect("the start point");
    let (stable_part, saddle_part) = if straight > lp[0] && straight < lp[1] {
        (&inner, &outer)
    } else {
        (&outer, &inner)
    };
    assert!(stable_part.iter().all(|(_, p)| p.stable));
    for (_, p) in saddle_part.iter() {
        let positive = p.eigenvalues.iter().filter(|e| e.re > 0.0).count();
        assert_eq!(positive, 1, "δ = {}: {:?}", p.param, p.eigenvalues);
    }
}

#[test]
fn fig5_the_simplified_models_keep_the_folds_close_to_the_real_plant() {
    let p = paper();
    let real = folds(&p.fig5[0].branch)[1];
    for m in &p.fig5[1..] {
        let d = folds(&m.branch)[1];
        assert!(
            (d - real).abs() < 0.1 * real,
            "{:?}: {d} vs {real}",
            m.model
        );
    }
    // Model (d) has exactly the equilibria of model (c): the same folds.
    let (c, d) = (folds(&p.fig5[2].branch), folds(&p.canonical));
    for (x, y) in c.iter().zip(&d) {
        assert!((x - y).abs() < 1e-10, "{c:?} vs {d:?}");
    }
}

#[test]
fn fig6_the_uncontrolled_car_spins_and_mcs_holds_a_turn_bounded_by_the_tyres() {
    let runs = &paper().fig6.runs;
    assert!(matches!(runs[0].run.status, RunStatus::Completed), "HFR");
    assert!(
        matches!(runs[1].run.status, RunStatus::Spun { .. }),
        "LFR spins"
    );
    for r in &runs[2..] {
        assert_eq!(r.run.status, RunStatus::Completed, "{}", r.label);
    }
    // It cannot follow the high-friction car: in a steady turn the rear axle bounds the yaw
    // rate, r ≤ μ D_r l/(m a_f V).
    let car = skidpad_vehicle::Car::paper(skidpad_vehicle::Road::Low);
    let r_max = skidpad_paper::claims::rear_axle_yaw_rate_bound(&car);
    let r_hfr = runs[0].run.final_r();
    assert!(r_max < r_hfr);
    for r in &runs[2..] {
        assert!(r.run.final_r() < r_max, "{}", r.label);
    }
}

#[test]
fn the_rear_axle_bound_is_the_plateau_of_the_closed_loop_steady_states() {
    // The closed form against the continued steady states of both closed loops: their largest
    // yaw rate reaches the bound to 0.1 % and never exceeds it.
    let p = paper();
    let car = skidpad_vehicle::Car::paper(skidpad_vehicle::Road::Low);
    let bound = skidpad_paper::claims::rear_axle_yaw_rate_bound(&car);
    let can = skidpad_vehicle::Canonical { car };
    for c in &p.fig7.closed {
        let r_max = c
            .curve
            .points
            .iter()
            .map(|q| {
                if c.plant == Plant::Canonical {
                    can.to_single_track(q.state[0], q.state[1], 20.0, 1.0)
                        .1
                        .abs()
                } else {
                    q.state[1].abs()
                }
            })
            .fold(0.0, f64::max);
        assert!(
            r_max <= bound * (1.0 + 1e-9),
            "{:?}: {r_max} > {bound}",
            c.plant
        );
        assert!(r_max > 0.999 * bound, "{:?}: {r_max} vs {bound}", c.plant);
    }
}

#[test]
fn every_figure_of_the_paper_has_a_claim_with_a_computed_verdict() {
    let claims = skidpad_paper::claims(paper());
    for fig in [
        "Fig. 2", "Fig. 4", "Fig. 5", "Fig. 6", "Fig. 7", "Fig. 8", "Fig. 9", "Fig. 10", "Fig. 11",
    ] {
        assert!(claims.iter().any(|c| c.figure == fig), "{fig}");
    }
    // The verdicts follow the measurements: the HFR path cannot be followed (rear-axle bound),
    // and the LFR fold is not at 0.015.
    let v = |fig: &str, needle: &str| {
        claims
            .iter()
            .find(|c| c.figure == fig && c.paper.contains(needle))
            .unwrap()
            .verdict
    };
    assert_eq!(v("Fig. 6", "follows"), skidpad_paper::Verdict::Differs);
    assert_eq!(v("Fig. 2", "low-friction"), skidpad_paper::Verdict::Differs);
    assert_eq!(v("Fig. 7", "no fold"), skidpad_paper::Verdict::Agrees);
}

#[test]
fn fig7_the_closed_loop_has_no_fold_and_a_larger_yaw_rate() {
    let f7 = &paper().fig7;
    let open_fold_r = f7
        .open
        .special(Label::Lp)
        .map(|s| s.state[1].abs())
        .fold(0.0, f64::max);
    for c in &f7.closed {
        assert_eq!(c.curve.special(Label::Lp).count(), 0, "{:?}", c.plant);
        // The steady states simulated from rest lie on the continued curve.
        for s in c.simulated.iter().filter(|s| s.residual < 1e-5) {
            assert!(s.curve_distance < 1e-4, "{:?} at δ = {}", c.plant, s.delta);
        }
        // Larger steady yaw rate than the open loop's fold allows.
        let r_max = c
            .simulated
            .iter()
            .filter(|s| s.stable && s.residual < 1e-5)
            .map(|s| s.r.abs())
            .fold(0.0, f64::max);
        assert!(
            r_max > open_fold_r,
            "{:?}: {r_max} vs {open_fold_r}",
            c.plant
        );
    }
    // On the canonical plant every simulated steady state over |δ| ≤ 0.06 settles and is stable.
    let can = f7
        .closed
        .iter()
        .find(|c| c.plant == Plant::Canonical)
        .unwrap();
    assert_eq!(can.simulated.len(), 13);
    assert!(can.simulated.iter().all(|s| s.stable && s.residual < 1e-5));
}

#[test]
fn fig8_nonlinear_reference_tracks_beta_better_linear_tracks_r_better() {
    let p = paper();
    let rms = |k: usize| p.fig8.runs[k].run.rms_tracking.expect("MCS run");
    let (lin, non) = (rms(1), rms(2));
    assert!(non.beta < lin.beta, "β: {non:?} vs {lin:?}");
    assert!(lin.r < non.r, "r: {lin:?} vs {non:?}");
    for f in [&p.fig8, &p.fig9] {
        for r in &f.runs {
            assert_eq!(
                r.run.status,
                RunStatus::Completed,
                "δ = {}: {}",
                f.delta,
                r.label
            );
        }
    }
}

#[test]
fn fig10_mcs_absorbs_the_simplifications() {
    let runs = &paper().fig10.runs;
    let (a, b) = (&runs[0].run, &runs[1].run);
    // The same steady turn to within 1 % of its yaw rate and 0.5 mrad of sideslip.
    assert!((a.final_r() - b.final_r()).abs() < 0.01 * a.final_r().abs());
    assert!((a.final_beta() - b.final_beta()).abs() < 5e-4);
}

/// The tuning's cost, recomputed here from a run's series (independently of the optimiser's
/// own bookkeeping): ∫ ((β − β_m)/β_s)² + ((r − r_m)/r_s)² dt with β_s, r_s the final
/// reference values.
fn tracking_cost(c_e: &[f64]) -> f64 {
    let mut spec = skidpad_steer::optimise::tuning_spec();
    spec.mcs_mut().unwrap().c_e = Some(c_e.to_vec());
    let run = skidpad_steer::run(&spec).unwrap();
    assert_eq!(run.status, RunStatus::Completed);
    let s = &run.series;
    let bs = s.beta_ref.last().unwrap().abs();
    let rs = s.r_ref.last().unwrap().abs();
    (1..s.t.len())
        .map(|k| {
            let e =
                ((s.beta[k] - s.beta_ref[k]) / bs).powi(2) + ((s.r[k] - s.r_ref[k]) / rs).powi(2);
            e * (s.t[k] - s.t[k - 1])
        })
        .sum()
}

#[test]
fn fig11_the_tuned_output_weights_beat_the_start_at_the_same_norm() {
    let f = &paper().fig11;
    let norm = |c: &[f64]| c[0].hypot(c[1]);
    assert!((norm(&f.tuned.c_e) - norm(&f.start)).abs() < 1e-12 * norm(&f.start));
    let (start, tuned) = (tracking_cost(&f.start), tracking_cost(&f.tuned.c_e));
    assert!(
        (tuned - f.tuned.cost).abs() < 1e-9 * tuned,
        "{tuned} vs {}",
        f.tuned.cost
    );
    assert!(tuned < 0.9 * start, "tuned {tuned} vs start {start}");
    for r in &f.runs {
        assert_eq!(r.run.status, RunStatus::Completed, "{}", r.label);
    }
    // The tuned C_e keeps control with the limited actuator too, within its lock.
    let limited = &f.runs[2].run;
    assert!(limited.peak_delta_f <= skidpad_vehicle::Actuator::DEFAULT.max_angle * (1.0 + 1e-6));
    assert!(
        limited.saturated_time > 0.0,
        "the slew limit acts on the step"
    );
}

#[test]
fn robustness_no_car_spins_with_mcs_most_spin_without() {
    let study = &paper().robustness;
    let open = skidpad_study::LoopSummary::of(&study.open);
    let mcs = skidpad_study::LoopSummary::of(&study.mcs);
    assert_eq!((open.runs, mcs.runs), (400, 400));
    assert_eq!(mcs.spun, 0, "MCS: 0 of 400 spin");
    assert_eq!(mcs.failed + open.failed, 0);
    assert!(open.spun > 300, "open loop: {} of 400 spin", open.spun);
}

#[test]
fn spin_map_no_car_spins_inside_the_fold() {
    let m = &paper().spin_map;
    assert_eq!(m.rows.len(), 24 * 15);
    assert_eq!(m.counts.inside_spun, 0, "{:?}", m.counts);
    assert!(
        m.counts.beyond_spun > 10 * m.counts.beyond_kept.max(1),
        "{:?}",
        m.counts
    );
}

#[test]
fn portrait_a_stable_focus_between_two_saddles() {
    let p = &paper().portrait;
    let kinds: Vec<_> = p.portrait.equilibria.iter().map(|e| e.kind).collect();
    use skidpad_analysis::EqType::*;
    assert_eq!(kinds, vec![Saddle, StableFocus, Saddle]);
    let (fine, coarse) = (p.portrait.basin.fraction, p.coarse.fraction);
    assert!(
        fine > 0.1 && fine < 0.9 && (fine - coarse).abs() < 0.02,
        "{fine} vs {coarse}"
    );
}

/// The controller comparison: every controller within the actuator's limits; past the LFR
/// car's fold the open loop spins on every step while MCS, PI and LQR hold it; the baselines
/// spin no perturbed car either.
#[test]
fn controller_comparison_within_actuator_limits() {
    let p = paper();
    let c = &p.comparison;
    let act = skidpad_vehicle::Actuator::DEFAULT;
    assert_eq!(c.steps.len(), 5 * 4);
    for o in c
        .steps
        .iter()
        .chain(c.iso7401.iter().map(|t| &t.outcome))
        .filter(|o| o.controller != "open loop")
    {
        assert!(o.peak_delta_f <= act.max_angle + 1e-12, "{o:?}");
        assert!(o.peak_delta_f_rate <= act.max_rate + 1e-9, "{o:?}");
    }
    for o in c.steps.iter().filter(|o| o.manoeuvre.starts_with("LFR")) {
        let spun = matches!(o.status, skidpad_steer::RunStatus::Spun { .. });
        assert_eq!(spun, o.controller == "open loop", "{o:?}");
    }
    for rows in [&p.robustness.pi_limited, &p.robustness.lqr_limited] {
        let s = skidpad_study::LoopSummary::of(rows);
        assert_eq!((s.runs, s.spun, s.failed), (400, 0, 0));
    }
    // The low-friction car cannot reach 0.3 g with any controller: no sine-with-dwell test.
    for d in c.swd.iter().filter(|d| d.car == "LFR") {
        assert!(d.test.benchmark.a.is_none() && d.test.runs.is_empty());
    }
}
