//! MCS on a linear phase-canonical plant whose parameters the controller does not know: the
//! tracking error must go to zero (the MCS convergence theorem for linear plants).

use skidpad_core::{Scalar, System};
use skidpad_mcs::{McsDesign, McsLoop, McsWeights, ReferenceModel};
use skidpad_sim::{simulate, Input, Output, SimOptions, Status};

/// The plant x' = A x + B u with A = [[0,1],[a1,a2]] (open-loop unstable), B = [0, b]; its
/// parameter 0 is the input u.
struct Plant {
    a1: f64,
    a2: f64,
    b: f64,
}

impl System for Plant {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        1
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        f[0] = x[1];
        f[1] = x[0] * self.a1 + x[1] * self.a2 + p[0] * self.b;
    }
}

/// A square wave ρ(t) (persistent excitation), ±1 every 5 s.
struct Square;
impl Input for Square {
    fn params(&self, t: f64, p: &mut [f64]) {
        p[0] = if (t / 5.0).floor() as i64 % 2 == 0 {
            1.0
        } else {
            -1.0
        };
    }
    fn breakpoints(&self) -> Vec<f64> {
        (1..12).map(|k| 5.0 * k as f64).collect()
    }
}

#[test]
fn tracking_error_goes_to_zero_on_an_unknown_linear_plant() {
    let reference = ReferenceModel {
        n: 2,
        a_m: vec![0.0, 1.0, -4.0, -2.8],
        b_m: vec![0.0, 4.0],
    };
    let design = McsDesign::new(
        reference,
        None,
        McsWeights {
            alpha: 500.0,
            beta_w: 50.0,
            sigma: 0.0,
        },
    )
    .unwrap();
    assert!(design.lyapunov_residual < 1e-14);
    let plant = Plant {
        a1: 1.5,
        a2: 0.3,
        b: 2.0,
    };
    let sys = McsLoop::new(plant, design).unwrap();
    assert_eq!(sys.n_states(), 7);
    assert_eq!(sys.state_names()[6], "k_r_i");
    let opts = SimOptions {
        output: Output::Every(0.05),
        ..Default::default()
    };
    let tr = simulate(&sys, &Square, &[0.0; 7], 0.0, 60.0, &opts, &[]).unwrap();
    assert_eq!(tr.status, Status::Completed);
    let err = |y: &Vec<f64>| {
        let e = sys.tracking_error(y);
        e[0].hypot(e[1])
    };
    // Error over the first period versus the last one.
    let first: f64 =
        tr.t.iter()
            .zip(&tr.y)
            .filter(|(t, _)| **t < 5.0)
            .map(|(_, y)| err(y))
            .fold(0.0, f64::max);
    let last: f64 =
        tr.t.iter()
            .zip(&tr.y)
            .filter(|(t, _)| **t > 55.0)
            .map(|(_, y)| err(y))
            .fold(0.0, f64::max);
    assert!(
        first > 0.05,
        "the untuned loop starts with a real error: {first}"
    );
    assert!(
        last < 1e-2 * first,
        "error did not decay: first {first:e}, last {last:e}"
    );
    let y = tr.final_state();
    assert!(err(&y.to_vec()) < 1e-3, "final error {}", err(&y.to_vec()));
}
