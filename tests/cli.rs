//! End-to-end tests of the `skidpad` binary.

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn skidpad(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skidpad"))
        .args(args)
        .output()
        .expect("run skidpad")
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("skidpad-cli-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn json(args: &[&str]) -> Value {
    let out = skidpad(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON document")
}

#[test]
fn continue_json_has_the_documented_fields() {
    let v = json(&[
        "continue", "--road", "lfr", "--model", "full", "--param", "delta", "--min", "-0.1",
        "--max", "0.1", "--json",
    ]);
    let pts = v["points"].as_array().unwrap();
    assert!(pts.len() > 20);
    for p in pts {
        assert!(p["param"].is_f64() && p["state"]["beta"].is_f64() && p["state"]["r"].is_f64());
        assert!(p["stable"].is_boolean());
    }
    let sps = v["special_points"].as_array().unwrap();
    let lps: Vec<f64> = sps
        .iter()
        .filter(|s| s["label"] == "LP")
        .map(|s| s["param"].as_f64().unwrap())
        .collect();
    assert_eq!(lps.len(), 2, "{sps:?}");
    assert!(
        lps.iter().all(|p| (p.abs() - 0.0158).abs() < 1e-3),
        "{lps:?}"
    );
    for s in sps {
        let ev = s["eigenvalues"].as_array().unwrap();
        assert_eq!(ev.len(), 2);
        assert_eq!(ev[0].as_array().unwrap().len(), 2);
        assert!(s["state"]["beta"].is_f64());
    }
    assert!(v["stop_reason"]
        .as_str()
        .unwrap()
        .contains("parameter window"));
    for k in [
        "points",
        "newton_iterations",
        "rhs_evals",
        "jacobian_evals",
        "rejected_steps",
        "wall_time_s",
    ] {
        assert!(v["stats"][k].is_number(), "stats.{k}");
    }
}

#[test]
fn canonical_model_uses_its_own_state_names() {
    let v = json(&[
        "continue",
        "--road",
        "hfr",
        "--model",
        "canonical",
        "--json",
    ]);
    let p = &v["points"][0]["state"];
    assert!(p["alpha_r"].is_f64() && p["alpha_r_dot"].is_f64(), "{p}");
}

#[test]
fn speed_and_mu_can_be_free() {
    let v = json(&["continue", "--param", "speed", "--delta", "0.01", "--json"]);
    let lp = v["special_points"].as_array().unwrap();
    assert!(
        lp.iter().any(|s| s["label"] == "LP"),
        "a fold in speed at δ = 0.01"
    );
    let v = json(&["continue", "--param", "mu", "--delta", "0.01", "--json"]);
    assert!(v["points"].as_array().unwrap().len() > 10);
}

#[test]
fn table_output_lists_the_folds() {
    let out = skidpad(&["continue"]);
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    assert_eq!(s.lines().filter(|l| l.starts_with("LP")).count(), 2, "{s}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("parameter window"));
}

#[test]
fn bad_input_gives_clear_errors_and_exit_codes() {
    let out = skidpad(&["continue", "--min", "0.1", "--max", "-0.1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("window"));

    let out = skidpad(&["continue", "--road", "icy"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("lfr"));

    let dir = tmpdir("badcar");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/vehicles/paper-lfr.toml"
    ))
    .unwrap()
    .replace("mass = 1500.0", "mass = -1500.0");
    let f = dir.join("car.toml");
    std::fs::write(&f, text).unwrap();
    let out = skidpad(&["continue", "--vehicle", f.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("vehicle.mass") && e.contains("car.toml:"), "{e}");

    let out = skidpad(&["continue", "--vehicle", "/nonexistent/car.toml"]);
    assert_eq!(out.status.code(), Some(2));

    // A fixed steering angle beyond the fold cannot be reached from δ = 0.
    let out = skidpad(&["continue", "--param", "speed", "--delta", "0.05"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("fold"));

    // --out that is a file
    let out = skidpad(&["continue", "--out", f.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not a folder"));

    let out = skidpad(&["continue", "--speed", "-3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("speed"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn vehicle_file_gives_the_built_in_result() {
    let a = json(&["continue", "--road", "hfr", "--json"]);
    let b = json(&[
        "continue",
        "--vehicle",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/vehicles/paper-hfr.toml"
        ),
        "--json",
    ]);
    assert_eq!(
        a["special_points"][0]["param"],
        b["special_points"][0]["param"]
    );
}

#[test]
fn out_writes_csv_svg_png() {
    let dir = tmpdir("out");
    let out = skidpad(&["continue", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success());
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    for ext in ["csv", "svg", "png"] {
        assert!(names.iter().any(|n| n.ends_with(ext)), "{names:?}");
    }
    assert!(!names.iter().any(|n| n.starts_with(".tmp")), "{names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn paper_writes_every_figure_and_the_report() {
    let dir = tmpdir("paper");
    let out = skidpad(&["paper", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "fig2.svg",
        "fig2.png",
        "fig2_lfr.csv",
        "fig2_hfr.csv",
        "fig4.svg",
        "fig4.png",
        "fig4.csv",
        "fig5.svg",
        "fig5.png",
        "fig5_full.csv",
        "report.md",
    ] {
        let m = std::fs::metadata(dir.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(m.len() > 100, "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("fig2_lfr.csv")).unwrap();
    assert!(!csv.contains("NaN") && !csv.contains("inf"));
    assert!(csv.lines().filter(|l| l.ends_with(",LP")).count() == 2);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("0.015841"), "{report}");
    assert!(
        report.contains("**0 limit points**"),
        "closed loop without folds"
    );
    assert!(
        report.contains("spins (|β| reaches π/2) at t = 4.1"),
        "{report}"
    );
    // No temporaries are left (determinism is checked on the cheaper commands below; the
    // paper's computations are checked in skidpad-paper's tests).
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.starts_with(".tmp"), "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_json_has_the_documented_fields() {
    let v = json(&[
        "simulate",
        "--road",
        "lfr",
        "--steer",
        "step:0.03",
        "--t-end",
        "6",
        "--json",
    ]);
    assert_eq!(v["status"], "spun");
    assert!(v["spin_time"].as_f64().unwrap() > 3.0);
    assert!(v["final_state"]["beta"].is_f64() && v["final_state"]["r"].is_f64());
    for k in ["t", "beta", "r", "delta", "delta_f", "X", "Y"] {
        assert!(v["series"][k].as_array().unwrap().len() > 100, "series.{k}");
    }
    for k in [
        "rhs_evals",
        "accepted_steps",
        "rejected_steps",
        "wall_time_s",
    ] {
        assert!(v["stats"][k].is_number(), "stats.{k}");
    }
    let v = json(&[
        "simulate",
        "--steer",
        "step:0.03",
        "--controller",
        "mcs",
        "--plant",
        "real",
        "--reference",
        "nonlinear",
        "--json",
    ]);
    assert_eq!(v["status"], "completed");
    assert_eq!(v["t_final"], 4.0);
    for k in ["k1", "k2", "k_r"] {
        assert_eq!(
            v["series"][k].as_array().unwrap().len(),
            v["series"]["t"].as_array().unwrap().len()
        );
    }
    // sampled at --dt
    let t = v["series"]["t"].as_array().unwrap();
    assert!((t[1].as_f64().unwrap() - 0.01).abs() < 1e-12);
}

#[test]
fn simulate_bad_input_is_a_clear_error() {
    for (args, needle) in [
        (vec!["simulate", "--steer", "stp:0.1"], "expected one of"),
        (
            vec!["simulate", "--steer", "step:0.1", "--rtol", "-1"],
            "rtol",
        ),
        (
            vec!["simulate", "--steer", "step:0.1", "--atol", "0"],
            "atol",
        ),
        (
            vec![
                "simulate",
                "--steer",
                "step:0.1",
                "--controller",
                "mcs",
                "--alpha",
                "-5",
            ],
            "alpha",
        ),
        (
            vec![
                "simulate",
                "--steer",
                "step:0.1",
                "--controller",
                "mcs",
                "--c-e",
                "1",
            ],
            "c-e",
        ),
        (
            vec!["simulate", "--steer", "file:/nonexistent.csv"],
            "nonexistent",
        ),
        (vec!["simulate", "--steer", "step:0.1", "--dt", "0"], "dt"),
    ] {
        let out = skidpad(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains(needle), "{args:?}: {e}");
    }
}

#[test]
fn simulate_out_writes_series_and_plots() {
    let dir = tmpdir("sim");
    let csv = dir.join("steer.csv");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&csv, "t,delta\n0,0\n0.5,0.02\n4,0.02\n").unwrap();
    let spec = format!("file:{}", csv.display());
    let out = skidpad(&[
        "simulate",
        "--steer",
        &spec,
        "--controller",
        "mcs",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["simulation.csv", "simulation.svg", "simulation.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let text = std::fs::read_to_string(dir.join("simulation.csv")).unwrap();
    assert!(text.starts_with("t,beta,r,delta,delta_f,X,Y"));
    assert!(!text.contains("NaN"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn map_json_has_params_objects() {
    let v = json(&["map", "--road", "lfr", "--params", "delta,speed", "--json"]);
    let curves = v["curves"].as_array().unwrap();
    assert_eq!(curves.len(), 2);
    for c in curves {
        let pts = c["points"].as_array().unwrap();
        assert!(pts.len() > 20);
        for p in pts {
            assert!(p["params"]["delta"].is_f64() && p["params"]["speed"].is_f64());
            assert!(p["state"]["beta"].is_f64() && p["state"]["r"].is_f64());
        }
        assert!(c["stop_reason"].as_str().unwrap().contains("speed = 60"));
    }
    let v = json(&[
        "map", "--params", "delta,mu", "--min", "-0.5,0.2", "--max", "0.5,1.5", "--json",
    ]);
    assert!(v["curves"][0]["points"][0]["params"]["mu"].is_f64());
    let out = skidpad(&["map", "--params", "delta,beta"]);
    assert_eq!(out.status.code(), Some(2));
    let v = json(&["map", "--controller", "mcs", "--json"]);
    let rows = v["closed_loop"].as_array().unwrap();
    assert_eq!(rows.len(), 12);
    assert!(rows[0]["params"]["speed"].is_f64());
    // the closed loop has no fold at the paper's speed and friction
    let at20 = rows
        .iter()
        .min_by(|a, b| {
            (a["params"]["speed"].as_f64().unwrap() - 20.0)
                .abs()
                .total_cmp(&(b["params"]["speed"].as_f64().unwrap() - 20.0).abs())
        })
        .unwrap();
    assert!(
        at20["limit_points"].as_array().unwrap().is_empty(),
        "{at20}"
    );
}

/// The arguments of the test sweep with `seed`, into `csv`.
fn sweep_args<'a>(csv: &'a std::path::Path, seed: &'a str) -> Vec<&'a str> {
    vec![
        "sweep",
        "--steer",
        "step:0.03",
        "--controller",
        "mcs",
        "--t-end",
        "2",
        "--vary",
        "mass=1200:1800,yaw_inertia=2400:3600,mu=0.7:1.3,speed=10:40",
        "--samples",
        "24",
        "--seed",
        seed,
        "--csv",
        csv.to_str().unwrap(),
    ]
}

fn sweep(csv: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = sweep_args(csv, "7");
    args.extend_from_slice(extra);
    let out = skidpad(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn sweeps_are_reproducible_shardable_and_resumable() {
    let dir = tmpdir("sweep");
    std::fs::create_dir_all(&dir).unwrap();
    let whole = dir.join("whole.csv");
    sweep(&whole, &[]);
    let again = dir.join("again.csv");
    sweep(&again, &["--threads", "1"]);
    let w = std::fs::read_to_string(&whole).unwrap();
    assert_eq!(
        w,
        std::fs::read_to_string(&again).unwrap(),
        "same seed, same rows (any thread count)"
    );
    assert_eq!(w.lines().count(), 25);
    // shards concatenated and sorted by run equal the whole sweep
    let mut rows: Vec<String> = Vec::new();
    for i in 0..3 {
        let p = dir.join(format!("shard{i}.csv"));
        sweep(&p, &["--shard", &format!("{i}/3")]);
        rows.extend(
            std::fs::read_to_string(&p)
                .unwrap()
                .lines()
                .skip(1)
                .map(|s| s.to_string()),
        );
    }
    rows.sort_by_key(|r| r.split(',').next().unwrap().parse::<u64>().unwrap());
    let whole_rows: Vec<&str> = w.lines().skip(1).collect();
    assert_eq!(rows, whole_rows);
    // a sweep killed half-way (here: its file cut in the middle of a line) and resumed equals
    // one run straight through
    let cut = dir.join("cut.csv");
    let half = w.len() / 2 + 7;
    std::fs::write(&cut, &w.as_bytes()[..half]).unwrap();
    // (a killed sweep leaves its settings record beside the file)
    let record = |p: &std::path::Path| {
        p.with_file_name(format!(
            "{}.settings",
            p.file_name().unwrap().to_string_lossy()
        ))
    };
    std::fs::copy(record(&whole), record(&cut)).unwrap();
    sweep(&cut, &["--resume"]);
    assert_eq!(std::fs::read_to_string(&cut).unwrap(), w);
    // resuming a complete file changes nothing
    sweep(&cut, &["--resume"]);
    assert_eq!(std::fs::read_to_string(&cut).unwrap(), w);
    // a file of another sweep is refused
    std::fs::write(&cut, "run,x\n").unwrap();
    let out = skidpad(&[
        "sweep",
        "--steer",
        "step:0.03",
        "--vary",
        "delta=0:0.1:3",
        "--csv",
        cut.to_str().unwrap(),
        "--resume",
    ]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "a file of another sweep is bad input"
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("other settings"));
    // doctored files: each is refused (exit 2) and left as it was
    let lines: Vec<&str> = w.lines().collect();
    let join = |ls: &[&str]| ls.iter().map(|l| format!("{l}\n")).collect::<String>();
    let other_seed = {
        // the same design with another seed
        let p = dir.join("seed8.csv");
        let out = skidpad(&sweep_args(&p, "8"));
        assert!(out.status.success());
        std::fs::read_to_string(&p).unwrap()
    };
    assert_ne!(other_seed, w);
    let mut edited = lines.clone();
    let e = edited[3].replacen(",1.", ",2.", 1);
    edited[3] = &e;
    let doctored: Vec<(&str, String)> = vec![
        ("another seed", other_seed),
        (
            "a duplicated row",
            join(&[&lines[..4], &lines[3..4]].concat()),
        ),
        (
            "reordered rows",
            join(&[&lines[..2], &lines[3..4], &lines[2..3]].concat()),
        ),
        ("an edited parameter", join(&edited)),
        ("CRLF line ends", join(&lines).replace('\n', "\r\n")),
        ("another shard", {
            let p = dir.join("shard1.csv");
            std::fs::read_to_string(&p).unwrap()
        }),
    ];
    for (what, text) in doctored {
        std::fs::write(&cut, &text).unwrap();
        let mut args = sweep_args(&cut, "7");
        args.push("--resume");
        let out = skidpad(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains("--resume"), "{what}: {err}");
        assert_eq!(
            std::fs::read_to_string(&cut).unwrap(),
            text,
            "{what}: the file is left alone"
        );
    }
    // The same rows resumed with other settings (the manoeuvre without MCS, another actuator or
    // sideslip limit) are refused, the file left alone.
    std::fs::write(&cut, &w.as_bytes()[..half]).unwrap();
    for extra in [
        vec!["--sideslip-limit", "0.01"],
        vec!["--max-steer", "0.3"],
        vec!["--rtol", "1e-6"],
    ] {
        let mut args = sweep_args(&cut, "7");
        args.push("--resume");
        args.extend(extra.iter());
        let out = skidpad(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains("other settings"), "{extra:?}: {err}");
        assert_eq!(std::fs::read(&cut).unwrap(), &w.as_bytes()[..half]);
    }
    // no NaN in a sweep file
    assert!(!w.contains("NaN") && !w.contains("inf"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_bad_specs_are_usage_errors() {
    for (vary, extra, needle) in [
        ("masss=1:2:3", vec![], "unknown sweep parameter"),
        ("mass=1:2", vec![], "wrong number"),
        ("mass=1:2:3", vec!["--samples", "5"], "wrong number"),
        ("mass=a:2:3", vec![], "not a finite number"),
        ("mass=1:2:3", vec!["--shard", "3/2"], "--shard"),
    ] {
        let mut args = vec![
            "sweep",
            "--steer",
            "step:0.03",
            "--vary",
            vary,
            "--csv",
            "/tmp/never.csv",
        ];
        args.extend(extra);
        let out = skidpad(&args);
        assert_eq!(out.status.code(), Some(2), "{vary}");
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(needle),
            "{vary}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// The numbers of a JSON array.
fn f64s(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn bench_reports_every_standard_problem() {
    let v = json(&["bench", "--json", "--sweep-runs", "8"]);
    let probs = v["problems"].as_array().unwrap();
    assert_eq!(probs.len(), 6);
    assert!(probs[4]["name"]
        .as_str()
        .unwrap()
        .starts_with("driver_cycles"));
    assert!(probs[5]["name"]
        .as_str()
        .unwrap()
        .starts_with("brusselator_cycles"));
    // C measured in the same run, every time also in units of it; no overhead ratio below 1.
    let c_run = v["c_s"].as_f64().unwrap();
    assert!(c_run > 0.0 && c_run < 1e-5, "C = {c_run} s");
    // Each figure in C is over the C measured around it; the run's C is their median.
    let mut cs = Vec::new();
    for p in probs {
        let m = p["median_s"].as_f64().unwrap();
        let pc = p["c_s"].as_f64().unwrap();
        cs.push(pc);
        assert!(m > 0.0 && pc > 0.0);
        assert!((p["median_c"].as_f64().unwrap() - m / pc).abs() <= 1e-9 * m / pc);
        if let Some(r) = p["overhead_ratio"].as_f64() {
            assert!(r >= 1.0, "{r}");
        }
        if let Some(r) = p["chained_ratio"].as_f64() {
            assert!(r >= 0.95, "{r}");
            if let Some(bare) = p["bare_rhs_s"].as_f64() {
                assert!(p["chained_rhs_s"].as_f64().unwrap() >= bare);
            }
        }
    }
    // The diagram problem is `continue`'s default branch: the same work, counted the same way
    // (a Jacobian is n + 1 = 3 dual sweeps).
    let c = json(&[
        "continue", "--road", "lfr", "--min", "-0.1", "--max", "0.1", "--json",
    ]);
    let st = &c["stats"];
    assert_eq!(
        probs[0]["rhs_evals"].as_u64().unwrap(),
        st["rhs_evals"].as_u64().unwrap() + 3 * st["jacobian_evals"].as_u64().unwrap()
    );
    assert!(probs[1]["bare_rhs_s"].as_f64().unwrap() > 0.0);
    assert!(v["sweep"]["timings"][0]["threads"].as_u64().unwrap() == 1);
    // Each sweep timing is the median of its repetitions, all of them listed.
    for t in v["sweep"]["timings"].as_array().unwrap() {
        let mut each = f64s(&t["repeats_s"]);
        assert_eq!(each.len(), 5);
        each.sort_by(f64::total_cmp);
        assert_eq!(t["wall_s"].as_f64().unwrap(), each[2]);
        let rc = f64s(&t["repeats_c_s"]);
        assert_eq!(rc.len(), 5);
        cs.extend(rc);
    }
    cs.sort_by(f64::total_cmp);
    assert_eq!(c_run, cs[cs.len() / 2]);
}

#[test]
fn portrait_json_and_files() {
    let dir = tmpdir("portrait");
    let v = json(&["portrait", "--delta", "0.01", "--grid", "16", "--json"]);
    assert_eq!(v["equilibria"].as_array().unwrap().len(), 3);
    assert_eq!(v["equilibria"][1]["type"], "stable_focus");
    assert!(v["basin"]["area"].as_f64().unwrap() > 0.0);
    let out = skidpad(&[
        "portrait",
        "--delta",
        "0.01",
        "--grid",
        "8",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert!(dir.join("portrait.png").exists() && dir.join("portrait_separatrices.csv").exists());
    let out = skidpad(&["portrait", "--beta", "0.3,-0.3"]);
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mcs_settings_without_mcs_are_rejected() {
    for (args, want) in [
        (
            &["simulate", "--steer", "step:0.03", "--alpha", "5"][..],
            "--alpha",
        ),
        (
            &[
                "simulate",
                "--steer",
                "step:0.03",
                "--reference",
                "nonlinear",
            ][..],
            "--reference",
        ),
        (
            &["simulate", "--steer", "step:0.03", "--c-e", "1,2"][..],
            "--c-e",
        ),
        (
            &[
                "simulate",
                "--steer",
                "step:0.03",
                "--plant",
                "untransformed",
            ][..],
            "untransformed",
        ),
        (
            &[
                "sweep",
                "--steer",
                "step:0.03",
                "--vary",
                "beta_w=1:2:2",
                "--csv",
                "/tmp/skidpad-never.csv",
            ][..],
            "beta_w",
        ),
    ] {
        let out = skidpad(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(want) && err.to_lowercase().contains("mcs"),
            "{args:?}: {err}"
        );
    }
    assert!(!std::path::Path::new("/tmp/skidpad-never.csv").exists());
}

#[test]
fn a_second_sweep_into_a_locked_file_fails_and_leaves_the_first_intact() {
    let dir = tmpdir("sweep-lock");
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("s.csv");
    let args = |csv: &str| {
        vec![
            "sweep".to_string(),
            "--steer".into(),
            "step:0.03".into(),
            "--controller".into(),
            "mcs".into(),
            "--vary".into(),
            "delta=0.01:0.05:400".into(),
            "--threads".into(),
            "1".into(),
            "--csv".into(),
            csv.to_string(),
        ]
    };
    let first = Command::new(env!("CARGO_BIN_EXE_skidpad"))
        .args(args(csv.to_str().unwrap()))
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // wait until the first sweep has the file (its header is written once it holds the lock)
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(true, |s| s.is_empty()) {
        assert!(t0.elapsed().as_secs() < 60, "the first sweep did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let second = Command::new(env!("CARGO_BIN_EXE_skidpad"))
        .args(args(csv.to_str().unwrap()))
        .output()
        .unwrap();
    let out = first.wait_with_output().unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(err.contains("locked"), "{err}");
    // the first file is a complete, clean sweep: the same as one written alone
    let alone = dir.join("alone.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_skidpad"))
        .args(args(alone.to_str().unwrap()))
        .output()
        .unwrap();
    assert!(out.status.success());
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap(),
        std::fs::read_to_string(&alone).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs the binary with `args` (stdin closed, stdout to `stdout`), killing it after 60 s.
fn run_bounded(args: &[&str], stdout: std::process::Stdio) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_skidpad"))
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(stdout)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
            return (status.code(), err);
        }
        if t0.elapsed().as_secs() > 60 {
            let _ = child.kill();
            panic!("{args:?} hangs");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn no_input_of_the_hardening_review_panics_or_hangs() {
    let dir = tmpdir("hardening");
    std::fs::create_dir_all(&dir).unwrap();
    let tiny = dir.join("tiny.csv");
    std::fs::write(&tiny, "0,0\n1e-320,0.03\n1,0.03\n").unwrap();
    let tiny_spec = format!("file:{}", tiny.display());
    let out = dir.join("out");
    let null = std::process::Stdio::null;
    let cases: Vec<(Vec<&str>, i32, &str)> = vec![
        (vec!["simulate", "--steer", "ramp:0.03,1e-320"], 0, ""),
        (vec!["simulate", "--steer", "step:0.03@1e-320"], 0, ""),
        (vec!["simulate", "--steer", &tiny_spec], 0, ""),
        (
            vec![
                "simulate",
                "--steer",
                "sine:1e308,1",
                "--out",
                out.to_str().unwrap(),
            ],
            2,
            "below pi/2",
        ),
        (vec!["portrait", "--beta=-1e308,1e308"], 2, "--beta"),
        (vec!["continue", "--vehicle", "/dev/zero"], 2, "larger than"),
        (
            vec!["simulate", "--steer", "file:/dev/zero"],
            2,
            "larger than",
        ),
        (
            vec![
                "sweep",
                "--steer",
                "step:0.03",
                "--vary",
                "delta=0:1:2",
                "--metrics-dt",
                "1e-9",
                "--csv",
                "/tmp/skidpad-never.csv",
            ],
            2,
            "--metrics-dt",
        ),
        (
            vec![
                "sweep",
                "--steer",
                "step:0.03",
                "--vary",
                "delta=0:1:2",
                "--threads",
                "100000",
                "--csv",
                "/tmp/skidpad-never.csv",
            ],
            2,
            "--threads",
        ),
        (
            vec![
                "sweep",
                "--steer",
                "step:0.03",
                "--vary",
                "delta=-1e308:1e308:3",
                "--csv",
                "/tmp/skidpad-never.csv",
            ],
            2,
            "too wide",
        ),
        (
            vec!["bench", "--sweep-runs", "18446744073709551615"],
            2,
            "--sweep-runs",
        ),
        (vec!["portrait", "--grid", "1000"], 2, "--grid"),
    ];
    for (args, code, needle) in &cases {
        let (got, err) = run_bounded(args, null());
        assert_eq!(got, Some(*code), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // A full disk is a runtime error naming standard output.
    let full = std::fs::File::create("/dev/full").unwrap();
    let (got, err) = run_bounded(&["continue"], full.into());
    assert_eq!(got, Some(1), "{err}");
    assert!(err.contains("standard output"), "{err}");
    // A reader that goes away ends the command quietly.
    let mut child = Command::new(env!("CARGO_BIN_EXE_skidpad"))
        .args(["map", "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(141), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!std::path::Path::new("/tmp/skidpad-never.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn one_exit_code_rule_across_commands() {
    // A start point outside the window is bad input for every command that meets it.
    for args in [
        &["continue", "--min", "0.1", "--max", "0.2"][..],
        &["map", "--min=-0.5,70", "--max", "0.5,80"][..],
    ] {
        let out = skidpad(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("outside the window"), "{args:?}: {err}");
    }
    // A start that the branch from straight-ahead driving cannot reach is a runtime failure.
    let out = skidpad(&["continue", "--param", "speed", "--delta", "0.05"]);
    assert_eq!(out.status.code(), Some(1));
    // A long step past the window bound lands on it rather than leaving the model's domain.
    let out = skidpad(&["continue", "--param", "speed", "--min", "1", "--max", "150"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("at speed = 150") && err.contains("at speed = 1"),
        "{err}"
    );
}

#[test]
fn each_kind_of_error_has_one_exit_code_in_every_command() {
    let dir = tmpdir("exit-table");
    std::fs::create_dir_all(&dir).unwrap();
    let bad_car = dir.join("bad.toml");
    std::fs::write(&bad_car, "[vehicle]\nmass = -1\n").unwrap();
    let bad = bad_car.to_str().unwrap();
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let f = file.to_str().unwrap();
    // (kind, command line, exit code)
    let table: Vec<(&str, Vec<&str>, i32)> = vec![
        ("invalid car", vec!["continue", "--vehicle", bad], 2),
        (
            "invalid car",
            vec!["simulate", "--vehicle", bad, "--steer", "step:0.01"],
            2,
        ),
        ("invalid car", vec!["map", "--vehicle", bad], 2),
        ("invalid car", vec!["portrait", "--vehicle", bad], 2),
        (
            "invalid car",
            vec![
                "sweep",
                "--vehicle",
                bad,
                "--steer",
                "step:0.01",
                "--vary",
                "delta=0:1:2",
                "--csv",
                "/tmp/skidpad-never.csv",
            ],
            2,
        ),
        ("unknown name", vec!["continue", "--model", "fulll"], 2),
        (
            "unknown name",
            vec!["simulate", "--steer", "step:0.01", "--method", "rk4"],
            2,
        ),
        ("unknown name", vec!["map", "--road", "icy"], 2),
        ("out is a file", vec!["continue", "--out", f], 2),
        (
            "out is a file",
            vec!["simulate", "--steer", "step:0.01", "--out", f],
            2,
        ),
        ("out is a file", vec!["map", "--out", f], 2),
        ("out is a file", vec!["portrait", "--out", f], 2),
        ("out is a file", vec!["paper", "--out", f], 2),
        ("out is a file", vec!["tire", "--out", f], 2),
        (
            "csv in a missing folder",
            vec![
                "sweep",
                "--steer",
                "step:0.01",
                "--vary",
                "delta=0:1:2",
                "--csv",
                "/nonexistent-skidpad/s.csv",
            ],
            2,
        ),
        (
            "unreachable start",
            vec!["continue", "--param", "speed", "--delta", "0.05"],
            1,
        ),
        (
            "unreachable start",
            vec!["continue", "--param", "mu", "--delta", "-0.05"],
            1,
        ),
    ];
    for (kind, args, code) in &table {
        let out = skidpad(args);
        assert_eq!(
            out.status.code(),
            Some(*code),
            "{kind}: {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mcs_with_the_default_actuator_stays_within_its_limits() {
    let doc = json(&[
        "simulate",
        "--road",
        "lfr",
        "--steer",
        "step:0.06",
        "--controller",
        "mcs",
        "--t-end",
        "7",
        "--json",
    ]);
    let max = doc["actuator"]["max_angle"].as_f64().unwrap();
    assert_eq!(doc["actuator"]["model"], "limited");
    assert!(doc["peak_delta_f"].as_f64().unwrap() <= max * (1.0 + 1e-5));
    assert!(doc["peak_delta_f_rate"].as_f64().unwrap() <= 0.4 * (1.0 + 1e-9));
    assert!(doc["saturated_time"].as_f64().unwrap() > 0.0);
    // The status says whether the car kept control.
    assert_eq!(doc["status"], "completed");
    assert!(doc["lost_control_at"].is_null());
    // Without a controller it loses control first, then spins.
    let open = json(&[
        "simulate",
        "--road",
        "lfr",
        "--steer",
        "step:0.06",
        "--json",
    ]);
    assert_eq!(open["status"], "spun");
    assert!(open["lost_control_at"].as_f64().unwrap() < open["spin_time"].as_f64().unwrap());
}

#[test]
fn actuator_options_act_or_are_rejected() {
    let base = ["simulate", "--steer", "step:0.03", "--t-end", "1"];
    for (extra, needle) in [
        (
            vec!["--max-steer", "0.3"],
            "--max-steer sets the steering actuator",
        ),
        (vec!["--actuator", "ideal"], "--actuator sets"),
        (vec!["--anti-windup", "none"], "--anti-windup sets"),
        (
            vec![
                "--controller",
                "mcs",
                "--actuator",
                "ideal",
                "--max-steer-rate",
                "1",
            ],
            "--max-steer-rate acts on a limited actuator",
        ),
        (
            vec!["--controller", "mcs", "--max-steer", "0"],
            "--max-steer 0",
        ),
        (vec!["--sideslip-limit", "2"], "--sideslip-limit"),
    ] {
        let mut a = base.to_vec();
        a.extend(extra.iter());
        let out = skidpad(&a);
        assert_eq!(out.status.code(), Some(2), "{a:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains(needle), "{a:?}: {e}");
    }
    // A tighter angle limit acts.
    let doc = json(&[
        "simulate",
        "--road",
        "lfr",
        "--steer",
        "step:0.04",
        "--controller",
        "mcs",
        "--max-steer",
        "0.05",
        "--json",
    ]);
    assert!(doc["peak_delta_f"].as_f64().unwrap() <= 0.05 * (1.0 + 1e-5));
    assert_eq!(doc["actuator"]["max_angle"], 0.05);
}

#[test]
fn map_with_mcs_writes_its_csv_and_figure() {
    let dir = tmpdir("map-mcs");
    let d = dir.to_str().unwrap();
    let out = skidpad(&["map", "--controller", "mcs", "--max", "0.05,30", "--out", d]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("map_speed_mcs.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "speed,delta_min,delta_max,points,limit_points,limit_point_deltas"
    );
    assert_eq!(lines.count(), 12, "12 values of the speed");
    for ext in ["svg", "png"] {
        assert!(dir.join(format!("map_speed_mcs.{ext}")).exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_map_curve_leaving_the_delta_window_says_so() {
    let out = skidpad(&["map", "--road", "hfr"]);
    assert!(out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("delta left its window at delta = -0.5"), "{e}");
}

#[test]
fn sweep_summarises_draws_and_designs_on_the_nominal_car() {
    let dir = tmpdir("sweep-summary");
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("s.csv");
    let (c, d) = (csv.to_str().unwrap(), dir.to_str().unwrap());
    let base = ["sweep", "--steer", "step:0.03", "--t-end", "6", "--csv", c];
    let mut a = base.to_vec();
    a.extend([
        "--vary",
        "delta=0.004:0.096:4,speed=6:40:3",
        "--json",
        "--out",
        d,
    ]);
    let doc = json(&a);
    let counts = &doc["counts"];
    let total: u64 = ["completed", "lost_control", "spun", "failed", "invalid"]
        .iter()
        .map(|k| counts[k].as_u64().unwrap())
        .sum();
    assert_eq!((total, doc["runs_in_file"].as_u64()), (12, Some(12)));
    assert!(counts["spun"].as_u64().unwrap() > 0);
    assert!(dir.join("sweep.svg").exists() && dir.join("sweep.png").exists());
    // --design acts only with MCS.
    let mut bad = base.to_vec();
    bad.extend(["--vary", "mass=1200:1800:2", "--design", "nominal"]);
    let out = skidpad(&bad);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--design"));
    // The paper's robustness study, from the command line: the same rows, byte for byte.
    let nominal = skidpad_vehicle::Car::paper(skidpad_vehicle::Road::Low);
    let study = skidpad_study::robustness(&nominal, 40, 2003);
    let mut cli = base.to_vec();
    cli.extend([
        "--vary",
        "mass=1200:1800,yaw_inertia=2400:3600,mu=0.7:1.3,speed=10:40",
        "--samples",
        "40",
        "--seed",
        "2003",
        "--controller",
        "mcs",
        "--actuator",
        "ideal",
        "--design",
        "nominal",
    ]);
    let out = skidpad(&cli);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut want = skidpad_study::sweep::header(&study.design);
    want.push('\n');
    for r in &study.mcs {
        want.push_str(&r.csv());
        want.push('\n');
    }
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), want);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn messages_cut_long_input_lines() {
    let dir = tmpdir("long-lines");
    std::fs::create_dir_all(&dir).unwrap();
    let toml = dir.join("long.toml");
    std::fs::write(
        &toml,
        format!("[vehicle]\nmass = {}x\n", "1".repeat(60_000)),
    )
    .unwrap();
    let csv = dir.join("long.csv");
    std::fs::write(&csv, format!("0,0\n1,{}x\n", "9".repeat(100_000))).unwrap();
    let steer = format!("file:{}", csv.display());
    for args in [
        vec!["continue", "--vehicle", toml.to_str().unwrap()],
        vec!["simulate", "--steer", steer.as_str()],
    ] {
        let out = skidpad(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(
            e.len() < 2000 && e.contains("more characters"),
            "{args:?}: {} bytes",
            e.len()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn outputs_are_byte_identical_from_run_to_run() {
    // Continuation, simulation with MCS and the parallel sweep: the same bytes twice.
    let dir = tmpdir("determinism");
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("s.csv");
    let c = csv.to_str().unwrap();
    for args in [
        vec!["continue", "--road", "lfr", "--json"],
        vec![
            "simulate",
            "--steer",
            "step:0.04",
            "--controller",
            "mcs",
            "--json",
        ],
        vec!["map", "--road", "hfr", "--json"],
    ] {
        let (a, b) = (skidpad(&args), skidpad(&args));
        assert!(a.status.success(), "{args:?}");
        // Wall times differ; everything else must not.
        let strip = |o: &[u8]| {
            String::from_utf8_lossy(o)
                .lines()
                .filter(|l| !l.contains("wall_time"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(strip(&a.stdout), strip(&b.stdout), "{args:?}");
    }
    let sweep = |threads: &str| {
        let out = skidpad(&[
            "sweep",
            "--steer",
            "step:0.03",
            "--t-end",
            "3",
            "--vary",
            "mass=1200:1800,mu=0.7:1.3",
            "--samples",
            "40",
            "--controller",
            "mcs",
            "--csv",
            c,
            "--threads",
            threads,
        ]);
        assert!(out.status.success());
        std::fs::read(&csv).unwrap()
    };
    assert_eq!(sweep("1"), sweep("2"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_on_the_untransformed_plant_tunes_c_e_once() {
    let dir = tmpdir("sweep-untransformed");
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("u.csv");
    let out = skidpad(&[
        "sweep",
        "--steer",
        "step:0.02",
        "--t-end",
        "3",
        "--controller",
        "mcs",
        "--plant",
        "untransformed",
        "--vary",
        "mu=0.9:1.1:2",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("C_e tuned on the base car"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn review_findings_are_errors_or_act() {
    let dir = tmpdir("review3");
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("s.csv");
    let c = csv.to_str().unwrap();
    for (args, needle) in [
        (
            vec![
                "sweep",
                "--steer",
                "step:0.03",
                "--vary",
                "delta=0.02:0.06:3,delta=0.1:0.2:2",
                "--csv",
                c,
            ],
            "varied twice",
        ),
        (
            vec![
                "sweep",
                "--steer",
                "step:0.03",
                "--vary",
                "delta=0.02:0.06:3",
                "--dt",
                "0.5",
                "--csv",
                c,
            ],
            "--dt",
        ),
        (
            vec!["simulate", "--steer", "step:0.03", "--dt", "5"],
            "--dt 5",
        ),
        (
            vec!["simulate", "--steer", "step:0.03", "--rtol", "1"],
            "--rtol",
        ),
        (
            vec!["simulate", "--steer", "step:0.03", "--atol", "1e300"],
            "--atol",
        ),
        (
            vec!["map", "--controller", "mcs", "--model", "canonical"],
            "--model canonical",
        ),
    ] {
        let out = skidpad(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains(needle), "{args:?}: {e}");
    }
    // The lock is a mechanical stop: never passed, whatever the integration error.
    for max in ["1e-6", "0.05"] {
        let doc = json(&[
            "simulate",
            "--steer",
            "step:0.06",
            "--controller",
            "mcs",
            "--max-steer",
            max,
            "--rtol",
            "1e-6",
            "--atol",
            "1e-8",
            "--json",
        ]);
        let m: f64 = max.parse().unwrap();
        assert!(
            doc["peak_delta_f"].as_f64().unwrap() <= m,
            "{max}: {}",
            doc["peak_delta_f"]
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn iso4138_prints_the_understeer_gradient_of_both_paper_cars() {
    for road in ["lfr", "hfr"] {
        let v = json(&["test", "iso4138", "--road", road, "--json"]);
        let k = v["understeer_gradient"]["rad_per_m_s2"].as_f64().unwrap();
        let lin = v["understeer_gradient"]["linear_formula_rad_per_m_s2"]
            .as_f64()
            .unwrap();
        assert!((k - lin).abs() <= 1e-6 * lin.abs(), "{road}: {k} vs {lin}");
        assert!(v["characteristic_speed"].as_f64().unwrap() > 0.0);
        assert!(v["critical_speed"].is_null());
        // The last stable turn is the fold: its steering-angle gradient vanishes.
        let turns = v["turns"].as_array().unwrap();
        let last = turns.last().unwrap()["steer_gradient"].as_f64().unwrap();
        assert!(last.abs() < 1e-9, "{road}: {last}");
    }
    let dir = tmpdir("iso4138");
    let out = skidpad(&["test", "iso4138", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success());
    assert!(dir.join("iso4138.csv").is_file() && dir.join("iso4138.png").is_file());
    let out = skidpad(&["test", "iso4138", "--max-steer", "2"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn angles_take_deg_and_speeds_kph_and_implausible_angles_warn() {
    let a = json(&["simulate", "--steer", "step:2deg", "--t-end", "1", "--json"]);
    let b = json(&[
        "simulate",
        "--steer",
        &format!("step:{}", 2f64.to_radians()),
        "--t-end",
        "1",
        "--json",
    ]);
    assert_eq!(a["final_state"], b["final_state"]);
    // 32° of handwheel through the default steering ratio 16 is 2° of road wheel.
    let c = json(&["simulate", "--steer", "step:32hw", "--t-end", "1", "--json"]);
    let (dc, da) = (
        c["series"]["delta"][1].as_f64().unwrap(),
        a["series"]["delta"][1].as_f64().unwrap(),
    );
    assert!((dc - da).abs() <= 1e-15, "{dc} vs {da}");
    let a = json(&["continue", "--speed", "72kph", "--json"]);
    let b = json(&["continue", "--speed", "20", "--json"]);
    assert_eq!(a["special_points"], b["special_points"]);
    let out = skidpad(&["simulate", "--steer", "step:1", "--t-end", "0.2"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("warning") && err.contains("deg"), "{err}");
    // Past pi/2 it is not a road-wheel angle at all: an error.
    let out = skidpad(&["simulate", "--steer", "step:2", "--t-end", "0.2"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("below pi/2"));
    let out = skidpad(&["simulate", "--steer", "step:2deg", "--t-end", "0.2"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning"));
    let out = skidpad(&["continue", "--speed", "90mph"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn iso7401_small_step_has_the_linear_models_yaw_rate_gain() {
    for road in ["lfr", "hfr"] {
        let iso = json(&["test", "iso4138", "--road", road, "--json"]);
        let k = iso["understeer_gradient"]["linear_formula_rad_per_m_s2"]
            .as_f64()
            .unwrap();
        let (v, l) = (
            iso["speed"].as_f64().unwrap(),
            iso["wheelbase"].as_f64().unwrap(),
        );
        let m = json(&[
            "test",
            "iso7401",
            "--road",
            road,
            "--amplitude",
            "0.0005",
            "--t-end",
            "20",
            "--json",
        ]);
        let gain = m["metrics"]["yaw_rate_gain"].as_f64().unwrap();
        // Steady state of the linear single-track model: r/δ = V/(l + K V²).
        let want = v / (l + k * v * v);
        assert!(
            (gain - want).abs() <= 1e-4 * want,
            "{road}: {gain} vs {want}"
        );
        let ay = m["metrics"]["a_y_gain"].as_f64().unwrap();
        assert!(
            (ay - v * want).abs() <= 1e-4 * v * want,
            "{road}: a_y gain {ay}"
        );
        assert!(m["metrics"]["yaw_rate_response_time"].as_f64().unwrap() > 0.0);
    }
    // The low-friction car cannot reach ISO 7401's 4 m/s² in a stable steady turn: said so.
    let out = skidpad(&["test", "iso7401", "--road", "lfr"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot reach 4 m/s²"));
}

#[test]
fn sine_with_dwell_on_the_paper_cars_and_a_tir_car() {
    let v = json(&["test", "sine-dwell", "--road", "hfr", "--json"]);
    let a = v["benchmark"]["a"]
        .as_f64()
        .expect("the HFR car reaches 0.3 g");
    assert!(a > 0.0 && a < 1.0, "A = {a} rad of handwheel");
    let runs = v["runs"].as_array().unwrap();
    assert!(runs.len() >= 22, "{}", runs.len());
    // Left and right runs of the mirror-symmetric paper car are mirror images.
    for pair in runs.chunks(2) {
        assert_eq!(pair[0]["status"], pair[1]["status"]);
        for k in ["ratio_1_0", "ratio_1_75", "lateral_displacement"] {
            if let (Some(x), Some(y)) = (pair[0][k].as_f64(), pair[1][k].as_f64()) {
                assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{k}: {x} vs {y}");
            }
        }
    }
    // The first runs (1.5A) are held; a run that spins fails.
    assert_eq!(runs[0]["pass"], true);
    for r in runs {
        if r["status"] == "spun" {
            assert_eq!(r["pass"], false);
        }
    }
    // The low-friction car cannot reach 0.3 g: no benchmark, no runs.
    let v = json(&["test", "sine-dwell", "--road", "lfr", "--json"]);
    assert!(v["benchmark"]["a"].is_null() && v["runs"].as_array().unwrap().is_empty());
    let out = skidpad(&["test", "sine-dwell", "--road", "lfr"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("cannot reach 0.3 g"));
    let car = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/vehicles/coupe-tir.toml");
    let v = json(&[
        "test",
        "sine-dwell",
        "--vehicle",
        car.to_str().unwrap(),
        "--json",
    ]);
    assert!(v["benchmark"]["a"].is_f64() && !v["runs"].as_array().unwrap().is_empty());
}

#[test]
fn simulate_with_the_baseline_controllers() {
    for (c, k_r) in [("pi", Some(0.3)), ("lqr", None)] {
        let doc = json(&[
            "simulate",
            "--road",
            "lfr",
            "--steer",
            "step:0.04",
            "--t-end",
            "7",
            "--controller",
            c,
            "--json",
        ]);
        assert_eq!(doc["status"], "completed", "{c}");
        assert_eq!(doc["controller"], c);
        assert_eq!(doc["baseline"]["law"], c);
        assert_eq!(doc["actuator"]["model"], "limited");
        assert_eq!(doc["anti_windup"], "conditional");
        if let Some(k) = k_r {
            assert_eq!(doc["baseline"]["gains"]["k_r"], k);
        } else {
            assert!(doc["baseline"]["riccati_residual"].as_f64().unwrap() < 1e-12);
        }
        assert!(doc["peak_delta_f"].as_f64().unwrap() <= 0.5);
        let s = &doc["series"];
        assert!(s["r_ref"].as_array().unwrap().len() > 100);
        assert!(s.get("k1").is_none(), "MCS gains only with MCS");
    }
    // Unbounded target: the tracking controller steers the low-friction car into a spin.
    let doc = json(&[
        "simulate",
        "--road",
        "lfr",
        "--steer",
        "step:0.04",
        "--t-end",
        "7",
        "--controller",
        "pi",
        "--yaw-limit",
        "none",
        "--json",
    ]);
    assert_eq!(doc["status"], "spun");
    let doc = json(&[
        "test",
        "iso7401",
        "--road",
        "hfr",
        "--controller",
        "lqr",
        "--json",
    ]);
    assert_eq!(doc["controller"], "lqr");
    assert!(doc["metrics"]["yaw_rate_response_time"].as_f64().unwrap() > 0.0);
    // --out of the standard tests: the run and its figure; the sine with dwell's table (header
    // only for a car that cannot reach 0.3 g, said on stderr).
    let dir = tmpdir("iso7401_out");
    let out = skidpad(&[
        "test",
        "iso7401",
        "--road",
        "hfr",
        "--controller",
        "pi",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    for f in ["iso7401.csv", "iso7401.svg", "iso7401.png"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.join("iso7401.csv")).unwrap();
    assert!(csv.starts_with("t,beta,r,delta,delta_f,X,Y,a_y,beta_ref,r_ref\n"));
    let dir = tmpdir("swd_out");
    let out = skidpad(&[
        "test",
        "sine-dwell",
        "--road",
        "lfr",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let csv = std::fs::read_to_string(dir.join("sine_dwell.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1);
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot reach 0.3 g"));
}

#[test]
fn baseline_options_act_or_are_rejected() {
    let base = ["simulate", "--steer", "step:0.02"];
    for (extra, needle) in [
        (vec!["--kp", "1"], "--kp"),
        (vec!["--controller", "mcs", "--ki", "1"], "--ki"),
        (vec!["--controller", "pi", "--lqr-r", "1"], "--lqr-r"),
        (vec!["--controller", "lqr", "--lqr-q", "1,2"], "--lqr-q"),
        (vec!["--controller", "lqr", "--lqr-q", "1,2,0"], "--lqr-q"),
        (vec!["--controller", "lqr", "--lqr-r", "0"], "--lqr-r"),
        (vec!["--controller", "pi", "--kp", "nan"], "--kp"),
        (
            vec!["--controller", "pi", "--yaw-limit", "-1"],
            "--yaw-limit",
        ),
        (
            vec!["--controller", "mcs", "--yaw-limit", "0.8"],
            "--yaw-limit",
        ),
        (
            vec!["--controller", "pi", "--plant", "canonical"],
            "--plant",
        ),
        (vec!["--controller", "lqr", "--alpha", "1e5"], "--alpha"),
    ] {
        let mut args = base.to_vec();
        args.extend(extra.iter().copied());
        let out = skidpad(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(e.contains(needle), "{args:?}: {e}");
    }
    for args in [
        vec!["portrait", "--controller", "pi"],
        vec!["map", "--controller", "lqr"],
    ] {
        let out = skidpad(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("--controller"));
    }
}
