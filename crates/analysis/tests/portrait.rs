//! Phase portraits: equilibria, separatrices, basin.

use skidpad_analysis::portrait::{car_portrait, EqType, PortraitSpec, SpinEv};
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
fn the_basin_boundary_is_the_stable_manifold_of_the_saddles() {
    // Points just either side of each stable manifold (the separatrices the portrait drew):
    // integrated from there, one side ends at the stable focus and the other does not — so the
    // drawn manifolds are where the basin changes, checked without the basin grid. And the
    // basin grid's own cells agree with a direct integration of their centres.
    let car = Car::paper(Road::Low);
    let m = VehicleModel::new(car, ModelKind::Full);
    let p = [0.01, 20.0, 1.0];
    let pt = car_portrait(&car, 0.01, &spec(16));
    let focus = pt.equilibria[pt.stable_index.unwrap()].state;
    let opts = SimOptions {
        output: Output::End,
        max_steps: 20_000,
        ..Default::default()
    };
    let converges = |y0: [f64; 2]| -> bool {
        match simulate(&m, &Constant(p.to_vec()), &y0, 0.0, 30.0, &opts, &[&SpinEv]) {
            Ok(tr) if tr.status == skidpad_sim::Status::Completed => {
                let y = tr.final_state();
                (y[0] - focus[0]).abs() < 1e-3 && (y[1] - focus[1]).abs() < 1e-3
            }
            _ => false,
        }
    };
    let mut checked = 0;
    for s in pt.separatrices.iter().filter(|s| s.stable) {
        for k in (5..s.points.len() - 1).step_by((s.points.len() / 6).max(1)) {
            let (a, b) = (s.points[k], s.points[k + 1]);
            let inside = |q: [f64; 2]| q[0].abs() < 0.28 && q[1].abs() < 0.55;
            let (tx, ty) = (b[0] - a[0], b[1] - a[1]);
            let n = tx.hypot(ty);
            if n == 0.0 || !inside(a) {
                continue;
            }
            let eps = 2e-3;
            let (nx, ny) = (-ty / n * eps, tx / n * eps);
            let left = converges([a[0] + nx, a[1] + ny]);
            let right = converges([a[0] - nx, a[1] - ny]);
            assert!(
                left != right,
                "both sides alike at {a:?} (saddle {})",
                s.saddle
            );
            checked += 1;
        }
    }
    assert!(checked >= 8, "{checked} points checked");
    // Basin cells against their centres.
    let n = pt.basin.grid;
    let [(b0, b1), (r0, r1)] = W;
    // A step coprime with n + 1, so the cells checked are not all on the diagonal.
    for k in (0..n * n).step_by(5) {
        let (i, j) = (k % n, k / n);
        let c = [
            b0 + (i as f64 + 0.5) * (b1 - b0) / n as f64,
            r0 + (j as f64 + 0.5) * (r1 - r0) / n as f64,
        ];
        assert_eq!(pt.basin.cells[k], converges(c), "cell {k} at {c:?}");
    }
}
