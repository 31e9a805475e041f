//! Cycles of systems whose orbits are known in closed form.

use super::*;
use crate::palc::{continuation, ContinuationPar};
use skidpad_core::Scalar;
use std::f64::consts::PI;

/// `r' = p r + a r³ + b r⁵`, `θ' = ω + c r²` in Cartesian form.
#[derive(Clone, Copy)]
struct Radial {
    a: f64,
    b: f64,
    omega: f64,
    c: f64,
}

impl System for Radial {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        1
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let r2 = x[0] * x[0] + x[1] * x[1];
        let g = p[0] + r2 * self.a + r2 * r2 * self.b;
        let w = r2 * self.c + self.omega;
        f[0] = x[0] * g - x[1] * w;
        f[1] = x[1] * g + x[0] * w;
    }
}

fn hopf_branch<M: System + Clone>(
    sys: M,
    p0: f64,
    x0: &[f64],
    lo: f64,
    hi: f64,
) -> (Problem<M>, Branch) {
    let problem = Problem::new(sys, vec![p0], 0);
    let par = ContinuationPar {
        p_min: lo,
        p_max: hi,
        ..Default::default()
    };
    let b = continuation(&problem, x0, &par).unwrap();
    (problem, b)
}

#[test]
fn hopf_normal_form_gives_the_exact_circles() {
    // supercritical, with a twist: radius √p, period 2π/(ω + c p), multiplier exp(−2p T)
    let sys = Radial {
        a: -1.0,
        b: 0.0,
        omega: 2.0,
        c: 0.5,
    };
    let (problem, eq) = hopf_branch(sys, -0.5, &[0.0, 0.0], -0.5, 1.0);
    let h = eq.special(Label::Hopf).next().unwrap();
    assert!(h.param.abs() < 1e-12);
    // between mesh points the collocation polynomial is accurate to O(h^{m+1}) (at them to
    // O(h^{2m})): 40 intervals put the extrema within 1e-10 of the circle
    let opts = CycleOptions {
        p_max: 1.0,
        ntst: 40,
        ..Default::default()
    };
    let br = cycles_from_hopf(&problem, &eq, h, &opts).unwrap();
    let origin = br.hopf.as_ref().unwrap();
    assert!(origin.l1.unwrap() < 0.0);
    assert!((origin.transversality.unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(br.stop, CycleStop::ParameterWindow { bound: 1.0 });
    assert!(br.points.len() > 5);
    for pt in &br.points {
        let r = pt.param.sqrt();
        assert!(pt.param > 0.0, "cycles on the unstable side");
        assert!((pt.max[0] - r).abs() < 1e-9, "{} vs {r}", pt.max[0]);
        assert!((pt.min[1] + r).abs() < 1e-9);
        let t = 2.0 * PI / (2.0 + 0.5 * pt.param);
        assert!((pt.period - t).abs() < 1e-9 * t, "{} vs {t}", pt.period);
        let nontrivial = (-2.0 * pt.param * t).exp();
        let m = &pt.multipliers;
        assert!(pt.trivial_error < 1e-9);
        let other = if (m[0].re - 1.0).abs() < (m[1].re - 1.0).abs() {
            m[1]
        } else {
            m[0]
        };
        assert!(
            (other.re - nontrivial).abs() < 1e-8,
            "{} vs {nontrivial}",
            other.re
        );
        assert!(pt.stable);
        assert!((pt.l2_norm - r).abs() < 1e-9);
    }
    assert!(br.special_points.is_empty());
}

#[test]
fn the_normal_form_predicts_the_first_cycle() {
    // p = p_H − ω l₁ ρ²/α′ to leading order: here r² = p exactly, r = 2ρ‖q‖·… — the first
    // orbit's parameter agrees with the prediction to the next order in ds
    let sys = Radial {
        a: -1.0,
        b: 0.0,
        omega: 1.0,
        c: 0.0,
    };
    let (problem, eq) = hopf_branch(sys, -0.5, &[0.0, 0.0], -0.5, 1.0);
    let h = eq.special(Label::Hopf).next().unwrap();
    for ds in [1e-2, 1e-3] {
        let opts = CycleOptions {
            ds,
            max_points: 1,
            ..Default::default()
        };
        let br = cycles_from_hopf(&problem, &eq, h, &opts).unwrap();
        let o = br.hopf.as_ref().unwrap();
        let first = &br.points[0];
        // the orbit's L2 norm is ds (the pseudo-arclength condition): radius ds = √2 ρ
        let rho = ds / 2f64.sqrt();
        let predicted = o.param + o.amplitude_coefficient.unwrap() * rho * rho;
        assert!(
            (first.param - predicted).abs() < 1e-6 * ds,
            "{} vs {predicted}",
            first.param
        );
        assert!((first.max[0] - first.param.sqrt()).abs() < 1e-10);
    }
}

#[test]
fn subcritical_hopf_turns_at_the_fold_of_cycles() {
    // r' = p r + r³ − r⁵: unstable cycles from p = 0 (p < 0), a fold of cycles at
    // p = −1/4, r² = 1/2, stable cycles beyond it
    let sys = Radial {
        a: 1.0,
        b: -1.0,
        omega: 1.0,
        c: 0.0,
    };
    let (problem, eq) = hopf_branch(sys, -0.5, &[0.0, 0.0], -0.5, 0.5);
    let h = eq.special(Label::Hopf).next().unwrap();
    let opts = CycleOptions {
        p_min: -0.5,
        p_max: 0.5,
        ds: 0.02,
        ..Default::default()
    };
    let br = cycles_from_hopf(&problem, &eq, h, &opts).unwrap();
    assert!(br.hopf.as_ref().unwrap().l1.unwrap() > 0.0);
    let lpc: Vec<_> = br.special(CycleLabel::Lpc).collect();
    assert_eq!(lpc.len(), 1, "{:?}", br.special_points);
    let l = lpc[0];
    assert_eq!(l.status, Location::Located);
    assert!((l.param + 0.25).abs() < 1e-9, "{}", l.param);
    let (_, rmax) = l.orbit.extrema(0);
    assert!((rmax - 0.5f64.sqrt()).abs() < 1e-6, "{rmax}");
    // stability changes at the fold: unstable before, stable after
    let before = &br.points[l.index - 1];
    let after = &br.points[l.index + 1];
    assert!(!before.stable && after.stable);
    // the first cycles lie on the stable side of the equilibrium (p < 0)
    assert!(br.points[0].param < 0.0);
}

/// Two uncoupled planar systems: a Hopf normal-form cycle of radius √p and a linear focus
/// `z' = (p − ½) z + i ω₂ z`, so the cycle's multipliers include `e^{(p − ½)T} e^{±iω₂T}`:
/// a Neimark–Sacker point at exactly `p = ½`.
#[derive(Clone, Copy)]
struct CycleTimesFocus;

impl System for CycleTimesFocus {
    fn n_states(&self) -> usize {
        4
    }
    fn n_params(&self) -> usize {
        1
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let r2 = x[0] * x[0] + x[1] * x[1];
        f[0] = x[0] * (p[0] - r2) - x[1];
        f[1] = x[1] * (p[0] - r2) + x[0];
        let s = p[0] - 0.5;
        f[2] = x[2] * s - x[3] * 0.7;
        f[3] = x[3] * s + x[2] * 0.7;
    }
}

#[test]
fn neimark_sacker_is_located_where_the_focus_loses_stability() {
    let (problem, eq) = hopf_branch(CycleTimesFocus, -0.4, &[0.0; 4], -0.4, 0.45);
    let h = eq
        .special(Label::Hopf)
        .find(|h| h.param.abs() < 1e-9)
        .expect("Hopf at p = 0");
    let opts = CycleOptions {
        p_max: 0.9,
        ds: 0.05,
        ..Default::default()
    };
    let br = cycles_from_hopf(&problem, &eq, h, &opts).unwrap();
    let ns: Vec<_> = br.special(CycleLabel::Ns).collect();
    assert_eq!(ns.len(), 1, "{:?}", br.special_points);
    assert!((ns[0].param - 0.5).abs() < 1e-9, "{}", ns[0].param);
    let m = &ns[0].multipliers;
    // the pair on the unit circle at angle ω₂ T = 0.7 · 2π
    let pair = m.iter().find(|m| m.im > 1e-6).unwrap();
    assert!((pair.re.hypot(pair.im) - 1.0).abs() < 1e-8);
    let angle = pair.im.atan2(pair.re).rem_euclid(2.0 * PI);
    let want = (0.7 * 2.0 * PI).rem_euclid(2.0 * PI);
    assert!((angle - want).abs() < 1e-8 || (angle - (2.0 * PI - want)).abs() < 1e-8);
    assert!(br.special(CycleLabel::Pd).next().is_none());
    assert!(br.points.iter().all(|p| p.stable == (p.param < 0.5)));
}

#[test]
fn bad_options_are_refused_by_name() {
    let bad = CycleOptions {
        ntst: 1,
        ..Default::default()
    };
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("ntst"), "{e}");
    let bad = CycleOptions {
        ds: f64::NAN,
        ..Default::default()
    };
    assert!(bad.validate().unwrap_err().to_string().contains("`ds`"));
    let bad = CycleOptions {
        ncol: 9,
        ..Default::default()
    };
    assert!(bad.validate().unwrap_err().to_string().contains("ncol"));
}

#[test]
fn a_sampled_orbit_is_corrected_and_continued() {
    let sys = Radial {
        a: -1.0,
        b: 0.0,
        omega: 1.0,
        c: 0.0,
    };
    // a rough circle of radius 0.9 at p = 0.64 (true radius 0.8), period guessed 6.0
    let times: Vec<f64> = (0..50).map(|i| i as f64 * 6.0 / 50.0).collect();
    let states: Vec<Vec<f64>> = times
        .iter()
        .map(|t| {
            vec![
                0.9 * (t * 2.0 * PI / 6.0).cos(),
                0.9 * (t * 2.0 * PI / 6.0).sin(),
            ]
        })
        .collect();
    let orbit = Orbit::from_samples(&times, &states, 6.0, 0.64, 20, 4).unwrap();
    let problem = Problem::new(sys, vec![0.64], 0);
    let opts = CycleOptions {
        p_max: 1.0,
        ..Default::default()
    };
    let br = cycles_from_orbit(&problem, &orbit, true, &opts).unwrap();
    let p0 = &br.points[0];
    assert!((p0.param - 0.64).abs() < 1e-15);
    assert!((p0.max[0] - 0.8).abs() < 1e-9);
    assert!((p0.period - 2.0 * PI).abs() < 1e-9);
    assert!(br.points.iter().all(|p| p.param >= 0.64 - 1e-12));
    assert_eq!(br.stop, CycleStop::ParameterWindow { bound: 1.0 });
}

/// The unit circle `r = 1, z = 0` with the transverse plane `(r − 1, z)` turning half a turn
/// per revolution (a Möbius band): in the turning frame `u' = diag(p, −1) u`, so the cycle
/// exists for every `p`, its period is 2π and its multipliers are `1, −e^{2πp}, −e^{−2π}`:
/// a period doubling at exactly `p = 0`.
#[derive(Clone, Copy)]
struct MobiusBand;

impl System for MobiusBand {
    fn n_states(&self) -> usize {
        3
    }
    fn n_params(&self) -> usize {
        1
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
        let (c, s) = (x[0] / r, x[1] / r);
        let (rho, z) = (r - 1.0, x[2]);
        let (mean, half) = ((p[0] - 1.0) * 0.5, (p[0] + 1.0) * 0.5);
        let drho = (mean + half * c) * rho + half * s * z - z * 0.5;
        let dz = half * s * rho + (mean - half * c) * z + rho * 0.5;
        f[0] = drho * c - x[1];
        f[1] = drho * s + x[0];
        f[2] = dz;
    }
}

#[test]
fn period_doubling_is_located_where_the_flip_multiplier_reaches_minus_one() {
    let times: Vec<f64> = (0..64).map(|i| i as f64 * 2.0 * PI / 64.0).collect();
    let states: Vec<Vec<f64>> = times.iter().map(|t| vec![t.cos(), t.sin(), 0.0]).collect();
    let orbit = Orbit::from_samples(&times, &states, 2.0 * PI, -0.3, 30, 4).unwrap();
    let problem = Problem::new(MobiusBand, vec![-0.3], 0);
    let opts = CycleOptions {
        p_max: 0.3,
        ds: 0.05,
        ..Default::default()
    };
    let br = cycles_from_orbit(&problem, &orbit, true, &opts).unwrap();
    let pd: Vec<_> = br.special(CycleLabel::Pd).collect();
    assert_eq!(pd.len(), 1, "{:?}", br.special_points);
    assert_eq!(pd[0].status, Location::Located);
    assert!(pd[0].param.abs() < 1e-9, "{}", pd[0].param);
    let flip = pd[0]
        .multipliers
        .iter()
        .find(|m| (m.re + 1.0).abs() < 1e-6)
        .expect("a multiplier at −1");
    assert!(flip.im.abs() < 1e-12);
    for pt in &br.points {
        assert!((pt.period - 2.0 * PI).abs() < 1e-9);
        let want = -(2.0 * PI * pt.param).exp();
        assert!(
            pt.multipliers
                .iter()
                .any(|m| (m.re - want).abs() < 1e-7 * want.abs()),
            "{:?} vs {want}",
            pt.multipliers
        );
        if pt.label.is_none() {
            assert_eq!(pt.stable, pt.param < 0.0);
        }
    }
    assert!(br.special(CycleLabel::Ns).next().is_none());
    assert!(br.special(CycleLabel::Lpc).next().is_none());
}

/// Two Hopf points joined by one branch of cycles: `r' = r (p (1 − p) − r²)`, cycles of radius
/// `√(p(1 − p))` for `0 < p < 1`.
#[derive(Clone, Copy)]
struct Bubble;

impl System for Bubble {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        1
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let r2 = x[0] * x[0] + x[1] * x[1];
        let g = p[0] * (-p[0] + 1.0) - r2;
        f[0] = x[0] * g - x[1];
        f[1] = x[1] * g + x[0];
    }
}

#[test]
fn a_branch_joining_two_hopf_points_stops_at_the_second() {
    let (problem, eq) = hopf_branch(Bubble, -0.5, &[0.0, 0.0], -0.5, 1.5);
    let hs: Vec<_> = eq.special(Label::Hopf).collect();
    assert_eq!(hs.len(), 2);
    for (h, other) in [(hs[0], hs[1].param), (hs[1], hs[0].param)] {
        let opts = CycleOptions {
            p_min: -0.5,
            p_max: 1.5,
            ds: 0.01,
            ds_max: 0.2,
            ..Default::default()
        };
        let br = cycles_from_hopf(&problem, &eq, h, &opts).unwrap();
        match br.stop {
            CycleStop::Collapsed { param } => assert!((param - other).abs() < 0.1, "{param}"),
            ref s => panic!("stopped: {s:?}"),
        }
        assert!(br.special_points.is_empty(), "{:?}", br.special_points);
        for p in &br.points {
            let r = (p.param * (1.0 - p.param)).sqrt();
            assert!((p.max[0] - r).abs() < 1e-6, "{} vs {r}", p.max[0]);
        }
    }
}
