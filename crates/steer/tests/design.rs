//! The MCS design chain against independent references: the reference model is the canonical
//! model's own Jacobian at the origin (by dual numbers), its single-track twin has the same
//! eigenvalues, `P` has a closed form for a companion matrix, and a controller "designed once on
//! the nominal car" does not change with the car it runs on.

use skidpad_core::linalg::eigenvalues;
use skidpad_core::Evaluator;
use skidpad_steer::closed_loop::{linear_canonical_reference, linear_single_track_reference};
use skidpad_steer::{design_for, McsConfig, Plant, Reference, DEFAULT_WEIGHTS};
use skidpad_vehicle::{Canonical, Car, Road};

#[test]
fn the_linear_reference_is_the_canonical_models_jacobian_at_the_origin() {
    for road in Road::ALL {
        for v in [10.0, 20.0, 35.0] {
            let car = Car::paper(road);
            let can = Canonical { car };
            // Jacobian of (10) in (α_r, α_r') and δ at the origin, by dual numbers.
            let mut ev = Evaluator::new(&can, &[0.0, v, 1.0], 0);
            let (mut f, mut jac) = (vec![0.0; 2], vec![0.0; 6]);
            ev.f_jac(&[0.0, 0.0, 0.0], &mut f, &mut jac);
            let r = linear_canonical_reference(&car, v);
            for i in 0..2 {
                for j in 0..2 {
                    let (want, got) = (jac[i * 3 + j], r.a_m[i * 2 + j]);
                    assert!(
                        (want - got).abs() <= 1e-12 * want.abs().max(1.0),
                        "{road:?} V={v} A[{i}][{j}]: {got} vs {want}"
                    );
                }
                let (want, got) = (jac[i * 3 + 2], r.b_m[i]);
                assert!((want - got).abs() <= 1e-12 * want.abs().max(1.0), "B[{i}]");
            }
            // The single-track twin (J = m a_f a_r) is the same system in (β, r): same
            // eigenvalues.
            let twin = linear_single_track_reference(&car, v);
            let mut e1 = eigenvalues(&r.a_m, 2).unwrap();
            let mut e2 = eigenvalues(&twin.a_m, 2).unwrap();
            let key = |e: &skidpad_core::linalg::Eigenvalue| (e.re, e.im);
            e1.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
            e2.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap());
            for (a, b) in e1.iter().zip(&e2) {
                let scale = a.re.hypot(a.im);
                assert!((a.re - b.re).abs() < 1e-9 * scale && (a.im - b.im).abs() < 1e-9 * scale);
            }
        }
    }
}

#[test]
fn p_and_c_e_have_the_closed_form_of_a_companion_matrix() {
    // A = [[0, 1], [−b, −a]] with Q = I: p₁₂ = 1/(2b), p₂₂ = (1 + b)/(2ab),
    // p₁₁ = a/(2b) + (1 + b)/(2a); C_e = [0 1] P = [p₁₂, p₂₂].
    let car = Car::paper(Road::Low);
    let m = McsConfig::new(Plant::Real, Reference::Linear);
    let d = design_for(&car, &m).unwrap();
    let am = &d.reference.a_m;
    let (b, a) = (-am[2], -am[3]);
    let p12 = 1.0 / (2.0 * b);
    let p22 = (1.0 + b) / (2.0 * a * b);
    let p11 = a / (2.0 * b) + (1.0 + b) / (2.0 * a);
    let want = [p11, p12, p12, p22];
    for (k, (got, w)) in d.p.iter().zip(want).enumerate() {
        assert!((got - w).abs() < 1e-10 * w.abs(), "P[{k}]: {got} vs {w}");
    }
    assert_eq!(d.c_e.len(), 2);
    assert!((d.c_e[0] - p12).abs() < 1e-10 * p12 && (d.c_e[1] - p22).abs() < 1e-10 * p22);
    // The residual of Aᵀ P + P A + I, recomputed here.
    let p = &d.p;
    for i in 0..2 {
        for j in 0..2 {
            let mut s = if i == j { 1.0 } else { 0.0 };
            for k in 0..2 {
                s += am[k * 2 + i] * p[k * 2 + j] + p[i * 2 + k] * am[k * 2 + j];
            }
            assert!(s.abs() < 1e-9, "residual[{i}][{j}] = {s}");
        }
    }
    assert_eq!(d.weights, DEFAULT_WEIGHTS);
}

#[test]
fn a_controller_designed_on_the_nominal_car_does_not_change_with_the_car() {
    let nominal = Car::paper(Road::Low);
    let mut perturbed = nominal;
    perturbed.vehicle.mass *= 1.2;
    perturbed.vehicle.yaw_inertia *= 0.85;
    perturbed.mu = 0.8;
    perturbed.vehicle.speed = 32.0;
    let mut fixed = McsConfig::new(Plant::Real, Reference::Linear);
    fixed.design_car = Some(nominal);
    assert_eq!(
        design_for(&perturbed, &fixed).unwrap(),
        design_for(&nominal, &fixed).unwrap()
    );
    // Designed per car, it does change (so the equality above is not trivial).
    let per_car = McsConfig::new(Plant::Real, Reference::Linear);
    let (a, b) = (
        design_for(&perturbed, &per_car).unwrap(),
        design_for(&nominal, &per_car).unwrap(),
    );
    assert_ne!(a.reference, b.reference);
    assert_ne!(a.c_e, b.c_e);
}
