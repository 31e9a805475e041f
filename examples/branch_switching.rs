//! Branch switching and a Hopf curve on a model of your own: the Rosenzweig–MacArthur
//! predator–prey system
//!
//! ```text
//! x' = x (1 − x/K) − x y / (1 + x),     y' = y (x / (1 + x) − d),
//! ```
//!
//! prey `x` with carrying capacity `K`, predator `y` with death rate `d`. Without predators
//! (`y = 0, x = K`) the prey-only state loses stability where predators can invade, at the
//! transcritical branch point `d = K/(1 + K)`; there the coexistence branch
//! `x* = d/(1 − d)`, `y* = (1 − x*/K)(1 + x*)` crosses. On it the paradox of enrichment sets in at
//! the Hopf point `x* = (K − 1)/2`, i.e. `d = (K − 1)/(K + 1)`. The example continues the
//! prey-only branch in `d`, switches to the coexistence branch at the BP (from `(branch, BP)`),
//! finds the Hopf point there and continues it in `(d, K)` (from `(branch, H)`), each against
//! its closed form.
//!
//! `cargo run --example branch_switching`

use skidpad::cont::{
    continuation, hopf_curve, switch_branch, ContinuationPar, Label, NoObserver, Problem, Scalar,
    System,
};

#[derive(Clone)]
struct PredatorPrey;

impl System for PredatorPrey {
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
        vec!["d".into(), "K".into()]
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let (d, k) = (p[0], p[1]);
        let (prey, pred) = (x[0], x[1]);
        let eaten = prey * pred / (prey + 1.0);
        f[0] = prey * (S::one() - prey / k) - eaten;
        f[1] = eaten - d * pred;
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let k = 3.0;
    let par = ContinuationPar {
        p_min: 0.05,
        p_max: 0.95,
        ..Default::default()
    };
    // The prey-only branch (x = K, y = 0) in d, from d = 0.9.
    let prey_only = continuation(
        &Problem::new(PredatorPrey, vec![0.9, k], 0),
        &[k, 0.0],
        &par,
    )?;
    let bp = prey_only
        .special(Label::Bp)
        .next()
        .ok_or("no branch point on the prey-only branch")?;
    let d_bp = k / (1.0 + k);
    println!(
        "BP at d = {:.15} (exact K/(1+K) = {d_bp:.15}), x = {:.15}, y = {:.1e}",
        bp.param, bp.state[0], bp.state[1]
    );
    assert!((bp.param - d_bp).abs() < 1e-12);

    // Switch: the coexistence branch through the BP.
    let coexistence = switch_branch(&PredatorPrey, &prey_only, bp, &par, &mut NoObserver)?;
    let worst = coexistence
        .points
        .iter()
        .filter(|p| p.state[1].abs() > 1e-9) // the BP itself lies on both branches
        .map(|p| {
            let x = p.param / (1.0 - p.param);
            (p.state[0] - x).abs() / (1.0 + x)
        })
        .fold(0.0, f64::max);
    println!(
        "coexistence branch: {} points, largest relative distance from x* = d/(1 - d): {worst:.1e}",
        coexistence.points.len()
    );
    // The least accurate points are those next to the BP, where the corrector's Jacobian is
    // nearly singular (the two branches are close): about 10⁻⁹ at 10⁻³ from it.
    assert!(worst < 1e-8);

    // The paradox of enrichment: the Hopf point on the coexistence branch …
    let h = coexistence
        .special(Label::Hopf)
        .next()
        .ok_or("no Hopf point on the coexistence branch")?;
    let d_h = (k - 1.0) / (k + 1.0);
    println!(
        "H at d = {:.15} (exact (K-1)/(K+1) = {d_h:.15}), omega = {:.12}, l1 = {:?}",
        h.param,
        h.frequency.unwrap_or(f64::NAN),
        h.normal_form
    );
    assert!((h.param - d_h).abs() < 1e-10);

    // … continued in (d, K) for K in [2, 6], from the branch and the point.
    let curve = hopf_curve(
        &PredatorPrey,
        &coexistence,
        h,
        1,
        &ContinuationPar {
            p_min: 2.0,
            p_max: 6.0,
            ..Default::default()
        },
    )?;
    let worst = curve
        .points
        .iter()
        .map(|p| (p.params[0] - (p.params[1] - 1.0) / (p.params[1] + 1.0)).abs())
        .fold(0.0, f64::max);
    println!(
        "Hopf curve: {} points, largest distance from d = (K-1)/(K+1): {worst:.1e}; {}",
        curve.points.len(),
        curve.branch.stop_summary()
    );
    assert!(worst < 1e-9 && curve.points.len() > 10);
    Ok(())
}
