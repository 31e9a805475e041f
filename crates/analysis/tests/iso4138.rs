//! ISO 4138 from the branch: the understeer gradient at a_y → 0 against the linear single-track
//! formula, written out here from the Magic Formula's slope B·C·D; the steer gradient at a fold.

use skidpad_analysis::{iso4138, steer_gradient_at_folds, Iso4138};
use skidpad_vehicle::{Car, ModelKind, Road};

#[test]
fn understeer_gradient_of_the_paper_cars_is_the_linear_formula() {
    for road in [Road::Low, Road::High] {
        let car = Car::paper(road);
        let r = iso4138(&car, ModelKind::Full, (-0.5, 0.5)).unwrap();
        let [f, rr] = road.formulas();
        let (cf, cr) = (f.b * f.c * f.d, rr.b * rr.c * rr.d);
        let v = &car.vehicle;
        let l = v.a_f + v.a_r;
        let k = v.mass / l * (v.a_r / cf - v.a_f / cr);
        assert!(
            (r.k0 - k).abs() <= 1e-6 * k.abs(),
            "{road:?}: {} vs {k}",
            r.k0
        );
        assert!((r.k0_linear - k).abs() <= 1e-12 * k.abs());
        // The first steady turn's K (a_y = 0 exactly, δ = 0) is K₀ too.
        assert!((r.turns[0].understeer - k).abs() <= 1e-6 * k.abs());
        // K > 0 here: understeer, with the characteristic speed √(l/K).
        let vch = r.characteristic_speed.unwrap();
        assert!((vch - (l / k).sqrt()).abs() <= 1e-6 * vch, "{road:?}");
        eprintln!(
            "{road:?}: K = {:.9e} rad/(m/s²) = {:.6} deg/g, V_ch = {vch:.6} m/s, max a_y = {:.4} m/s²",
            r.k0,
            Iso4138::deg_per_g(r.k0),
            r.max_a_y
        );
        // The stable turns end at the fold, where the steering-angle gradient vanishes.
        let g = steer_gradient_at_folds(&r.branch);
        assert_eq!(g.len(), 2);
        let scale = l / (v.speed * v.speed);
        for x in g {
            assert!(
                x.abs() <= 1e-9 * scale,
                "{road:?}: dδ/da_y at the fold = {x:e}"
            );
        }
        let last = r.turns.last().unwrap();
        assert!(
            last.steer_gradient.abs() <= 1e-6 * scale,
            "{road:?}: {last:?}"
        );
        // a_y rises monotonically up to the fold.
        assert!(r.turns.windows(2).all(|w| w[1].a_y > w[0].a_y));
    }
}
