//! Minimal Control Synthesis on a plant it does not know: `x1' = x2`,
//! `x2' = 1.5 x1 + 0.3 x2 + 2 u` (open-loop unstable), made to follow the reference model
//! `x_m'' = −4 x_m − 2.8 x_m' + 4 ρ` under a square-wave input.
//!
//! `cargo run --example mcs_linear_plant`

use skidpad::base::{Scalar, System};
use skidpad::mcs::{McsDesign, McsLoop, McsWeights, ReferenceModel};
use skidpad::sim::{simulate, Input, Output, SimOptions};

/// The plant; its parameter 0 is the input `u`.
struct Plant;
impl System for Plant {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        1
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        f[0] = x[1];
        f[1] = x[0] * 1.5 + x[1] * 0.3 + p[0] * 2.0;
    }
}

/// ρ(t) = ±1, switching every 5 s.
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

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let reference = ReferenceModel {
        n: 2,
        a_m: vec![0.0, 1.0, -4.0, -2.8],
        b_m: vec![0.0, 4.0],
    };
    let weights = McsWeights {
        alpha: 500.0,
        beta_w: 50.0,
        sigma: 0.0,
    };
    let lp = McsLoop::new(Plant, McsDesign::new(reference, None, weights)?)?;
    let opts = SimOptions {
        output: Output::Every(0.05),
        ..Default::default()
    };
    let tr = simulate(
        &lp,
        &Square,
        &vec![0.0; lp.n_states()],
        0.0,
        60.0,
        &opts,
        &[],
    )?;
    let worst = |from: f64, to: f64| {
        tr.t.iter()
            .zip(&tr.y)
            .filter(|(t, _)| **t >= from && **t < to)
            .map(|(_, y)| {
                let e = lp.tracking_error(y);
                e[0].hypot(e[1])
            })
            .fold(0.0, f64::max)
    };
    let (first, last) = (worst(0.0, 5.0), worst(55.0, 60.1));
    println!("largest tracking error |x_m − x|: first 5 s {first:.3e}, last 5 s {last:.3e}");
    println!("{:?}; {} RHS evaluations", tr.status, tr.stats.rhs_evals);
    assert!(last < 1e-2 * first);
    Ok(())
}
