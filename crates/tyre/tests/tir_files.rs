//! The public `.tir` files of ../shared/data/tir: they load, and the MF 6.2 file's pure lateral
//! force matches MFeval's (reference_TNO_car205_60R15.json) to 1e-6 relative.

use skidpad_tyre::{AlphaStar, MfLateral, MfVersion};
use std::path::PathBuf;

fn shared(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/tir")
        .join(name)
}

fn load(name: &str) -> MfLateral {
    let text = std::fs::read_to_string(shared(name)).unwrap();
    MfLateral::from_tir_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn tno_mf62_matches_mfeval() {
    let text = std::fs::read_to_string(shared("reference_TNO_car205_60R15.json")).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let r = &doc["TNO_car205_60R15.tir"];
    let tyre = load("TNO_car205_60R15.tir");
    assert_eq!(tyre.version, MfVersion::Mf62);
    assert!(tyre.iso_w());
    let tan = tyre.with_alpha_star(AlphaStar::Tan);
    let mut worst: f64 = 0.0;
    let pts = r["points"].as_array().unwrap();
    assert!(pts.len() >= 30);
    for p in pts {
        let fz = p["Fz"].as_f64().unwrap();
        let a = p["alpha_deg"].as_f64().unwrap().to_radians();
        for (model, key) in [(&tyre, "Fy"), (&tan, "Fy_tan")] {
            let want = p[key].as_f64().unwrap();
            let got = model.force(a, fz, 1.0);
            let rel = (got - want).abs() / want.abs().max(1.0);
            worst = worst.max(rel);
            assert!(
                rel <= 1e-6,
                "{key} at Fz {fz}, α {a}: {got} vs {want} ({rel:e})"
            );
        }
    }
    eprintln!("worst relative difference from MFeval: {worst:e}");
}

/// The closed-form properties of the formula, checked on every file at three loads: `Fy = SVy`
/// at `αy = 0` (`α = −SHy`); the slope there is `Kyα` (central difference, h = 1e-6); the
/// largest `|Fy − SVy|` over α is `Dy = μy Fz` (Cy > 1: the sine reaches 1), with `μy` from the
/// file's coefficients read here.
#[test]
fn every_file_has_the_formulas_fixed_points() {
    use skidpad_tyre::TirFile;
    for (name, version) in [
        ("TNO_car205_60R15.tir", MfVersion::Mf62),
        ("MagicFormula61_Parameters.tir", MfVersion::Mf61),
        ("Sedan_Pac02Tire.tir", MfVersion::Mf52),
    ] {
        let text = std::fs::read_to_string(shared(name)).unwrap();
        let f = TirFile::parse(&text).unwrap();
        let tyre = MfLateral::from_tir(&f).unwrap();
        assert_eq!(tyre.version, version, "{name}");
        let g = |s: &str, k: &str, d: f64| f.num(s, k).unwrap().unwrap_or(d);
        let lat = "LATERAL_COEFFICIENTS";
        let fz0 = g("VERTICAL", "FNOMIN", f64::NAN) * g("SCALING_COEFFICIENTS", "LFZO", 1.0);
        let nom = g("OPERATING_CONDITIONS", "NOMPRES", 0.0);
        let dpi = if version == MfVersion::Mf52 || nom == 0.0 {
            0.0
        } else {
            (g("OPERATING_CONDITIONS", "INFLPRES", nom) - nom) / nom
        };
        for fz in [0.5 * fz0, fz0, 1.5 * fz0] {
            let dfz = (fz - fz0) / fz0;
            let shy = (g(lat, "PHY1", 0.0) + g(lat, "PHY2", 0.0) * dfz)
                * g("SCALING_COEFFICIENTS", "LHY", 1.0);
            let svy_raw = fz * (g(lat, "PVY1", 0.0) + g(lat, "PVY2", 0.0) * dfz);
            let a0 = -shy;
            let at0 = tyre.force(a0, fz, 1.0);
            assert!(
                (at0 - svy_raw).abs() <= 1e-9 * fz,
                "{name} Fz {fz}: Fy(-SHy) {at0} vs SVy {svy_raw}"
            );
            let h = 1e-6;
            let slope = (tyre.force(a0 + h, fz, 1.0) - tyre.force(a0 - h, fz, 1.0)) / (2.0 * h);
            let kya = tyre.kya(fz);
            assert!(
                (slope - kya).abs() <= 1e-5 * kya.abs(),
                "{name} Fz {fz}: slope {slope} vs Kya {kya}"
            );
            let pp = |k: &str| {
                if version == MfVersion::Mf52 {
                    0.0
                } else {
                    g(lat, k, 0.0)
                }
            };
            let muy = (g(lat, "PDY1", f64::NAN) + g(lat, "PDY2", 0.0) * dfz)
                * (1.0 + pp("PPY3") * dpi + pp("PPY4") * dpi * dpi)
                * g("SCALING_COEFFICIENTS", "LMUY", 1.0);
            let dy = muy * fz;
            let peak = (0..=40_000)
                .map(|k| -1.2 + 2.4 * k as f64 / 40_000.0)
                .map(|a| (tyre.force(a, fz, 1.0) - svy_raw).abs())
                .fold(0.0, f64::max);
            assert!(
                (peak - dy.abs()).abs() <= 1e-4 * dy.abs(),
                "{name} Fz {fz}: peak {peak} vs Dy {dy}"
            );
        }
    }
}

#[test]
fn symmetrised_tyres_are_odd_and_bad_files_say_where() {
    let tyre = load("TNO_car205_60R15.tir").symmetrised();
    for a in [0.01_f64, 0.05, 0.2] {
        let (p, m) = (tyre.force(a, 4000.0, 1.0), tyre.force(-a, 4000.0, 1.0));
        assert!((p + m).abs() <= 1e-9 * p.abs(), "{p} {m}");
    }
    // The real tyre is not: Fy(0) ≠ 0 from the offsets.
    assert!(
        load("TNO_car205_60R15.tir")
            .force(0.0_f64, 4000.0, 1.0)
            .abs()
            > 10.0
    );
    let e =
        MfLateral::from_tir_str("[MODEL]\nFITTYP = 62\n[VERTICAL]\nFNOMIN = 4000\n").unwrap_err();
    assert!(e.to_string().contains("PCY1"), "{e}");
    let e = MfLateral::from_tir_str("[UNITS]\nANGLE = 'deg'\n[MODEL]\nFITTYP = 62\n").unwrap_err();
    assert!(
        e.to_string().contains("line 2") && e.to_string().contains("ANGLE"),
        "{e}"
    );
    let e = MfLateral::from_tir_str("[MODEL]\nFITTYP = 44\n").unwrap_err();
    assert!(e.to_string().contains("FITTYP"), "{e}");
    let e = MfLateral::from_tir_str("[MODEL]\nUSE_MODE = 4\n").unwrap_err();
    assert!(e.to_string().contains("version"), "{e}");
}
