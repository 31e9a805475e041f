//! The HTTP layer: HTTP/1.1 over `std::net`, a thread per connection (at most
//! [`MAX_CONNECTIONS`]), keep-alive with an idle timeout, request heads parsed by `httparse`,
//! bodies by `Content-Length` up to [`MAX_BODY`]; every request is passed to
//! [`crate::respond`].
//!
//! Why not a server crate: tiny_http 0.12 (the small synchronous choice) starves a new
//! connection behind idle keep-alive ones — its task pool counts a woken thread as still waiting,
//! so a connection opened at the same moment as another is queued until some connection closes,
//! which a browser's keep-alive connections may never do; the explorer's page hung on it one
//! load in five. The async servers (hyper, axum) bring a runtime this CPU-bound, local tool does
//! not need. What is left is small: the head parsing is httparse's, the rest is below.

use crate::{respond, ApiError, Cancel, Response};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

/// The largest request body read \[bytes\] (a car file or a `.tir` is a few kB).
pub const MAX_BODY: usize = 1 << 20;
/// The largest request head \[bytes\].
pub const MAX_HEAD: usize = 16 << 10;
/// Connections served at once; more are answered 503 and closed.
pub const MAX_CONNECTIONS: usize = 64;
/// An idle keep-alive connection is closed after this long.
pub const IDLE: Duration = Duration::from_secs(30);
/// A request's head and body must arrive within this long of its first byte, and a response
/// must be taken within it: a client that drips bytes or never reads loses its connection.
pub const DEADLINE: Duration = Duration::from_secs(10);

/// Why the server could not start.
#[derive(Debug, thiserror::Error)]
#[error("cannot listen on {addr}: {message}")]
pub struct BindError {
    /// The address asked for.
    pub addr: String,
    /// The system's reason.
    pub message: String,
}

/// A bound server, not yet answering.
pub struct Server {
    listener: TcpListener,
    addr: SocketAddr,
}

/// A server answering requests; [`Running::stop`] ends it.
pub struct Running {
    stop: Arc<AtomicBool>,
    acceptor: JoinHandle<()>,
    /// Where it listens.
    pub addr: SocketAddr,
}

impl Server {
    /// Binds to `addr` (`127.0.0.1:8080`; port 0 picks a free port).
    pub fn bind(addr: &str) -> Result<Server, BindError> {
        let err = |e: std::io::Error| BindError {
            addr: addr.to_string(),
            message: e.to_string(),
        };
        let listener = TcpListener::bind(addr).map_err(err)?;
        let addr = listener.local_addr().map_err(err)?;
        Ok(Server { listener, addr })
    }

    /// Where it listens.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Starts answering: one thread accepts, each connection gets its own thread. The heavy
    /// routes (the portrait's basin) run their work on rayon's pool.
    pub fn spawn(self) -> Running {
        let stop = Arc::new(AtomicBool::new(false));
        let cancel = Arc::new(Cancel::default());
        let open = Arc::new(AtomicUsize::new(0));
        let flag = stop.clone();
        let listener = self.listener;
        let acceptor = std::thread::spawn(move || {
            for conn in listener.incoming() {
                if flag.load(Ordering::Acquire) {
                    break;
                }
                let Ok(stream) = conn else { continue };
                if open.fetch_add(1, Ordering::AcqRel) >= MAX_CONNECTIONS {
                    open.fetch_sub(1, Ordering::AcqRel);
                    let e = ApiError {
                        status: 503,
                        kind: "busy",
                        message: format!("more than {MAX_CONNECTIONS} connections at once"),
                    };
                    let mut s = stream;
                    refuse(&mut s, &e);
                    continue;
                }
                let (cancel, open) = (cancel.clone(), open.clone());
                let spawned = std::thread::Builder::new().spawn(move || {
                    serve_connection(stream, &cancel);
                    open.fetch_sub(1, Ordering::AcqRel);
                });
                if spawned.is_err() {
                    // No thread for it: the stream was dropped with the closure (closed).
                    continue;
                }
            }
        });
        Running {
            stop,
            acceptor,
            addr: self.addr,
        }
    }
}

impl Running {
    /// Blocks until the server stops (it runs until the process ends or [`Running::stop`]).
    pub fn wait(self) {
        let _ = self.acceptor.join();
    }

    /// Stops accepting connections (open ones finish their request and close when idle).
    pub fn stop(self) {
        self.stop.store(true, Ordering::Release);
        // Wake the acceptor with a connection of our own.
        let _ = TcpStream::connect(self.addr);
        let _ = self.acceptor.join();
    }
}

/// Writes an error as the connection's last response.
fn refuse(w: &mut TcpStream, e: &ApiError) {
    let _ = write_response(w, &Response::json(e.status, &e.body()), false, false);
}

/// Requests on one connection until it closes, asks to close, errs or idles out.
fn serve_connection(stream: TcpStream, cancel: &Cancel) {
    let _ = stream.set_nodelay(true);
    let _ = stream.set_write_timeout(Some(DEADLINE));
    let Ok(mut write) = stream.try_clone() else {
        return;
    };
    let mut read = BufReader::new(stream);
    loop {
        let _ = read.get_ref().set_read_timeout(Some(IDLE));
        let head = match read_head(&mut read) {
            Ok(Some(h)) => h,
            Ok(None) => break,
            Err(e) => {
                refuse(&mut write, &e);
                break;
            }
        };
        let req = match parse_head(&head) {
            Ok(r) => r,
            Err(e) => {
                refuse(&mut write, &e);
                break;
            }
        };
        if req.expect_continue
            && req.content_length > 0
            && req.content_length <= MAX_BODY
            && write.write_all(b"HTTP/1.1 100 Continue\r\n\r\n").is_err()
        {
            break;
        }
        let body = match read_body(&mut read, &req) {
            Ok(b) => b,
            Err(e) => {
                // The rest of the body is not read: the connection cannot go on. The client may
                // still be sending: drain a little (at most 1 s, 16 MiB) so that it reads the
                // answer instead of a reset.
                refuse(&mut write, &e);
                let _ = write.shutdown(Shutdown::Write);
                let _ = read
                    .get_ref()
                    .set_read_timeout(Some(Duration::from_secs(1)));
                let _ = std::io::copy(&mut read.by_ref().take(16 << 20), &mut std::io::sink());
                break;
            }
        };
        let t0 = std::time::Instant::now();
        let resp = respond(&req.method, &req.path, &body, cancel);
        if std::env::var_os("SKIDPAD_SERVE_LOG").is_some() {
            eprintln!(
                "{} {} {} {:.1} ms",
                req.method,
                req.path,
                resp.status,
                t0.elapsed().as_secs_f64() * 1e3
            );
        }
        let head_only = req.method == "HEAD";
        if write_response(&mut write, &resp, req.keep_alive, head_only).is_err() || !req.keep_alive
        {
            break;
        }
    }
    let _ = write.shutdown(Shutdown::Both);
}

/// The head up to its blank line; `None` when the connection closed (or idled) between
/// requests.
fn read_head(r: &mut BufReader<TcpStream>) -> Result<Option<Vec<u8>>, ApiError> {
    let mut head = Vec::new();
    let mut deadline = None;
    loop {
        if let Some(d) = deadline {
            if !set_remaining(r, d) {
                return Err(timeout("request head"));
            }
        }
        let mut line = Vec::new();
        let n = r
            .by_ref()
            .take((MAX_HEAD + 1 - head.len().min(MAX_HEAD)) as u64)
            .read_until(b'\n', &mut line);
        match n {
            Ok(0) | Err(_) if head.is_empty() => return Ok(None),
            Ok(0) | Err(_) => {
                return Err(ApiError::malformed(
                    "request head: connection closed inside it",
                ))
            }
            Ok(_) => {}
        }
        // Blank lines before a request are allowed (RFC 9112 §2.2).
        if head.is_empty() && (line == b"\r\n" || line == b"\n") {
            continue;
        }
        deadline.get_or_insert_with(|| std::time::Instant::now() + DEADLINE);
        head.extend_from_slice(&line);
        if head.len() > MAX_HEAD {
            return Err(ApiError {
                status: 431,
                kind: "too_large",
                message: format!("request head: more than {MAX_HEAD} bytes"),
            });
        }
        if line == b"\r\n" || line == b"\n" {
            return Ok(Some(head));
        }
    }
}

/// Sets the read timeout to what is left until `deadline`; `false` when nothing is.
fn set_remaining(r: &BufReader<TcpStream>, deadline: std::time::Instant) -> bool {
    let left = deadline.saturating_duration_since(std::time::Instant::now());
    !left.is_zero() && r.get_ref().set_read_timeout(Some(left)).is_ok()
}

fn timeout(what: &str) -> ApiError {
    ApiError {
        status: 408,
        kind: "timeout",
        message: format!(
            "{what}: not received within {} s of its first byte",
            DEADLINE.as_secs()
        ),
    }
}

struct Head {
    method: String,
    path: String,
    content_length: usize,
    keep_alive: bool,
    expect_continue: bool,
}

fn parse_head(head: &[u8]) -> Result<Head, ApiError> {
    let mut headers = [httparse::EMPTY_HEADER; 64];
    let mut req = httparse::Request::new(&mut headers);
    match req.parse(head) {
        Ok(httparse::Status::Complete(_)) => {}
        Ok(httparse::Status::Partial) => {
            return Err(ApiError::malformed("request head: incomplete"))
        }
        Err(e) => return Err(ApiError::malformed(format!("request head: {e}"))),
    }
    let version = req.version.unwrap_or(1);
    let mut keep_alive = version >= 1;
    let mut content_length = None;
    let mut expect_continue = false;
    for h in req.headers.iter() {
        let v = String::from_utf8_lossy(h.value);
        if h.name.eq_ignore_ascii_case("content-length") {
            let t = v.trim();
            let n: usize = t
                .bytes()
                .all(|b| b.is_ascii_digit())
                .then(|| t.parse().ok())
                .flatten()
                .ok_or_else(|| {
                    ApiError::malformed(format!("Content-Length {v:?}: expected a number of bytes"))
                })?;
            if content_length.is_some_and(|c| c != n) {
                return Err(ApiError::malformed("Content-Length: two different values"));
            }
            content_length = Some(n);
        } else if h.name.eq_ignore_ascii_case("expect") {
            expect_continue = v.trim().eq_ignore_ascii_case("100-continue");
        } else if h.name.eq_ignore_ascii_case("transfer-encoding") {
            return Err(ApiError {
                status: 411,
                kind: "malformed",
                message: "Transfer-Encoding: give the body with a Content-Length".into(),
            });
        } else if h.name.eq_ignore_ascii_case("connection") {
            let v = v.to_ascii_lowercase();
            if v.contains("close") {
                keep_alive = false;
            } else if v.contains("keep-alive") {
                keep_alive = true;
            }
        }
    }
    Ok(Head {
        method: req.method.unwrap_or("").to_string(),
        path: req.path.unwrap_or("/").to_string(),
        content_length: content_length.unwrap_or(0),
        keep_alive,
        expect_continue,
    })
}

fn read_body(r: &mut BufReader<TcpStream>, h: &Head) -> Result<Vec<u8>, ApiError> {
    if h.content_length > MAX_BODY {
        return Err(ApiError {
            status: 413,
            kind: "too_large",
            message: format!("request body: more than {MAX_BODY} bytes"),
        });
    }
    let deadline = std::time::Instant::now() + DEADLINE;
    let mut body = vec![0; h.content_length];
    let mut got = 0;
    while got < body.len() {
        if !set_remaining(r, deadline) {
            return Err(timeout("request body"));
        }
        match r.read(&mut body[got..]) {
            Ok(0) => {
                return Err(ApiError::malformed(
                    "request body: shorter than its Content-Length",
                ))
            }
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(_) => return Err(timeout("request body")),
        }
    }
    Ok(body)
}

fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        409 => "Conflict",
        411 => "Length Required",
        413 => "Content Too Large",
        422 => "Unprocessable Content",
        431 => "Request Header Fields Too Large",
        500 => "Internal Server Error",
        503 => "Service Unavailable",
        _ => "",
    }
}

fn write_response(
    w: &mut TcpStream,
    r: &Response,
    keep_alive: bool,
    head_only: bool,
) -> std::io::Result<()> {
    let head = format!(
        "HTTP/1.1 {} {}\r\nContent-Type: {}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: {}\r\n\r\n",
        r.status,
        reason(r.status),
        r.content_type,
        r.body.len(),
        if keep_alive { "keep-alive" } else { "close" }
    );
    let mut out = head.into_bytes();
    if !head_only {
        out.extend_from_slice(&r.body);
    }
    w.write_all(&out)?;
    w.flush()
}
