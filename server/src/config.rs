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
    /// Where `/api/describe` gets descriptions: `local` (SmolLM2 and the trained motion
    /// embedding, loaded at start), `openai` (any OpenAI-compatible server at `--base-url`, asked
    /// with the facts measured from the codes), or `off`.
    #[arg(long, value_enum, default_value = "local")]
    pub describe_backend: DescribeBackend,
    /// The VQ-VAE whose codes are described (its decoder gives the facts of the motion).
    #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
    pub prior: PathBuf,
    /// SmolLM2's GGUF (scripts/fetch-language-model unpacks it).
    #[arg(long, default_value = ego4o_language::DEFAULT_MODEL)]
    pub language_model: PathBuf,
    /// The motion embedding E_M (`train describe`).
    #[arg(long, default_value = "weights/describe-cpu.safetensors")]
    pub motion_embedding: PathBuf,
    /// all-MiniLM-L6-v2's folder, for `/api/embed-text` and the feature of each description
    /// (scripts/fetch-text-model unpacks it).
    #[arg(long, default_value = ego4o_text::DEFAULT_MODEL_DIR)]
    pub text_model: PathBuf,
    /// The OpenAI-compatible base URL of `--describe-backend openai`, up to `/chat/completions`
    /// (`http://host:port/v1`).
    #[arg(long)]
    pub base_url: Option<String>,
    /// The model name sent to `--base-url`.
    #[arg(long, default_value = "SmolLM2-135M-Instruct")]
    pub model: String,
    /// Generations at a time (one per core by default).
    #[arg(long, default_value_t = cores(), value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    pub describe_workers: usize,
    /// Requests that may wait for a worker; more get 429 with Retry-After.
    #[arg(long, default_value_t = 4)]
    pub describe_queue: usize,
    /// Most tokens one description or chat completion may have (a request may ask for fewer).
    #[arg(long, default_value_t = 64, value_parser = RangedU64ValueParser::<usize>::new().range(1..=1024))]
    pub describe_max_tokens: usize,
    /// Seconds one description may take from its admission, waiting included; generation stops
    /// there and answers what it has.
    #[arg(long, default_value_t = 10, value_parser = RangedU64ValueParser::<u64>::new().range(1..=600))]
    pub describe_timeout_s: u64,
}

/// Where descriptions come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DescribeBackend {
    Local,
    #[value(name = "openai")]
    OpenAi,
    Off,
}

fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

impl ServerConfig {
    pub fn session_idle(&self) -> Duration {
        Duration::from_secs(self.session_idle_s)
    }

    pub fn request_timeout(&self) -> Duration {
        Duration::from_secs(self.request_timeout_s)
    }

    pub fn describe_timeout(&self) -> Duration {
        Duration::from_secs(self.describe_timeout_s)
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
