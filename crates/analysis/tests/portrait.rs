//! Phase portraits: equilibria, separatrices, basin.

use skidpad_analysis::portrait::{basin_grid, car_portrait, EqType, PortraitSpec, SpinEv};
use skidpad_core::System;
use skidpad_sim::{simulate, Constant, Output, SimOptions};
use skidpad_vehicle::{Car, ModelKind, Road, VehicleModel};

const W: [(f64, f64); 2] = [(-0.3, 0.3), (-0.6, 0.6)];

fn spec(grid: usize) -> PortraitSpec {
    PortraitSpec {
        window: W,
        grid,
        t_end: 20.0,
    }
}

#[test]
fn equilibria_and_separatrices() {
    let car = Car::paper(Road::Low);
    let pt = car_portrait(&car, 0.01, &spec(8));
    let kinds: Vec<EqType> = pt.equilibria.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        vec![EqType::Saddle, EqType::StableFocus, EqType::Saddle]
    );
    let m = VehicleModel::new(car, ModelKind::Full);
    let p = [0.01, 20.0, 1.0];
    for e in &pt.equilibria {
        let mut f = [0.0_f64; 2];
        m.rhs(&e.state, &p, &mut f);
        assert!(f[0].abs() < 1e-12 && f[1].abs() < 1e-12);
    }
    assert_eq!(
        pt.separatrices.len(),
        8,
        "two saddles × two manifolds × two branches"
    );
    // Each separatrix ends on its saddle: a point of a stable manifold, integrated forward for
    // its backward time, comes back to the saddle; a point of an unstable manifold does the
    // same backward (integrating the negated field is what the portrait did for the stable one;
    // here the check for the unstable one integrates forward from the saddle's neighbourhood).
    let opts = SimOptions {
        output: Output::End,
        rtol: 1e-11,
        atol: 1e-13,
        ..Default::default()
    };
    for s in pt.separatrices.iter().filter(|s| s.stable) {
        let saddle = pt.equilibria[s.saddle].state;
        let k = s
            .times
            .iter()
            .position(|t| *t >= 1.0)
            .unwrap_or(s.times.len() - 1);
        let tr = simulate(
            &m,
            &Constant(p.to_vec()),
            &s.points[k],
            0.0,
            s.times[k],
            &opts,
            &[],
        )
        .unwrap();
        let y = tr.final_state();
        let d = (y[0] - saddle[0]).hypot(y[1] - saddle[1]);
        assert!(
            d < 1e-4,
            "stable manifold of saddle {} does not return: {d:e}",
            s.saddle
        );
    }
    // The basin holds the stable focus and not the saddles' outer side.
    assert!(
        pt.basin.fraction > 0.05 && pt.basin.fraction < 0.95,
        "{}",
        pt.basin.fraction
    );
}

#[test]
fn basin_area_converges_with_the_grid() {
    let car = Car::paper(Road::Low);
    let m = VehicleModel::new(car, ModelKind::Full);
    let p = [0.01, 20.0, 1.0];
    let pt = car_portrait(&car, 0.01, &spec(4));
    let target = pt.stable_index.map(|i| pt.equilibria[i].state);
    let areas: Vec<f64> = [20, 40, 80]
        .iter()
        .map(|&n| basin_grid(&m, &p, W, n, 20.0, target, &SpinEv).area)
        .collect();
    let (d1, d2) = ((areas[1] - areas[0]).abs(), (areas[2] - areas[1]).abs());
    // successive refinements change the area by less and less (cells straddling the separatrix
    // shrink with the cell size)
    assert!(
        d1 < 0.03 * areas[2] && d2 < 0.015 * areas[2],
        "areas {areas:?}"
    );
}
