//! What the server is told on the command line. The command-line defaults are the only defaults:
//! [`ServerConfig::default`] parses an empty command line.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use clap::Parser;
use clap::builder::RangedU64ValueParser;

/// Serves the web page and the npm package, and relays Sensor Logger pushes to the page as
/// server-sent events.
#[derive(Debug, Clone, Parser)]
#[command(name = "serve")]
pub struct ServerConfig {
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: SocketAddr,
    /// Folder served at `/` (its index.html at `/`).
    #[arg(long, default_value = "www")]
    pub www: PathBuf,
    /// Folder served at `/pkg/` (the npm package).
    #[arg(long, default_value = "pkg")]
    pub pkg: PathBuf,
    /// Largest request body accepted, in bytes; larger ones get 413.
    #[arg(long, default_value_t = 1 << 20)]
    pub max_body_bytes: usize,
    /// Messages kept per session for `Last-Event-ID` replay; also how far a subscriber may fall
    /// behind before it is told it lagged (256: 25 s of 10 pushes a second, minutes at Sensor
    /// Logger's usual one a second).
    #[arg(long, default_value_t = 256, value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    pub buffer_messages: usize,
    /// Bytes of messages kept per session at most (the newest one is always kept), so that
    /// sessions of large pushes stay bounded too: at most `max_sessions` x this in all.
    #[arg(long, default_value_t = 2 << 20)]
    pub buffer_bytes: usize,
    /// Most sessions open at once; creating one more gets 503.
    #[arg(long, default_value_t = 256)]
    pub max_sessions: usize,
    /// Seconds a session may go without a push and without a subscriber before it is dropped.
    #[arg(long, default_value_t = 600)]
    pub session_idle_s: u64,
    /// Seconds a request may take to get its response (an event stream only has to start).
    #[arg(long, default_value_t = 30)]
    pub request_timeout_s: u64,
}

impl ServerConfig {
    pub fn session_idle(&self) -> Duration {
        Duration::from_secs(self.session_idle_s)
    }

    pub fn request_timeout(&self) -> Duration {
        Duration::from_secs(self.request_timeout_s)
    }
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self::parse_from(["serve"])
    }
}
