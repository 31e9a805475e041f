//! Benchmarks of the open-loop bifurcation diagram (issue: foundation).
//!
//! Run with `cargo bench -p skidpad-vehicle --bench diagram`.

use divan::black_box;
use skidpad_cont::{continuation, ContinuationPar, Evaluator, Label, Problem, System};
use skidpad_vehicle::{Car, ModelKind, Road, VehicleModel};
const DELTA: usize = skidpad_vehicle::Param::Delta.index();

fn main() {
    divan::main();
}

fn lfr() -> VehicleModel {
    VehicleModel::new(Car::paper(Road::Low), ModelKind::Full)
}

/// The full low-friction diagram: both directions over δ ∈ [−0.1, 0.1], both folds located.
#[divan::bench]
fn lfr_diagram(bencher: divan::Bencher) {
    let m = lfr();
    let prob = Problem::new(m, m.default_params(0.0), DELTA);
    let par = ContinuationPar {
        p_min: -0.1,
        p_max: 0.1,
        ..Default::default()
    };
    // Sanity outside the timed loop: two folds.
    let b = continuation(&prob, &[0.0, 0.0], &par).unwrap();
    assert_eq!(b.special(Label::Lp).count(), 2);
    bencher.bench(|| continuation(black_box(&prob), black_box(&[0.0, 0.0]), &par).unwrap());
}

/// One bare right-hand-side evaluation (f64).
#[divan::bench]
fn rhs(bencher: divan::Bencher) {
    let m = lfr();
    let p = m.default_params(0.01);
    let mut f = [0.0; 2];
    bencher.bench_local(|| {
        m.rhs(black_box(&[0.02, 0.1]), black_box(&p), &mut f);
        f
    });
}

/// One RHS + full Jacobian ∂F/∂(β, r, δ) by dual numbers.
#[divan::bench]
fn rhs_and_jacobian(bencher: divan::Bencher) {
    let m = lfr();
    let p = m.default_params(0.01);
    let mut ev = Evaluator::new(&m, &p, DELTA);
    let mut f = [0.0; 2];
    let mut j = [0.0; 6];
    bencher.bench_local(|| {
        ev.f_jac(black_box(&[0.02, 0.1, 0.01]), &mut f, &mut j);
        j
    });
}

/// The (δ, V) fold curve of the low-friction car over V ∈ [5, 60] (one of the ± pair,
/// starting from the LP at V = 20), including the one-parameter diagram that finds its start.
#[divan::bench]
fn lfr_fold_curve_delta_speed(bencher: divan::Bencher) {
    let car = Car::paper(Road::Low);
    bencher.bench(|| {
        skidpad_analysis::fold_curves(
            black_box(&car),
            ModelKind::Full,
            skidpad_vehicle::Param::Speed,
            (5.0, 60.0),
            (-0.5, 0.5),
        )
        .unwrap()
    });
}
