//! Independent checks of the vehicle models and of the folds the engine finds on them.

use num_dual::Dual64;
use skidpad_cont::{
    continuation, solve_equilibrium, Branch, ContinuationPar, Label, Problem, System,
};
use skidpad_vehicle::{Canonical, Car, ModelKind, Road, SingleTrack, VehicleModel};
const DELTA: usize = skidpad_vehicle::Param::Delta.index();

fn branch(model: VehicleModel, ds: f64) -> Branch {
    let par = ContinuationPar {
        p_min: -0.1,
        p_max: 0.1,
        ds,
        ..Default::default()
    };
    continuation(
        &Problem::new(model, model.default_params(0.0), DELTA),
        &[0.0, 0.0],
        &par,
    )
    .unwrap()
}

/// Every paper car and model with its δ-branch (continued with step `1e-3`).
fn paper_branches() -> impl Iterator<Item = (Road, ModelKind, VehicleModel, Branch)> {
    Road::ALL.into_iter().flat_map(|road| {
        ModelKind::ALL.into_iter().map(move |kind| {
            let model = VehicleModel::new(Car::paper(road), kind);
            (road, kind, model, branch(model, 1e-3))
        })
    })
}

fn rhs_f64<M: System>(m: &M, x: &[f64], p: &[f64]) -> Vec<f64> {
    let mut f = vec![0.0; 2];
    m.rhs(x, p, &mut f);
    f
}

/// ∂F/∂x by dual numbers, evaluated directly on the model (not through the engine).
fn jac_x<M: System>(m: &M, x: &[f64], p: &[f64]) -> [[f64; 2]; 2] {
    let pd: Vec<Dual64> = p.iter().map(|&v| Dual64::from(v)).collect();
    let mut j = [[0.0; 2]; 2];
    for (k, col) in [0, 1].into_iter().enumerate() {
        let xd: Vec<Dual64> = (0..2)
            .map(|i| Dual64::new(x[i], if i == col { 1.0 } else { 0.0 }))
            .collect();
        let mut f = vec![Dual64::from(0.0); 2];
        m.rhs(&xd, &pd, &mut f);
        j[0][k] = f[0].eps;
        j[1][k] = f[1].eps;
    }
    j
}

/// Direct solve of the fold system G(β, r, δ) = (F, det ∂F/∂x) = 0 by Newton with a
/// finite-difference Jacobian of G: independent of the engine's minimally augmented system.
fn direct_fold<M: System>(m: &M, guess: [f64; 3], speed: f64) -> [f64; 3] {
    let g = |z: &[f64; 3]| {
        let p = [z[2], speed, 1.0];
        let f = rhs_f64(m, &z[..2], &p);
        let j = jac_x(m, &z[..2], &p);
        [f[0], f[1], j[0][0] * j[1][1] - j[0][1] * j[1][0]]
    };
    let mut z = guess;
    for _ in 0..60 {
        let g0 = g(&z);
        let mut jm = [[0.0; 3]; 3];
        for k in 0..3 {
            let h = 1e-7 * (1.0 + z[k].abs());
            let (mut zp, mut zm) = (z, z);
            zp[k] += h;
            zm[k] -= h;
            let (gp, gm) = (g(&zp), g(&zm));
            for i in 0..3 {
                jm[i][k] = (gp[i] - gm[i]) / (2.0 * h);
            }
        }
        // Cramer's rule for the 3×3 step.
        let det3 = |a: &[[f64; 3]; 3]| {
            a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
                - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
        };
        let d = det3(&jm);
        let mut step = [0.0; 3];
        for (k, s) in step.iter_mut().enumerate() {
            let mut a = jm;
            for i in 0..3 {
                a[i][k] = g0[i];
            }
            *s = det3(&a) / d;
        }
        for k in 0..3 {
            z[k] -= step[k];
        }
        if step.iter().map(|s| s.abs()).fold(0.0, f64::max) < 1e-16 {
            break;
        }
    }
    z
}

#[test]
fn folds_agree_with_direct_solve_of_fold_system() {
    for (road, kind, model, b) in paper_branches() {
        let lps: Vec<_> = b.special(Label::Lp).collect();
        assert_eq!(lps.len(), 2, "{road:?} {kind:?}: {:?}", b.special_points);
        for lp in lps {
            // Perturbed guess so the direct solve does real work.
            let guess = [lp.state[0] * 1.05, lp.state[1] * 0.95, lp.param * 1.02];
            let z = direct_fold(&model, guess, 20.0);
            assert!(
                (z[2] - lp.param).abs() <= 1e-12,
                "{road:?} {kind:?}: engine {} direct {}",
                lp.param,
                z[2]
            );
            assert!((z[0] - lp.state[0]).abs() < 1e-8 && (z[1] - lp.state[1]).abs() < 1e-8);
            let a = lp.normal_form.expect("normal form");
            assert!(a.abs() > 1.0, "non-degenerate fold, a = {a}");
        }
    }
}

#[test]
fn lfr_folds_match_the_paper() {
    let b = branch(
        VehicleModel::new(Car::paper(Road::Low), ModelKind::Full),
        1e-3,
    );
    let mut ps: Vec<f64> = b.special(Label::Lp).map(|s| s.param).collect();
    ps.sort_by(f64::total_cmp);
    // Paper: δ ≈ ±0.015 rad.
    assert!(
        (ps[0] + 0.015).abs() < 1.5e-3 && (ps[1] - 0.015).abs() < 1.5e-3,
        "{ps:?}"
    );
    // Mirror symmetry of the fold pair.
    assert!((ps[0] + ps[1]).abs() < 1e-13, "{ps:?}");
    // The high-friction road's folds lie further out.
    let h = branch(
        VehicleModel::new(Car::paper(Road::High), ModelKind::Full),
        1e-3,
    );
    let hmax = h
        .special(Label::Lp)
        .map(|s| s.param.abs())
        .fold(0.0, f64::max);
    assert!(hmax > 3.0 * ps[1], "{hmax}");
}

#[test]
fn mirror_symmetry_of_equilibria() {
    for kind in [
        ModelKind::Full,
        ModelKind::LinearSlip,
        ModelKind::LinearFront,
    ] {
        let model = VehicleModel::new(Car::paper(Road::Low), kind);
        let b = branch(model, 1e-3);
        for pt in &b.points {
            let p = [-pt.param, 20.0, 1.0];
            let f = rhs_f64(&model, &[-pt.state[0], -pt.state[1]], &p);
            assert!(f[0].abs() < 1e-9 && f[1].abs() < 1e-9, "{kind:?} {f:?}");
            // the mirror image is itself on the computed branch (within interpolation): check
            // by Newton from the mirrored point at −δ — it converges immediately.
            let (x, it) =
                solve_equilibrium(&model, &p, &[-pt.state[0], -pt.state[1]], 1e-12, 5).unwrap();
            assert!(it <= 2 && (x[0] + pt.state[0]).abs() < 1e-9);
        }
    }
}

#[test]
fn ad_jacobian_matches_central_differences() {
    let pts = [[0.01, 0.05], [-0.1, 0.3], [0.2, -0.4], [0.0, 0.0]];
    for road in Road::ALL {
        for kind in ModelKind::ALL {
            let model = VehicleModel::new(Car::paper(road), kind);
            for x in pts {
                for delta in [0.0, 0.02, -0.05] {
                    let p = [delta, 20.0, 0.9];
                    let j = jac_x(&model, &x, &p);
                    for k in 0..2 {
                        let h = 1e-6;
                        let (mut xp, mut xm) = (x, x);
                        xp[k] += h;
                        xm[k] -= h;
                        let (fp, fm) = (rhs_f64(&model, &xp, &p), rhs_f64(&model, &xm, &p));
                        for i in 0..2 {
                            let fd = (fp[i] - fm[i]) / (2.0 * h);
                            assert!(
                                (fd - j[i][k]).abs() <= 1e-6 * (1.0 + fd.abs()),
                                "{road:?} {kind:?} x={x:?} d{i}/d{k}: ad {} fd {fd}",
                                j[i][k]
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Model (c) with J = m a_f a_r and cos β = 1: the reference for the canonical form.
fn model_c_ideal(road: Road) -> (SingleTrack, Canonical) {
    let mut car = Car::paper(road);
    car.vehicle.yaw_inertia = car.vehicle.ideal_yaw_inertia();
    let mut st = SingleTrack::new(car, ModelKind::LinearFront).unwrap();
    st.yaw_cos_beta = false;
    (
        st,
        Canonical {
            car: Car::paper(road),
        },
    )
}

#[test]
fn canonical_vector_field_is_model_c_mapped() {
    // d/dt φ(β, r) along model (c) equals the canonical field at φ(β, r), with φ the map
    // (β, r) ↦ (α_r, α_r'); the map's Jacobian comes from dual numbers.
    for road in Road::ALL {
        let (st, can) = model_c_ideal(road);
        for (beta, r, delta) in [(0.01, 0.05, 0.0), (-0.05, 0.2, 0.02), (0.1, -0.3, -0.03)] {
            let p = [delta, 20.0, 1.0];
            let fc = rhs_f64(&st, &[beta, r], &p);
            let mut dphi = [[0.0; 2]; 2];
            for k in 0..2 {
                let (b, rr) = if k == 0 {
                    (Dual64::new(beta, 1.0), Dual64::from(r))
                } else {
                    (Dual64::from(beta), Dual64::new(r, 1.0))
                };
                let (a, ad) = can.from_single_track(b, rr, Dual64::from(20.0), Dual64::from(1.0));
                dphi[0][k] = a.eps;
                dphi[1][k] = ad.eps;
            }
            let (x1, x2) = can.from_single_track(beta, r, 20.0, 1.0);
            let fd = rhs_f64(&can, &[x1, x2], &p);
            for i in 0..2 {
                let mapped = dphi[i][0] * fc[0] + dphi[i][1] * fc[1];
                assert!(
                    (mapped - fd[i]).abs() < 1e-9 * (1.0 + fd[i].abs()),
                    "{mapped} {}",
                    fd[i]
                );
            }
            // and the inverse map inverts
            let (b2, r2) = can.to_single_track(x1, x2, 20.0, 1.0);
            assert!((b2 - beta).abs() < 1e-14 && (r2 - r).abs() < 1e-14);
        }
    }
}

fn rk4<M: System>(m: &M, x0: [f64; 2], p: &[f64], t_end: f64, h: f64) -> Vec<[f64; 2]> {
    let mut x = x0;
    let mut out = vec![x];
    let n = (t_end / h).round() as usize;
    for _ in 0..n {
        let k1 = rhs_f64(m, &x, p);
        let x2 = [x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]];
        let k2 = rhs_f64(m, &x2, p);
        let x3 = [x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]];
        let k3 = rhs_f64(m, &x3, p);
        let x4 = [x[0] + h * k3[0], x[1] + h * k3[1]];
        let k4 = rhs_f64(m, &x4, p);
        for i in 0..2 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out.push(x);
    }
    out
}

#[test]
fn canonical_trajectories_and_equilibria_match_model_c() {
    for road in Road::ALL {
        let (st, can) = model_c_ideal(road);
        for delta in [0.005, 0.01, -0.012] {
            let p = [delta, 20.0, 1.0];
            let (xe, _) = solve_equilibrium(&st, &p, &[0.0, 0.0], 1e-13, 50).unwrap();
            let (ye, _) = solve_equilibrium(&can, &p, &[0.0, 0.0], 1e-13, 50).unwrap();
            let (x1, x2) = can.from_single_track(xe[0], xe[1], 20.0, 1.0);
            assert!((x1 - ye[0]).abs() < 1e-10 && (x2 - ye[1]).abs() < 1e-10);
            // Trajectories from rest over 2 s.
            let ta = rk4(&st, [0.0, 0.0], &p, 2.0, 1e-3);
            let (c1, c2) = can.from_single_track(0.0, 0.0, 20.0, 1.0);
            let tb = rk4(&can, [c1, c2], &p, 2.0, 1e-3);
            for (a, b) in ta.iter().zip(&tb).step_by(50) {
                let (m1, m2) = can.from_single_track(a[0], a[1], 20.0, 1.0);
                assert!(
                    (m1 - b[0]).abs() < 1e-9 && (m2 - b[1]).abs() < 1e-8,
                    "{road:?} δ={delta}: ({m1}, {m2}) vs {b:?}"
                );
            }
        }
    }
}

#[test]
fn branch_does_not_depend_on_initial_step() {
    for road in Road::ALL {
        let model = VehicleModel::new(Car::paper(road), ModelKind::Full);
        let b1 = branch(model, 1e-4);
        let b2 = branch(model, 2e-2);
        let l1: Vec<_> = b1.special(Label::Lp).collect();
        let l2: Vec<_> = b2.special(Label::Lp).collect();
        assert_eq!(l1.len(), l2.len());
        for (a, b) in l1.iter().zip(&l2) {
            assert!(
                (a.param - b.param).abs() <= 1e-12,
                "{} {}",
                a.param,
                b.param
            );
            assert!((a.state[0] - b.state[0]).abs() <= 1e-9);
        }
        // Both end on the window with the same state.
        for (a, b) in [
            (b1.points.first(), b2.points.first()),
            (b1.points.last(), b2.points.last()),
        ] {
            let (a, b) = (a.unwrap(), b.unwrap());
            assert_eq!(a.param, b.param);
            assert!((a.state[0] - b.state[0]).abs() < 1e-9, "{a:?} {b:?}");
        }
    }
}

#[test]
fn bad_vehicle_input_is_a_clear_error() {
    let mut car = Car::paper(Road::Low);
    car.vehicle.speed = -1.0;
    assert!(car
        .validate()
        .unwrap_err()
        .to_string()
        .contains("vehicle.speed"));
    car.vehicle.speed = 20.0;
    car.vehicle.mass = f64::NAN;
    assert!(car
        .validate()
        .unwrap_err()
        .to_string()
        .contains("vehicle.mass"));
    car.vehicle.mass = 1500.0;
    car.mu = 0.0;
    assert!(car.validate().unwrap_err().to_string().contains("tyres.mu"));
}

#[test]
fn example_files_load() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/vehicles");
    for (file, road) in [
        ("paper-lfr.toml", Road::Low),
        ("paper-hfr.toml", Road::High),
    ] {
        let car = Car::from_toml_file(&dir.join(file)).unwrap();
        assert_eq!(car, Car::paper(road), "{file}");
    }
}

#[test]
fn fold_curve_in_delta_and_speed() {
    let car = Car::paper(Road::Low);
    let curves = skidpad_analysis::fold_curves(
        &car,
        ModelKind::Full,
        skidpad_vehicle::Param::Speed,
        (5.0, 60.0),
        (-0.5, 0.5),
    )
    .unwrap();
    assert_eq!(curves.len(), 2);
    let b = branch(VehicleModel::new(car, ModelKind::Full), 1e-3);
    let lps: Vec<f64> = b.special(Label::Lp).map(|s| s.param).collect();
    for fc in &curves {
        // passes through the one-parameter LP at V = 20
        let near = fc
            .points
            .iter()
            .min_by(|p, q| {
                (p.params[1] - 20.0)
                    .abs()
                    .total_cmp(&(q.params[1] - 20.0).abs())
            })
            .unwrap();
        assert!((near.params[1] - 20.0).abs() < 1e-9, "{:?}", near.params);
        assert!(
            lps.iter().any(|l| (l - near.params[0]).abs() < 1e-9),
            "{:?} vs {lps:?}",
            near.params
        );
        // and agrees with a direct solve of the fold system at several speeds
        for target in [8.0, 15.0, 30.0, 45.0] {
            let Some(w) = fc
                .points
                .windows(2)
                .find(|w| (w[0].params[1] - target) * (w[1].params[1] - target) <= 0.0)
            else {
                continue;
            };
            let s = (target - w[0].params[1]) / (w[1].params[1] - w[0].params[1]);
            let guess = [
                w[0].state[0] + s * (w[1].state[0] - w[0].state[0]),
                w[0].state[1] + s * (w[1].state[1] - w[0].state[1]),
                w[0].params[0] + s * (w[1].params[0] - w[0].params[0]),
            ];
            let m = VehicleModel::new(car, ModelKind::Full);
            let z = direct_fold(&m, guess, target);
            // The curve's own defining system (Moore–Spence) solved at exactly that speed from
            // the interpolated curve point, against the separately written det-formulation.
            let v: Vec<f64> = (0..2).map(|k| w[0].state[k] - w[1].state[k]).collect();
            let ms = skidpad_cont::MooreSpence {
                system: m,
                pa: DELTA,
                c: {
                    let n = (v[0] * v[0] + v[1] * v[1]).sqrt();
                    vec![v[0] / n, v[1] / n]
                },
            };
            let nv = ms.c.clone();
            let y0 = vec![guess[0], guess[1], nv[0], nv[1], guess[2]];
            let (y, _) = solve_equilibrium(&ms, &[0.0, target, 1.0], &y0, 1e-13, 50).unwrap();
            assert!(
                (z[2] - y[4]).abs() <= 1e-12,
                "V = {target}: direct {} vs fold curve {}",
                z[2],
                y[4]
            );
            assert!(
                (z[2] - guess[2]).abs() < 1e-4,
                "the curve passes within interpolation error"
            );
        }
    }
    // the folds move out with lower speed: |δ_fold| larger at 8 m/s than at 40 m/s
    let at = |v: f64| {
        curves[0]
            .points
            .iter()
            .min_by(|p, q| (p.params[1] - v).abs().total_cmp(&(q.params[1] - v).abs()))
            .unwrap()
            .params[0]
            .abs()
    };
    assert!(at(8.0) > at(40.0));
}

#[test]
fn speed_diagrams_at_mirrored_steering_angles_are_mirrored() {
    // The branch in V at δ = −0.01 is the mirror image of the one at +0.01 (a session-2 review
    // found every negative δ reported as unreachable).
    let lp = |delta: f64| {
        let mut spec = skidpad_analysis::DiagramSpec::new(
            Car::paper(Road::Low),
            ModelKind::Full,
            skidpad_vehicle::Param::Speed,
        );
        spec.delta = delta;
        let b = skidpad_analysis::diagram(&spec).unwrap();
        let found = b.special(Label::Lp).next().cloned();
        found.expect("a fold in V")
    };
    let (p, m) = (lp(0.01), lp(-0.01));
    assert!(
        (p.param - m.param).abs() < 1e-9,
        "{} vs {}",
        p.param,
        m.param
    );
    for (a, b) in p.state.iter().zip(&m.state) {
        assert!((a + b).abs() < 1e-9, "{:?} vs {:?}", p.state, m.state);
    }
    // Beyond the fold the start cannot be reached, on either side, and the message names it.
    for d in [0.05, -0.05] {
        let mut spec = skidpad_analysis::DiagramSpec::new(
            Car::paper(Road::Low),
            ModelKind::Full,
            skidpad_vehicle::Param::Speed,
        );
        spec.delta = d;
        match skidpad_analysis::diagram(&spec) {
            Err(skidpad_analysis::DiagramError::Unreachable { turn, .. }) => {
                assert!((turn.abs() - 0.015841341802151).abs() < 1e-9, "{turn}")
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn every_fold_curve_point_is_a_fold_of_its_own_speed_and_none_is_skipped() {
    let car = Car::paper(Road::Low);
    let m = VehicleModel::new(car, ModelKind::Full);
    let curves = skidpad_analysis::fold_curves(
        &car,
        ModelKind::Full,
        skidpad_vehicle::Param::Speed,
        (5.0, 60.0),
        (-0.5, 0.5),
    )
    .unwrap();
    for fc in &curves {
        // No silent skips: every continued point inside the δ window is a curve point.
        let inside = fc
            .branch
            .points
            .iter()
            .filter(|p| p.state[4].abs() <= 0.5)
            .count();
        assert_eq!(fc.points.len(), inside);
        for p in &fc.points {
            // The separately written det-formulation solved at the point's own speed.
            let z = direct_fold(&m, [p.state[0], p.state[1], p.params[0]], p.params[1]);
            assert!(
                (z[2] - p.params[0]).abs() <= 1e-10 && (z[0] - p.state[0]).abs() <= 1e-10,
                "V = {}: direct δ = {} vs curve {}",
                p.params[1],
                z[2],
                p.params[0]
            );
        }
    }
}

/// At a located fold one eigenvalue is zero by definition; its computed real part is
/// round-off, of either sign (the two paper cars' differ). The branch's point there is reported
/// as not stable, on every car and model, while its neighbours keep what their eigenvalues say:
/// one side stable, the other a saddle.
#[test]
fn a_located_fold_is_not_reported_stable_whatever_the_sign_of_its_round_off() {
    for (road, kind, _, b) in paper_branches() {
        let mut folds = 0;
        for (i, p) in b.points.iter().enumerate() {
            if p.label != Some(Label::Lp) {
                continue;
            }
            folds += 1;
            // The critical eigenvalue is zero to round-off, the other negative.
            let crit = p
                .eigenvalues
                .iter()
                .map(|e| e.re.abs())
                .fold(f64::MAX, f64::min);
            assert!(crit < 1e-10, "{road:?} {kind:?}: {:?}", p.eigenvalues);
            assert!(
                !p.stable,
                "{road:?} {kind:?} LP at {}: reported stable",
                p.param
            );
            let (before, after) = (&b.points[i - 1], &b.points[i + 1]);
            assert!(
                before.stable != after.stable,
                "{road:?} {kind:?}: neighbours {} {}",
                before.stable,
                after.stable
            );
        }
        assert_eq!(folds, 2, "{road:?} {kind:?}");
    }
}
