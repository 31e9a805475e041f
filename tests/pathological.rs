//! Pathological inputs finish with a status or stop reason — no hang, no panic, no NaN.

use serde_json::Value;
use std::process::Command;

fn car_file(name: &str, from: &str, to: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/vehicles/paper-lfr.toml"
    ))
    .unwrap();
    assert!(text.contains(from), "{from}");
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("skidpad-patho");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

/// Runs skidpad with `--json`; returns the exit code and the parsed document (if any).
fn run(args: &[&str]) -> (i32, Option<Value>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_skidpad"))
        .args(args)
        .output()
        .unwrap();
    let code = out.status.code().expect("exited, not killed");
    let doc = serde_json::from_slice(&out.stdout).ok();
    (code, doc, String::from_utf8_lossy(&out.stderr).to_string())
}

/// No `null` anywhere a number belongs (serde_json turns NaN into null).
fn assert_no_null(v: &Value, path: &str) {
    match v {
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                assert!(!x.is_null(), "null at {path}[{i}]");
                assert_no_null(x, &format!("{path}[{i}]"));
            }
        }
        Value::Object(m) => {
            for (k, x) in m {
                let allowed_null = skidpad_output::json::OPTIONAL_FIELDS;
                if x.is_null() {
                    assert!(allowed_null.contains(&k.as_str()), "null at {path}.{k}");
                }
                assert_no_null(x, &format!("{path}.{k}"));
            }
        }
        Value::Number(n) => assert!(n.as_f64().is_some_and(f64::is_finite), "{path}"),
        _ => {}
    }
}

fn check_continue(args: &[&str]) {
    let mut a = vec!["continue"];
    a.extend_from_slice(args);
    a.push("--json");
    let (code, doc, err) = run(&a);
    assert!(code == 0 || code == 1, "{a:?}: exit {code}: {err}");
    if code == 0 {
        let doc = doc.expect("JSON on success");
        assert!(doc["stop_reason"].is_string());
        assert_no_null(&doc, "$");
        assert!(
            err.lines().count() >= 1,
            "one stderr line with the stop reason"
        );
    } else {
        assert!(err.starts_with("error: "), "{err}");
    }
}

fn check_simulate(args: &[&str]) {
    let mut a = vec!["simulate", "--max-steps", "20000", "--json"];
    a.extend_from_slice(args);
    let (code, doc, err) = run(&a);
    let doc = doc.expect("JSON");
    let st = doc["status"].as_str().unwrap();
    assert!(
        ["completed", "lost_control", "spun", "failed"].contains(&st),
        "{st}"
    );
    // exit 0 for results (completed, spun), 1 for a numerical failure
    assert_eq!(code, if st == "failed" { 1 } else { 0 }, "{a:?}: {err}");
    assert_no_null(&doc, "$");
}

#[test]
fn tiny_speed() {
    let f = car_file("tinyv", "speed = 20.0", "speed = 0.01");
    let f = f.to_str().unwrap();
    check_continue(&["--vehicle", f]);
    check_simulate(&["--vehicle", f, "--steer", "step:0.03"]);
    check_simulate(&[
        "--vehicle",
        f,
        "--steer",
        "step:0.03",
        "--controller",
        "mcs",
    ]);
    check_continue(&["--param", "speed", "--min", "0.001", "--max", "100"]);
}

#[test]
fn curvature_factor_above_one() {
    let f = car_file("e15", "E = -1.999 ", "E = 1.5 ");
    let f = f.to_str().unwrap();
    check_continue(&["--vehicle", f]);
    check_simulate(&["--vehicle", f, "--steer", "step:0.03"]);
    check_simulate(&[
        "--vehicle",
        f,
        "--steer",
        "step:0.03",
        "--controller",
        "mcs",
    ]);
}

#[test]
fn huge_steering_angles() {
    check_continue(&["--min", "-3", "--max", "3"]);
    // Past pi/2 a road-wheel angle is refused; just below it, the run is a result.
    let (code, _, err) = run(&["simulate", "--steer", "step:3", "--json"]);
    assert_eq!(code, 2, "{err}");
    check_simulate(&["--steer", "step:1.5"]);
    check_simulate(&["--steer", "step:1.5", "--controller", "mcs"]);
    check_simulate(&["--steer", "sine:1.5,5"]);
}

#[test]
fn almost_no_friction() {
    let f = car_file("nofric", "mu = 1.0 ", "mu = 1e-9 ");
    let f = f.to_str().unwrap();
    check_continue(&["--vehicle", f]);
    check_simulate(&["--vehicle", f, "--steer", "step:0.03"]);
    check_simulate(&[
        "--vehicle",
        f,
        "--steer",
        "step:0.03",
        "--controller",
        "mcs",
    ]);
    check_continue(&["--param", "mu", "--min", "0.0001", "--max", "10"]);
    // zero friction itself is a validation error naming the field
    let z = car_file("zerofric", "mu = 1.0 ", "mu = 0.0 ");
    let (code, _, err) = run(&["continue", "--vehicle", z.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("tyres.mu"), "{err}");
}

#[test]
fn stiff_parameters() {
    let f = car_file("stiff", "yaw_inertia = 3000.0", "yaw_inertia = 1e-3");
    let f = f.to_str().unwrap();
    check_continue(&["--vehicle", f]);
    check_simulate(&["--vehicle", f, "--steer", "step:0.03"]);
    check_simulate(&[
        "--vehicle",
        f,
        "--steer",
        "step:0.03",
        "--controller",
        "mcs",
    ]);
    let (code, doc, _) = run(&[
        "simulate",
        "--vehicle",
        f,
        "--steer",
        "step:0.03",
        "--max-steps",
        "500",
        "--json",
    ]);
    assert_eq!(code, 1);
    let doc = doc.unwrap();
    assert_eq!(doc["status"], "failed");
    assert!(doc["failure"].as_str().unwrap().contains("budget"));
}
