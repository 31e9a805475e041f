//! Each claim of the paper beside what skidpad measured, with a verdict computed from the
//! results of [`crate::compute`] (never written by hand).

use crate::Paper;
use skidpad_cont::Label;
use skidpad_steer::{CarRun, RunStatus};
use skidpad_vehicle::{Actuator, Car, Road};

/// How a measurement compares with the paper's statement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// What we measured supports the statement.
    Agrees,
    /// What we measured contradicts it (or matches only in part).
    Differs,
    /// The paper gives too little to compare with.
    NotChecked,
}

impl Verdict {
    /// `agrees`, `differs` or `not checked`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Differs => "differs",
            Verdict::NotChecked => "not checked",
        }
    }

    fn of(ok: bool) -> Verdict {
        if ok {
            Verdict::Agrees
        } else {
            Verdict::Differs
        }
    }
}

/// One claim of the paper.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// The figure it is about (`Fig. 2`, ...).
    pub figure: &'static str,
    /// What the paper says.
    pub paper: String,
    /// What skidpad measured.
    pub measured: String,
    /// The comparison.
    pub verdict: Verdict,
    /// Why, or what the difference means.
    pub why: String,
}

fn lps(b: &skidpad_cont::Branch) -> Vec<f64> {
    b.special(Label::Lp).map(|s| s.param).collect()
}

fn spun(r: &CarRun) -> bool {
    matches!(r.status, RunStatus::Spun { .. })
}

fn held(r: &CarRun) -> bool {
    r.status == RunStatus::Completed
}

/// The steady yaw-rate bound of a car through its rear axle: the yaw balance
/// `a_f F_f = a_r F_r` with the lateral balance `m V r = F_f + F_r` gives
/// `r = F_r l/(m a_f V) ≤ μ D_r l/(m a_f V)` — for plant (1)–(3) and for plant (10) alike.
pub fn rear_axle_yaw_rate_bound(car: &Car) -> f64 {
    let v = &car.vehicle;
    car.mu * car.peak_forces().1 * v.wheelbase() / (v.mass * v.a_f * v.speed)
}

/// Every claim of the paper, figure by figure, with the measured values.
pub fn claims(p: &Paper) -> Vec<Claim> {
    let mut out = Vec::new();
    let lfr = lps(&p.fig2.lfr);
    let hfr = lps(&p.fig2.hfr);
    let lfr_max = lfr.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    let hfr_max = hfr.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    let gap = lfr_max - 0.015;
    out.push(Claim {
        figure: "Fig. 2",
        paper: "low-friction road: saddle-node (fold) bifurcations at δ ≈ ±0.015 rad".into(),
        measured: format!("folds at δ = ±{lfr_max:.5} rad"),
        verdict: Verdict::of(gap.abs() < 5e-4),
        why: format!(
            "{lfr_max:.5} rounds to {:.3}, not 0.015: the gap is {gap:.5} rad ({:.1} %). The paper reads its value off a MATCONT diagram and gives no more digits; with Tables 1–2 as printed the fold is where we report it.",
            lfr_max,
            100.0 * gap / 0.015
        ),
    });
    out.push(Claim {
        figure: "Fig. 2",
        paper: "high-friction road: the folds lie further out, inside the plotted ±0.06 rad".into(),
        measured: format!("folds at δ = ±{hfr_max:.5} rad"),
        verdict: Verdict::of(hfr_max > lfr_max && hfr_max < 0.06),
        why: "located on the same continuation with exact Jacobians.".into(),
    });
    let peak_ok = Road::ALL.into_iter().enumerate().all(|(k, road)| {
        let t = road.formulas();
        [t[0].d, t[1].d].iter().enumerate().all(|(axle, d)| {
            let m = p.fig4.force[k][axle].iter().fold(0.0_f64, |a, b| a.max(*b));
            (m - d).abs() < 1e-3 * d
        })
    });
    out.push(Claim {
        figure: "Fig. 4",
        paper: "Magic Formula characteristics of Table 2 (peak D per axle and road)".into(),
        measured: "the curves' maxima on α ∈ [0, 0.5] rad equal D to 0.1 %".into(),
        verdict: Verdict::of(peak_ok),
        why: "Table 2's coefficients are used as printed.".into(),
    });
    let f5: Vec<f64> = p
        .fig5
        .iter()
        .map(|m| lps(&m.branch).iter().fold(0.0_f64, |a, b| a.max(b.abs())))
        .collect();
    let close = f5.iter().all(|d| (d - f5[0]).abs() < 0.2 * f5[0]);
    out.push(Claim {
        figure: "Fig. 5",
        paper: "models (a), (b), (c) have qualitatively the same diagram, folds close together"
            .into(),
        measured: format!(
            "fold |δ| of (a), (b), (c): {}",
            f5.iter()
                .map(|d| format!("{d:.5}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        verdict: Verdict::of(close && f5.len() == 3),
        why: "a qualitative claim, judged as: every fold within 20 % of model (a)'s (the paper gives no values); the figure zooms on the folds as the paper does.".into(),
    });
    let r6 = &p.fig6.runs;
    out.push(Claim {
        figure: "Fig. 6",
        paper: "at δ = 0.03 rad the uncontrolled low-friction car spins; the high-friction car does not; MCS keeps the low-friction car from spinning".into(),
        measured: format!(
            "LFR no control: {}; HFR: {}; MCS on plant (10): {}",
            r6[1].run.status.as_str(),
            r6[0].run.status.as_str(),
            r6[2].run.status.as_str()
        ),
        verdict: Verdict::of(spun(&r6[1].run) && held(&r6[0].run) && held(&r6[2].run)),
        why: format!(
            "also with the real plant and the limited actuator: {}.",
            r6[4].run.status.as_str()
        ),
    });
    let car = Car::paper(Road::Low);
    let bound = rear_axle_yaw_rate_bound(&car);
    let (r_hfr, r_mcs) = (r6[0].run.final_r(), r6[2].run.final_r());
    out.push(Claim {
        figure: "Fig. 6",
        paper: "with MCS the low-friction car follows the high-friction car's path".into(),
        measured: format!("steady r = {r_mcs:.4} rad/s with MCS vs {r_hfr:.4} rad/s of the HFR car"),
        verdict: Verdict::of((r_mcs - r_hfr).abs() < 0.05 * r_hfr),
        why: format!(
            "no controller can: in a steady turn the rear axle bounds the yaw rate, r = F_r l/(m a_f V) ≤ μ D_r l/(m a_f V) = {bound:.4} rad/s for the low-friction car (plants (1)–(3) and (10) alike), below the {r_hfr:.4} rad/s the HFR path needs."
        ),
    });
    let f7 = &p.fig7;
    let folds: usize = f7
        .closed
        .iter()
        .map(|c| c.curve.special(Label::Lp).count())
        .sum();
    let lock = Actuator::DEFAULT.max_angle;
    let count = |v: &[skidpad_steer::steady::SimulatedSteadyState], in_lock: bool| {
        v.iter()
            .filter(|s| s.held() && (!in_lock || s.peak_delta_f <= lock))
            .count()
    };
    let can = &f7.closed[0];
    let real = &f7.closed[1];
    out.push(Claim {
        figure: "Fig. 7",
        paper: "with MCS the closed loop has no fold and is stable for every steer angle shown (|δ| ≤ 0.06 rad)".into(),
        measured: format!(
            "{folds} closed-loop folds; held from rest (settled, stable off the gain manifold, |β| < 10°): plant (10) {}/{n}, real plant {}/{n} with the ideal actuator — of these within the {lock} rad lock on the way: {} and {}; with the limited actuator {} and {}",
            count(&can.simulated, false),
            count(&real.simulated, false),
            count(&can.simulated, true),
            count(&real.simulated, true),
            count(&can.simulated_limited, false),
            count(&real.simulated_limited, false),
            n = can.simulated.len()
        ),
        verdict: Verdict::of(folds == 0 && count(&can.simulated, false) == can.simulated.len()),
        why: "the paper's set-up (plant (10), unlimited steering) agrees; where the transient needs front-wheel angles beyond the lock the stability is not physical, and the limited actuator shows what remains.".into(),
    });
    let rms = |r: &CarRun| {
        r.rms_tracking
            .map(|t| (t.beta, t.r))
            .unwrap_or((f64::NAN, f64::NAN))
    };
    let (l2, n2) = (&p.fig8.runs[1].run, &p.fig8.runs[2].run);
    out.push(Claim {
        figure: "Fig. 8",
        paper: "δ = 0.02 rad: the nonlinear reference gives better tracking of β".into(),
        measured: format!(
            "RMS β − β_m: nonlinear {:.2e}, linear {:.2e} rad (plant (10))",
            rms(n2).0,
            rms(l2).0
        ),
        verdict: Verdict::of(rms(n2).0 < rms(l2).0),
        why: "weights α, β_w and Q are not given in the paper; ours are stated above.".into(),
    });
    out.push(Claim {
        figure: "Fig. 8",
        paper: "δ = 0.02 rad: the linear reference gives better tracking of r".into(),
        measured: format!(
            "RMS r − r_m: linear {:.2e}, nonlinear {:.2e} rad/s (plant (10))",
            rms(l2).1,
            rms(n2).1
        ),
        verdict: Verdict::of(rms(l2).1 < rms(n2).1),
        why: "the same weights for both references.".into(),
    });
    let (l4, n4) = (&p.fig9.runs[1].run, &p.fig9.runs[2].run);
    out.push(Claim {
        figure: "Fig. 9",
        paper: "δ = 0.04 rad: the linear reference gives the smaller δ_f spike".into(),
        measured: format!(
            "peak |δ_f|: linear {:.4}, nonlinear {:.4} rad (plant (10)); real plant: {:.4}, {:.4} rad",
            l4.peak_delta_f, n4.peak_delta_f, p.fig9.runs[3].run.peak_delta_f, p.fig9.runs[4].run.peak_delta_f
        ),
        verdict: Verdict::of(l4.peak_delta_f < n4.peak_delta_f),
        why: "on the paper's plant (10); the spike sizes depend on the unstated weights.".into(),
    });
    let r10 = &p.fig10.runs;
    let (a, b) = (&r10[0].run, &r10[1].run);
    let dr = (a.final_r() - b.final_r()).abs() / a.final_r().abs();
    out.push(Claim {
        figure: "Fig. 10",
        paper: "removing the ideal mass distribution and the linear front tyre changes the closed loop little".into(),
        measured: format!(
            "final r differs by {:.2} %, final β by {:.1e} rad; the transient's peak |δ_f| grows {:+.0} % ({:.4} vs {:.4} rad)",
            100.0 * dr,
            (a.final_beta() - b.final_beta()).abs(),
            100.0 * (b.peak_delta_f / a.peak_delta_f - 1.0),
            a.peak_delta_f,
            b.peak_delta_f
        ),
        verdict: Verdict::of(dr < 0.01),
        why: format!(
            "with the limited actuator the real plant {} with peak |δ_f| {:.4} rad.",
            if held(&r10[2].run) { "holds the turn" } else { "does not hold the turn" },
            r10[2].run.peak_delta_f
        ),
    });
    let f11 = &p.fig11;
    let beyond: Vec<&crate::RegionRun> = f11.region.iter().filter(|g| spun(&g.open)).collect();
    let ideal_ok = beyond.iter().filter(|g| held(&g.ideal)).count();
    let ideal_in_lock = beyond
        .iter()
        .filter(|g| held(&g.ideal) && g.ideal.peak_delta_f <= lock)
        .count();
    let limited_ok = beyond.iter().filter(|g| held(&g.limited)).count();
    out.push(Claim {
        figure: "Fig. 11",
        paper: "MCS on the untransformed plant with a numerically optimal C_e still enlarges the stability region".into(),
        measured: format!(
            "of {} step steers where the uncontrolled car spins (δ = {}), MCS in (β, r) holds {} with the ideal actuator ({} within the {lock} rad lock) and {} with the limited actuator",
            beyond.len(),
            beyond.iter().map(|g| format!("{}", g.delta)).collect::<Vec<_>>().join(", "),
            ideal_ok,
            ideal_in_lock,
            limited_ok
        ),
        verdict: Verdict::of(!beyond.is_empty() && ideal_in_lock == beyond.len()),
        why: format!(
            "with unlimited steering it holds {ideal_ok} of {n} steps, but {} of those need front-wheel angles beyond the lock, up to {:.1} rad; with the limited actuator {limited_ok} of {n} hold, so the region grows, but less than an unlimited loop suggests.",
            ideal_ok - ideal_in_lock,
            beyond.iter().map(|g| g.ideal.peak_delta_f).fold(0.0, f64::max),
            n = beyond.len()
        ),
    });
    out.push(Claim {
        figure: "Fig. 11",
        paper: "C_e is found by numerical optimisation (no cost function or values given)".into(),
        measured: format!(
            "optimal C_e = [{:.4}, {:.4}] at cost {:.4}; cost landscape over the direction of C_e in `fig11_landscape.*`",
            f11.tuned.c_e[0], f11.tuned.c_e[1], f11.tuned.cost
        ),
        verdict: Verdict::NotChecked,
        why: "the paper gives neither the cost nor the C_e it found.".into(),
    });
    out
}
