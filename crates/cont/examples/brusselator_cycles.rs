//! Limit cycles of the Brusselator: the equilibrium branch in `B`, its Hopf point, and the
//! branch of cycles born there, with periods, amplitudes and Floquet multipliers.
//!
//! `cargo run --release -p skidpad-cont --example brusselator_cycles`

use skidpad_cont::{
    continuation, cycles_from_hopf, ContinuationPar, CycleOptions, Label, Problem, Scalar, System,
};

/// `x' = A − (B + 1) x + x² y`, `y' = B x − x² y`.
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
        vec!["A".into(), "B".into()]
    }
    fn rhs<S: Scalar>(&self, x: &[S], p: &[S], f: &mut [S]) {
        let x2y = x[0] * x[0] * x[1];
        f[0] = p[0] - (p[1] + 1.0) * x[0] + x2y;
        f[1] = p[1] * x[0] - x2y;
    }
}

fn main() {
    let problem = Problem::new(Brusselator, vec![1.0, 1.5], 1);
    let par = ContinuationPar {
        p_min: 1.5,
        p_max: 3.0,
        ..Default::default()
    };
    let eq = continuation(&problem, &[1.0, 1.5], &par).expect("equilibria");
    let h = eq.special(Label::Hopf).next().expect("a Hopf point");
    println!(
        "H at B = {:.12}, omega = {:.12}, l1 = {:.6e}",
        h.param,
        h.frequency.unwrap_or(f64::NAN),
        h.normal_form.unwrap_or(f64::NAN)
    );
    let opts = CycleOptions {
        ntst: 40,
        ncol: 4,
        ds: 0.02,
        ds_max: 0.1,
        p_min: 1.5,
        p_max: 3.0,
        ..Default::default()
    };
    let repeats: usize = std::env::var("REPEATS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let mut br = cycles_from_hopf(&problem, &eq, h, &opts).expect("cycles");
    for _ in 1..repeats {
        br = cycles_from_hopf(&problem, &eq, h, &opts).expect("cycles");
    }
    println!(
        "{:>10} {:>12} {:>10} {:>10} {:>12} {:>6}",
        "B", "period", "max x", "max y", "mu_2", "stable"
    );
    for p in br.points.iter().step_by(5) {
        // the non-trivial multiplier of a planar cycle is the smaller one
        let small = p
            .multipliers
            .iter()
            .map(|m| m.re.hypot(m.im))
            .fold(f64::INFINITY, f64::min);
        println!(
            "{:>10.6} {:>12.9} {:>10.6} {:>10.6} {:>12.5e} {:>6}",
            p.param, p.period, p.max[0], p.max[1], small, p.stable
        );
    }
    println!(
        "{} orbits, {} Newton iterations, {} linear solves, {:.2} ms; stopped: {}",
        br.stats.points,
        br.stats.newton_iterations,
        br.stats.linear_solves,
        br.stats.wall_time_s * 1e3,
        br.stop.describe("B")
    );
}
