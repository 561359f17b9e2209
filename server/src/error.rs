//! Every error the server answers is JSON `{"error": "..."}` with a fitting status.

use std::time::Duration;

use axum::Json;
use axum::extract::rejection::PathRejection;
use axum::http::header::RETRY_AFTER;
use axum::http::{HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use serde_json::json;

use super::gate::NoWorker;
use super::sessions::{Refusal, Role};

#[derive(Debug)]
pub struct ApiError {
    status: StatusCode,
    message: String,
    /// Whole seconds for a Retry-After header.
    retry_after_s: Option<u64>,
}

impl ApiError {
    pub fn new(status: StatusCode, message: impl Into<String>) -> Self {
        Self { status, message: message.into(), retry_after_s: None }
    }

    pub fn message(&self) -> &str {
        &self.message
    }

    /// 429 for `what` over its rate, with how long to wait.
    pub fn too_many(what: &str, wait: Duration) -> Self {
        let seconds = wait.as_secs_f64().ceil().max(1.0) as u64;
        let message = format!("too many {what}; retry after {seconds} s");
        Self { retry_after_s: Some(seconds), ..Self::new(StatusCode::TOO_MANY_REQUESTS, message) }
    }

    /// 503 for a request admitted to a model whose workers stayed busy past `limit`, or 500 for
    /// a closed gate.
    pub fn no_worker(no_worker: NoWorker, limit: Duration) -> Self {
        match no_worker {
            NoWorker::Waited => Self::new(StatusCode::SERVICE_UNAVAILABLE, format!("no worker came free within {} s; try again", limit.as_secs())),
            NoWorker::Closed => Self::new(StatusCode::INTERNAL_SERVER_ERROR, "the model's workers are closed"),
        }
    }

    /// Why a request to session `id` is refused.
    pub fn refused(id: &str, refusal: Refusal) -> Self {
        match refusal {
            Refusal::Unknown => Self::unknown_session(id),
            Refusal::WrongKey(role) => {
                let url = match role {
                    Role::Push => "push",
                    Role::View => "events",
                };
                Self::new(StatusCode::FORBIDDEN, format!("wrong or missing key for session {id}: use the {url} URL the session was created with"))
            }
            Refusal::TooManySubscribers { max } => {
                let message = format!("session {id} already has {max} event streams open (--max-subscribers)");
                Self { retry_after_s: Some(5), ..Self::new(StatusCode::TOO_MANY_REQUESTS, message) }
            }
        }
    }

    pub fn unknown_session(id: &str) -> Self {
        Self::new(StatusCode::NOT_FOUND, format!("unknown session {id}: create one with POST /api/sessions"))
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut response = (self.status, Json(json!({ "error": self.message }))).into_response();
        if let Some(seconds) = self.retry_after_s {
            response.headers_mut().insert(RETRY_AFTER, HeaderValue::from(seconds));
        }
        response
    }
}

/// A path segment that is not valid percent-encoded UTF-8.
impl From<PathRejection> for ApiError {
    fn from(rejection: PathRejection) -> Self {
        Self::new(rejection.status(), rejection.body_text())
    }
}

pub async fn not_found() -> ApiError {
    ApiError::new(StatusCode::NOT_FOUND, "not found")
}

pub async fn method_not_allowed() -> ApiError {
    ApiError::new(StatusCode::METHOD_NOT_ALLOWED, "method not allowed on this path")
}
