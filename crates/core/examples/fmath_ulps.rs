//! How far `skidpad_core::fmath` is from the system libm, over 10⁸ arguments and the hard cases
//! (the module docs say which), and `sin_c_atan` from its reference for four shape factors;
//! exits with 1 above the bounds.
//!
//! ```sh
//! cargo run --release -p skidpad-core --example fmath_ulps [ARGUMENTS] [SEED]
//! ```

use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let n: u64 = match args.next().map(|a| a.parse()) {
        None => 100_000_000,
        Some(Ok(n)) => n,
        Some(Err(_)) => {
            eprintln!("error: ARGUMENTS: expected a whole number of arguments to try");
            std::process::exit(2);
        }
    };
    let seed: u64 = match args.next().map(|a| a.parse()) {
        None => 1,
        Some(Ok(s)) => s,
        Some(Err(_)) => {
            eprintln!("error: SEED: expected a whole number");
            std::process::exit(2);
        }
    };
    let t = Instant::now();
    let worst = skidpad_core::fmath::accuracy(n, seed);
    println!(
        "{n} arguments (seed {seed}) and the hard cases, {:.1} s; largest distance from the system libm:",
        t.elapsed().as_secs_f64()
    );
    let mut fail = false;
    for w in worst {
        println!("  {:8} {:.3} ulp at {:e}", w.function, w.max_ulps, w.at);
        fail |= w.max_ulps > 2.0;
    }
    // The Magic Formula's outer part sin(C·atan(w)) for the built-in cars' shape factors
    // (1.3 and 1.56) and the ends of its range, against the compensated libm composition.
    for c in [0.5, 1.3, 1.56, 2.0] {
        let t = Instant::now();
        let w = skidpad_core::fmath::sin_c_atan_accuracy(n, seed, c);
        println!(
            "  sin_c_atan C = {c}: {:.3} ulp at {:e}; {:.3} of the conditioned scale at {:e} ({:.1} s)",
            w.max_ulps,
            w.at,
            w.max_conditioned,
            w.at_conditioned,
            t.elapsed().as_secs_f64()
        );
        // A NaN distance fails too.
        let within = |x: f64, bound: f64| x.is_finite() && x <= bound;
        fail |= !within(w.max_conditioned, 3.0);
    }
    if fail {
        eprintln!(
            "error: above the bound (2 ulp; for sin_c_atan 3 units of the conditioned scale)"
        );
        std::process::exit(1);
    }
}
