//! Cycles found by continuation against published values and against simulation.

use skidpad_analysis::{simulate_cycle, CycleSimSpec};
use skidpad_cont::{
    continuation, cycles_from_hopf, cycles_from_orbit, ContinuationPar, CycleOptions, Label, Orbit,
    Problem, Scalar, System,
};

/// The van der Pol oscillator `x'' − μ (1 − x²) x' + x = 0`.
#[derive(Clone, Copy)]
struct VanDerPol;

impl System for VanDerPol {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        1
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        f[0] = x[1];
        f[1] = p[0] * (-(x[0] * x[0]) + 1.0) * x[1] - x[0];
    }
}

/// The Brusselator `x' = A − (B + 1) x + x² y`, `y' = B x − x² y`, parameters `(A, B)`.
#[derive(Clone, Copy)]
struct Brusselator;

impl System for Brusselator {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        2
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let x2y = x[0] * x[0] * x[1];
        f[0] = p[0] - (p[1] + 1.0) * x[0] + x2y;
        f[1] = p[1] * x[0] - x2y;
    }
}

#[test]
fn van_der_pol_cycle_has_the_published_period_and_amplitude() {
    // μ = 1: T = 6.663286859323130…, max x = 2.008619860874843… (high-precision values of
    // the literature, e.g. Urabe's Galerkin computations)
    let spec = CycleSimSpec {
        settle: 50.0,
        ..Default::default()
    };
    let sim = simulate_cycle(&VanDerPol, &[1.0], &[2.0, 0.0], &spec).unwrap();
    assert!(
        (sim.period - 6.66328685932313).abs() < 1e-9,
        "{}",
        sim.period
    );
    assert!(
        (sim.max[0] - 2.008619860874843).abs() < 1e-9,
        "{}",
        sim.max[0]
    );
    // the simulated orbit, sampled, corrected by collocation
    let mut times = Vec::new();
    let mut states = Vec::new();
    let n = 200;
    let x0 = sim.at_section.clone();
    let tr = skidpad_sim::simulate(
        &VanDerPol,
        &skidpad_sim::Constant(vec![1.0]),
        &x0,
        0.0,
        sim.period,
        &skidpad_sim::SimOptions {
            rtol: 1e-10,
            atol: 1e-12,
            output: skidpad_sim::Output::Every(sim.period / n as f64),
            ..Default::default()
        },
        &[],
    )
    .unwrap();
    for (t, x) in tr.t.iter().zip(&tr.y) {
        times.push(*t);
        states.push(x.clone());
    }
    let orbit = Orbit::from_samples(&times, &states, sim.period, 1.0, 60, 5).unwrap();
    let problem = Problem::new(VanDerPol, vec![1.0], 0);
    let opts = CycleOptions {
        p_max: 2.0,
        ds: 0.05,
        ..Default::default()
    };
    let br = cycles_from_orbit(&problem, &orbit, true, &opts).unwrap();
    let first = &br.points[0];
    assert!(
        (first.period - 6.66328685932313).abs() < 1e-9,
        "{}",
        first.period
    );
    assert!(
        (first.max[0] - 2.008619860874843).abs() < 1e-8,
        "{}",
        first.max[0]
    );
    assert!(first.stable && first.trivial_error < 1e-9);
    // μ = 2: T = 7.629874479…, compared with a simulation at the last point's μ
    let last = br.points.last().unwrap();
    assert!((last.param - 2.0).abs() < 1e-12);
    let sim2 = simulate_cycle(&VanDerPol, &[2.0], &[2.0, 0.0], &spec).unwrap();
    assert!(
        (last.period - sim2.period).abs() < 1e-8,
        "{} vs {}",
        last.period,
        sim2.period
    );
    assert!((last.max[0] - sim2.max[0]).abs() < 1e-8);
    assert!((last.max[1] - sim2.max[1]).abs() < 1e-8);
}

#[test]
fn brusselator_cycles_from_its_hopf_point_agree_with_simulation() {
    let a = 1.0;
    let problem = Problem::new(Brusselator, vec![a, 1.5], 1);
    let par = ContinuationPar {
        p_min: 1.5,
        p_max: 3.0,
        ..Default::default()
    };
    let eq = continuation(&problem, &[a, 1.5 / a], &par).unwrap();
    let h = eq.special(Label::Hopf).next().expect("Hopf point");
    // B = 1 + A², ω = A, supercritical
    assert!((h.param - (1.0 + a * a)).abs() < 1e-12);
    assert!((h.frequency.unwrap() - a).abs() < 1e-12);
    assert!(h.normal_form.unwrap() < 0.0);
    let opts = CycleOptions {
        p_max: 3.0,
        // between mesh points the polynomial is accurate to O(h^{m+1}): degree 6 on 40
        // intervals puts the extrema within 1e-9 (degree 4 on 80 intervals: 2e-8)
        ntst: 40,
        ncol: 6,
        ds: 0.02,
        ..Default::default()
    };
    let br = cycles_from_hopf(&problem, &eq, h, &opts).unwrap();
    assert!(br.points.iter().all(|p| p.param > h.param && p.stable));
    // Re λ = (B − 1 − A²)/2 on the branch (the equilibrium (A, B/A) moves with B): 1/2
    let o = br.hopf.as_ref().unwrap();
    assert!(
        (o.transversality.unwrap() - 0.5).abs() < 1e-10,
        "{:?}",
        o.transversality
    );
    for target in [2.2, 3.0] {
        let pt = br
            .points
            .iter()
            .min_by(|x, y| {
                (x.param - target)
                    .abs()
                    .partial_cmp(&(y.param - target).abs())
                    .unwrap()
            })
            .unwrap();
        let spec = CycleSimSpec {
            settle: 200.0,
            section: 0,
            level: a,
            ..Default::default()
        };
        let sim = simulate_cycle(
            &Brusselator,
            &[a, pt.param],
            &[a + 0.1, pt.param / a],
            &spec,
        )
        .unwrap();
        assert!(
            (pt.period - sim.period).abs() < 1e-8,
            "B = {}: {} vs {}",
            pt.param,
            pt.period,
            sim.period
        );
        for i in 0..2 {
            assert!(
                (pt.max[i] - sim.max[i]).abs() < 1e-8,
                "{} vs {}",
                pt.max[i],
                sim.max[i]
            );
            assert!(
                (pt.min[i] - sim.min[i]).abs() < 1e-8,
                "{} vs {}",
                pt.min[i],
                sim.min[i]
            );
        }
    }
}
