//! The project's small server (binary `serve`): it serves the web page and the npm package,
//! relays Sensor Logger "HTTP Push" messages from a phone to the page, and describes motion.
//!
//! - `GET /health`: `{"status":"ok","sessions":n,"uptimeS":s}`
//! - `POST /api/sessions`: 201 `{"id","push","events"}`, each URL with its key
//! - `POST /api/push/{id}?key=PUSH_KEY`: a Sensor Logger body; 200 `{"accepted": entries}`
//! - `GET /api/events/{id}?key=VIEW_KEY`: `text/event-stream`, one event per push (`id:` its
//!   `seq`), `Last-Event-ID` replay, `event: lagged` for a subscriber that fell too far behind
//! - `POST /api/describe` and `POST /v1/chat/completions`: descriptions of motion codes, and the
//!   language model as an OpenAI-compatible chat model (see [`describe`])
//! - `POST /api/embed-text`: a text's feature for the capture's text token (see [`text`])
//!
//! Every error is JSON `{"error": "..."}`. What a stranger on the network can do is bounded: API
//! posts must be JSON and same-origin (or from `--allow-origin`), session creation and pushes are
//! rate-limited per client address, connections are capped and must send their headers in time,
//! sessions without pushes are dropped even while watched, and static files stay inside their
//! folders.

mod config;
mod describe;
mod error;
mod events;
mod gate;
mod guard;
mod limits;
mod push;
mod routes;
mod sessions;
mod static_files;
mod text;

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::{ConnectInfo, DefaultBodyLimit, Request, State};
use axum::http::StatusCode;
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::net::TcpListener;
use tokio::sync::Semaphore;
use tower::ServiceExt;

use error::ApiError;
use limits::RateLimit;

pub use config::{DescribeBackend, ServerConfig};
pub use describe::{Describer, Description, Descriptions, MOST_WINDOWS};
pub use text::{MOST_TEXT_CHARS, TextFeatures};
pub use sessions::{Delivery, Message, NewSession, Refusal, Relay, Role, Subscription, TooManySessions};

/// The client's address, as handlers read it (`ConnectInfo<Peer>`).
pub type Peer = SocketAddr;

/// How often idle sessions are looked for; a session lives at most this much past its idle limit.
const SWEEP_EVERY: Duration = Duration::from_secs(5);

/// What every handler shares.
#[derive(Clone)]
pub struct AppState {
    pub relay: Arc<Relay>,
    pub config: Arc<ServerConfig>,
    pub started: Instant,
    pub descriptions: Arc<Descriptions>,
    pub text: Arc<TextFeatures>,
    creations: Arc<RateLimit>,
    pushes: Arc<RateLimit>,
}

impl AppState {
    /// A server that neither describes nor gives text features (`/api/describe` and
    /// `/api/embed-text` answer 503 saying so).
    pub fn new(config: ServerConfig) -> Self {
        let descriptions = Descriptions::Unavailable("descriptions were not loaded on this server".into());
        Self::with_models(config, descriptions, TextFeatures::Unavailable("text features were not loaded on this server".into()))
    }

    pub fn with_models(config: ServerConfig, descriptions: Descriptions, text: TextFeatures) -> Self {
        let per_minute = f64::from(config.sessions_per_minute);
        let per_second = f64::from(config.pushes_per_second);
        Self {
            relay: Arc::new(Relay::new(&config)),
            creations: Arc::new(RateLimit::new(per_minute / 60.0, per_minute)),
            pushes: Arc::new(RateLimit::new(per_second, 2.0 * per_second)),
            config: Arc::new(config),
            started: Instant::now(),
            descriptions: Arc::new(descriptions),
            text: Arc::new(text),
        }
    }

    /// Drops idle sessions and the rate buckets of quiet addresses.
    pub fn sweep(&self) {
        self.relay.drop_idle(self.config.session_idle());
        self.creations.forget_full();
        self.pushes.forget_full();
    }
}

/// The `key` of a query string (`key=...`), or empty.
fn key_of(query: Option<&str>) -> &str {
    query.unwrap_or_default().split('&').find_map(|pair| pair.strip_prefix("key=")).unwrap_or_default()
}

/// The whole server: the API, then the static files for every other path.
pub fn router(state: AppState) -> Router {
    let static_files = static_files::static_routes(&state.config);
    routes::api_routes()
        .method_not_allowed_fallback(error::method_not_allowed)
        .layer(DefaultBodyLimit::max(state.config.max_body_bytes))
        .layer(middleware::from_fn_with_state(state.config.clone(), guard::api_requests))
        .with_state(state.clone())
        .merge(static_files)
        .layer(middleware::from_fn_with_state(state.config.request_timeout(), time_limit))
        .layer(middleware::from_fn_with_state(guard::Headers::for_site(&state.config), guard::security_headers))
}

/// Answers 408 when a response takes longer than the limit. Only the time to the response's head
/// counts, so an event stream, whose head comes at once, may stay open.
async fn time_limit(State(limit): State<Duration>, request: Request, next: Next) -> Response {
    match tokio::time::timeout(limit, next.run(request)).await {
        Ok(response) => response,
        Err(_) => {
            let message = format!("no response within {} s", limit.as_secs());
            ApiError::new(StatusCode::REQUEST_TIMEOUT, message).into_response()
        }
    }
}

/// Serves `state` on `listener` until the process is stopped: HTTP/1.1 connections up to
/// `--max-connections` (one more is closed at once), each with `--header-timeout-s` to send its
/// headers, the client's address given to the handlers; idle sessions swept every few seconds.
pub async fn serve(listener: TcpListener, state: AppState) -> std::io::Result<()> {
    let sweeper = state.clone();
    tokio::spawn(async move {
        let mut sweep = tokio::time::interval(SWEEP_EVERY);
        loop {
            sweep.tick().await;
            sweeper.sweep();
        }
    });
    let connections = Arc::new(Semaphore::new(state.config.max_connections));
    let header_timeout = state.config.header_timeout();
    let app = router(state);
    loop {
        let (stream, peer) = match listener.accept().await {
            Ok(accepted) => accepted,
            // Out of file descriptors, or a connection reset before it was taken: the server
            // goes on once some close.
            Err(error) => {
                eprintln!("accept: {error}");
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        // Over the cap the stream is dropped here, which closes it.
        let Ok(permit) = connections.clone().try_acquire_owned() else { continue };
        let app = app.clone();
        tokio::spawn(async move {
            let service = hyper::service::service_fn(move |mut request: Request<hyper::body::Incoming>| {
                request.extensions_mut().insert(ConnectInfo::<Peer>(peer));
                app.clone().oneshot(request)
            });
            let connection = hyper::server::conn::http1::Builder::new()
                .timer(TokioTimer::new())
                .header_read_timeout(header_timeout)
                .serve_connection(TokioIo::new(stream), service);
            // A client that goes away mid-request is no error of the server's.
            let _ = connection.await;
            drop(permit);
        });
    }
}

/// Listens on `config.addr`, prints the URL, and serves ([`serve`]).
pub async fn run(config: ServerConfig) -> std::io::Result<()> {
    let listener = TcpListener::bind(config.addr).await?;
    for (folder, path) in [(&config.www, "/"), (&config.pkg, "/pkg/")] {
        if !folder.is_dir() {
            eprintln!("warning: {} does not exist; {path} will answer 404", folder.display());
        }
    }
    let started = Instant::now();
    let (descriptions, text) = tokio::task::spawn_blocking({
        let config = config.clone();
        move || (Descriptions::load(&config), TextFeatures::load(&config))
    })
    .await
    .map_err(std::io::Error::other)?;
    match &descriptions {
        Descriptions::Ready(describer) => println!("describing with {} (loaded in {:.1} s)", describer.model(), started.elapsed().as_secs_f64()),
        Descriptions::Unavailable(why) => eprintln!("warning: {why}"),
    }
    match &text {
        TextFeatures::Ready(_) => println!("text features from {}", text::MODEL_NAME),
        TextFeatures::Unavailable(why) => eprintln!("warning: {why}"),
    }
    println!("listening on http://{}", listener.local_addr()?);
    serve(listener, AppState::with_models(config, descriptions, text)).await
}
