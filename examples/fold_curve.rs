//! A stability boundary from one limit point, in one call: the fold of the low-friction car's
//! diagram in `δ` continued in `(δ, V)`. Below the curve the car has a stable steady turn
//! connected to straight-ahead driving; above it, none.
//!
//! `cargo run --example fold_curve`

use skidpad::analysis::{diagram, step_defaults, DiagramSpec};
use skidpad::base::interp::first_at;
use skidpad::cont::{fold_curve, Label};
use skidpad::vehicle::{Car, ModelKind, Param, Road, VehicleModel};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let car = Car::paper(Road::Low);
    let branch = diagram(&DiagramSpec::new(car, ModelKind::Full, Param::Delta))?;
    let lp = branch.special(Label::Lp).last().ok_or("no fold")?;
    println!(
        "LP at δ = {:.9} rad, V = 20 m/s ({:?})",
        lp.param, lp.status
    );
    let mut par = step_defaults((5.0, 60.0));
    (par.p_min, par.p_max) = (5.0, 60.0);
    let model = VehicleModel::new(car, ModelKind::Full);
    let curve = fold_curve(&model, &branch, lp, Param::Speed.index(), (-0.5, 0.5), &par)?;
    println!(
        "fold curve: {} points; {}",
        curve.points.len(),
        curve.branch.stop_summary()
    );
    for v in [10.0, 20.0, 30.0, 40.0, 60.0] {
        if let Some(d) = first_at(&curve.points, |p| p.params[1], |p| p.params[0], v) {
            println!(
                "  V = {v:>4} m/s: a stable steady turn for |δ| < {:.4} rad",
                d.abs()
            );
        }
    }
    Ok(())
}
