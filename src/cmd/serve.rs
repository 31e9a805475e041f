//! `skidpad serve`: the explorer, a local web app (`skidpad_serve`).

use crate::cli::{note, CliError};
use crate::usage;
use clap::Args;

/// Arguments of `skidpad serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Port (0 picks a free one; the address is printed).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to bind: 127.0.0.1 (this machine only) unless told otherwise.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Open the page in the default browser (xdg-open, open or start).
    #[arg(long)]
    pub open: bool,
}

/// `skidpad serve`.
pub fn run_serve(a: &ServeArgs) -> Result<(), CliError> {
    if a.host.parse::<std::net::IpAddr>().is_err() {
        return Err(usage!(
            "--host {:?}: expected an IP address (127.0.0.1, ::1, 0.0.0.0)",
            a.host
        ));
    }
    let addr = if a.host.contains(':') {
        format!("[{}]:{}", a.host, a.port)
    } else {
        format!("{}:{}", a.host, a.port)
    };
    let server = skidpad_serve::Server::bind(&addr).map_err(CliError::runtime)?;
    let url = format!("http://{}/", server.addr());
    // The address on stdout, alone on its line, for scripts (the browser tests read it).
    println!("skidpad explorer: {url}");
    note("press Ctrl-C to stop");
    let running = server.spawn();
    if a.open {
        let opener = if cfg!(target_os = "macos") {
            "open"
        } else if cfg!(windows) {
            "explorer"
        } else {
            "xdg-open"
        };
        if let Err(e) = std::process::Command::new(opener).arg(&url).spawn() {
            note(&format!(
                "skidpad serve: --open: cannot start {opener} ({e}); open {url} by hand"
            ));
        }
    }
    running.wait();
    Ok(())
}
