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
    /// Seconds a session may go without a push before it is dropped, watched or not (so that idle
    /// event streams cannot hold sessions forever); its streams then end.
    #[arg(long, default_value_t = 600)]
    pub session_idle_s: u64,
    /// Event streams one session may have open at once; one more gets 429.
    #[arg(long, default_value_t = 8)]
    pub max_subscribers: usize,
    /// Connections open at once; past it a new connection is closed at once, so the process stays
    /// under its file limit and `/health` keeps answering. The load test of 200 streams needs 400.
    #[arg(long, default_value_t = 1024)]
    pub max_connections: usize,
    /// Seconds a client may take to send a request's headers (a client trickling a byte a second
    /// is cut off).
    #[arg(long, default_value_t = 10)]
    pub header_timeout_s: u64,
    /// Sessions one client address may create per minute (a burst of as many, then one per
    /// 60 / this seconds); more get 429 with Retry-After.
    #[arg(long, default_value_t = 30, value_parser = RangedU64ValueParser::<u32>::new().range(1..))]
    pub sessions_per_minute: u32,
    /// Pushes one client address may send per second (Sensor Logger sends a few; a burst of twice
    /// as many is allowed); more get 429 with Retry-After. Every stream of a load test comes from
    /// one loopback address, so a load test raises it.
    #[arg(long, default_value_t = 100, value_parser = RangedU64ValueParser::<u32>::new().range(1..))]
    pub pushes_per_second: u32,
    /// An origin (such as `https://example.org`) whose pages may call the API cross-origin; by
    /// default only the server's own pages can.
    #[arg(long)]
    pub allow_origin: Option<String>,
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

    pub fn header_timeout(&self) -> Duration {
        Duration::from_secs(self.header_timeout_s)
    }
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self::parse_from(["serve"])
    }
}
