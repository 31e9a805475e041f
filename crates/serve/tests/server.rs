//! The explorer's server over a real socket, without a browser: the page, every route, bad
//! requests (a clear 4xx, never a crash), cancellation and concurrent clients.

use serde_json::Value;
use skidpad_serve::Server;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

fn start() -> skidpad_serve::Running {
    Server::bind("127.0.0.1:0").expect("bind").spawn()
}

/// One request over a fresh connection: (status, body).
fn request(addr: SocketAddr, method: &str, path: &str, body: &[u8]) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(addr).expect("connect");
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let head = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        body.len()
    );
    s.write_all(head.as_bytes()).unwrap();
    // A large body may be refused before it is all sent: the write error is then expected.
    let _ = s.write_all(body);
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    let text = String::from_utf8_lossy(&out);
    let status: u16 = text
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("no status line in {text:?}"));
    let at = out
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("end of head")
        + 4;
    (status, out[at..].to_vec())
}

fn post(addr: SocketAddr, path: &str, body: &str) -> (u16, Value) {
    let (st, b) = request(addr, "POST", path, body.as_bytes());
    let v = serde_json::from_slice(&b)
        .unwrap_or_else(|e| panic!("{path}: not JSON ({e}): {}", String::from_utf8_lossy(&b)));
    (st, v)
}

#[test]
fn page_and_assets_are_served_from_the_binary() {
    let srv = start();
    let (st, b) = request(srv.addr, "GET", "/", b"");
    assert_eq!(st, 200);
    let html = String::from_utf8(b).unwrap();
    assert!(html.contains("<script src=\"/app.js\">"), "{html}");
    // No outside resources: the page works offline.
    assert!(!html.contains("http://") && !html.contains("https://"));
    for p in ["/app.js", "/plot.js", "/style.css"] {
        let (st, b) = request(srv.addr, "GET", p, b"");
        assert_eq!(st, 200, "{p}");
        assert!(b.len() > 500, "{p}");
    }
    let (st, v) = request(srv.addr, "GET", "/api", b"");
    assert_eq!(st, 200);
    let v: Value = serde_json::from_slice(&v).unwrap();
    assert_eq!(v["routes"].as_array().unwrap().len(), 7);
    srv.stop();
}

#[test]
fn routes_give_the_library_documents() {
    let srv = start();
    // The paper car's folds on the low-friction road at 20 m/s, as `skidpad continue` gives
    // them (README): δ = ±0.015841341802151.
    let (st, d) = post(srv.addr, "/api/diagram", r#"{"car": {"road": "lfr"}}"#);
    assert_eq!(st, 200, "{d}");
    let lps: Vec<f64> = d["special_points"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["label"] == "LP")
        .map(|p| p["param"].as_f64().unwrap())
        .collect();
    assert_eq!(lps.len(), 2);
    for lp in lps {
        assert!((lp.abs() - 0.015841341802151).abs() < 1e-14, "{lp}");
    }
    // Raising the tyres' peak by 20 % moves the folds outward.
    let (_, d2) = post(
        srv.addr,
        "/api/diagram",
        r#"{"car": {"road": "lfr", "tyre_peak": 1.2}}"#,
    );
    let lp2 = d2["special_points"][0]["param"].as_f64().unwrap().abs();
    assert!(lp2 > 0.0159, "{lp2}");
    let (st, m) = post(
        srv.addr,
        "/api/map",
        r#"{"car": {"road": "lfr"}, "second": "speed", "window": [5, 60], "delta_window": [-0.3, 0.3]}"#,
    );
    assert_eq!(st, 200, "{m}");
    // The fold curve in (δ, V) passes through the diagram's fold at 20 m/s.
    let c = &m["curves"][0]["points"];
    let near = c
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["params"]["speed"].as_f64().unwrap(),
                p["params"]["delta"].as_f64().unwrap(),
            )
        })
        .min_by(|a, b| (a.0 - 20.0).abs().total_cmp(&(b.0 - 20.0).abs()))
        .unwrap();
    assert!((near.0 - 20.0).abs() < 2.0, "{near:?}");
    let (st, p) = post(
        srv.addr,
        "/api/portrait",
        r#"{"car": {}, "delta": 0.01, "grid": 12, "arrows": 5}"#,
    );
    assert_eq!(st, 200, "{p}");
    assert_eq!(p["basin"]["cells"].as_str().unwrap().len(), 144);
    assert_eq!(p["field"].as_array().unwrap().len(), 25);
    assert!(!p["separatrices"][0]["beta"].as_array().unwrap().is_empty());
    // From the stable steady turn the car stays there.
    let stable = p["equilibria"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["type"] == "stable_node" || e["type"] == "stable_focus")
        .unwrap();
    let (b, r) = (
        stable["state"]["beta"].as_f64().unwrap(),
        stable["state"]["r"].as_f64().unwrap(),
    );
    let (st, t) = post(
        srv.addr,
        "/api/trajectory",
        &format!(r#"{{"car": {{}}, "delta": 0.01, "state": [{b}, {r}], "t_end": 2}}"#),
    );
    assert_eq!(st, 200, "{t}");
    assert_eq!(t["status"], "completed");
    let last = t["r"].as_array().unwrap().last().unwrap().as_f64().unwrap();
    assert!((last - r).abs() < 1e-8, "{last} vs {r}");
    // A step beyond the fold spins the open-loop car; MCS holds it.
    let (st, s) = post(
        srv.addr,
        "/api/simulate",
        r#"{"car": {}, "steer": "step:0.03", "t_end": 7}"#,
    );
    assert_eq!(st, 200, "{s}");
    assert_eq!(s["status"], "spun");
    let (_, s) = post(
        srv.addr,
        "/api/simulate",
        r#"{"car": {}, "steer": "step:0.03", "controller": "mcs", "t_end": 7}"#,
    );
    assert_eq!(s["status"], "completed", "{s}");
    let (st, s) = post(
        srv.addr,
        "/api/simulate",
        r#"{"car": {"road": "hfr"}, "steer": "dwell:0.05", "controller": "lqr", "t_end": 4}"#,
    );
    assert_eq!(st, 200, "{s}");
    srv.stop();
}

#[test]
fn bad_requests_get_a_clear_4xx() {
    let srv = start();
    let cases: &[(&str, &str, u16, &str)] = &[
        ("/api/diagram", r#"{"car": "#, 400, "not valid JSON"),
        ("/api/diagram", "[1, 2]", 422, "request body"),
        (
            "/api/diagram",
            r#"{"car": {"speed": 200}}"#,
            422,
            "car.speed 200",
        ),
        (
            "/api/diagram",
            r#"{"car": {"sped": 20}}"#,
            422,
            "unknown field `sped`",
        ),
        (
            "/api/diagram",
            r#"{"car": {"road": "ice"}}"#,
            422,
            "car.road",
        ),
        ("/api/diagram", r#"{"window": [0.1, -0.1]}"#, 422, "window"),
        ("/api/diagram", r#"{"car": {"a_f": 3}}"#, 422, "car.a_f 3"),
        (
            "/api/diagram",
            r#"{"car": {"tir": "not a tyre"}}"#,
            422,
            "car.tir",
        ),
        ("/api/map", r#"{"second": "mass"}"#, 422, "second"),
        (
            "/api/map",
            r#"{"second": "speed", "window": [0, 1e9]}"#,
            422,
            "window",
        ),
        (
            "/api/portrait",
            r#"{"delta": 0.01, "grid": 100000}"#,
            422,
            "grid 100000",
        ),
        (
            "/api/portrait",
            r#"{"delta": 0.01, "arrows": 1000}"#,
            422,
            "arrows",
        ),
        (
            "/api/portrait",
            r#"{"delta": 0.01, "beta": [-1e9, 1e9]}"#,
            422,
            "beta",
        ),
        (
            "/api/portrait",
            r#"{"delta": 0.01, "t_end": -1}"#,
            422,
            "t_end",
        ),
        (
            "/api/portrait",
            r#"{"delta": 1e400}"#,
            400,
            "number out of range",
        ),
        (
            "/api/trajectory",
            r#"{"delta": 0.01, "state": [0, 0], "t_end": 1e6}"#,
            422,
            "t_end",
        ),
        (
            "/api/simulate",
            r#"{"steer": "file:/etc/passwd"}"#,
            422,
            "reads no files",
        ),
        (
            "/api/simulate",
            r#"{"steer": "step:0.03", "controller": "magic"}"#,
            422,
            "controller",
        ),
        ("/api/simulate", r#"{"steer": "wiggle"}"#, 422, "steer"),
        ("/api/simulate", r#"{"steer": "dwell:5"}"#, 422, "amplitude"),
        (
            "/api/simulate",
            r#"{"steer": "step:0.03", "max_steer": -1}"#,
            422,
            "max_steer",
        ),
        ("/api/nothing", "{}", 404, "no such"),
        ("/api/car", "[]", 422, "expected a JSON object"),
        ("/api/portrait", r#"{"delta": 1000}"#, 422, "delta 1000"),
        (
            "/api/trajectory",
            r#"{"delta": 0, "state": [1e300, 0]}"#,
            422,
            "state [1e300, 0]",
        ),
        (
            "/api/diagram",
            r#"{"car": {"mass": 1e-9}}"#,
            422,
            "car.mass 1e-9",
        ),
    ];
    // A car file with a negative mass: the library's message, naming the field.
    let toml = include_str!("../../../examples/vehicles/paper-lfr.toml")
        .replace("mass = 1500.0", "mass = -5.0");
    let bad_car = serde_json::json!({"car": {"toml": toml}}).to_string();
    let (st, v) = post(srv.addr, "/api/diagram", &bad_car);
    assert_eq!(st, 422, "{v}");
    let msg = v["error"].as_str().unwrap();
    assert!(msg.contains("vehicle.mass") && msg.contains("-5"), "{msg}");
    for (path, body, status, needle) in cases {
        let (st, v) = post(srv.addr, path, body);
        assert_eq!(st, *status, "{path} {body}: {v}");
        let msg = v["error"].as_str().unwrap();
        assert!(
            msg.contains(needle),
            "{path} {body}: {msg:?} lacks {needle:?}"
        );
    }
    let (st, _) = request(srv.addr, "GET", "/api/diagram", b"");
    assert_eq!(st, 405);
    let (st, _) = request(srv.addr, "DELETE", "/", b"");
    assert_eq!(st, 405);
    // A body over the limit is refused unread.
    let big = vec![b' '; skidpad_serve::server::MAX_BODY + 10];
    let (st, _) = request(srv.addr, "POST", "/api/diagram", &big);
    assert_eq!(st, 413);
    let (st, _) = request(srv.addr, "HEAD", "/api", b"");
    assert_eq!(st, 200);
    // Two different lengths: refused, not guessed.
    {
        let mut s = TcpStream::connect(srv.addr).unwrap();
        s.write_all(b"POST /api/car HTTP/1.1\r\nContent-Length: 2\r\nContent-Length: 3\r\n\r\n{}")
            .unwrap();
        let mut out = String::new();
        let _ = s.read_to_string(&mut out);
        assert!(out.starts_with("HTTP/1.1 400"), "{out}");
    }
    // A client that asks before sending its body is told to go on.
    {
        let mut s = TcpStream::connect(srv.addr).unwrap();
        s.write_all(b"POST /api/car HTTP/1.1\r\nContent-Length: 2\r\nExpect: 100-continue\r\nConnection: close\r\n\r\n")
            .unwrap();
        let mut buf = [0u8; 25];
        s.read_exact(&mut buf).unwrap();
        assert_eq!(&buf, b"HTTP/1.1 100 Continue\r\n\r\n");
        s.write_all(b"{}").unwrap();
        let mut out = String::new();
        let _ = s.read_to_string(&mut out);
        assert!(out.starts_with("HTTP/1.1 200"), "{out}");
    }
    // Garbage that is not HTTP at all leaves the server answering.
    {
        let mut s = TcpStream::connect(srv.addr).unwrap();
        let _ = s.write_all(b"\x00\x01garbage\r\n\r\n");
    }
    let (st, _) = post(srv.addr, "/api/car", "{}");
    assert_eq!(st, 200);
    srv.stop();
}

#[test]
fn a_newer_request_cancels_the_older_portrait() {
    let srv = start();
    let addr = srv.addr;
    // The big basin (200² simulations, seconds of work) is superseded by a small one.
    let slow = std::thread::spawn(move || {
        let t0 = Instant::now();
        let r = post(
            addr,
            "/api/portrait",
            r#"{"delta": 0.01, "grid": 200, "t_end": 40, "cancel": {"key": "test/p", "seq": 1}}"#,
        );
        (r, t0.elapsed())
    });
    std::thread::sleep(Duration::from_millis(150));
    let (st, _) = post(
        addr,
        "/api/portrait",
        r#"{"delta": 0.01, "grid": 4, "cancel": {"key": "test/p", "seq": 2}}"#,
    );
    assert_eq!(st, 200);
    let ((st, v), _took) = slow.join().unwrap();
    assert_eq!(st, 409, "{v}");
    assert_eq!(v["kind"], "cancelled");
    srv.stop();
}

/// The document without its wall times (the only fields that differ between equal requests).
fn untimed(v: &mut Value) {
    let m = v.as_object_mut().unwrap();
    m.remove("elapsed_s");
    m["stats"].as_object_mut().unwrap().remove("wall_time_s");
}

#[test]
fn concurrent_clients_get_the_same_answers() {
    let srv = start();
    let addr = srv.addr;
    let handles: Vec<_> = (0..8)
        .map(|k| {
            std::thread::spawn(move || {
                (0..4)
                    .map(|_| {
                        let body = format!(r#"{{"car": {{"speed": {}}}}}"#, 15 + k);
                        let (st, mut v) = post(addr, "/api/diagram", &body);
                        assert_eq!(st, 200);
                        untimed(&mut v);
                        v
                    })
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    for (k, h) in handles.into_iter().enumerate() {
        let docs = h.join().unwrap();
        assert!(docs.windows(2).all(|w| w[0] == w[1]), "client {k}");
        // And equal to one request alone.
        let (_, mut alone) = post(
            addr,
            "/api/diagram",
            &format!(r#"{{"car": {{"speed": {}}}}}"#, 15 + k),
        );
        untimed(&mut alone);
        assert_eq!(docs[0], alone);
    }
    srv.stop();
}
