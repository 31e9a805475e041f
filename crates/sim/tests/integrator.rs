//! The integrator against exact solutions.

use skidpad_core::{Scalar, System};
use skidpad_sim::{simulate, Constant, Event, Input, Method, Output, SimOptions, Status};

/// x' = v, v' = −ω² x: x = cos ωt, v = −ω sin ωt from (1, 0).
struct Oscillator;
impl System for Oscillator {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        1
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into(), "v".into()]
    }
    fn param_names(&self) -> Vec<String> {
        vec!["omega".into()]
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        f[0] = x[1];
        f[1] = -x[0] * p[0] * p[0];
    }
}

/// y' = u(t) with a step input: y = max(0, t − 1) · 2.
struct Integrator;
impl System for Integrator {
    fn n_states(&self) -> usize {
        1
    }
    fn n_params(&self) -> usize {
        1
    }
    fn state_names(&self) -> Vec<String> {
        vec!["y".into()]
    }
    fn param_names(&self) -> Vec<String> {
        vec!["u".into()]
    }
    fn rhs<S: Scalar>(&self, _x: &[S], p: &[S], f: &mut [S]) {
        f[0] = p[0];
    }
}

struct Step;
impl Input for Step {
    fn params(&self, t: f64, p: &mut [f64]) {
        p[0] = if t >= 1.0 { 2.0 } else { 0.0 };
    }
    fn breakpoints(&self) -> Vec<f64> {
        vec![1.0]
    }
}

struct XZero;
impl Event for XZero {
    fn name(&self) -> &str {
        "x=0"
    }
    fn value(&self, _t: f64, y: &[f64]) -> f64 {
        y[0]
    }
}

fn opts(method: Method, rtol: f64, output: Output) -> SimOptions {
    SimOptions {
        method,
        rtol,
        atol: rtol * 1e-2,
        output,
        ..Default::default()
    }
}

#[test]
fn endpoint_and_dense_output_accuracy() {
    let w = 2.0;
    for method in [Method::Dopri5, Method::Dop853] {
        for rtol in [1e-6, 1e-9, 1e-12] {
            let tr = simulate(
                &Oscillator,
                &Constant(vec![w]),
                &[1.0, 0.0],
                0.0,
                10.0,
                &opts(method, rtol, Output::Every(0.037)),
                &[],
            )
            .unwrap();
            assert_eq!(tr.status, Status::Completed);
            assert_eq!(tr.t_final(), 10.0);
            let mut worst: f64 = 0.0;
            for (t, y) in tr.t.iter().zip(&tr.y) {
                worst = worst
                    .max((y[0] - (w * t).cos()).abs())
                    .max((y[1] + w * (w * t).sin()).abs() / w);
            }
            // Global error over 3 periods stays within a modest multiple of the tolerance.
            assert!(
                worst < 200.0 * rtol,
                "{method:?} rtol {rtol}: worst {worst:e}"
            );
            assert!(tr.stats.rhs_evals > 0 && tr.stats.accepted_steps > 0);
        }
    }
}

#[test]
fn dop853_is_cheaper_than_dopri5_at_tight_tolerance() {
    let run = |m| {
        simulate(
            &Oscillator,
            &Constant(vec![2.0]),
            &[1.0, 0.0],
            0.0,
            10.0,
            &opts(m, 1e-10, Output::End),
            &[],
        )
        .unwrap()
        .stats
        .rhs_evals
    };
    assert!(run(Method::Dop853) < run(Method::Dopri5));
}

#[test]
fn event_located_to_round_off() {
    for method in [Method::Dopri5, Method::Dop853] {
        let tr = simulate(
            &Oscillator,
            &Constant(vec![1.0]),
            &[1.0, 0.0],
            0.0,
            10.0,
            &opts(method, 1e-10, Output::Every(0.1)),
            &[&XZero],
        )
        .unwrap();
        match tr.status {
            Status::Event { ref name, t } => {
                assert_eq!(name, "x=0");
                assert!(
                    (t - std::f64::consts::FRAC_PI_2).abs() < 1e-8,
                    "{method:?} {t}"
                );
                assert_eq!(tr.t_final(), t);
            }
            ref s => panic!("{s:?}"),
        }
        // samples stop before the event
        assert!(tr.t.windows(2).all(|w| w[1] > w[0]));
    }
}

#[test]
fn restarts_at_input_discontinuities() {
    let tr = simulate(
        &Integrator,
        &Step,
        &[0.0],
        0.0,
        3.0,
        &opts(Method::Dop853, 1e-10, Output::Every(0.5)),
        &[],
    )
    .unwrap();
    for (t, y) in tr.t.iter().zip(&tr.y) {
        let exact = 2.0 * (t - 1.0).max(0.0);
        assert!((y[0] - exact).abs() < 1e-12, "t={t}: {} vs {exact}", y[0]);
    }
}

#[test]
fn bad_options_are_errors() {
    let c = Constant(vec![1.0]);
    let bad = |o: SimOptions| {
        simulate(&Oscillator, &c, &[1.0, 0.0], 0.0, 1.0, &o, &[])
            .unwrap_err()
            .to_string()
    };
    assert!(bad(SimOptions {
        rtol: -1.0,
        ..Default::default()
    })
    .contains("rtol"));
    assert!(bad(SimOptions {
        atol: f64::NAN,
        ..Default::default()
    })
    .contains("atol"));
    assert!(bad(SimOptions {
        output: Output::Every(0.0),
        ..Default::default()
    })
    .contains("dt"));
    let e = simulate(
        &Oscillator,
        &c,
        &[1.0],
        0.0,
        1.0,
        &SimOptions::default(),
        &[],
    )
    .unwrap_err();
    assert!(e.to_string().contains("length"));
    let e = simulate(
        &Oscillator,
        &c,
        &[1.0, 0.0],
        0.0,
        -1.0,
        &SimOptions::default(),
        &[],
    )
    .unwrap_err();
    assert!(e.to_string().contains("t_end"));
}

#[test]
fn step_budget_is_a_failure_status() {
    let o = SimOptions {
        max_steps: 3,
        ..Default::default()
    };
    let tr = simulate(
        &Oscillator,
        &Constant(vec![50.0]),
        &[1.0, 0.0],
        0.0,
        10.0,
        &o,
        &[],
    )
    .unwrap();
    assert!(
        matches!(tr.status, Status::Failed { ref reason, .. } if *reason == skidpad_sim::Failure::StepBudget { max_steps: 3 }),
        "{:?}",
        tr.status
    );
    assert!(tr.y.iter().flatten().all(|v| v.is_finite()));
}

#[test]
fn the_public_stepper_lands_on_stop_times_and_interpolates_the_exact_solution() {
    use skidpad_sim::{Solver, StepOutcome};
    let w = 2.0;
    let input = Constant(vec![w]);
    let o = SimOptions {
        rtol: 1e-10,
        atol: 1e-12,
        ..Default::default()
    };
    let mut s = Solver::new(&Oscillator, &input, &[1.0, 0.0], 0.0, 1.0, &o).unwrap();
    let mut steps = 0;
    let mut y = [0.0; 2];
    // Drive it to t = 1, checking the dense output in the middle of every step.
    while let StepOutcome::Accepted { t_old, t } = s.step().unwrap() {
        steps += 1;
        let tm = 0.5 * (t_old + t);
        s.interpolate(tm, &mut y).unwrap();
        assert!((y[0] - (w * tm).cos()).abs() < 1e-8, "t = {tm}: {y:?}");
    }
    assert!(steps > 3);
    assert_eq!(s.t(), 1.0, "lands exactly on the stop time");
    // Move the stop time on and continue.
    s.set_stop_time(2.5).unwrap();
    while let StepOutcome::Accepted { .. } = s.step().unwrap() {}
    assert_eq!(s.t(), 2.5);
    assert!((s.y()[0] - (w * 2.5).cos()).abs() < 1e-8);
    assert!((s.y()[1] + w * (w * 2.5).sin()).abs() < 1e-8);
    assert!(
        s.set_stop_time(2.0).is_err(),
        "the stop time cannot go back"
    );
    assert!(s.interpolate(2.4, &mut y).is_err(), "no step just accepted");
    // The driver gives the same end state and work as driving the stepper by hand to t = 1
    // (with no sampling, so no dense output: the same steps).
    let o = SimOptions {
        output: Output::End,
        ..o
    };
    let tr = simulate(&Oscillator, &input, &[1.0, 0.0], 0.0, 1.0, &o, &[]).unwrap();
    let mut s = Solver::new(&Oscillator, &input, &[1.0, 0.0], 0.0, 1.0, &o).unwrap();
    while let StepOutcome::Accepted { .. } = s.step().unwrap() {}
    assert_eq!(tr.final_state(), s.y());
    assert_eq!(tr.stats.rhs_evals, s.stats().rhs_evals);
}

/// x' = v, v' = 1 − x from rest: x = 1 − cos t, v = sin t.
struct Forced;
impl System for Forced {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        0
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into(), "v".into()]
    }
    fn param_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn rhs<S: Scalar>(&self, x: &[S], _p: &[S], f: &mut [S]) {
        f[0] = x[1];
        f[1] = S::one() - x[0];
    }
}

/// From a state at rest (y = 0, as every manoeuvre starts) Hairer's initial guess is capped
/// at 100 times a 1e-6 probe; the probe is repeated while the cap binds, so the first step is
/// not 1e-4 followed by steps growing tenfold. The first step (t of the first output sample
/// after 0 with `Output::Steps`) and the accuracy against the closed form are both checked.
#[test]
fn a_start_from_rest_takes_a_full_first_step() {
    for method in [Method::Dopri5, Method::Dop853] {
        let tr = simulate(
            &Forced,
            &Constant(Vec::new()),
            &[0.0, 0.0],
            0.0,
            2.0 * std::f64::consts::PI,
            &opts(method, 1e-8, Output::Steps),
            &[],
        )
        .unwrap();
        assert_eq!(tr.status, Status::Completed);
        let first = tr.t[1];
        assert!(first > 1e-3, "{method:?}: first step {first:e}");
        for (t, y) in tr.t.iter().zip(&tr.y) {
            let e = (y[0] - (1.0 - t.cos())).abs().max((y[1] - t.sin()).abs());
            assert!(e < 1e-7, "{method:?}: error {e:e} at t = {t}");
        }
    }
}

/// x' = 1 while x < 10⁻³, infinite beyond (a model that blows up away from its start).
struct BlowsUp;
impl System for BlowsUp {
    fn n_states(&self) -> usize {
        1
    }
    fn n_params(&self) -> usize {
        0
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into()]
    }
    fn param_names(&self) -> Vec<String> {
        Vec::new()
    }
    fn rhs<S: Scalar>(&self, x: &[S], _p: &[S], f: &mut [S]) {
        f[0] = if x[0].re() < 1e-3 {
            S::one()
        } else {
            S::from(f64::INFINITY)
        };
    }
}

/// A probe of the initial step that lands where the derivative is infinite does not make the
/// step 0 (which would never advance): the step of the last finite probe is taken.
#[test]
fn an_infinite_probe_does_not_stop_the_start() {
    for method in [Method::Dopri5, Method::Dop853] {
        let tr = simulate(
            &BlowsUp,
            &Constant(Vec::new()),
            &[0.0],
            0.0,
            5e-4,
            &opts(method, 1e-8, Output::End),
            &[],
        )
        .unwrap();
        assert_eq!(tr.status, Status::Completed, "{method:?}");
        let x = tr.y.last().unwrap()[0];
        assert!((x - 5e-4).abs() < 1e-15, "{method:?}: x = {x}");
    }
}
