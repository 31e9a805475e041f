//! A model of your own: the Brusselator `x' = a − (b + 1) x + x² y`, `y' = b x − x² y`, written
//! once generic over the scalar. Its equilibrium `(a, b/a)` loses stability at the Hopf point
//! `b = 1 + a²`; the example finds it on a branch in `b`, continues it in `(b, a)` from the
//! branch and the point, in one call, and follows the limit cycles born there (period,
//! amplitude, Floquet multipliers) from the same `(branch, point)`.
//!
//! `cargo run --example own_system`

use skidpad::cont::{
    continuation, cycles_from_hopf, hopf_curve, ContinuationPar, CycleOptions, Label, Problem,
    Scalar, System,
};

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
    // The cycles born at the Hopf point, up to b = 3 (40 mesh intervals of degree 4).
    let opts = CycleOptions {
        ntst: 40,
        ncol: 4,
        ds: 0.02,
        ds_max: 0.1,
        p_min: 0.5,
        p_max: 3.0,
        ..Default::default()
    };
    let cycles = cycles_from_hopf(
        &Problem::new(Brusselator, vec![1.0, 1.0], 1),
        &branch,
        h,
        &opts,
    )?;
    println!(
        "{:>10} {:>12} {:>10} {:>10} {:>12} {:>6}",
        "b", "period", "max x", "max y", "mu_2", "stable"
    );
    let n = cycles.points.len();
    for (i, p) in cycles.points.iter().enumerate() {
        if i % 6 != 0 && i + 1 != n {
            continue;
        }
        // the non-trivial multiplier of a planar cycle is the smaller one
        let mu2 = p
            .multipliers
            .iter()
            .map(|m| m.re.hypot(m.im))
            .fold(f64::INFINITY, f64::min);
        println!(
            "{:>10.6} {:>12.9} {:>10.6} {:>10.6} {:>12.5e} {:>6}",
            p.param, p.period, p.max[0], p.max[1], mu2, p.stable
        );
    }
    println!(
        "{} orbits, {} Newton iterations, {:.1} ms; stopped: {}",
        cycles.stats.points,
        cycles.stats.newton_iterations,
        cycles.stats.wall_time_s * 1e3,
        cycles.stop.describe("b")
    );
    // supercritical (l1 < 0): stable cycles on the side where the equilibrium is unstable, and
    // the first one's period 2π/ω
    assert!(cycles.points.iter().all(|p| p.stable && p.param > h.param));
    assert!((cycles.points[0].period - 2.0 * std::f64::consts::PI).abs() < 1e-3);
    Ok(())
}
