use super::*;
use num_dual::{Dual3_64, Dual64, DualNum, HyperDual64};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

#[test]
fn within_two_ulps_of_libm_on_a_million_arguments_and_the_hard_cases() {
    for w in accuracy(1_000_000, 7) {
        assert!(
            w.max_ulps <= 2.0,
            "{}: {} ulp at {:e}",
            w.function,
            w.max_ulps,
            w.at
        );
    }
}

#[test]
fn special_values() {
    assert_eq!(atan_f64(0.0).to_bits(), 0.0f64.to_bits());
    assert_eq!(atan_f64(-0.0).to_bits(), (-0.0f64).to_bits());
    assert_eq!(atan_f64(f64::INFINITY), FRAC_PI_2);
    assert_eq!(atan_f64(f64::NEG_INFINITY), -FRAC_PI_2);
    assert_eq!(atan_f64(1.0), FRAC_PI_4);
    assert_eq!(atan_f64(1e300), FRAC_PI_2);
    assert!(atan_f64(f64::NAN).is_nan());
    assert_eq!(sin_f64(-0.0).to_bits(), (-0.0f64).to_bits());
    assert_eq!(sin_cos_f64(-0.0).0.to_bits(), (-0.0f64).to_bits());
    assert_eq!(cos_f64(0.0), 1.0);
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(sin_f64(x).is_nan() && cos_f64(x).is_nan());
        let (s, c) = sin_cos_f64(x);
        assert!(s.is_nan() && c.is_nan());
    }
    // Closed forms (rounded values of exact results).
    assert!(ulps(sin_f64(PI / 6.0), 0.5) <= 1.0);
    assert!(ulps(cos_f64(PI / 3.0), 0.5) <= 1.0);
    assert!(ulps(atan_f64(3f64.sqrt()), PI / 3.0) <= 1.0);
    // Machin-like: atan(1/2) + atan(1/3) = π/4 (1/3 rounded moves the sum by 0.1 ulp).
    assert!(ulps(atan_f64(0.5) + atan_f64(1.0 / 3.0), FRAC_PI_4) <= 1.0);
    // Outside the reduced range: the system libm itself.
    assert_eq!(sin_f64(1e6), 1e6f64.sin());
    assert_eq!(cos_f64(-3e9), (-3e9f64).cos());
}

/// The derivatives are those of num-dual's own functions (both exact formulas; they may differ
/// by the rounding of the value they start from).
#[test]
fn dual_numbers_carry_exact_derivatives() {
    let close = |a: f64, b: f64| (a - b).abs() <= 4e-16 * b.abs().max(1.0);
    for x0 in [
        -30.0, -2.0, -0.9, -0.3, 0.0, 0.2, 0.5, 0.7, 1.3, 2.0, 5.0, 800.0,
    ] {
        let x = Dual64::from_re(x0).derivative();
        for (ours, theirs) in [
            (atan(x), x.atan()),
            (sin(x), x.sin()),
            (cos(x), x.cos()),
            (sin_cos(x).0, x.sin()),
            (sin_cos(x).1, x.cos()),
        ] {
            assert!(
                close(ours.re, theirs.re) && close(ours.eps, theirs.eps),
                "{x0}"
            );
        }
        let h = HyperDual64::from_re(x0).derivative1().derivative2();
        for (ours, theirs) in [(atan(h), h.atan()), (sin(h), h.sin()), (cos(h), h.cos())] {
            assert!(
                close(ours.eps1, theirs.eps1) && close(ours.eps1eps2, theirs.eps1eps2),
                "{x0}"
            );
        }
        let t = Dual3_64::from_re(x0).derivative();
        for (ours, theirs) in [(atan(t), t.atan()), (sin(t), t.sin()), (cos(t), t.cos())] {
            assert!(
                close(ours.v1, theirs.v1) && close(ours.v2, theirs.v2) && close(ours.v3, theirs.v3),
                "{x0}: {ours:?} {theirs:?}"
            );
        }
    }
    // atan_ratio: the derivatives of atan(y/x) in both arguments, against num-dual's
    // composition, and the value against the quotient's.
    for (y0, x0) in [
        (0.3, 1.0),
        (-2.5, 0.4),
        (7.0, 0.99),
        (0.01, 0.2),
        (-0.7, 1e-3),
    ] {
        let (y, x) = (Dual64::from_re(y0).derivative(), Dual64::from_re(x0));
        let (ours, theirs) = (atan_ratio(y, x), (y / x).atan());
        assert!(
            close(ours.re, theirs.re) && close(ours.eps, theirs.eps),
            "{y0} {x0}"
        );
        let (y, x) = (Dual64::from_re(y0), Dual64::from_re(x0).derivative());
        let (ours, theirs) = (atan_ratio(y, x), (y / x).atan());
        assert!(
            close(ours.re, theirs.re) && close(ours.eps, theirs.eps),
            "{y0} {x0}"
        );
        let h = HyperDual64::from_re(y0).derivative1().derivative2();
        let hx = HyperDual64::from_re(x0);
        let (ours, theirs) = (atan_ratio(h, hx), (h / hx).atan());
        assert!(close(ours.eps1eps2, theirs.eps1eps2), "{y0} {x0}");
        assert!(ulps(atan_ratio_f64(y0, x0), y0.atan2(x0)) <= 1.0);
    }
    // x ≤ 0, infinities and NaN take the quotient.
    assert_eq!(atan_ratio_f64(1.0, -2.0), atan_f64(-0.5));
    assert_eq!(atan_ratio_f64(f64::INFINITY, 1.0), FRAC_PI_2);
    assert!(atan_ratio_f64(f64::NAN, 1.0).is_nan() && atan_ratio_f64(1.0, f64::NAN).is_nan());
    assert_eq!(atan_ratio_f64(1e305, 1e305), FRAC_PI_4);
    // Subnormal and tiny denominators (found by review: products c·x are rounded there).
    for (y, x) in [
        (0.0, 5e-324),
        (5e-324, 5e-324),
        (5e-324, 1.5e-323),
        (1.163378232725171e-308, 2.3176402507502367e-308),
    ] {
        assert!(
            ulps(atan_ratio_f64(y, x), f64::atan2(y, x)) <= 1.0,
            "{y} {x}"
        );
    }
    // cos just below the sin shortcut's threshold is not 1 (1 − x²/2 rounds below it).
    let x = 1.2e-8;
    assert_eq!(sin_cos_f64(x).1, x.cos());
    assert_eq!(sin_cos_f64(x).1, cos_f64(x));
    // A composition: d/dx sin(2 atan x) = 2 cos(2 atan x)/(1 + x²), by the closed form
    // sin(2 atan x) = 2x/(1 + x²).
    for x0 in [-1.7, 0.3, 0.9, 4.0] {
        let x = Dual64::from_re(x0).derivative();
        let y = sin(atan(x) * 2.0);
        let exact = (2.0 - 2.0 * x0 * x0) / ((1.0 + x0 * x0) * (1.0 + x0 * x0));
        assert!((y.eps - exact).abs() <= 1e-15, "{x0}");
        assert!((y.re - 2.0 * x0 / (1.0 + x0 * x0)).abs() <= 1e-15);
    }
}

/// The processor check against the kernel's own reading of CPUID (`/proc/cpuinfo`'s flags),
/// an independent reference: both say whether FMA and AVX are there.
#[cfg(all(target_os = "linux", target_arch = "x86_64", target_feature = "fma"))]
#[test]
fn the_processor_check_agrees_with_proc_cpuinfo() {
    let info = std::fs::read_to_string("/proc/cpuinfo").expect("/proc/cpuinfo");
    let flags = info
        .lines()
        .find(|l| l.starts_with("flags"))
        .expect("a flags line");
    let has = |f: &str| flags.split_whitespace().any(|w| w == f);
    assert_eq!(super::fma_and_avx_usable(), has("fma") && has("avx"));
    assert_eq!(
        super::unsupported_processor().is_none(),
        has("fma") && has("avx")
    );
}

/// `sin_c_atan` against the reference over a million arguments for shape factors across its
/// range, and a closed form: `sin(2 atan w) = 2w/(1 + w²)` (an independent reference, no libm).
#[test]
fn sin_c_atan_is_within_its_bounds() {
    for c in [0.4, 1.0, 1.3, 1.56, 1.9, 2.0] {
        let w = sin_c_atan_accuracy(250_000, 11, c);
        assert!(w.max_conditioned <= 3.0, "{w:?}");
    }
    let mut state = 5u64;
    for _ in 0..100_000 {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = (state >> 11) as f64 / (1u64 << 53) as f64;
        // |w| ≤ 0.4: 2w/(1 + w²) is within an ulp and a half, far from where g is flat.
        let x = (u - 0.5) * 0.8;
        let exact = 2.0 * x / (1.0 + x * x);
        assert!(ulps(sin_c_atan_f64(x, 2.0), exact) <= 3.0, "{x}");
    }
}

#[test]
fn sin_c_atan_outside_its_table_is_the_composition() {
    for c in [1.3, 2.5, 0.0, -1.0, f64::NAN] {
        for w in [
            0.0,
            -0.0,
            1e-300,
            0.01,
            -0.015,
            64.0,
            -1e9,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            let want = sin_f64(atan_f64(w) * c);
            let got = sin_c_atan_f64(w, c);
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{c} {w}"
            );
        }
        assert!(sin_c_atan_f64(f64::NAN, c).is_nan());
    }
    // Inside the range the public function is the table's value, to the bit (the cache hands
    // out the table built for its C), and a different function from the composition: they
    // differ by an ulp or two on some arguments.
    let table = SinCAtanTable::new(1.3).unwrap();
    let mut differ = 0;
    for k in 0..20_000 {
        let w = 0.0157 + k as f64 * 0.0031;
        assert_eq!(
            table.eval(w).to_bits(),
            sin_c_atan_f64(w, 1.3).to_bits(),
            "{w}"
        );
        differ += usize::from(table.eval(w) != sin_f64(atan_f64(w) * 1.3));
    }
    assert!(differ > 1000, "{differ}");
    // C beyond the table's range: the composition on every argument.
    assert_eq!(sin_c_atan_f64(0.7, 2.5), sin_f64(atan_f64(0.7) * 2.5));
    assert!(SinCAtanTable::new(2.5).is_none() && SinCAtanTable::new(0.0).is_none());
    // Odd, to the bit.
    for w in [0.02, 0.3, 1.0, 7.5, 63.9] {
        assert_eq!(sin_c_atan_f64(-w, 1.3), -sin_c_atan_f64(w, 1.3));
    }
}

/// The values do not depend on what the caches hold: a table pushed out and built again, and
/// one built by another thread, give the same bits.
#[test]
fn sin_c_atan_values_do_not_depend_on_the_caches() {
    let args: Vec<f64> = (1..200).map(|k| 0.0173 * k as f64).collect();
    let first: Vec<u64> = args
        .iter()
        .map(|&w| sin_c_atan_f64(w, 1.37).to_bits())
        .collect();
    // More shape factors than the caches hold push 1.37's table out of both.
    for k in 0..(CACHE_SIZE + 8) {
        let _ = sin_c_atan_f64(0.5, 0.5 + k as f64 * 1e-3);
    }
    let again: Vec<u64> = args
        .iter()
        .map(|&w| sin_c_atan_f64(w, 1.37).to_bits())
        .collect();
    assert_eq!(first, again);
    let other = std::thread::spawn(move || {
        args.iter()
            .map(|&w| sin_c_atan_f64(w, 1.37).to_bits())
            .collect::<Vec<u64>>()
    })
    .join()
    .unwrap();
    assert_eq!(first, other);
}

/// The derivatives are those of num-dual's composition `sin(c·atan(w))`.
#[test]
fn sin_c_atan_carries_exact_derivatives() {
    // Relative (the derivatives fall to 1e-6 at |w| = 100). The values are the table's, a few
    // ulps from the composition's, more where g is small beside ∂g/∂θ (C = 2, w = −30: 14 ulp
    // of conditioning); `sin_c_atan_is_within_its_bounds` measures them.
    let close = |a: f64, b: f64| (a - b).abs() <= 2e-15 * b.abs() + 1e-300;
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs() + 1e-300;
    for c in [1e-3, 1.3, 1.56, 2.0, 2.5] {
        for w0 in [-30.0, -2.0, -0.3, 0.0, 0.01, 0.2, 0.9, 5.0, 63.0, 100.0] {
            let w = Dual64::from_re(w0).derivative();
            let (ours, theirs) = (sin_c_atan(w, c), (w.atan() * c).sin());
            assert!(
                near(ours.re, theirs.re) && close(ours.eps, theirs.eps),
                "{c} {w0}: {ours:?} {theirs:?}"
            );
            let h = HyperDual64::from_re(w0).derivative1().derivative2();
            let (ours, theirs) = (sin_c_atan(h, c), (h.atan() * c).sin());
            assert!(
                close(ours.eps1, theirs.eps1) && close(ours.eps1eps2, theirs.eps1eps2),
                "{c} {w0}"
            );
            let t = Dual3_64::from_re(w0).derivative();
            let (ours, theirs) = (sin_c_atan(t, c), (t.atan() * c).sin());
            assert!(
                close(ours.v1, theirs.v1) && close(ours.v2, theirs.v2) && close(ours.v3, theirs.v3),
                "{c} {w0}: {ours:?} {theirs:?}"
            );
        }
    }
}
