//! Stability boundaries of a car whose axles saturate together (examples/vehicles/compact.toml):
//! the loss of stability is a double zero eigenvalue where a second branch crosses, checked
//! against the closed form of the point.

use skidpad_analysis::{diagram, switch, DiagramSpec, Start};
use skidpad_cont::Label;
use skidpad_vehicle::{Car, ModelKind, Param};

fn compact() -> Car {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/vehicles/compact.toml"
    );
    Car::from_toml_file(std::path::Path::new(path)).unwrap()
}

/// The slip angle of the Magic Formula's peak, `B(1−E)α + E atan(Bα) = tan(π/(2C))`, by
/// bisection (written out here, independent of the tyre crate).
fn peak_slip(b: f64, c: f64, e: f64) -> f64 {
    let g =
        |a: f64| b * (1.0 - e) * a + e * (b * a).atan() - (std::f64::consts::PI / (2.0 * c)).tan();
    let (mut lo, mut hi) = (0.0, 1.5);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if g(m) > 0.0 {
            hi = m;
        } else {
            lo = m;
        }
    }
    0.5 * (lo + hi)
}

/// Both axles at their peaks with exact slip kinematics: `r = (D_f + D_r)/(mV)`,
/// `tan(−α_r) = tan β − a_r r/(V cos β)` ⇒ `β = asin(a_r r cos α_r/V) − α_r`,
/// `δ = α_f + atan(tan β + a_f r/(V cos β))`.
fn both_at_peak(car: &Car, v: f64) -> (f64, f64, f64) {
    let veh = &car.vehicle;
    let t = formulas(car);
    let af = peak_slip(t.front.b, t.front.c, t.front.e);
    let ar = peak_slip(t.rear.b, t.rear.c, t.rear.e);
    let r = (t.front.d + t.rear.d) * car.mu / (veh.mass * v);
    let beta = (veh.a_r * r * ar.cos() / v).asin() - ar;
    let delta = af + (beta.tan() + veh.a_f * r / (v * beta.cos())).atan();
    (delta, beta, r)
}

/// The compact car's axles are the paper's formula.
struct Axles {
    front: skidpad_vehicle::MagicFormula,
    rear: skidpad_vehicle::MagicFormula,
}

fn formulas(car: &Car) -> Axles {
    Axles {
        front: *car.tyres.front.formula().unwrap(),
        rear: *car.tyres.rear.formula().unwrap(),
    }
}

fn slips(car: &Car, v: f64, beta: f64, r: f64, delta: f64) -> (f64, f64) {
    let veh = &car.vehicle;
    let rv = r / (v * beta.cos());
    (
        delta - (beta.tan() + rv * veh.a_f).atan(),
        -(beta.tan() - rv * veh.a_r).atan(),
    )
}

#[test]
fn the_compact_car_loses_stability_at_a_double_zero_where_a_second_branch_crosses() {
    let car = compact();
    for v in [15.0, 20.0, 25.0, 40.0, 90.0] {
        let mut spec =
            DiagramSpec::new(car, ModelKind::Full, Param::Delta).with_window((-0.3, 0.3));
        spec.speed = v;
        let b = diagram(&spec).unwrap();
        let labels: Vec<Label> = b.special_points.iter().map(|s| s.label).collect();
        assert_eq!(
            labels,
            [Label::Bt, Label::Bt],
            "V = {v}: {:?}",
            b.special_points
        );
        let (delta, beta, r) = both_at_peak(&car, v);
        let bt = &b.special_points[1];
        assert!(
            (bt.param - delta).abs() <= 1e-10,
            "V = {v}: δ {} vs {delta}",
            bt.param
        );
        assert!((bt.state[0] - beta).abs() <= 1e-10 && (bt.state[1] - r).abs() <= 1e-10);
        // Stable straight-ahead side, a saddle beyond: the steady turn is lost there.
        let (before, after) = b.sides(bt);
        assert_eq!(
            (
                before.unwrap().unstable_dim(),
                after.unwrap().unstable_dim()
            ),
            (0, 1)
        );
        assert!(
            bt.second_tangent.is_some(),
            "V = {v}: the crossing branch is confirmed"
        );
        // The second branch: near the point one axle is past its peak and the other below it.
        let second = switch(&spec, &b, 2).unwrap();
        let t = formulas(&car);
        let (pf, pr) = (
            peak_slip(t.front.b, t.front.c, t.front.e),
            peak_slip(t.rear.b, t.rear.c, t.rear.e),
        );
        let mut checked = 0;
        for p in &second.points {
            let d = (p.param - delta).abs();
            if d > 1e-4 && d < 5e-3 {
                let (af, ar) = slips(&car, v, p.state[0], p.state[1], p.param);
                assert!(
                    (af - pf) * (ar - pr) < 0.0,
                    "V = {v}: δ = {} α_f {af} α_r {ar}",
                    p.param
                );
                checked += 1;
            }
        }
        assert!(checked >= 2, "V = {v}: {checked} points checked");
        // … while on the first branch both are on the same side.
        for p in &b.points {
            let d = (p.param - delta).abs();
            if d > 1e-4 && d < 5e-3 {
                let (af, ar) = slips(&car, v, p.state[0], p.state[1], p.param);
                assert!((af - pf) * (ar - pr) > 0.0);
            }
        }
    }
}

#[test]
fn a_branch_can_start_from_any_equilibrium_or_a_simulation_end_state() {
    let car = Car::paper(skidpad_vehicle::Road::Low);
    let base = DiagramSpec::new(car, ModelKind::Full, Param::Delta).with_window((-0.1, 0.1));
    let from_zero = diagram(&base).unwrap();
    // A point of the branch at δ = 0.01, perturbed, as the guess.
    let p = from_zero
        .points
        .iter()
        .min_by(|a, b| (a.param - 0.01).abs().total_cmp(&(b.param - 0.01).abs()))
        .unwrap();
    let guess = vec![p.state[0] * 1.05, p.state[1] * 0.95];
    let mut spec = base.clone();
    spec.start = Start::State {
        state: guess.clone(),
        at: p.param,
    };
    let b = diagram(&spec).unwrap();
    let lps = |b: &skidpad_cont::Branch| -> Vec<f64> {
        let mut v: Vec<f64> = b.special(Label::Lp).map(|s| s.param).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let (a, c) = (lps(&from_zero), lps(&b));
    assert_eq!(a.len(), c.len());
    for (x, y) in a.iter().zip(&c) {
        assert!((x - y).abs() < 1e-12, "{a:?} vs {c:?}");
    }
    // Settling from a small sideslip at δ = 0.01 ends on the stable steady turn there.
    spec.start = Start::Settle {
        state: vec![0.02, 0.0],
        at: 0.01,
        time: 20.0,
    };
    let s = diagram(&spec).unwrap();
    let start = s.points.iter().find(|q| q.arclength == 0.0).unwrap();
    assert!(start.stable && (start.param - 0.01).abs() < 1e-15);
    let on_first = from_zero
        .points
        .iter()
        .any(|q| (q.param - 0.01).abs() < 1e-3);
    assert!(on_first);
    // A start state of the wrong length is an error naming it.
    spec.start = Start::State {
        state: vec![0.0],
        at: 0.0,
    };
    let e = diagram(&spec).unwrap_err().to_string();
    assert!(e.contains("start state"), "{e}");
}

#[test]
fn the_stability_region_of_the_compact_car_is_bounded_by_its_bt_points() {
    let car = compact();
    let region = skidpad_analysis::stability_region(
        &car,
        ModelKind::Full,
        Param::Speed,
        (8.0, 60.0),
        (-0.5, 0.5),
        53,
    )
    .unwrap();
    assert!(!region.is_empty());
    assert_eq!(region.boundary_labels(), [Label::Bt]);
    for row in &region.rows {
        let (delta, _, _) = both_at_peak(&car, row.value);
        let (lo, hi) = (row.lower.as_ref().unwrap(), row.upper.as_ref().unwrap());
        assert!(
            (hi.delta() - delta).abs() <= 1e-10,
            "V = {}: {hi:?} vs {delta}",
            row.value
        );
        assert!(
            (lo.delta() + delta).abs() <= 1e-10,
            "V = {}: {lo:?} vs {delta}",
            row.value
        );
    }
    // In friction: D scales with μ, so r and δ at the point follow from the same closed form.
    let region = skidpad_analysis::stability_region(
        &car,
        ModelKind::Full,
        Param::Mu,
        (0.2, 1.5),
        (-0.5, 0.5),
        27,
    )
    .unwrap();
    for row in &region.rows {
        let mut c = car;
        c.mu *= row.value;
        let (delta, _, _) = both_at_peak(&c, c.vehicle.speed);
        let hi = row.upper.as_ref().unwrap();
        assert_eq!(hi.kind(), "BT");
        assert!(
            (hi.delta() - delta).abs() <= 1e-10,
            "μ = {}: {hi:?} vs {delta}",
            row.value
        );
    }
}

#[test]
fn the_paper_cars_region_is_bounded_by_its_folds() {
    for road in [skidpad_vehicle::Road::Low, skidpad_vehicle::Road::High] {
        let car = Car::paper(road);
        let region = skidpad_analysis::stability_region(
            &car,
            ModelKind::Full,
            Param::Speed,
            (10.0, 40.0),
            (-0.5, 0.5),
            4,
        )
        .unwrap();
        assert_eq!(region.boundary_labels(), [Label::Lp], "{road:?}");
        // At the car's own speed the edges are the diagram's LPs.
        let b =
            diagram(&DiagramSpec::new(car, ModelKind::Full, Param::Delta).with_window((-0.5, 0.5)))
                .unwrap();
        let row = region.rows.iter().find(|r| r.value == 20.0).unwrap();
        let lps: Vec<f64> = b.special(Label::Lp).map(|s| s.param).collect();
        let hi = row.upper.as_ref().unwrap().delta();
        assert!(
            lps.iter().any(|l| (l - hi).abs() < 1e-14),
            "{lps:?} vs {hi}"
        );
    }
}
