//! Elementary functions for right-hand sides: `atan`, `sin`, `cos`, `sin_cos`, `atan_ratio`,
//! within one unit in the last place of the system libm on every argument measured, inlined, and
//! generic over [`Scalar`] with exact derivatives; and the Magic Formula's `sin(C·atan(w))` as
//! one function, [`sin_c_atan`] (its own bounds below).
//!
//! The single-track car's right-hand side is a chain of six `atan` and three `sin`/`cos`
//! (slip angle → Magic Formula's inner and outer `atan` → `sin`), so its cost is the latency
//! of those calls. The system libm's functions are opaque calls with branches for every range
//! and (glibc) accuracy checks; the [`libm`](https://crates.io/crates/libm) crate is a port of
//! the same fdlibm algorithms, not inlined across crates, and measured no faster on this
//! machine. These are written here so that they inline into the model: one short polynomial
//! on the reduced argument, evaluated in Estrin's scheme (independent products for the
//! out-of-order core), a fast path without division or reduction for the small arguments a
//! car mostly sees, and the system libm for what lies outside the reduced range (huge, infinite
//! or NaN arguments of `sin`/`cos`).
//!
//! - `atan`: for `2⁻⁶ ≤ |x| < 2⁶`, a table of 192 intervals (16 per octave, picked by the
//!   exponent and the top four mantissa bits): `atan(c + t) = H + (L + t P(t))` about the
//!   interval's midpoint `c` (`t = |x| − c` exact by Sterbenz's lemma), `atan(c) = H + L` as two
//!   doubles and `P` of degree 7 — no division and no branch on the interval, so that the
//!   Magic Formula's two dependent `atan`s wait only for bit operations, a load and a short
//!   polynomial. Below `2⁻⁶`, `u + u³ Q(u²)` with `Q` of degree 10 (fitted on `|u| ≤ 7/16`);
//!   above `2⁶`, `π/2 − atan(1/|x|)` on the same polynomial. `atan_ratio(y, x)` is `atan(y/x)`
//!   for `x > 0` by the reduction `atan(c) + atan((y − c x)/(x + c y))` with `c ∈ {0, ½, 1,
//!   3/2, ∞}` applied to the pair (the numerators exact), so that its one division is the only
//!   one. (The table on the rounded quotient, with the quotient's remainder as a correction,
//!   was measured twice: as accurate, and slower on the car's right-hand side both times.)
//! - `sin`/`cos`: `x = k π/2 + r` with `|r| ≤ π/4`, `r` carried as two doubles (π/2 in three
//!   parts, the first two of 42 bits so that `k·P₁` and `k·P₂` are exact for `|x| ≤ 1024`);
//!   `sin r = r + r³ S(r²)` (`S` of degree 6), `cos r = 1 − r²/2 + r⁴ C(r²)` (`C` of degree 5).
//! - `sin_c_atan(w, C) = sin(C·atan(w))`, the Magic Formula's outer part, in one step: a table
//!   per shape factor `C` on `atan`'s intervals, built at run time the first time `C` is used
//!   (see [`SinCAtanTable`] for the fit, the range and the caches). Its error is measured
//!   against `sin(p) + cos(p)·p_lo` at `p + p_lo = C·atan(w)` (musl's functions, the `libm`
//!   crate) by [`sin_c_atan_accuracy`], over 10⁸ arguments per `C` in `fmath_ulps`, in
//!   units of what rounding alone accounts for — an ulp of the result plus `atan`'s half ulp
//!   times `∂g/∂θ = C cos Cθ`, which any evaluation through `θ = atan w` carries, the
//!   reference too: at most 3 (measured: 1.47 for `C = 0.5`, 1.82 and 1.84 for the built-in
//!   cars' 1.3 and 1.56, 1.99 for 2). In ulps of the reference that is 2–4 ulp where `g` is
//!   not small beside `∂g/∂θ`, more for `C` near 2 at large `|w|` (256 ulp at `w = −135`,
//!   beyond the table, where the composition itself runs and `g` is 0.015).
//!
//! The coefficients are fitted by `tools/fmath_coeffs.py` (Chebyshev interpolation in
//! 60-digit arithmetic; it prints the fits' own errors, below 0.2 ulp; `--atan-table` writes
//! `fmath/atan_table.rs`). The functions' error
//! against the system libm is measured over 10⁸ arguments (uniform, log-uniform over 2^±60,
//! random bit patterns, and the hard cases: doubles next to multiples of π/2 and next to the
//! reduction's break points, tiny and subnormal denominators of `atan_ratio`) by `cargo run
//! --release -p skidpad-core --example fmath_ulps`: at most 1.000 ulp. It fails above 2 ulp (the
//! bound promised; `ulps` measures in the spacing above the reference, so one unit may be two
//! just below a power of two); the unit tests check 10⁶ of them and the special values.
//!
//! For a dual number `x = x₀ + d` the functions return the truncated Taylor series
//! `f(x₀) + f′(x₀) d + f″(x₀) d²/2 + f‴(x₀) d³/6` (as many terms as the type carries
//! derivatives, [`num_dual::DualNum::NDERIV`]): the derivatives are the exact derivatives of `atan`,
//! `sin`, `cos` at `x₀`, so Jacobians, Hessians and the third derivatives of the normal forms
//! are as exact as with num-dual's own functions. Types with more than three derivatives use
//! num-dual's functions.

use crate::Scalar;

/// `Q` of `atan(u) = u + u³ Q(u²)` on `|u| ≤ 7/16` (`tools/fmath_coeffs.py`).
const ATAN_Q: [f64; 11] = [
    -0.33333333333333326,
    0.1999999999998777,
    -0.1428571428314864,
    0.11111110900560475,
    -0.09090900195560148,
    0.07692087348767168,
    -0.06663239299107136,
    0.05847724720645106,
    -0.05033942776485848,
    0.03782521866106712,
    -0.017547235157290005,
];
/// `S` of `sin r = r + r³ S(r²)` on `|r| ≤ π/4`.
const SIN_S: [f64; 7] = [
    -0.16666666666666666,
    0.008333333333333331,
    -0.00019841269841265065,
    2.7557319219339167e-06,
    -2.5052106232447578e-08,
    1.6058531618986147e-10,
    -7.586697117706918e-13,
];
/// `C` of `cos r = 1 − r²/2 + r⁴ C(r²)` on `|r| ≤ π/4`.
const COS_C: [f64; 6] = [
    0.041666666666666664,
    -0.0013888888888887398,
    2.480158729876569e-05,
    -2.7557317271729793e-07,
    2.08761462684032e-09,
    -1.1382632425521717e-11,
];

/// Break points of `atan`'s reduction: `|x|` below the first needs none.
const ATAN_BREAK: [f64; 4] = [0.4375, 0.6875, 1.1875, 2.4375];
/// The centre `c` of each interval (`∞` for the last, handled as `−1/x`).
const ATAN_CENTRE: [f64; 5] = [0.0, 0.5, 1.0, 1.5, 0.0];
/// `atan(c)` rounded to a double, and the rest (60-digit values).
const ATAN_HI: [f64; 5] = [
    0.0,
    0.4636476090008061,
    std::f64::consts::FRAC_PI_4,
    0.982793723247329,
    std::f64::consts::FRAC_PI_2,
];
const ATAN_LO: [f64; 5] = [
    0.0,
    2.2698777452961687e-17,
    3.061616997868383e-17,
    1.3903311031230998e-17,
    6.123233995736766e-17,
];
/// `atan_f64`'s table spans `2⁻⁶ <= |x| < 2⁶`, 16 intervals per octave (the sign, the exponent
/// and the top four mantissa bits, `bits >> 48`, number them).
const TABLE_MIN: f64 = 0.015625;
const TABLE_MAX: f64 = 64.0;
/// The bits that pick the interval, and the bit of its midpoint below them.
const TABLE_KEY: u64 = 0xffff_0000_0000_0000;
const TABLE_HALF: u64 = 0x0000_8000_0000_0000;

mod atan_table;
use atan_table::ATAN_TABLE;
mod sin_c_atan;
pub use sin_c_atan::{
    sin_c_atan_accuracy, sin_c_atan_f64, SinCAtanTable, SinCAtanWorst, CACHE_SIZE, C_MAX,
};

/// Above this `1/x` is below half an ulp of π/2: `atan` is π/2 to rounding.
const ATAN_HUGE: f64 = 1.152921504606847e18; // 2^60

/// π/2 = P₁ + P₂ + P₃; P₁ and P₂ have 42 significant bits.
const P1: f64 = 1.570796326794607;
const P2: f64 = 2.8960739716218175e-13;
const P3: f64 = 1.6446256936324258e-26;
/// The reduction is exact up to here (`|k| < 2¹¹`); beyond it the system libm is called.
const REDUCE_MAX: f64 = 1024.0;
/// Below this `sin x = x` to rounding (`x²/6` under half an ulp; `cos x` is not 1 yet above
/// 2^−26.5).
const TINY: f64 = 1.4901161193847656e-8; // 2^-26

#[inline(always)]
fn atan_poly(u: f64) -> (f64, f64) {
    let z = u * u;
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let c = &ATAN_Q;
    let q0 = fma(fma(c[3], z, c[2]), z2, fma(c[1], z, c[0]));
    let q1 = fma(fma(c[7], z, c[6]), z2, fma(c[5], z, c[4]));
    let q2 = fma(c[10], z2, fma(c[9], z, c[8]));
    let q = fma(q2, z8, fma(q1, z4, q0));
    (u * z, q)
}

/// `a·b + c`: fused, with one rounding, where the build targets FMA (every AArch64; x86-64
/// with `-C target-feature=+fma`, which the workspace's `.cargo/config.toml` sets), else a
/// product and a sum. Never a call to the C library's `fma`, which would cost more than the
/// polynomial. The two forms differ in the last digit: results of a build with FMA differ
/// from one without by rounding (both within the accuracy measured by `fmath_ulps`).
#[inline(always)]
fn fma(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(any(target_feature = "fma", target_arch = "aarch64"))]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(any(target_feature = "fma", target_arch = "aarch64")))]
    {
        a * b + c
    }
}

/// The sign bit of an `f64`.
const SIGN_BIT: u64 = 0x8000_0000_0000_0000;

/// `x`'s bits and `mask`, `or` and `xor` below: in the floating-point registers on x86-64
/// (SSE2's `andpd`, `orpd`, `xorpd`, one cycle each), where `f64::from_bits` of an integer
/// operation makes LLVM move the value to an integer register and back (two transfers of
/// three cycles each, on the chain of a dependent `atan`).
#[inline(always)]
fn bits_and(x: f64, mask: u64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::_mm_set_sd;
        use std::arch::x86_64::{_mm_and_pd, _mm_castsi128_pd, _mm_cvtsd_f64, _mm_set1_epi64x};
        // SAFETY: SSE2 is part of every x86-64 processor; no memory is touched.
        unsafe {
            let m = _mm_castsi128_pd(_mm_set1_epi64x(mask as i64));
            _mm_cvtsd_f64(_mm_and_pd(_mm_set_sd(x), m))
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        f64::from_bits(x.to_bits() & mask)
    }
}

/// See [`bits_and`].
#[inline(always)]
fn bits_or(x: f64, mask: u64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::_mm_set_sd;
        use std::arch::x86_64::{_mm_castsi128_pd, _mm_cvtsd_f64, _mm_or_pd, _mm_set1_epi64x};
        // SAFETY: as in `bits_and`.
        unsafe {
            let m = _mm_castsi128_pd(_mm_set1_epi64x(mask as i64));
            _mm_cvtsd_f64(_mm_or_pd(_mm_set_sd(x), m))
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        f64::from_bits(x.to_bits() | mask)
    }
}

/// `x`'s bits xor `y`'s. See [`bits_and`].
#[inline(always)]
fn bits_xor(x: f64, y: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_cvtsd_f64, _mm_set_sd, _mm_xor_pd};
        // SAFETY: as in `bits_and`.
        unsafe { _mm_cvtsd_f64(_mm_xor_pd(_mm_set_sd(x), _mm_set_sd(y))) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        f64::from_bits(x.to_bits() ^ y.to_bits())
    }
}

/// `H + (L + t Q(t))` on the row of `a`'s interval, `t = a − c` about its midpoint `c` and
/// `Q` of degree 7 in Estrin's scheme (`row = [H, L, q₀ … q₇]`), with the sign bit of `x`
/// (the sum is positive: `atan_f64`'s table and `SinCAtanTable`'s). `c` shares the top bits of
/// `a` and `t` is exact (Sterbenz: `c` is within a factor 17/16 of `a`); `c` comes from `a`'s
/// bits without a trip through the integer registers (the row's index is formed there, beside
/// it).
///
/// # Safety
/// `TABLE_MIN <= a < TABLE_MAX`: then `bits >> 48` runs over the table's 192 keys from
/// `TABLE_MIN`'s. The row is loaded unchecked, so that the key's offset folds into the load's
/// address (the row's load is on the chain: its address waits for `a`'s bits).
#[inline(always)]
unsafe fn table_eval(table: &[[f64; 10]; 192], a: f64, x: f64) -> f64 {
    let c = bits_or(bits_and(a, TABLE_KEY), TABLE_HALF);
    let i = ((a.to_bits() >> 48) - (TABLE_MIN.to_bits() >> 48)) as usize;
    debug_assert!(i < table.len());
    // SAFETY: the caller's range of `a`, above.
    let row = unsafe { table.get_unchecked(i) };
    let t = a - c;
    let p = &row[2..];
    let t2 = t * t;
    let t4 = t2 * t2;
    let poly = fma(
        fma(fma(p[7], t, p[6]), t2, fma(p[5], t, p[4])),
        t4,
        fma(fma(p[3], t, p[2]), t2, fma(p[1], t, p[0])),
    );
    bits_xor(row[0] + fma(t, poly, row[1]), bits_and(x, SIGN_BIT))
}

/// `atan(x)` for `f64`, within 1 ulp of the system libm (see the module docs).
#[inline(always)]
pub fn atan_f64(x: f64) -> f64 {
    let a = x.abs();
    if a < TABLE_MIN {
        // The odd polynomial, relative to |x|.
        let (uz, q) = atan_poly(a);
        return fma(uz, q, a).copysign(x);
    }
    if a < TABLE_MAX {
        // No division and no branch on the interval: a chain of dependent `atan`s (the Magic
        // Formula's two) waits only for bit operations, the row and a polynomial of degree 7.
        // SAFETY: TABLE_MIN <= a < TABLE_MAX.
        return unsafe { table_eval(&ATAN_TABLE, a, x) };
    }
    // |x| >= 64 (and NaN, which fails both comparisons and stays NaN here):
    // atan |x| = π/2 − atan(1/|x|), 1/|x| <= 1/64 on the odd polynomial.
    let ac = if a > ATAN_HUGE { ATAN_HUGE } else { a };
    let u = -1.0 / ac;
    let (uz, q) = atan_poly(u);
    (ATAN_HI[4] + (u + fma(uz, q, ATAN_LO[4]))).copysign(x)
}

#[inline(always)]
fn sin_kernel(rh: f64, rl: f64) -> f64 {
    let z = rh * rh;
    let z2 = z * z;
    let s = &SIN_S;
    let p = fma(
        fma(s[6], z2, fma(s[5], z, s[4])),
        z2 * z2,
        fma(fma(s[3], z, s[2]), z2, fma(s[1], z, s[0])),
    );
    rh + fma(rh * z, p, rl * fma(-0.5, z, 1.0))
}

#[inline(always)]
fn cos_kernel(rh: f64, rl: f64) -> f64 {
    let z = rh * rh;
    let z2 = z * z;
    let c = &COS_C;
    let p = fma(
        fma(c[5], z, c[4]),
        z2 * z2,
        fma(fma(c[3], z, c[2]), z2, fma(c[1], z, c[0])),
    );
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    // 1 − w is exact and (1 − w) − hz is the rounding error of w, also exact.
    w + (((1.0 - w) - hz) + fma(z2, p, -(rh * rl)))
}

/// `x = k π/2 + rh + rl` for `π/4 < |x| ≤ REDUCE_MAX`.
#[inline(always)]
fn reduce(x: f64) -> (i64, f64, f64) {
    let a = x.abs();
    if a <= 3.0 * std::f64::consts::FRAC_PI_4 {
        // k = ±1: a − P₁ is exact (Sterbenz) and so is the rounding error of t − P₂.
        let t = a - P1;
        let rh = t - P2;
        let rl = ((t - rh) - P2) - P3;
        if x < 0.0 {
            (-1, -rh, -rl)
        } else {
            (1, rh, rl)
        }
    } else {
        // Round x·2/π to the nearest integer by the 1.5·2⁵² shift.
        const SHIFT: f64 = 6755399441055744.0;
        let kf = (x * std::f64::consts::FRAC_2_PI + SHIFT) - SHIFT;
        let t = x - kf * P1;
        let w = kf * P2;
        // Two-sum of t − w (either may be the larger), then the third part.
        let y = t - w;
        let bb = y - t;
        let e = (t - (y - bb)) + (-w - bb);
        let f = e - kf * P3;
        let rh = y + f;
        let rl = (y - rh) + f;
        (kf as i64, rh, rl)
    }
}

/// Flips the sign of `v` when bit 1 of `k` is set.
#[inline(always)]
fn flip(v: f64, k: i64) -> f64 {
    f64::from_bits(v.to_bits() ^ (((k as u64) & 2) << 62))
}

/// `sin(x)` for `f64`, within 1 ulp of the system libm.
#[inline(always)]
pub fn sin_f64(x: f64) -> f64 {
    let a = x.abs();
    if a <= std::f64::consts::FRAC_PI_4 {
        if a < TINY {
            return x;
        }
        return sin_kernel(x, 0.0);
    }
    if a.is_nan() || a > REDUCE_MAX {
        return x.sin();
    }
    let (k, rh, rl) = reduce(x);
    let v = if k & 1 == 0 {
        sin_kernel(rh, rl)
    } else {
        cos_kernel(rh, rl)
    };
    flip(v, k)
}

/// `cos(x)` for `f64`, within 1 ulp of the system libm.
#[inline(always)]
pub fn cos_f64(x: f64) -> f64 {
    let a = x.abs();
    if a <= std::f64::consts::FRAC_PI_4 {
        return cos_kernel(x, 0.0);
    }
    if a.is_nan() || a > REDUCE_MAX {
        return x.cos();
    }
    let (k, rh, rl) = reduce(x);
    let v = if k & 1 == 0 {
        cos_kernel(rh, rl)
    } else {
        sin_kernel(rh, rl)
    };
    flip(v, k + 1)
}

/// `(sin x, cos x)` for `f64`, each within 1 ulp of the system libm.
#[inline(always)]
pub fn sin_cos_f64(x: f64) -> (f64, f64) {
    let a = x.abs();
    if a <= std::f64::consts::FRAC_PI_4 {
        if a < TINY {
            return (x, cos_kernel(x, 0.0));
        }
        return (sin_kernel(x, 0.0), cos_kernel(x, 0.0));
    }
    if a.is_nan() || a > REDUCE_MAX {
        return x.sin_cos();
    }
    let (k, rh, rl) = reduce(x);
    let (s, c) = (sin_kernel(rh, rl), cos_kernel(rh, rl));
    let (s, c) = if k & 1 == 0 { (s, c) } else { (c, s) };
    (flip(s, k), flip(c, k + 1))
}

/// `f(x₀ + d)` as the Taylor polynomial from `derivs = [f(x₀), f′(x₀), f″(x₀), f‴(x₀)]`, the
/// derivatives computed only as far as `S` carries them.
#[inline(always)]
fn taylor<S: Scalar>(x: S, value: f64, derivs: impl FnOnce(u32) -> [f64; 3]) -> S {
    if S::NDERIV == 0 {
        return S::from(value);
    }
    let d = x - x.re();
    let [d1, d2, d3] = derivs(S::NDERIV as u32);
    let mut out = d * d1 + value;
    if S::NDERIV >= 2 {
        let d_2 = d * d;
        out += d_2 * (0.5 * d2);
        if S::NDERIV >= 3 {
            out += d_2 * d * (d3 / 6.0);
        }
    }
    out
}

/// `atan′`, `atan″`, `atan‴` at `x0` (the first only for `order` 1).
#[inline(always)]
fn atan_derivatives(x0: f64, order: u32) -> [f64; 3] {
    let w = 1.0 / (1.0 + x0 * x0);
    if order == 1 {
        return [w, 0.0, 0.0];
    }
    let w2 = w * w;
    [w, -2.0 * x0 * w2, (6.0 * x0 * x0 - 2.0) * w2 * w]
}

/// `atan(x)` for any [`Scalar`]: [`atan_f64`] with exact derivatives.
#[inline(always)]
pub fn atan<S: Scalar>(x: S) -> S {
    if S::NDERIV > 3 {
        return x.atan();
    }
    let x0 = x.re();
    taylor(x, atan_f64(x0), |order| atan_derivatives(x0, order))
}

/// `atan(y/x)` for `x > 0` (where it equals `atan2(y, x)`), for `f64`: the quotient is never
/// formed, so the reduction's one division is the only one (a slip angle's `atan(tan β + …)`
/// written as a ratio saves two divisions on its critical path). For `x ≤ 2⁻¹⁰⁰⁰` (`x ≤ 0`
/// included), non-finite or huge (≥ 2¹⁰⁰⁰) arguments, [`atan_f64`] of the quotient.
#[inline(always)]
pub fn atan_ratio_f64(y: f64, x: f64) -> f64 {
    // Beyond 2^1000 the products c·x, c·a below could overflow; below 2^−1000 they are
    // rounded (subnormal), which would break the interval choice and the exact numerators.
    const BIG: f64 = 1.0715086071862673e301;
    const SMALL: f64 = 9.332636185032189e-302;
    if !(x > SMALL && x < BIG && y.abs() < BIG) {
        return atan_f64(y / x);
    }
    let a = y.abs();
    let r = if a < ATAN_BREAK[0] * x {
        let u = a / x;
        let (uz, q) = atan_poly(u);
        fma(uz, q, u)
    } else {
        let i = 1
            + usize::from(a >= ATAN_BREAK[1] * x)
            + usize::from(a >= ATAN_BREAK[2] * x)
            + usize::from(a >= ATAN_BREAK[3] * x);
        // a − c·x is exact for c = ½ and 1 (Sterbenz: a within [c x/2, 2 c x] there); for
        // c = 3/2 the product is not a double, and the fused form rounds only once.
        let (num, den) = if i == 4 {
            (-x, a)
        } else {
            (fma(-ATAN_CENTRE[i], x, a), fma(ATAN_CENTRE[i], a, x))
        };
        let u = num / den;
        let (uz, q) = atan_poly(u);
        ATAN_HI[i] + (u + fma(uz, q, ATAN_LO[i]))
    };
    r.copysign(y)
}

/// `atan(y/x)` for `x > 0`, for any [`Scalar`]: [`atan_ratio_f64`] with the exact derivatives
/// of `atan(y/x)`.
#[inline(always)]
pub fn atan_ratio<S: Scalar>(y: S, x: S) -> S {
    if S::NDERIV == 0 {
        return S::from(atan_ratio_f64(y.re(), x.re()));
    }
    if S::NDERIV > 3 {
        return (y / x).atan();
    }
    let q = y / x;
    let q0 = q.re();
    taylor(q, atan_ratio_f64(y.re(), x.re()), |order| {
        atan_derivatives(q0, order)
    })
}

/// `sin(c·atan(w))` for any [`Scalar`] (the Magic Formula's outer part, `c` its shape
/// factor): [`sin_c_atan_f64`] with the exact derivatives of `sin(c·atan(w))`.
#[inline(always)]
pub fn sin_c_atan<S: Scalar>(w: S, c: f64) -> S {
    if S::NDERIV > 3 {
        return (w.atan() * c).sin();
    }
    let w0 = w.re();
    taylor(w, sin_c_atan_f64(w0, c), |order| {
        // θ = atan w: θ′ = q, θ″ = −2 w q², θ‴ = (6 w² − 2) q³ with q = 1/(1 + w²).
        let [d1, d2, d3] = atan_derivatives(w0, order);
        let (s, co) = sin_cos_f64(c * atan_f64(w0));
        let g1 = c * co * d1;
        if order == 1 {
            return [g1, 0.0, 0.0];
        }
        let c2 = c * c;
        [
            g1,
            c * co * d2 - c2 * s * d1 * d1,
            c * co * d3 - 3.0 * c2 * s * d1 * d2 - c2 * c * co * d1 * d1 * d1,
        ]
    })
}

/// `sin(x)` for any [`Scalar`]: [`sin_f64`] with exact derivatives.
#[inline(always)]
pub fn sin<S: Scalar>(x: S) -> S {
    if S::NDERIV > 3 {
        return x.sin();
    }
    let x0 = x.re();
    if S::NDERIV == 0 {
        return S::from(sin_f64(x0));
    }
    let (s, c) = sin_cos_f64(x0);
    taylor(x, s, |_| [c, -s, -c])
}

/// `cos(x)` for any [`Scalar`]: [`cos_f64`] with exact derivatives.
#[inline(always)]
pub fn cos<S: Scalar>(x: S) -> S {
    if S::NDERIV > 3 {
        return x.cos();
    }
    let x0 = x.re();
    if S::NDERIV == 0 {
        return S::from(cos_f64(x0));
    }
    let (s, c) = sin_cos_f64(x0);
    taylor(x, c, |_| [-s, -c, s])
}

/// `(sin x, cos x)` for any [`Scalar`]: [`sin_cos_f64`] with exact derivatives.
#[inline(always)]
pub fn sin_cos<S: Scalar>(x: S) -> (S, S) {
    if S::NDERIV > 3 {
        return x.sin_cos();
    }
    let x0 = x.re();
    let (s, c) = sin_cos_f64(x0);
    (taylor(x, s, |_| [c, -s, -c]), taylor(x, c, |_| [-s, -c, s]))
}

/// The processor's lack of an instruction this build uses: `Some(message)` when the build
/// targets FMA (x86-64 with `-C target-feature=+fma`, which in LLVM implies AVX) and the
/// processor or the operating system does not provide both, so that a program can refuse to
/// start with a message instead of dying of an illegal instruction. Read from CPUID and
/// XGETBV directly: `is_x86_feature_detected!` answers from the build's own target features,
/// so it would say yes here whatever the processor. (A processor without AVX may still fault
/// before this runs, in code of the program's start compiled with VEX encoding.)
pub fn unsupported_processor() -> Option<&'static str> {
    #[cfg(all(target_arch = "x86_64", target_feature = "fma"))]
    if !fma_and_avx_usable() {
        return Some(
            "this build uses AVX and fused multiply-add (FMA) instructions, which this processor \
             or system lacks; rebuild without `-C target-feature=+fma` (delete the lines in \
             .cargo/config.toml)",
        );
    }
    None
}

/// CPUID leaf 1: FMA (ECX bit 12), AVX (bit 28), OSXSAVE (bit 27); then XGETBV: the operating
/// system saves the SSE and AVX registers (XCR0 bits 1 and 2).
#[cfg(all(target_arch = "x86_64", target_feature = "fma"))]
fn fma_and_avx_usable() -> bool {
    let ecx = std::arch::x86_64::__cpuid(1).ecx;
    let (fma, osxsave, avx) = (
        ecx & (1 << 12) != 0,
        ecx & (1 << 27) != 0,
        ecx & (1 << 28) != 0,
    );
    if !(fma && osxsave && avx) {
        return false;
    }
    let (lo, _hi): (u32, u32);
    // SAFETY: XGETBV with ECX = 0 is defined when OSXSAVE is set, checked above.
    unsafe {
        std::arch::asm!("xgetbv", in("ecx") 0u32, out("eax") lo, out("edx") _hi,
            options(nomem, nostack, preserves_flags));
    }
    lo & 0b110 == 0b110
}

/// Distance of `a` from `reference` in units of the last place of `reference` (the spacing of
/// doubles at `|reference|`); 0 when both are equal or both NaN, infinite when only one is NaN.
pub fn ulps(a: f64, reference: f64) -> f64 {
    if a == reference || (a.is_nan() && reference.is_nan()) {
        return 0.0;
    }
    if a.is_nan() || reference.is_nan() || reference.is_infinite() || a.is_infinite() {
        return f64::INFINITY;
    }
    let r = reference.abs();
    let ulp = f64::from_bits(r.to_bits() + 1) - r;
    (a - reference).abs() / ulp
}

/// The largest error of one function found by [`accuracy`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorstCase {
    /// Its name (`atan`, `sin`, `cos`, `sin_cos`, `atan_ratio`).
    pub function: &'static str,
    /// The largest distance from the system libm, in ulps of libm's value.
    pub max_ulps: f64,
    /// Where it occurred.
    pub at: f64,
}

/// The next draw of xorshift64* (cheap and full-period; the accuracy checks' arguments need
/// spread, not cryptography): its 64 bits and a uniform number in `[0, 1)` from the top 53.
fn next_random(state: &mut u64) -> (u64, f64) {
    *state ^= *state >> 12;
    *state ^= *state << 25;
    *state ^= *state >> 27;
    let r = state.wrapping_mul(0x2545_f491_4f6c_dd1d);
    (r, (r >> 11) as f64 / (1u64 << 53) as f64)
}

/// How far these functions are from the system libm: the largest distance in ulps
/// ([`ulps`]) of `atan`, `sin`, `cos`, both halves of `sin_cos` and `atan_ratio` (against
/// `atan2`, with a denominator log-uniform over `2^−32 … 2^32`, 1 in the hard cases), over `n`
/// arguments drawn
/// from `seed` (a third uniform on `[−8, 8]`, a third log-uniform in magnitude over
/// `2^−60 … 2^60`, a third random bit patterns: subnormals, NaNs, huge values — infinities only
/// by chance, the unit tests check them), then
/// the hard cases: the doubles next to `k π/2` for `|k| ≤ 651` (the reduction's cancellation)
/// and next to every break point (`7/16, 11/16, 19/16, 39/16, π/4, 3π/4, 1024`), each with
/// 64 neighbours on either side, and `atan_ratio` with tiny and subnormal denominators.
pub fn accuracy(n: u64, seed: u64) -> [WorstCase; 5] {
    let mut worst = [
        ("atan", 0.0, 0.0),
        ("sin", 0.0, 0.0),
        ("cos", 0.0, 0.0),
        ("sin_cos", 0.0, 0.0),
        ("atan_ratio", 0.0, 0.0),
    ];
    // `w > 0` is the denominator of `atan_ratio(x, w)`, checked against libm's `atan2`.
    let mut check = |x: f64, w: f64| {
        let (s, c) = sin_cos_f64(x);
        let errs = [
            ulps(atan_f64(x), x.atan()),
            ulps(sin_f64(x), x.sin()),
            ulps(cos_f64(x), x.cos()),
            ulps(s, x.sin()).max(ulps(c, x.cos())),
            ulps(atan_ratio_f64(x, w), x.atan2(w)),
        ];
        for (w, e) in worst.iter_mut().zip(errs) {
            // A NaN distance is recorded too (`ulps` never returns one).
            if e.is_nan() || e > w.1 {
                *w = (w.0, e, x);
            }
        }
    };
    let mut state = seed | 1;
    for j in 0..n {
        let (r, unit) = next_random(&mut state);
        let x = match j % 3 {
            0 => (unit - 0.5) * 16.0,
            1 => {
                let e = (r & 0x7ff) as f64 / 2047.0 * 120.0 - 60.0;
                let sign = if r & 0x800 == 0 { 1.0 } else { -1.0 };
                sign * (1.0 + unit) * e.exp2()
            }
            _ => f64::from_bits(r),
        };
        // The denominator: log-uniform over 2^−32 … 2^32 from the other bits.
        let r2 = r.rotate_left(29);
        let w =
            (1.0 + (r2 >> 12) as f64 / (1u64 << 52) as f64) * ((r2 & 0x3f) as f64 - 32.0).exp2();
        check(x, w);
    }
    let mut around = |centre: f64| {
        let mut up = centre;
        let mut down = centre;
        for _ in 0..64 {
            check(up, 1.0);
            check(-up, 1.0);
            check(down, 1.0);
            check(-down, 1.0);
            up = f64::from_bits(up.to_bits() + 1);
            down = f64::from_bits(down.to_bits() - 1);
        }
    };
    for k in 1..=651 {
        around(k as f64 * std::f64::consts::FRAC_PI_2);
    }
    for b in ATAN_BREAK {
        around(b);
    }
    // The edges of `atan_f64`'s table intervals and where the table begins and ends.
    for k in 0..=ATAN_TABLE.len() {
        around(TABLE_MIN * (1.0 + (k % 16) as f64 / 16.0) * ((k / 16) as f64).exp2());
    }
    around(std::f64::consts::FRAC_PI_4);
    around(3.0 * std::f64::consts::FRAC_PI_4);
    around(REDUCE_MAX);
    around(ATAN_HUGE);
    around(TINY);
    for w in [
        5e-324,
        1.5e-323,
        1e-310,
        2.3176402507502367e-308,
        9.5e-302,
        1e-300,
        3e-200,
    ] {
        for m in [0.0, 0.3, 0.5, 0.7, 1.0, 1.3, 1.6, 2.0, 3.0, 100.0, 1e10] {
            check(m * w, w);
            check(-m * w, w);
        }
    }
    worst.map(|(function, max_ulps, at)| WorstCase {
        function,
        max_ulps,
        at,
    })
}

#[cfg(test)]
mod tests;
