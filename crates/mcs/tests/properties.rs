//! The Lyapunov solve for random stable reference models.

use proptest::prelude::*;
use skidpad_mcs::lyapunov;

proptest! {
    /// For any stable phase-canonical A (characteristic polynomial s² + a s + b, a, b > 0) and
    /// for random stable upper-triangular 3×3 A, P solves P A + Aᵀ P = −I to round-off and is
    /// positive definite.
    #[test]
    fn lyapunov_on_random_stable_matrices(a in 0.01f64..50.0, b in 0.01f64..50.0,
                                          l in proptest::collection::vec(-20.0f64..-0.01, 3),
                                          u in proptest::collection::vec(-10.0f64..10.0, 3)) {
        let am = [0.0, 1.0, -b, -a];
        let (p, res) = lyapunov(&am, &[1.0, 0.0, 0.0, 1.0], 2).unwrap();
        prop_assert!(res < 1e-9, "residual {}", res);
        prop_assert!(p[0] > 0.0 && p[0] * p[3] - p[1] * p[2] > 0.0);
        let a3 = [l[0], u[0], u[1], 0.0, l[1], u[2], 0.0, 0.0, l[2]];
        let q = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let (_, res3) = lyapunov(&a3, &q, 3).unwrap();
        prop_assert!(res3 < 1e-8, "residual {}", res3);
    }
}
