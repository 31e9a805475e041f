//! Property tests: parsers never panic; trajectories are mirror-symmetric.

use proptest::prelude::*;
use skidpad_steer::{run, SimSpec, Steering};
use skidpad_vehicle::Road;

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// The steering-spec parser never panics (inputs naming files are not opened here).
    #[test]
    fn spec_parser_never_panics(chars in proptest::collection::vec(any::<char>(), 0..64)) {
        let s: String = chars.into_iter().collect();
        if !s.starts_with("file:") {
            let _ = Steering::parse(&s);
        }
    }

    /// Nor on near-valid specs.
    #[test]
    fn spec_parser_on_near_valid_specs(kind in 0usize..4, a in any::<f64>(), b in any::<f64>(), t in any::<f64>()) {
        let k = ["step", "ramp", "sine", "bogus"][kind];
        for s in [format!("{k}:{a}"), format!("{k}:{a},{b}"), format!("{k}:{a},{b}@{t}"), format!("{k}:{a}@{t}")] {
            if let Ok(st) = Steering::parse(&s) {
                for x in [0.0, 0.5, 10.0] {
                    prop_assert!(st.value(x).is_finite());
                }
            }
        }
    }

    /// The CSV reader never panics.
    #[test]
    fn csv_reader_never_panics(chars in proptest::collection::vec(any::<char>(), 0..200)) {
        let s: String = chars.into_iter().collect();
        if let Ok(st) = Steering::from_csv_str(&s, "x.csv") {
            prop_assert!(st.value(0.3).is_finite());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    /// δ → −δ mirrors the whole trajectory: (β, r, Y) → (−β, −r, −Y).
    #[test]
    fn trajectories_mirror(d in 0.001f64..0.05, hfr in any::<bool>()) {
        let road = if hfr { Road::High } else { Road::Low };
        let mut a = SimSpec::new(road, Steering::Step { amplitude: d, at: 0.0 });
        a.t_end = 2.0;
        let mut b = a.clone();
        b.steering = Steering::Step { amplitude: -d, at: 0.0 };
        let (ra, rb) = (run(&a).unwrap(), run(&b).unwrap());
        prop_assert_eq!(ra.series.t.len(), rb.series.t.len());
        for k in 0..ra.series.t.len() {
            prop_assert!((ra.series.beta[k] + rb.series.beta[k]).abs() < 1e-12);
            prop_assert!((ra.series.r[k] + rb.series.r[k]).abs() < 1e-12);
            prop_assert!((ra.series.y[k] + rb.series.y[k]).abs() < 1e-9);
        }
    }
}
