//! The Magic Formula against values computed outside skidpad: the standard form
//! `F = D sin(C atan(Bα − E(Bα − atan Bα)))` evaluated in Python's double precision, and the
//! peak slip from its closed-form condition `B(1−E)α + E atan(Bα) = tan(π/(2C))` solved by
//! bisection (reference command in `docs/verification.md`). A formula ignoring `E`, or with
//! `B` and `C` swapped, fails here, where oddness and `|F| ≤ D` cannot tell.

use skidpad_tyre::Road;

/// (road, axle, F(0.05), F(0.2), α at the peak) — axle 0 front, 1 rear.
const REFERENCE: [(Road, usize, f64, f64, f64); 4] = [
    (
        Road::Low,
        0,
        2040.5577422924293,
        2214.4809593749114,
        0.0953300225705523,
    ),
    (
        Road::Low,
        1,
        1724.809373920474,
        1352.8085184360223,
        0.05912797958187531,
    ),
    (
        Road::High,
        0,
        2811.308794964967,
        6413.226967483784,
        0.22807396029164156,
    ),
    (
        Road::High,
        1,
        3073.373797570692,
        5417.399048454706,
        0.1769069973012838,
    ),
];

#[test]
fn table_2_tyres_give_the_hand_computed_forces_and_peaks() {
    for (road, axle, f05, f20, peak) in REFERENCE {
        let mf = road.formulas()[axle];
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        assert!(rel(mf.force(0.05, 1.0), f05) < 1e-12, "{road:?} {axle}");
        assert!(rel(mf.force(0.2, 1.0), f20) < 1e-12, "{road:?} {axle}");
        // The peak: F = D there, and F falls on both sides.
        let fp = mf.force(peak, 1.0);
        assert!(rel(fp, mf.d) < 1e-12, "{road:?} {axle}: {fp}");
        assert!(mf.force(peak * 0.99, 1.0) < fp && mf.force(peak * 1.01, 1.0) < fp);
        // The friction scale multiplies D.
        assert!(rel(mf.force(0.05, 0.5), 0.5 * f05) < 1e-12);
    }
}
