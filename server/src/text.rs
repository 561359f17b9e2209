//! Sentence features of text for the capture's text token (all-MiniLM-L6-v2, 384 numbers of unit
//! length), so a page can hand a description to the capture without downloading MiniLM:
//!
//! - `POST /api/embed-text` `{"text": "..."}` (at most [`MOST_TEXT_CHARS`] characters) answers
//!   `{feature, model, ms}`; bounded like descriptions (`--describe-workers` at a time, then
//!   `--describe-queue`, then 429 with Retry-After).
//! - Each `/api/describe` answer carries `feature`, its own text's feature (null where this
//!   server has no text encoder), computed once the description is made (outside the gate: each
//!   follows one admitted description, and takes milliseconds).

use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use axum::Json;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::rejection::BytesRejection;
use axum::http::StatusCode;
use ego4o_text::TextEncoder;
use serde::{Deserialize, Serialize};

use crate::AppState;
use crate::config::ServerConfig;
use crate::error::ApiError;
use crate::gate::Gate;
use crate::push::json_body;

/// Longer texts are refused: a description is a sentence or two, and the forward's cost grows
/// with the square of the length.
pub const MOST_TEXT_CHARS: usize = 1000;

const RETRY_AFTER: Duration = Duration::from_secs(1);

/// The model `/api/embed-text` and `/health` name.
pub const MODEL_NAME: &str = "all-MiniLM-L6-v2";

/// Whether this server gives text features.
pub enum TextFeatures {
    Ready(Arc<TextEmbedder>),
    /// Why not, as `/api/embed-text` answers it (503).
    Unavailable(String),
}

impl TextFeatures {
    pub fn load(config: &ServerConfig) -> Self {
        match TextEncoder::load(&config.text_model) {
            Ok(encoder) => Self::Ready(Arc::new(TextEmbedder {
                encoder: Mutex::new(encoder),
                gate: Gate::new(config.describe_workers, config.describe_queue),
                timeout: config.describe_timeout(),
            })),
            Err(why) => Self::Unavailable(format!("text features are unavailable on this server: {why} (scripts/setup fetches MiniLM)")),
        }
    }

    pub fn model_name(&self) -> Option<&'static str> {
        matches!(self, Self::Ready(_)).then_some(MODEL_NAME)
    }

    /// The feature of a text this server generated, outside the gate (the generation's own turn
    /// bounds it); `None` without an encoder or for an empty text.
    pub async fn feature_of_own_text(&self, text: &str) -> Option<Vec<f32>> {
        let Self::Ready(embedder) = self else { return None };
        let (embedder, text) = (embedder.clone(), text.to_string());
        tokio::task::spawn_blocking(move || embedder.feature(&text).ok()).await.ok().flatten()
    }
}

pub struct TextEmbedder {
    /// One burn module is not run from two threads at once.
    encoder: Mutex<TextEncoder>,
    gate: Gate,
    timeout: Duration,
}

impl TextEmbedder {
    fn feature(&self, text: &str) -> ego4o_text::Result<Vec<f32>> {
        let encoder = self.encoder.lock().unwrap_or_else(PoisonError::into_inner);
        let mut features = encoder.sentence_features(&[text])?;
        Ok(features.pop().unwrap_or_default())
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EmbedBody {
    text: String,
}

#[derive(Serialize)]
pub struct EmbedAnswer {
    feature: Vec<f32>,
    model: &'static str,
    ms: u64,
}

/// `POST /api/embed-text`.
pub async fn embed_text(State(state): State<AppState>, body: Result<Bytes, BytesRejection>) -> Result<Json<EmbedAnswer>, ApiError> {
    let embedder = match state.text.as_ref() {
        TextFeatures::Ready(embedder) => embedder.clone(),
        TextFeatures::Unavailable(why) => return Err(ApiError::new(StatusCode::SERVICE_UNAVAILABLE, why.clone())),
    };
    let request: EmbedBody = json_body(&state, body)?;
    let length = request.text.chars().count();
    if length > MOST_TEXT_CHARS {
        return Err(ApiError::new(StatusCode::BAD_REQUEST, format!("the text has {length} characters; this server reads at most {MOST_TEXT_CHARS}")));
    }
    if request.text.trim().is_empty() {
        return Err(ApiError::new(StatusCode::BAD_REQUEST, "the text is empty"));
    }
    let started = Instant::now();
    let ticket = embedder.gate.admit().map_err(|_| ApiError::too_many("text feature requests waiting (--describe-queue)", RETRY_AFTER))?;
    let turn = embedder.gate.turn_by(ticket, started + embedder.timeout).await.map_err(|no_worker| ApiError::no_worker(no_worker, embedder.timeout))?;
    let feature = tokio::task::spawn_blocking(move || {
        let _turn = turn;
        embedder.feature(&request.text)
    })
    .await
    .map_err(|e| ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?
    .map_err(|e| ApiError::new(StatusCode::BAD_REQUEST, e.to_string()))?;
    Ok(Json(EmbedAnswer { feature, model: MODEL_NAME, ms: started.elapsed().as_millis() as u64 }))
}
