//! A model of your own: the Brusselator `x' = a − (b + 1) x + x² y`, `y' = b x − x² y`, written
//! once generic over the scalar. Its equilibrium `(a, b/a)` loses stability at the Hopf point
//! `b = 1 + a²`; the example finds it on a branch in `b` and continues it in `(b, a)` from the
//! branch and the point, in one call.
//!
//! `cargo run --example own_system`

use skidpad::cont::{continuation, hopf_curve, ContinuationPar, Label, Problem, Scalar, System};

#[derive(Clone)]
struct Brusselator;

impl System for Brusselator {
    fn n_states(&self) -> usize {
        2
    }
    fn n_params(&self) -> usize {
        2
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into(), "y".into()]
    }
    fn param_names(&self) -> Vec<String> {
        vec!["a".into(), "b".into()]
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let (a, b) = (p[0], p[1]);
        f[0] = a - (b + 1.0) * x[0] + x[0] * x[0] * x[1];
        f[1] = b * x[0] - x[0] * x[0] * x[1];
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The branch in b at a = 1 from the equilibrium (1, 1) at b = 1.
    let par = ContinuationPar {
        p_min: 0.5,
        p_max: 3.0,
        ..Default::default()
    };
    let branch = continuation(
        &Problem::new(Brusselator, vec![1.0, 1.0], 1),
        &[1.0, 1.0],
        &par,
    )?;
    let h = branch.special(Label::Hopf).next().ok_or("no Hopf point")?;
    println!(
        "{} at b = {:.12} (exact 2), ω = {:.12} (exact 1), l1 = {:?}, {:?}",
        h.label,
        h.param,
        h.frequency.unwrap_or(f64::NAN),
        h.normal_form,
        h.status
    );
    // Continue the Hopf point in (b, a), a free in [0.5, 2].
    let curve = hopf_curve(
        &Brusselator,
        &branch,
        h,
        0,
        &ContinuationPar {
            p_min: 0.5,
            p_max: 2.0,
            ..Default::default()
        },
    )?;
    let worst = curve
        .points
        .iter()
        .map(|p| (p.params[0] - (1.0 + p.params[1] * p.params[1])).abs())
        .fold(0.0, f64::max);
    println!(
        "Hopf curve: {} points, largest distance from b = 1 + a²: {worst:.1e}; {}",
        curve.points.len(),
        curve.branch.stop_summary()
    );
    assert!(worst < 1e-9);
    Ok(())
}
