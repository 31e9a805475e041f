#!/usr/bin/env python3
"""Coefficients of skidpad-core's elementary-function kernels (`crates/core/src/fmath.rs`).

Each kernel is a polynomial in z = u^2 on the reduced interval, fitted by interpolation at the
Chebyshev nodes of that interval in 60-digit arithmetic (mpmath), then rounded to f64. The
script prints the coefficients and the fit's largest relative error of the whole kernel
(u + u^3 Q(u^2), etc.) on a dense grid, before rounding to f64 and before the kernel's own
rounding in f64 arithmetic; the f64 function's error is measured against libm by
`cargo run --release -p skidpad-core --example fmath_ulps`.

    python3 tools/fmath_coeffs.py
"""
import mpmath as mp

mp.mp.dps = 60


def cheb_fit(g, a, b, deg):
    """Coefficients c0..cdeg (increasing powers) of the interpolant of g at Chebyshev nodes."""
    n = deg + 1
    nodes = [(a + b) / 2 + (b - a) / 2 * mp.cos(mp.pi * (2 * k + 1) / (2 * n)) for k in range(n)]
    mat = mp.matrix([[x ** j for j in range(n)] for x in nodes])
    rhs = mp.matrix([g(x) for x in nodes])
    return list(mp.lu_solve(mat, rhs))


def q_atan(z):
    if z == 0:
        return mp.mpf(-1) / 3
    s = mp.sqrt(z)
    return (mp.atan(s) - s) / (z * s)


def s_sin(z):
    if z == 0:
        return mp.mpf(-1) / 6
    s = mp.sqrt(z)
    return (mp.sin(s) - s) / (z * s)


def c_cos(z):
    if z == 0:
        return mp.mpf(1) / 24
    return (mp.cos(mp.sqrt(z)) - 1 + z / 2) / (z * z)


def poly(c, z):
    return sum(ci * z ** i for i, ci in enumerate(c))


def report(name, g, umax, deg, whole):
    zmax = mp.mpf(umax) ** 2
    c = cheb_fit(g, mp.mpf(0), zmax, deg)
    c64 = [float(ci) for ci in c]
    worst = 0
    for k in range(1, 2001):
        u = mp.mpf(umax) * k / 2000
        exact, approx = whole(u, c64)
        worst = max(worst, abs(approx / exact - 1))
    print(f"{name}: degree {deg} in z on |u| <= {float(umax)!r}, "
          f"relative error of the f64 coefficients {float(worst):.3e} "
          f"({float(worst / mp.mpf(2) ** -53):.4f} ulp)")
    for ci in c64:
        print(f"    {ci!r},")


def atan_whole(u, c):
    return mp.atan(u), u + u ** 3 * poly([mp.mpf(x) for x in c], u * u)


def sin_whole(u, c):
    return mp.sin(u), u + u ** 3 * poly([mp.mpf(x) for x in c], u * u)


def cos_whole(u, c):
    return mp.cos(u), 1 - u * u / 2 + u ** 4 * poly([mp.mpf(x) for x in c], u * u)


if __name__ == "__main__":
    import sys
    degs = [int(a) for a in sys.argv[1:4]] if len(sys.argv) > 3 else [10, 6, 5]
    report("atan", q_atan, mp.mpf(7) / 16, degs[0], atan_whole)
    report("sin", s_sin, mp.pi / 4, degs[1], sin_whole)
    report("cos", c_cos, mp.pi / 4, degs[2], cos_whole)
