//! # skidpad-serve — the explorer
//!
//! A local web app over skidpad's library: the page and its scripts are embedded in the binary
//! (no CDN, works offline), and every view is drawn from the JSON API in [`api`], whose routes
//! are thin wrappers of the library's calls returning the library's JSON documents (the same
//! as `skidpad … --json`). [`server`] is the HTTP layer (HTTP/1.1 over `std::net`, a thread per connection);
//! [`respond`] maps one request to one response and is what the tests call without a socket.
//!
//! ```
//! use skidpad_serve::{respond, Cancel};
//!
//! let cancel = Cancel::default();
//! let r = respond("POST", "/api/diagram", br#"{"car": {"road": "lfr", "speed": 25}}"#, &cancel);
//! assert_eq!(r.status, 200);
//! let doc: serde_json::Value = serde_json::from_slice(&r.body).unwrap();
//! assert_eq!(doc["special_points"][0]["label"], "LP");
//! let bad = respond("POST", "/api/diagram", br#"{"car": {"speed": -1}}"#, &cancel);
//! assert_eq!(bad.status, 422);
//! ```

pub mod api;
pub mod server;

pub use api::ApiError;
pub use server::{Running, Server};

use std::collections::HashMap;
use std::sync::Mutex;

/// The latest request number of each cancel key: a request is superseded when a newer one with
/// its key has arrived (the explorer's portrait, refined while the user moves on).
#[derive(Debug, Default)]
pub struct Cancel {
    latest: Mutex<HashMap<String, u64>>,
}

/// A registered request (see [`Cancel::register`]).
#[derive(Debug, Clone)]
pub struct Token {
    key: String,
    seq: u64,
}

/// Keys kept before the table is emptied (clients that went away leave their keys behind).
const MAX_KEYS: usize = 10_000;

impl Cancel {
    /// Registers request `seq` of the stream `key` (at most 100 bytes).
    pub fn register(&self, key: &str, seq: u64) -> Result<Token, ApiError> {
        if key.is_empty() || key.len() > 100 {
            return Err(ApiError::invalid(format!(
                "cancel.key: expected 1 to 100 bytes, got {}",
                key.len()
            )));
        }
        let mut m = self.latest.lock().unwrap_or_else(|p| p.into_inner());
        if m.len() >= MAX_KEYS && !m.contains_key(key) {
            m.clear();
        }
        let e = m.entry(key.to_string()).or_insert(seq);
        *e = (*e).max(seq);
        Ok(Token {
            key: key.to_string(),
            seq,
        })
    }

    /// Whether a newer request of `t`'s stream has arrived.
    pub fn superseded(&self, t: &Token) -> bool {
        let m = self.latest.lock().unwrap_or_else(|p| p.into_inner());
        m.get(&t.key).is_some_and(|&s| s > t.seq)
    }
}

/// One HTTP response: status, content type and body.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// HTTP status.
    pub status: u16,
    /// `Content-Type`.
    pub content_type: &'static str,
    /// Body.
    pub body: Vec<u8>,
}

impl Response {
    fn json(status: u16, v: &serde_json::Value) -> Self {
        Self {
            status,
            content_type: "application/json",
            body: serde_json::to_vec(v).expect("a JSON value serialises"),
        }
    }
    fn error(e: &ApiError) -> Self {
        Self::json(e.status, &e.body())
    }
}

/// The embedded page and scripts: `(path, content type, text)`.
pub const ASSETS: &[(&str, &str, &str)] = &[
    (
        "/",
        "text/html; charset=utf-8",
        include_str!("../assets/index.html"),
    ),
    (
        "/app.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/app.js"),
    ),
    (
        "/plot.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/plot.js"),
    ),
    (
        "/style.css",
        "text/css; charset=utf-8",
        include_str!("../assets/style.css"),
    ),
];

/// The response to one request: the embedded page for `GET`, the API for `POST /api/…`.
/// Never panics: a panic inside a route (a bug) is caught and answered with a 500.
pub fn respond(method: &str, path: &str, body: &[u8], cancel: &Cancel) -> Response {
    let path = path.split(['?', '#']).next().unwrap_or("");
    let path = if path == "/index.html" { "/" } else { path };
    if let Some((_, ct, text)) = ASSETS.iter().find(|(p, _, _)| *p == path) {
        return if method == "GET" || method == "HEAD" {
            Response {
                status: 200,
                content_type: ct,
                body: text.as_bytes().to_vec(),
            }
        } else {
            Response::error(&method_not_allowed(method, path, "GET"))
        };
    }
    if path == "/api" {
        return if method == "GET" || method == "HEAD" {
            Response::json(200, &api::describe())
        } else {
            Response::error(&method_not_allowed(method, path, "GET"))
        };
    }
    type Route = fn(&[u8], &Cancel) -> Result<serde_json::Value, ApiError>;
    let route: Option<Route> = match path {
        "/api/car" => Some(|b, _| api::car(b)),
        "/api/diagram" => Some(|b, _| api::diagram_route(b)),
        "/api/map" => Some(|b, _| api::map(b)),
        "/api/portrait" => Some(api::portrait),
        "/api/cancel" => Some(api::cancel_route),
        "/api/trajectory" => Some(|b, _| api::trajectory(b)),
        "/api/simulate" => Some(|b, _| api::simulate(b)),
        _ => None,
    };
    let Some(route) = route else {
        return Response::error(&ApiError {
            status: 404,
            kind: "not_found",
            message: format!("{path}: no such page or route (GET /api lists the routes)"),
        });
    };
    if method != "POST" {
        return Response::error(&method_not_allowed(method, path, "POST"));
    }
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| route(body, cancel))) {
        Ok(Ok(v)) => Response::json(200, &v),
        Ok(Err(e)) => Response::error(&e),
        Err(_) => Response::error(&ApiError {
            status: 500,
            kind: "internal",
            message: format!("{path}: internal error (a bug: please report the request)"),
        }),
    }
}

fn method_not_allowed(method: &str, path: &str, allowed: &str) -> ApiError {
    ApiError {
        status: 405,
        kind: "method",
        message: format!("{method} {path}: expected {allowed}"),
    }
}
