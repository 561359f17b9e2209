//! The API: one line per route in [`api_routes`].

use axum::Json;
use axum::Router;
use axum::extract::State;
use axum::http::StatusCode;
use axum::routing::{any, get, post};
use serde_json::{Value, json};

use super::error::{self, ApiError};
use super::{AppState, events, push};

pub fn api_routes() -> Router<AppState> {
    Router::new()
        .route("/health", get(health))
        .route("/api/sessions", post(create_session))
        .route("/api/push/{id}", post(push::push))
        .route("/api/events/{id}", get(events::events))
        // Anything else under /api/ is a mistake to report in JSON, not a static file to look for.
        .route("/api/{*rest}", any(error::not_found))
}

async fn health(State(state): State<AppState>) -> Json<Value> {
    Json(json!({
        "status": "ok",
        "sessions": state.relay.count(),
        "uptimeS": state.started.elapsed().as_secs(),
    }))
}

async fn create_session(State(state): State<AppState>) -> Result<(StatusCode, Json<Value>), ApiError> {
    let id = state.relay.create().map_err(|full| {
        ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("all {} sessions are in use (--max-sessions); try again later", full.max),
        )
    })?;
    let urls = json!({ "id": id, "push": format!("/api/push/{id}"), "events": format!("/api/events/{id}") });
    Ok((StatusCode::CREATED, Json(urls)))
}
