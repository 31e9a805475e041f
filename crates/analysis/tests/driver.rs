//! The driver-in-the-loop car: a subcritical Hopf point in speed, its branch of unstable limit
//! cycles, and simulations that confirm both (the cycle is the edge of straight running's basin).

use skidpad_analysis::{driver_cycles, DriverStudy};
use skidpad_cont::{Label, System};
use skidpad_sim::{simulate, Constant, Output, SimOptions};
use skidpad_vehicle::{Car, DriverParam, Road};

fn study() -> DriverStudy {
    let mut s = DriverStudy::new(Car::paper(Road::High), DriverParam::Speed, (5.0, 40.0));
    s.cycles.ntst = 40;
    s.cycles.ncol = 6;
    s
}

/// Largest |x_i| over a trajectory after time `from`.
fn peak(t: &[f64], y: &[Vec<f64>], i: usize, from: f64) -> f64 {
    t.iter()
        .zip(y)
        .filter(|(t, _)| **t >= from)
        .map(|(_, x)| x[i].abs())
        .fold(0.0, f64::max)
}

#[test]
fn subcritical_hopf_in_speed_and_its_unstable_cycles_agree_with_simulation() {
    let s = study();
    let r = driver_cycles(&s).unwrap();
    let hopf: Vec<_> = r.equilibria.special(Label::Hopf).collect();
    assert_eq!(hopf.len(), 1, "{:?}", r.equilibria.special_points);
    let h = hopf[0];
    let vh = h.param;
    assert!((20.0..35.0).contains(&vh), "V_H = {vh}");
    // straight running: stable below V_H, unstable above, confirmed by simulation of a small
    // disturbance (β = 0.001 rad) — independent of the eigenvalues
    let (sys, mut params) = s.system();
    let opts = SimOptions {
        output: Output::Every(0.05),
        ..Default::default()
    };
    let mut x0 = vec![0.0; sys.n_states()];
    x0[0] = 1e-3;
    for (v, grows) in [(vh - 1.0, false), (vh + 1.0, true)] {
        params[DriverParam::Speed.index()] = v;
        let tr = simulate(&sys, &Constant(params.clone()), &x0, 0.0, 60.0, &opts, &[]).unwrap();
        let late = peak(&tr.t, &tr.y, 0, 50.0);
        assert_eq!(late > 1e-3, grows, "V = {v}: |β| late {late}");
    }
    // subcritical: l₁ > 0, the cycles lie below V_H where straight running is stable, and are
    // unstable
    let l1 = h.normal_form.unwrap();
    assert!(l1 > 0.0);
    assert_eq!(r.cycles.len(), 1);
    let br = &r.cycles[0];
    assert!(br.points.len() > 20);
    for p in &br.points[1..] {
        assert!(p.param < vh, "a cycle at {} above V_H", p.param);
        assert!(!p.stable);
    }
    // the first cycle where the normal form puts it
    let o = br.hopf.as_ref().unwrap();
    let first = &br.points[0];
    let rho = s.cycles.ds / 2f64.sqrt();
    let predicted = o.amplitude_coefficient.unwrap() * rho * rho;
    assert!(
        ((first.param - vh) - predicted).abs() < 0.05 * predicted.abs(),
        "{} vs {predicted}",
        first.param - vh
    );
    // a cycle a few m/s below V_H, against simulation: one period from its own state returns
    // to it, with the same extrema
    let k = br
        .points
        .iter()
        .position(|p| p.param < vh - 3.0)
        .expect("cycles 3 m/s below V_H");
    let (pt, orbit) = (&br.points[k], &br.orbits[k]);
    params[DriverParam::Speed.index()] = pt.param;
    let start = orbit.state_at(0.0);
    let fine = SimOptions {
        rtol: 1e-12,
        atol: 1e-14,
        output: Output::Every(pt.period / 4000.0),
        ..Default::default()
    };
    let tr = simulate(
        &sys,
        &Constant(params.clone()),
        &start,
        0.0,
        pt.period,
        &fine,
        &[],
    )
    .unwrap();
    let end = tr.final_state();
    for i in 0..sys.n_states() {
        assert!(
            (end[i] - start[i]).abs() < 1e-8 * (1.0 + start[i].abs()),
            "state {i}: {} vs {}",
            end[i],
            start[i]
        );
    }
    let beta_max = tr.y.iter().map(|x| x[0]).fold(f64::NEG_INFINITY, f64::max);
    // sampled every T/4000: within (2π/4000)²/2 of the true maximum
    assert!(
        (beta_max - pt.max[0]).abs() < 1e-6 * pt.max[0].abs(),
        "{beta_max} vs {}",
        pt.max[0]
    );
    // the unstable cycle bounds the basin of straight running: a disturbance 5 % inside it dies
    // out, one 5 % outside grows until the driver loses the car
    for (scale, lost) in [(0.95, false), (1.05, true)] {
        let x: Vec<f64> = start.iter().map(|v| v * scale).collect();
        let tr = simulate(&sys, &Constant(params.clone()), &x, 0.0, 120.0, &opts, &[]).unwrap();
        let late = peak(&tr.t, &tr.y, 0, 100.0);
        let max = peak(&tr.t, &tr.y, 0, 0.0);
        if lost {
            assert!(max > 2.0 * pt.max[0], "scale {scale}: peak |β| {max}");
        } else {
            assert!(late < 1e-3 * pt.max[0], "scale {scale}: late |β| {late}");
        }
    }
}
