//! The equilibria of a car against the steering angle, from straight-ahead driving: the paper's
//! low-friction car, or the car of a TOML file given as the first argument.
//!
//! `cargo run --example car_diagram [-- examples/vehicles/paper-hfr.toml]`

use skidpad::analysis::{diagram, DiagramSpec};
use skidpad::output::text::special_points;
use skidpad::vehicle::{Car, ModelKind, Param, Road};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (car, name) = match std::env::args().nth(1) {
        Some(path) => (Car::from_toml_file(path.as_ref())?, path),
        None => (Car::paper(Road::Low), "paper LFR".to_string()),
    };
    let spec = DiagramSpec::new(car, ModelKind::Full, Param::Delta).with_window((-0.1, 0.1));
    let branch = diagram(&spec)?;
    print!("{}", special_points(&branch, &name));
    Ok(())
}
