//! The project's small server (binary `serve`, feature `serve`): it serves the web page and the
//! npm package, and relays Sensor Logger "HTTP Push" messages from a phone to the page.
//!
//! - `GET /health`: `{"status":"ok","sessions":n,"uptimeS":s}`
//! - `POST /api/sessions`: 201 `{"id","push","events"}`
//! - `POST /api/push/{id}`: a Sensor Logger body; 200 `{"accepted": entries}`
//! - `GET /api/events/{id}`: `text/event-stream`, one event per push (`id:` its `seq`),
//!   `Last-Event-ID` replay, `event: lagged` for a subscriber that fell too far behind
//!
//! Every error is JSON `{"error": "..."}`.

mod config;
mod error;
mod events;
mod push;
mod routes;
mod sessions;
mod static_files;

use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::StatusCode;
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use tokio::net::TcpListener;

use error::ApiError;

pub use config::ServerConfig;
pub use sessions::{Delivery, Message, Relay, Subscription, TooManySessions};

/// How often idle sessions are looked for; a session lives at most this much past its idle limit.
const SWEEP_EVERY: Duration = Duration::from_secs(5);

/// What every handler shares.
#[derive(Clone)]
pub struct AppState {
    pub relay: Arc<Relay>,
    pub config: Arc<ServerConfig>,
    pub started: Instant,
}

impl AppState {
    pub fn new(config: ServerConfig) -> Self {
        Self { relay: Arc::new(Relay::new(&config)), config: Arc::new(config), started: Instant::now() }
    }
}

/// The whole server: the API, then the static files for every other path.
pub fn router(state: AppState) -> Router {
    let static_files = static_files::static_routes(&state.config);
    routes::api_routes()
        .method_not_allowed_fallback(error::method_not_allowed)
        .layer(DefaultBodyLimit::max(state.config.max_body_bytes))
        .with_state(state.clone())
        .merge(static_files)
        .layer(middleware::from_fn_with_state(state.config.request_timeout(), time_limit))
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

/// Listens on `config.addr`, prints the URL, drops idle sessions every few seconds, and serves
/// until the process is stopped.
pub async fn run(config: ServerConfig) -> std::io::Result<()> {
    let listener = TcpListener::bind(config.addr).await?;
    for (folder, path) in [(&config.www, "/"), (&config.pkg, "/pkg/")] {
        if !folder.is_dir() {
            eprintln!("warning: {} does not exist; {path} will answer 404", folder.display());
        }
    }
    let state = AppState::new(config);
    let (relay, idle) = (state.relay.clone(), state.config.session_idle());
    tokio::spawn(async move {
        let mut sweep = tokio::time::interval(SWEEP_EVERY);
        loop {
            sweep.tick().await;
            relay.drop_idle(idle);
        }
    });
    println!("listening on http://{}", listener.local_addr()?);
    axum::serve(listener, router(state)).await
}
