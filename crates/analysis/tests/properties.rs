//! Property tests of the vehicle models and of the continuation on them.

use proptest::prelude::*;
use skidpad_cont::{continuation, solve_equilibrium, ContinuationPar, Label, Problem, System};
use skidpad_vehicle::{Car, ModelKind, Road, VehicleModel};
const DELTA: usize = skidpad_vehicle::Param::Delta.index();

fn kind(i: usize) -> ModelKind {
    ModelKind::ALL[i % 4]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// (δ, β, r) → (−δ, −β, −r) maps the vector field onto its negative, for every model.
    #[test]
    fn mirror_symmetry_of_the_field(k in 0usize..4, hfr in any::<bool>(), x0 in -0.5f64..0.5, x1 in -1.0f64..1.0, d in -0.1f64..0.1) {
        let road = if hfr { Road::High } else { Road::Low };
        let m = VehicleModel::new(Car::paper(road), kind(k));
        let (mut f, mut g) = ([0.0; 2], [0.0; 2]);
        m.rhs(&[x0, x1], &[d, 20.0, 1.0], &mut f);
        m.rhs(&[-x0, -x1], &[-d, 20.0, 1.0], &mut g);
        prop_assert!((f[0] + g[0]).abs() <= 1e-12 * (1.0 + f[0].abs()));
        prop_assert!((f[1] + g[1]).abs() <= 1e-12 * (1.0 + f[1].abs()));
    }

    /// Equilibria are mirror-symmetric: Newton from the mirrored point converges to it.
    #[test]
    fn mirror_symmetry_of_equilibria(k in 0usize..4, d in -0.012f64..0.012) {
        let m = VehicleModel::new(Car::paper(Road::Low), kind(k));
        let (x, _) = solve_equilibrium(&m, &[d, 20.0, 1.0], &[0.0, 0.0], 1e-13, 50).unwrap();
        let (y, _) = solve_equilibrium(&m, &[-d, 20.0, 1.0], &[0.0, 0.0], 1e-13, 50).unwrap();
        prop_assert!((x[0] + y[0]).abs() < 1e-12 && (x[1] + y[1]).abs() < 1e-12);
    }

    /// The located folds do not depend on the initial step size.
    #[test]
    fn folds_independent_of_initial_step(ds in 1e-5f64..0.04, hfr in any::<bool>()) {
        let road = if hfr { Road::High } else { Road::Low };
        let m = VehicleModel::new(Car::paper(road), ModelKind::Full);
        let prob = Problem::new(m, m.default_params(0.0), DELTA);
        let base = ContinuationPar { p_min: -0.1, p_max: 0.1, ..Default::default() };
        let a = continuation(&prob, &[0.0, 0.0], &base).unwrap();
        let b = continuation(&prob, &[0.0, 0.0], &ContinuationPar { ds, ..base }).unwrap();
        let la: Vec<f64> = a.special(Label::Lp).map(|s| s.param).collect();
        let lb: Vec<f64> = b.special(Label::Lp).map(|s| s.param).collect();
        prop_assert_eq!(la.len(), lb.len());
        for (p, q) in la.iter().zip(&lb) {
            prop_assert!((p - q).abs() <= 1e-12, "{} vs {}", p, q);
        }
    }

    /// The TOML loader never panics on arbitrary text.
    #[test]
    fn toml_loader_never_panics(chars in proptest::collection::vec(any::<char>(), 0..200)) {
        let s: String = chars.into_iter().collect();
        let _ = Car::from_toml_str(&s, "fuzz.toml");
    }

    /// A valid file with one number made invalid (zero, negative, not finite): the error names
    /// that field and its line; made another valid value: the car holds exactly that value.
    #[test]
    fn toml_errors_name_the_field_and_line(field in 0usize..100, kind in 0usize..5, scale in 0.1f64..10.0) {
        let text = Car::paper(Road::Low).to_toml_string("x").unwrap();
        let lines: Vec<&str> = text.lines().collect();
        // (line index, dotted field name) of every number that must be positive.
        let mut table = String::new();
        let mut fields = Vec::new();
        for (i, l) in lines.iter().enumerate() {
            let t = l.trim();
            if let Some(rest) = t.strip_prefix('[') {
                table = rest.split(']').next().unwrap().to_string();
            } else if let Some((k, v)) = t.split_once('=') {
                let (k, v) = (k.trim(), v.split('#').next().unwrap().trim());
                // E may be negative; the name and the actuator model are not numbers.
                if k != "E" && v.parse::<f64>().is_ok() {
                    fields.push((i, format!("{table}.{k}")));
                }
            }
        }
        prop_assert!(fields.len() >= 14);
        let (i, name) = &fields[field % fields.len()];
        let key = name.rsplit('.').next().unwrap();
        let set = |v: &str| {
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            out[*i] = format!("{key} = {v}");
            out.join("\n")
        };
        let bad = ["0.0", "-1.5", "nan", "inf", "-0.0"][kind];
        let e = Car::from_toml_str(&set(bad), "x.toml").unwrap_err().to_string();
        prop_assert!(e.contains(&format!("`{name}`")), "{}: {}", name, e);
        prop_assert!(e.starts_with(&format!("x.toml:{}:", i + 1)), "{}: {}", name, e);
        // A valid value is taken as given.
        let good = Car::from_toml_str(&set(&format!("{scale:?}")), "x.toml").unwrap();
        let back = good.to_toml_string("x").unwrap();
        let line = back.lines().nth(*i).unwrap();
        let value: f64 = line.split('=').nth(1).unwrap().split('#').next().unwrap().trim().parse().unwrap();
        prop_assert_eq!(value, scale);
    }
}
