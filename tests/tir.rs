//! Real tyres end to end: `skidpad tire --tir` against MFeval's values, a car with `.tir`
//! tyres through continue, map and simulate, and bad tyre files as errors naming the field.

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn skidpad(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skidpad"))
        .args(args)
        .output()
        .expect("run skidpad")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The public tyre files: `shared/data/tir` beside the project (the folder next to the clone),
/// found by walking up from the crate; `SKIDPAD_SHARED_TIR` overrides.
fn tir_dir() -> PathBuf {
    if let Ok(d) = std::env::var("SKIDPAD_SHARED_TIR") {
        return PathBuf::from(d);
    }
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors()
        .map(|a| a.join("shared/data/tir"))
        .find(|d| d.join("TNO_car205_60R15.tir").is_file())
        .unwrap_or_else(|| {
            panic!(
                "the public .tir files are not found in shared/data/tir beside {} (or set SKIDPAD_SHARED_TIR)",
                here.display()
            )
        })
}

fn shared(name: &str) -> String {
    tir_dir().join(name).display().to_string()
}

fn ok_json(args: &[&str]) -> Value {
    let out = skidpad(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON document")
}

/// The δ of the LPs of `continue --vehicle car` over ±0.2 rad.
fn folds(car: &str) -> Vec<f64> {
    let b = ok_json(&[
        "continue",
        "--vehicle",
        car,
        "--min",
        "-0.2",
        "--max",
        "0.2",
        "--json",
    ]);
    b["special_points"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["label"] == "LP")
        .map(|s| s["param"].as_f64().unwrap())
        .collect()
}

#[test]
fn tire_json_matches_mfeval_on_the_tno_file() {
    let text = std::fs::read_to_string(shared("reference_TNO_car205_60R15.json")).unwrap();
    let r: Value = serde_json::from_str(&text).unwrap();
    let pts = r["TNO_car205_60R15.tir"]["points"].as_array().unwrap();
    let alphas: Vec<String> = pts
        .iter()
        .map(|p| format!("{}deg", p["alpha_deg"]))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let doc = ok_json(&[
        "tire",
        "--tir",
        &shared("TNO_car205_60R15.tir"),
        "--fz",
        "2000,4000,6000",
        "--alpha",
        &alphas.join(","),
        "--json",
    ]);
    let got = doc["points"].as_array().unwrap();
    let mut matched = 0;
    for p in pts {
        let (fz, a) = (
            p["Fz"].as_f64().unwrap(),
            p["alpha_deg"].as_f64().unwrap().to_radians(),
        );
        let want = p["Fy"].as_f64().unwrap();
        let g = got
            .iter()
            .find(|q| {
                q["fz"].as_f64() == Some(fz) && (q["alpha"].as_f64().unwrap() - a).abs() < 1e-15
            })
            .expect("the point is printed");
        let fy = g["fy"].as_f64().unwrap();
        assert!(
            (fy - want).abs() <= 1e-6 * want.abs().max(1.0),
            "Fz {fz} α {a}: {fy} vs {want}"
        );
        matched += 1;
    }
    assert_eq!(matched, pts.len());
    assert_eq!(doc["version"], "MF 6.2");
}

#[test]
fn a_car_on_tir_tyres_runs_through_continue_map_and_simulate() {
    let car = root()
        .join("examples/vehicles/coupe-tir.toml")
        .display()
        .to_string();
    let lp = folds(&car);
    assert_eq!(lp.len(), 2, "{lp:?}");
    // The tyre's offsets make the folds asymmetric: located separately, no symmetry assumed.
    assert!((lp[0] + lp[1]).abs() > 1e-4, "{lp:?}");
    let m = ok_json(&["map", "--vehicle", &car, "--grid", "5", "--json"]);
    assert_eq!(m["region"]["bounded_by"][0], "LP");
    assert!(!m["curves"].as_array().unwrap().is_empty());
    let s = ok_json(&[
        "simulate",
        "--vehicle",
        &car,
        "--steer",
        "step:0.01",
        "--t-end",
        "3",
        "--json",
    ]);
    assert_eq!(s["status"], "completed");
}

#[test]
fn symmetrise_makes_the_folds_mirror_images() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("skidpad-tir");
    std::fs::create_dir_all(&dir).unwrap();
    let tyre = root()
        .join("examples/tyres/generic-205-55R16.tir")
        .display()
        .to_string();
    let text = std::fs::read_to_string(root().join("examples/vehicles/coupe-tir.toml"))
        .unwrap()
        .replace("../tyres/generic-205-55R16.tir", &tyre)
        .replace(
            "mu_scaling = \"peak\"",
            "mu_scaling = \"peak\"\nsymmetrise = true",
        );
    let car = dir.join("sym.toml");
    std::fs::write(&car, text).unwrap();
    let lp = folds(car.to_str().unwrap());
    assert_eq!(lp.len(), 2);
    assert!((lp[0] + lp[1]).abs() < 1e-12, "{lp:?}");
}

#[test]
fn bad_tyre_files_are_errors_naming_the_field() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("skidpad-tirbad");
    std::fs::create_dir_all(&dir).unwrap();
    let car = |front: &str| {
        let p = dir.join("car.toml");
        std::fs::write(
            &p,
            format!("[vehicle]\nmass = 1400.0\nyaw_inertia = 2200.0\na_f = 1.5\na_r = 1.1\nspeed = 25.0\n[tyres]\n[tyres.front]\n{front}\n[tyres.rear]\nB = 10.0\nC = 1.3\nD = 5000.0\nE = -0.5\n"),
        )
        .unwrap();
        p.display().to_string()
    };
    std::fs::write(
        dir.join("broken.tir"),
        "[MODEL]\nFITTYP = 62\n[LATERAL_COEFFICIENTS]\nPCY1 = abc\n",
    )
    .unwrap();
    for (front, want) in [
        ("file = \"missing.tir\"", "tyres.front.file"),
        ("file = \"broken.tir\"", "line 4: `PCY1`"),
        ("file = \"broken.tir\"\nB = 1.0", "either `file"),
        ("B = 1.0", "either `file"),
    ] {
        let out = skidpad(&["continue", "--vehicle", &car(front)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{front}: {err}");
        assert!(err.contains(want), "{front}: {err}");
    }
    let out = skidpad(&["tire", "--tir", "/nonexistent.tir"]);
    assert_eq!(out.status.code(), Some(2));
    let out = skidpad(&[
        "tire",
        "--tir",
        &shared("TNO_car205_60R15.tir"),
        "--alpha",
        "5dg",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--alpha"));
}
