//! The engine on systems whose bifurcations are known in closed form.

use skidpad_cont::{
    continuation, ContinuationPar, Kernel, Label, Location, Problem, Scalar, SpecialPoint,
    StopReason, System,
};

macro_rules! system {
    ($name:ident, $n:expr, $np:expr, |$x:ident, $p:ident, $f:ident| $body:block) => {
        #[derive(Clone)]
        struct $name;
        impl System for $name {
            fn n_states(&self) -> usize {
                $n
            }
            fn n_params(&self) -> usize {
                $np
            }
            fn state_names(&self) -> Vec<String> {
                (0..$n).map(|i| format!("x{i}")).collect()
            }
            fn param_names(&self) -> Vec<String> {
                (0..$np).map(|i| format!("p{i}")).collect()
            }
            fn rhs<S: Scalar>(&self, $x: &[S], $p: &[S], $f: &mut [S]) $body
        }
    };
}

// x' = p − x², y' = −y: fold at p = 0 with a = ½ pᵀB(q,q) = −1.
system!(Fold2, 2, 1, |x, p, f| {
    f[0] = p[0] - x[0] * x[0];
    f[1] = -x[1] + x[0] * x[0] * 0.5;
});

// Supercritical Hopf normal form: Hopf of the origin at p = 0 with ω = 2.
system!(HopfNf, 2, 1, |x, p, f| {
    let r2 = x[0] * x[0] + x[1] * x[1];
    f[0] = x[0] * p[0] - x[1] * 2.0 - x[0] * r2;
    f[1] = x[0] * 2.0 + x[1] * p[0] - x[1] * r2;
});

// Saddle whose trace crosses zero at p = 0.3: a neutral saddle, not a Hopf point.
system!(NeutralSaddle, 2, 1, |x, p, f| {
    f[0] = x[1];
    f[1] = x[0] + x[1] * (p[0] - 0.3);
});

// Transcritical crossing x' = p x − x² (+ a decoupled stable state): BP at p = 0.
system!(Transcritical, 2, 1, |x, p, f| {
    f[0] = p[0] * x[0] - x[0] * x[0];
    f[1] = -x[1];
});

// A three-state system with two folds (cubic S-curve) coupled to stable linear states.
system!(SCurve3, 3, 2, |x, p, f| {
    f[0] = p[0] + x[0] - x[0] * x[0] * x[0] + x[1] * 0.1;
    f[1] = -x[1] * 2.0 + x[2] + p[1];
    f[2] = -x[2] - x[1] * 0.5;
});

fn par(p_min: f64, p_max: f64) -> ContinuationPar {
    ContinuationPar {
        p_min,
        p_max,
        ..Default::default()
    }
}

#[test]
fn fold_located_to_round_off_with_normal_form() {
    let b = continuation(
        &Problem::new(Fold2, vec![1.0], 0),
        &[1.0, 0.5],
        &par(-1.0, 2.0),
    )
    .unwrap();
    let lps: Vec<_> = b.special(Label::Lp).collect();
    assert_eq!(lps.len(), 1, "{:?}", b.special_points);
    let lp = lps[0];
    assert!(lp.param.abs() <= 1e-12, "p = {}", lp.param);
    assert!(lp.state[0].abs() <= 1e-6, "x = {}", lp.state[0]);
    let a = lp.normal_form.unwrap();
    assert!((a + 1.0).abs() < 1e-6, "a = {a}");
    // one eigenvalue zero at the fold
    assert!(lp.eigenvalues.iter().any(|e| e.re.abs() < 1e-6));
    assert!(matches!(b.stop_forward, Some(StopReason::ParameterWindow { bound }) if bound == 2.0));
    assert!(matches!(b.stop_backward, Some(StopReason::ParameterWindow { bound }) if bound == 2.0));
    // stable upper branch x > 0, unstable lower branch
    for pt in &b.points {
        if pt.state[0] > 1e-3 {
            assert!(pt.stable);
        } else if pt.state[0] < -1e-3 {
            assert!(!pt.stable);
        }
    }
}

#[test]
fn hopf_located_and_neutral_saddle_rejected() {
    let b = continuation(
        &Problem::new(HopfNf, vec![-0.5], 0),
        &[0.0, 0.0],
        &par(-1.0, 1.0),
    )
    .unwrap();
    let h: Vec<_> = b.special(Label::Hopf).collect();
    assert_eq!(h.len(), 1, "{:?}", b.special_points);
    assert!(h[0].param.abs() <= 1e-12, "p = {}", h[0].param);
    assert!((h[0].frequency.unwrap() - 2.0).abs() < 1e-10);
    // supercritical: ż = (p + 2i) z − z|z|², l₁ = 2·(−1)/2 = −1
    assert!(
        (h[0].normal_form.unwrap() + 1.0).abs() < 1e-9,
        "{:?}",
        h[0].normal_form
    );

    let b = continuation(
        &Problem::new(NeutralSaddle, vec![-0.5], 0),
        &[0.0, 0.0],
        &par(-1.0, 1.0),
    )
    .unwrap();
    assert!(b.special_points.is_empty(), "{:?}", b.special_points);
}

#[test]
fn transcritical_branch_point() {
    let b = continuation(
        &Problem::new(Transcritical, vec![-0.5], 0),
        &[0.0, 0.0],
        &par(-1.0, 1.0),
    )
    .unwrap();
    let bp: Vec<_> = b.special(Label::Bp).collect();
    assert_eq!(bp.len(), 1, "{:?}", b.special_points);
    assert!(bp[0].param.abs() <= 1e-12, "p = {}", bp[0].param);
}

#[test]
fn three_state_s_curve_has_two_symmetric_folds() {
    // Equilibria: x1 = −(1/2)... reduce: x2 = −x1/2 ⇒ −2x1 − x1/2 + p1 = 0 ⇒ x1 = 0.4 p1.
    // With p1 = 0: x1 = x2 = 0 and p0 = x0³ − x0: folds at x0 = ±1/√3, p0 = ∓2/(3√3).
    let b = continuation(
        &Problem::new(SCurve3, vec![0.0, 0.0], 0),
        &[0.0, 0.0, 0.0],
        &par(-1.0, 1.0),
    )
    .unwrap();
    let lps: Vec<_> = b.special(Label::Lp).collect();
    assert_eq!(lps.len(), 2, "{:?}", b.special_points);
    let pexact = 2.0 / (3.0 * 3f64.sqrt());
    let mut ps: Vec<f64> = lps.iter().map(|s| s.param).collect();
    ps.sort_by(f64::total_cmp);
    assert!((ps[0] + pexact).abs() <= 1e-12, "{ps:?}");
    assert!((ps[1] - pexact).abs() <= 1e-12, "{ps:?}");
    assert!(b.stats.evals.jacobian_evals > 0 && b.stats.newton_iterations > 0);
}

#[test]
fn bad_options_are_errors() {
    let prob = Problem::new(Fold2, vec![1.0], 0);
    let e = continuation(&prob, &[1.0, 0.5], &par(1.0, -1.0)).unwrap_err();
    assert!(e.to_string().contains("p_min"), "{e}");
    let e = continuation(&prob, &[1.0, 0.5], &par(-1.0, 0.5)).unwrap_err();
    assert!(e.to_string().contains("outside the window"), "{e}");
    let bad = ContinuationPar {
        ds: f64::NAN,
        ..par(-1.0, 2.0)
    };
    assert!(continuation(&prob, &[1.0, 0.5], &bad)
        .unwrap_err()
        .to_string()
        .contains("`ds`"));
    // No equilibrium at p = −1: x² = −1.
    let prob = Problem::new(Fold2, vec![-1.0], 0);
    let e = continuation(&prob, &[1.0, 0.5], &par(-2.0, 2.0)).unwrap_err();
    assert!(e.to_string().contains("Newton did not converge"), "{e}");
}

#[test]
fn point_budget_is_a_stop_reason() {
    let p = ContinuationPar {
        max_points: 5,
        ..par(-1.0, 2.0)
    };
    let b = continuation(&Problem::new(Fold2, vec![1.0], 0), &[1.0, 0.5], &p).unwrap();
    assert!(matches!(
        b.stop_forward,
        Some(StopReason::PointBudget { max_points: 5 })
    ));
}

// A circle of equilibria: x² + p² = 1 (with a decoupled stable state) — a closed branch.
system!(Circle, 2, 1, |x, p, f| {
    f[0] = x[0] * x[0] + p[0] * p[0] - 1.0;
    f[1] = -x[1];
});

#[test]
fn closed_branch_is_detected_with_both_folds() {
    let b = continuation(
        &Problem::new(Circle, vec![0.0], 0),
        &[1.0, 0.0],
        &par(-2.0, 2.0),
    )
    .unwrap();
    assert!(
        matches!(b.stop_forward, Some(StopReason::ClosedLoop)),
        "{:?}",
        b.stop_forward
    );
    let mut lps: Vec<f64> = b.special(Label::Lp).map(|s| s.param).collect();
    lps.sort_by(f64::total_cmp);
    lps.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    assert_eq!(lps.len(), 2, "{lps:?}");
    assert!(
        (lps[0] + 1.0).abs() < 1e-12 && (lps[1] - 1.0).abs() < 1e-12,
        "{lps:?}"
    );
}

// Cusp normal form x' = p0 + p1 x − x³ (+ y' = −y): folds p0 = ±2 (p1/3)^{3/2}, cusp at 0.
system!(Cusp, 2, 2, |x, p, f| {
    f[0] = p[0] + p[1] * x[0] - x[0] * x[0] * x[0];
    f[1] = -x[1];
});

// Bogdanov–Takens normal form x' = y, y' = b1 + b2 x + x² + x y: fold b1 = b2²/4, BT at 0.
system!(BogdanovTakens, 2, 2, |x, p, f| {
    f[0] = x[1];
    f[1] = p[0] + p[1] * x[0] + x[0] * x[0] + x[0] * x[1];
});

/// The branch in `p[0]` from `x0` and its first LP.
fn first_lp<M: System>(m: M, params: Vec<f64>, x0: &[f64]) -> (skidpad_cont::Branch, SpecialPoint) {
    let b = continuation(&Problem::new(m, params, 0), x0, &par(-2.0, 2.0)).unwrap();
    let lp = b.special(Label::Lp).next().expect("an LP").clone();
    (b, lp)
}

#[test]
fn fold_curve_of_the_cusp() {
    let (branch, lp) = first_lp(Cusp, vec![0.0, 1.0], &[0.0, 0.0]);
    assert_eq!(lp.status, Location::Located);
    let fc = skidpad_cont::fold_curve(
        &Cusp,
        &branch,
        &lp,
        1,
        (-5.0, 5.0),
        &ContinuationPar {
            p_min: -1.0,
            p_max: 1.0,
            ds: 1e-3,
            ds_max: 0.02,
            ..Default::default()
        },
    )
    .unwrap();
    // every point satisfies p0 = ±2 (p1/3)^{3/2} (where p1 > 0)
    for pt in &fc.points {
        let [a, b] = pt.params;
        if b > 1e-6 {
            let exact = 2.0 * (b / 3.0).powf(1.5);
            assert!(
                (a.abs() - exact).abs() < 1e-8,
                "{a} vs ±{exact} at p1 = {b}"
            );
        }
    }
    let cps: Vec<_> = fc
        .special_points
        .iter()
        .filter(|s| s.label == skidpad_cont::FoldLabel::Cp)
        .collect();
    assert_eq!(cps.len(), 1, "{:?}", fc.special_points);
    assert!(
        cps[0].params[0].abs() < 1e-6 && cps[0].params[1].abs() < 1e-6,
        "{:?}",
        cps[0].params
    );
}

#[test]
fn fold_curve_with_bogdanov_takens() {
    // at b2 = 1 the fold is at b1 = 1/4, x = −1/2
    let (branch, lp) = first_lp(BogdanovTakens, vec![0.0, 1.0], &[-1.0, 0.0]);
    assert!((lp.param - 0.25).abs() < 1e-12);
    let fc = skidpad_cont::fold_curve(
        &BogdanovTakens,
        &branch,
        &lp,
        1,
        (-5.0, 5.0),
        &ContinuationPar {
            p_min: -1.0,
            p_max: 1.5,
            ds: 1e-3,
            ds_max: 0.02,
            ..Default::default()
        },
    )
    .unwrap();
    for pt in &fc.points {
        let [a, b] = pt.params;
        assert!((a - b * b / 4.0).abs() < 1e-9, "{a} vs {}", b * b / 4.0);
    }
    let bts: Vec<_> = fc
        .special_points
        .iter()
        .filter(|s| s.label == skidpad_cont::FoldLabel::Bt)
        .collect();
    assert_eq!(bts.len(), 1, "{:?}", fc.special_points);
    assert!(bts[0].params[1].abs() < 1e-6, "{:?}", bts[0].params);
    assert!(
        fc.special_points
            .iter()
            .all(|s| s.label != skidpad_cont::FoldLabel::Cp),
        "no false cusp at BT: {:?}",
        fc.special_points
    );
}

// Brusselator x' = a − (b + 1) x + x² y, y' = b x − x² y: equilibrium (a, b/a), Hopf at b = 1 + a².
system!(Brusselator, 2, 2, |x, p, f| {
    let (a, b) = (p[0], p[1]);
    f[0] = a - (b + 1.0) * x[0] + x[0] * x[0] * x[1];
    f[1] = b * x[0] - x[0] * x[0] * x[1];
});

#[test]
fn hopf_curve_of_the_brusselator() {
    // one-parameter branch in b at a = 1: Hopf at b = 2, ω = a = 1
    let b = continuation(
        &Problem::new(Brusselator, vec![1.0, 1.0], 1),
        &[1.0, 1.0],
        &par(0.5, 3.0),
    )
    .unwrap();
    let h = b.special(Label::Hopf).next().expect("a Hopf point").clone();
    assert!((h.param - 2.0).abs() < 1e-12, "{}", h.param);
    let omega = h.frequency.unwrap();
    assert!((omega - 1.0).abs() < 1e-10);
    // The eigenvector the point carries against the one by hand: J = [[b − 1, a²], [−b, −a²]]
    // = [[1, 1], [−2, −1]] has J v = iω v for v = (1, −1 + i), and any complex multiple of it.
    let Some(Kernel::Hopf { v_re, v_im }) = &h.kernel else {
        panic!("no eigenvector: {:?}", h.kernel)
    };
    let (vr, vi) = ([v_re[0], v_re[1]], [v_im[0], v_im[1]]);
    // v = c (1, −1 + i) with c = v₀ = vr[0] + i vi[0]: v₁ = c (−1 + i) = (−vr0 − vi0) + i (vr0 − vi0)
    assert!((vr[1] - (-vr[0] - vi[0])).abs() < 1e-9, "{vr:?} {vi:?}");
    assert!((vi[1] - (vr[0] - vi[0])).abs() < 1e-9, "{vr:?} {vi:?}");
    assert!(
        (vr[0].hypot(vi[0]) * 3f64.sqrt() - 1.0).abs() < 1e-9,
        "unit norm"
    );
    // The phase is fixed: the real part the larger, orthogonal to the imaginary part.
    let d = |a: &[f64], b: &[f64]| a[0] * b[0] + a[1] * b[1];
    assert!(
        d(&vr, &vr) >= d(&vi, &vi) && d(&vr, &vi).abs() < 1e-9,
        "{vr:?} {vi:?}"
    );
    let hc = skidpad_cont::hopf_curve(
        &Brusselator,
        &b,
        &h,
        0,
        &ContinuationPar {
            p_min: 0.5,
            p_max: 2.0,
            ds: 1e-3,
            ds_max: 0.05,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(hc.points.len() > 10);
    // A fold curve cannot start from an H point.
    assert!(matches!(
        skidpad_cont::fold_curve(&Brusselator, &b, &h, 0, (0.0, 3.0), &par(0.5, 2.0)),
        Err(skidpad_cont::ContError::WrongLabel { .. })
    ));
    for p in &hc.points {
        let [bb, a] = p.params;
        assert!(
            (bb - (1.0 + a * a)).abs() < 1e-9,
            "b = {bb} vs 1 + a² = {}",
            1.0 + a * a
        );
        assert!((p.omega - a).abs() < 1e-9, "ω = {} vs a = {a}", p.omega);
    }
}

// Generalised Hopf normal form: ẋ = px − ωy + (ax − by)r², ẏ = ωx + py + (bx + ay)r², with
// a, b, ω as parameters 1, 2, 3.
system!(HopfGen, 2, 4, |x, p, f| {
    let r2 = x[0] * x[0] + x[1] * x[1];
    let (a, b, w) = (p[1], p[2], p[3]);
    f[0] = x[0] * p[0] - x[1] * w + (x[0] * a - x[1] * b) * r2;
    f[1] = x[0] * w + x[1] * p[0] + (x[0] * b + x[1] * a) * r2;
});

#[test]
fn first_lyapunov_coefficient_of_the_normal_form() {
    // In the complex coordinate z = x + iy: ż = (p + iω) z + (a + ib) z|z|². With ⟨q, q⟩ = 1,
    // q = (1, −i)/√2, so z = √2 w and the coefficient of w|w|² is 2(a + ib): l₁ = 2a/ω.
    for (a, b, w) in [(-1.0, 0.0, 2.0), (1.0, 0.3, 1.5), (-0.5, -2.0, 1.0)] {
        let sys = HopfGen;
        let params = [0.0, a, b, w];
        let mut ev = skidpad_cont::Evaluator::new(&sys, &params, 0);
        let l1 = skidpad_cont::lyapunov::first_lyapunov(&mut ev, &[0.0, 0.0, 0.0], w).unwrap();
        assert!(
            (l1 - 2.0 * a / w).abs() < 1e-12,
            "a = {a}, b = {b}, ω = {w}: l1 = {l1}"
        );
    }
}

// The same normal form in the coordinates x = u + k u² + m u v, y = v + k v² (identity linear
// part): quadratic terms appear, but l₁ is invariant.
system!(HopfWarped, 2, 4, |x, p, f| {
    let (k, m) = (0.7, -0.4);
    let (u, v) = (x[0], x[1]);
    let xx = u + u * u * k + u * v * m;
    let yy = v + v * v * k;
    let r2 = xx * xx + yy * yy;
    let (a, b, w) = (p[1], p[2], p[3]);
    let fx = xx * p[0] - yy * w + (xx * a - yy * b) * r2;
    let fy = xx * w + yy * p[0] + (xx * b + yy * a) * r2;
    // [ẋ; ẏ] = J_φ [u̇; v̇] with J_φ = [[1 + 2ku + mv, mu], [0, 1 + 2kv]]
    let (j11, j12, j22) = (u * 2.0 * k + v * m + 1.0, u * m, v * 2.0 * k + 1.0);
    let vdot = fy / j22;
    f[0] = (fx - j12 * vdot) / j11;
    f[1] = vdot;
});

#[test]
fn first_lyapunov_coefficient_is_invariant_under_a_change_of_coordinates() {
    for (a, b, w) in [(-1.0, 0.0, 2.0), (1.0, 0.3, 1.5)] {
        let params = [0.0, a, b, w];
        let mut ev = skidpad_cont::Evaluator::new(&HopfWarped, &params, 0);
        let l1 = skidpad_cont::lyapunov::first_lyapunov(&mut ev, &[0.0, 0.0, 0.0], w).unwrap();
        assert!(
            (l1 - 2.0 * a / w).abs() < 1e-10,
            "a = {a}, ω = {w}: l1 = {l1}, expected {}",
            2.0 * a / w
        );
    }
}

#[test]
fn an_lp_carries_its_tangent_and_null_vectors() {
    // x' = p − x², y' = −y + x²/2 at the fold p = 0, x = y = 0: F_x = [[0, 0], [0, −1]], so
    // q = (1, 0) (largest component positive), p = (1, 0) with pᵀq = 1, and the branch turns
    // there: its tangent is (±1, 0, 0) in (x, y, p).
    let b = continuation(
        &Problem::new(Fold2, vec![1.0], 0),
        &[1.0, 0.5],
        &par(-1.0, 1.0),
    )
    .unwrap();
    let lp = b.special(Label::Lp).next().expect("an LP");
    assert_eq!(lp.status, Location::Located);
    let Some(Kernel::Fold { q, p }) = &lp.kernel else {
        panic!("no null vectors: {:?}", lp.kernel)
    };
    for (got, want) in [(q, [1.0, 0.0]), (p, [1.0, 0.0])] {
        assert!(
            (got[0] - want[0]).abs() < 1e-9 && (got[1] - want[1]).abs() < 1e-9,
            "{got:?}"
        );
    }
    assert!((lp.tangent[0].abs() - 1.0).abs() < 1e-6, "{:?}", lp.tangent);
    assert!(lp.tangent[2].abs() < 1e-6, "{:?}", lp.tangent);
    assert_eq!(b.params, vec![1.0]);
    assert_eq!(b.free, 0);
}

#[test]
fn an_observer_can_stop_a_run() {
    use skidpad_cont::{continuation_with_observer, Directions, Event, Flow, Observer};
    /// Stops after `left` accepted points.
    struct StopAfter {
        left: usize,
        events: usize,
    }
    impl Observer for StopAfter {
        fn observe(&mut self, event: Event<'_>) -> Flow {
            self.events += 1;
            if let Event::Point(_) = event {
                self.left = self.left.saturating_sub(1);
                if self.left == 0 {
                    return Flow::Stop;
                }
            }
            Flow::Continue
        }
    }
    let par = ContinuationPar {
        directions: Directions::Forward,
        ..par(-2.0, 2.0)
    };
    let mut obs = StopAfter { left: 5, events: 0 };
    let b = continuation_with_observer(
        &Problem::new(Fold2, vec![1.0], 0),
        &[1.0, 0.5],
        &par,
        &mut obs,
    )
    .unwrap();
    // The start point and the five points the observer saw.
    assert_eq!(b.points.len(), 6);
    assert!(
        matches!(b.stop_forward, Some(StopReason::Observer { .. })),
        "{:?}",
        b.stop_forward
    );
    assert_eq!(obs.events, 6, "five points and the stop");
}

// Fold2's x' = p − x², y' = −y seen through the non-orthogonal map u = M x,
// M = [[2, 1], [0.5, 1]]: the null vectors are no longer axis vectors and the Jacobian is not
// symmetric. With ‖q‖ = 1 and ⟨p, q⟩ = 1, a = ½ pᵀB(q,q) = −1/‖M e₁‖ = −1/√4.25.
system!(ShearedFold, 2, 1, |u, p, f| {
    // x = M⁻¹ u, M⁻¹ = [[1, −1], [−0.5, 2]] / 1.5
    let x0 = (u[0] - u[1]) * (1.0 / 1.5);
    let x1 = (u[0] * -0.5 + u[1] * 2.0) * (1.0 / 1.5);
    let (g0, g1) = (p[0] - x0 * x0, -x1);
    f[0] = g0 * 2.0 + g1;
    f[1] = g0 * 0.5 + g1;
});

#[test]
fn fold_normal_form_with_non_axis_null_vectors() {
    // Start on the stable branch x = (1, 0) at p = 1, i.e. u = M (1, 0) = (2, 0.5).
    let b = continuation(
        &Problem::new(ShearedFold, vec![1.0], 0),
        &[2.0, 0.5],
        &par(-1.0, 2.0),
    )
    .unwrap();
    let lps: Vec<_> = b.special(Label::Lp).collect();
    assert_eq!(lps.len(), 1, "{:?}", b.special_points);
    let lp = lps[0];
    assert!(lp.param.abs() <= 1e-10, "p = {}", lp.param);
    let want = -1.0 / 4.25f64.sqrt();
    let a = lp.normal_form.unwrap();
    assert!((a - want).abs() < 1e-6, "a = {a}, expected {want}");
    // The null vector is M e₁ normalised, oriented with its largest component positive.
    let Some(Kernel::Fold { q, .. }) = &lp.kernel else {
        panic!("LP without its kernel")
    };
    let k = 4.25f64.sqrt();
    assert!(
        (q[0] - 2.0 / k).abs() < 1e-6 && (q[1] - 0.5 / k).abs() < 1e-6,
        "{q:?}"
    );
}

// Pitchfork x' = p x − x³ with a stable state coupled in: the trivial branch x = 0 and the
// second branch p = x² cross at the origin; y = x² / 2 on both.
system!(Pitchfork, 2, 1, |x, p, f| {
    f[0] = p[0] * x[0] - x[0] * x[0] * x[0];
    f[1] = -x[1] + x[0] * x[0] * 0.5;
});

/// Switches at the only BP of `b` and checks every point of the second branch against
/// `on_second(x, p) = 0` and the BP's second tangent against `t2` (up to sign).
fn switch_and_check<M: System>(
    sys: &M,
    b: &skidpad_cont::Branch,
    on_second: impl Fn(&[f64], f64) -> f64,
    t2: &[f64],
) -> skidpad_cont::Branch {
    let bp: Vec<&SpecialPoint> = b.special(Label::Bp).collect();
    assert_eq!(bp.len(), 1, "{:?}", b.special_points);
    let t = bp[0].second_tangent.as_ref().expect("the BP is confirmed");
    let c: f64 = t.iter().zip(t2).map(|(a, b)| a * b).sum();
    assert!(
        (c.abs() - 1.0).abs() < 1e-10,
        "second tangent {t:?}, expected ±{t2:?}"
    );
    let second = skidpad_cont::switch_branch(
        sys,
        b,
        bp[0],
        &par(-1.0, 1.0),
        &mut skidpad_cont::NoObserver,
    )
    .unwrap();
    assert!(second.points.len() > 20, "{}", second.points.len());
    for pt in &second.points {
        let r = on_second(&pt.state, pt.param);
        // Within 10⁻³ of the branch point the two branches are closer than the corrector's
        // tolerance resolves: the special points located there are only good to about 10⁻⁹.
        let near = pt.state[0].abs().max(pt.param.abs()) < 1e-3;
        let tol = if near { 1e-8 } else { 1e-10 };
        assert!(
            r.abs() < tol,
            "off the second branch by {r:e} at p = {}",
            pt.param
        );
    }
    // The second branch passes back through the branch point (both halves are continued).
    let (lo, hi) = second
        .points
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), p| {
            (l.min(p.state[0]), h.max(p.state[0]))
        });
    assert!(lo < -0.1 && hi > 0.1, "x range {lo}..{hi}");
    second
}

#[test]
fn transcritical_switch_finds_the_second_branch_x_equals_p() {
    let sys = Transcritical;
    let b = continuation(
        &Problem::new(sys.clone(), vec![-0.5], 0),
        &[0.0, 0.0],
        &par(-1.0, 1.0),
    )
    .unwrap();
    let s = 0.5_f64.sqrt();
    let second = switch_and_check(&sys, &b, |x, p| x[0] - p, &[s, 0.0, s]);
    // Stability exchanges: x = p is stable for p > 0 (eigenvalue −p), unstable for p < 0.
    for pt in &second.points {
        if pt.param.abs() > 1e-3 {
            assert_eq!(pt.stable, pt.param > 0.0, "at p = {}", pt.param);
        }
    }
    // The BP is found again on the second branch, at the same place.
    let again: Vec<_> = second.special(Label::Bp).collect();
    assert_eq!(again.len(), 1, "{:?}", second.special_points);
    assert!(again[0].param.abs() < 1e-12 && again[0].state[0].abs() < 1e-12);
}

#[test]
fn pitchfork_switch_finds_the_parabola() {
    let sys = Pitchfork;
    let b = continuation(
        &Problem::new(sys.clone(), vec![-0.5], 0),
        &[0.0, 0.0],
        &par(-1.0, 1.0),
    )
    .unwrap();
    let bp: Vec<_> = b.special(Label::Bp).collect();
    assert_eq!(bp.len(), 1, "{:?}", b.special_points);
    assert!(bp[0].param.abs() < 1e-13, "p = {}", bp[0].param);
    // The second tangent is vertical in p: (1, 0, 0) — y = x²/2 is flat at the origin.
    let second = switch_and_check(
        &sys,
        &b,
        |x, p| (p - x[0] * x[0]).abs() + (x[1] - 0.5 * x[0] * x[0]).abs(),
        &[1.0, 0.0, 0.0],
    );
    // Its turning point at the origin is the branch point itself: one BP, no LP beside it.
    let labels: Vec<Label> = second.special_points.iter().map(|s| s.label).collect();
    assert_eq!(labels, [Label::Bp], "{:?}", second.special_points);
    // Supercritical: the parabola's points (p > 0) are stable.
    for pt in &second.points {
        if pt.param > 1e-3 {
            assert!(pt.stable, "at p = {}", pt.param);
        }
    }
}

#[test]
fn a_fold_is_not_a_branch_point_and_switching_there_is_refused() {
    let b = continuation(
        &Problem::new(Fold2, vec![0.5], 0),
        &[0.5_f64.sqrt(), 0.25],
        &par(-1.0, 1.0),
    )
    .unwrap();
    assert_eq!(b.special(Label::Bp).count(), 0, "{:?}", b.special_points);
    let lp = b.special(Label::Lp).next().unwrap();
    let e = skidpad_cont::switch_branch(
        &Fold2,
        &b,
        lp,
        &par(-1.0, 1.0),
        &mut skidpad_cont::NoObserver,
    )
    .unwrap_err();
    assert!(
        matches!(e, skidpad_cont::ContError::WrongLabel { .. }),
        "{e}"
    );
}

// x' = p − x, whose residual is NaN for p > 0.5 (a model undefined there).
system!(NanBeyond, 1, 1, |x, p, f| {
    let undefined = if p[0].re() > 0.5 { f64::NAN } else { 0.0 };
    f[0] = p[0] - x[0] + undefined;
});

/// A predictor past p = 0.5 gives the chord corrector a NaN residual; it hands over to full
/// Newton, which fails too, and the step is halved until it is too small. (Before, the chord
/// corrector kept the residual buffer on that path and full Newton indexed an empty one: a
/// panic.)
#[test]
fn a_non_finite_residual_at_the_predictor_halves_the_step() {
    let prob = Problem::new(NanBeyond, vec![0.0], 0);
    let par = ContinuationPar {
        p_min: -0.5,
        p_max: 2.0,
        ds: 0.05,
        ds_max: 0.2,
        ..Default::default()
    };
    let b = continuation(&prob, &[0.0], &par).expect("a branch, not a panic");
    let p_end = b
        .points
        .iter()
        .map(|q| q.param)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(p_end > 0.49 && p_end <= 0.5, "branch ends at p = {p_end}");
    assert!(matches!(
        b.stop_forward,
        Some(StopReason::StepSizeTooSmall { .. })
    ));
}
