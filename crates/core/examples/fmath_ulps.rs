//! How far `skidpad_core::fmath` is from the system libm, over 10⁸ arguments and the hard cases
//! (the module docs say which); exits with 1 above 2 ulp.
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
    if fail {
        eprintln!("error: above the 2 ulp bound");
        std::process::exit(1);
    }
}
