//! `skidpad cycles` end to end: the document, the files, and bad input.

use serde_json::Value;
use std::process::{Command, Output};

fn skidpad(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skidpad"))
        .args(args)
        .output()
        .expect("run skidpad")
}

#[test]
fn cycles_json_holds_the_hopf_point_and_its_cycle_branch() {
    let out = skidpad(&[
        "cycles",
        "--road",
        "hfr",
        "--max",
        "40",
        "--max-points",
        "40",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let sps = v["equilibria"]["special_points"].as_array().unwrap();
    let hopf: Vec<&Value> = sps.iter().filter(|s| s["label"] == "H").collect();
    assert_eq!(hopf.len(), 1);
    let vh = hopf[0]["param"].as_f64().unwrap();
    let cycles = v["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 1);
    let c = &cycles[0];
    assert_eq!(c["hopf"]["param"].as_f64().unwrap(), vh);
    assert!(c["hopf"]["l1"].as_f64().unwrap() > 0.0);
    let pts = c["points"].as_array().unwrap();
    assert_eq!(pts.len(), 40);
    for p in pts {
        assert!(p["period"].as_f64().unwrap() > 0.0);
        assert!(p["max"]["beta"].as_f64().unwrap() >= 0.0);
        assert_eq!(p["stable"], false);
        assert_eq!(p["multipliers"].as_array().unwrap().len(), 7);
    }
    assert!(c["stop_reason"].as_str().unwrap().contains("point budget"));
    assert_eq!(v["driver"]["pade_order"], 2);
    assert_eq!(v["params"]["preview"], 20.0);
}

#[test]
fn cycles_writes_tables_and_figures() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("skidpad-cycles");
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let out = skidpad(&[
        "cycles",
        "--road",
        "lfr",
        "--param",
        "gain",
        "--max",
        "0.1",
        "--max-points",
        "30",
        "--map",
        "delay",
        "--map-min",
        "0.1",
        "--map-max",
        "0.4",
        "--out",
        d,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Cycles 1 from H at gain"), "{text}");
    for f in [
        "cycles_lfr_gain.png",
        "cycles_lfr_gain.svg",
        "cycles_lfr_gain_cycles.csv",
        "cycles_lfr_gain_equilibria.csv",
        "cycles_lfr_gain_orbits.csv",
        "cycles_lfr_gain_hopf_curves.csv",
        "cycles_lfr_gain_hopf_map.png",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("cycles_lfr_gain_cycles.csv")).unwrap();
    assert!(csv.starts_with("branch,gain,period,l2_norm,beta_min,beta_max,"));
    assert_eq!(csv.lines().count(), 31);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_circle_tighter_than_the_car_can_hold_is_refused_with_its_limit() {
    let out = skidpad(&["cycles", "--road", "hfr", "--radius", "50"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("reaches its limit") && err.contains("53.2"),
        "{err}"
    );
    let out = skidpad(&[
        "cycles",
        "--road",
        "hfr",
        "--radius",
        "100",
        "--max-points",
        "20",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    // the steady turn: yaw rate V/R at 20 m/s on 100 m
    let p0 = v["equilibria"]["points"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["param"] == 20.0)
        .expect("the start point");
    assert!(
        (p0["state"]["r"].as_f64().unwrap() - 0.2).abs() < 0.01,
        "{p0}"
    );
}

#[test]
fn a_branch_between_two_hopf_points_is_followed_once() {
    let out = skidpad(&["cycles", "--param", "preview", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let hopf = v["equilibria"]["special_points"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["label"] == "H")
        .count();
    assert_eq!(hopf, 2);
    let cycles = v["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 1);
    assert_eq!(cycles[0]["stop"]["kind"], "collapsed");
    assert!(cycles[0]["special_points"].as_array().unwrap().is_empty());
}

#[test]
fn bad_cycles_input_is_a_usage_error_naming_the_flag() {
    for (args, needle) in [
        (
            vec!["--param", "speed", "--speed", "20", "--min", "25"],
            "outside the window",
        ),
        (vec!["--speed", "200"], "--speed"),
        (vec!["--gain", "-1"], "gain"),
        (vec!["--gain", "0"], "--gain 0"),
        (vec!["--lag", "1e9"], "--lag"),
        (vec!["--min", "-5"], "--min -5"),
        (vec!["--max", "1000"], "--max 1000"),
        (
            vec!["--map", "speed", "--param", "gain", "--map-min", "-10"],
            "--map-min",
        ),
        (vec!["--pade", "0", "--map", "delay"], "--pade 0"),
        (vec!["--ds", "1", "--ds-max", "0.1"], "ds"),
        (vec!["--ntst", "2000"], "--ntst"),
        (vec!["--lag", "0"], "lag"),
        (vec!["--pade", "9"], "pade"),
        (vec!["--param", "delay", "--pade", "0"], "--pade"),
        (vec!["--radius", "1"], "--radius"),
        (vec!["--min", "30", "--max", "40"], "outside the window"),
        (vec!["--ntst", "1"], "ntst"),
        (vec!["--ncol", "9"], "ncol"),
        (vec!["--ds", "0"], "ds"),
        (vec!["--max-points", "0"], "--max-points"),
        (vec!["--max-points", "10000"], "--max-points"),
        (vec!["--map", "speed"], "--map"),
        (vec!["--map-min", "0.1"], "--map"),
        (vec!["--period-factor", "0.5"], "period_factor"),
        (vec!["--param", "wobble"], "wobble"),
    ] {
        let mut a = vec!["cycles"];
        a.extend(args.iter());
        let out = skidpad(&a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
