//! The API: one line per route in [`api_routes`].

use axum::Json;
use axum::Router;
use axum::extract::{ConnectInfo, State};
use axum::http::StatusCode;
use axum::routing::{any, get, post};
use serde_json::{Value, json};

use super::error::{self, ApiError};
use super::{AppState, Peer, describe, events, push, text};

pub fn api_routes() -> Router<AppState> {
    Router::new()
        .route("/health", get(health))
        .route("/api/sessions", post(create_session))
        .route("/api/push/{id}", post(push::push))
        .route("/api/events/{id}", get(events::events))
        .route("/api/describe", post(describe::describe))
        .route("/v1/chat/completions", post(describe::chat_completions))
        .route("/api/embed-text", post(text::embed_text))
        .route("/v1/{*rest}", any(error::not_found))
        // Anything else under /api/ is a mistake to report in JSON, not a static file to look for.
        .route("/api/{*rest}", any(error::not_found))
}

async fn health(State(state): State<AppState>) -> Json<Value> {
    Json(json!({
        "status": "ok",
        "sessions": state.relay.count(),
        "uptimeS": state.started.elapsed().as_secs(),
        // The model that describes, or null where /api/describe answers 503.
        "describe": state.descriptions.model_name(),
        // The text encoder of /api/embed-text, or null where it answers 503.
        "text": state.text.model_name(),
    }))
}

/// 201 with the session's id and its two URLs, each with its key: the push URL for Sensor Logger,
/// the events URL for the page.
async fn create_session(State(state): State<AppState>, ConnectInfo(peer): ConnectInfo<Peer>) -> Result<(StatusCode, Json<Value>), ApiError> {
    state.creations.take(peer.ip()).map_err(|wait| ApiError::too_many("sessions created from this address", wait))?;
    let session = state.relay.create().map_err(|full| {
        ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("all {} sessions are in use (--max-sessions); try again later", full.max),
        )
    })?;
    let id = &session.id;
    let urls = json!({
        "id": id,
        "push": format!("/api/push/{id}?key={}", session.push_key),
        "events": format!("/api/events/{id}?key={}", session.view_key),
    });
    Ok((StatusCode::CREATED, Json(urls)))
}
