//! The two routes' bodies, answers and event streams.

use std::convert::Infallible;
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

use axum::Json;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::rejection::BytesRejection;
use axum::http::StatusCode;
use axum::response::sse::{Event, Sse};
use axum::response::{IntoResponse, Response};
use ego4o_language::chat::ChatRole;
use futures_util::stream;
use serde::Deserialize;
use serde_json::{Value, json};
use futures_util::StreamExt;
use tokio::sync::{mpsc, oneshot};

use super::{DescribeError, Describer, Description, Descriptions, RETRY_AFTER, finish_reason};
use crate::text::TextFeatures;
use crate::AppState;
use crate::error::ApiError;
use crate::push::json_body;

impl From<DescribeError> for ApiError {
    fn from(error: DescribeError) -> Self {
        match error {
            DescribeError::BadRequest(message) => ApiError::new(StatusCode::BAD_REQUEST, message),
            DescribeError::Busy => ApiError::too_many("description requests waiting (--describe-queue)", RETRY_AFTER),
            DescribeError::Waited(no_worker, limit) => ApiError::no_worker(no_worker, limit),
            DescribeError::Unsupported(message) => ApiError::new(StatusCode::SERVICE_UNAVAILABLE, message),
            DescribeError::Upstream(message) => ApiError::new(StatusCode::BAD_GATEWAY, message),
            DescribeError::Internal(message) => ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, message),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
struct DescribeBody {
    windows: Vec<Vec<u32>>,
    #[serde(default)]
    stream: bool,
    max_tokens: Option<usize>,
    min_tokens: Option<usize>,
}

fn describer(state: &AppState) -> Result<Arc<Describer>, ApiError> {
    match state.descriptions.as_ref() {
        Descriptions::Ready(describer) => Ok(describer.clone()),
        Descriptions::Unavailable(why) => Err(ApiError::new(StatusCode::SERVICE_UNAVAILABLE, why.clone())),
    }
}

/// What a streamed generation sends: pieces, then its end.
enum Streamed<T> {
    Piece(String),
    End(Result<T, ApiError>),
}

enum Phase<T> {
    Pieces(mpsc::UnboundedReceiver<String>, oneshot::Receiver<Result<T, ApiError>>),
    Ended,
}

/// Runs `job`, which sends its pieces of text to the sender of `pieces`, and streams them and
/// then its end as server-sent events. The pieces end when the job drops its sender, which it
/// does by finishing.
fn event_stream<T: Send + 'static>(
    job: impl Future<Output = Result<T, DescribeError>> + Send + 'static,
    pieces: mpsc::UnboundedReceiver<String>,
    events_of: impl Fn(Streamed<T>) -> Vec<Event> + Send + 'static,
) -> Response {
    let (send_end, end) = oneshot::channel();
    tokio::spawn(async move {
        // A reader that left no longer wants the end.
        let _ = send_end.send(job.await.map_err(ApiError::from));
    });
    let events = stream::unfold(Phase::Pieces(pieces, end), |phase| async move {
        match phase {
            Phase::Pieces(mut pieces, end) => match pieces.recv().await {
                Some(piece) => Some((Streamed::Piece(piece), Phase::Pieces(pieces, end))),
                None => {
                    let result = end.await.unwrap_or_else(|_| Err(ApiError::new(StatusCode::INTERNAL_SERVER_ERROR, "the generation ended without an answer")));
                    Some((Streamed::End(result), Phase::Ended))
                }
            },
            Phase::Ended => None,
        }
    });
    Sse::new(events.flat_map(move |item| stream::iter(events_of(item).into_iter().map(Ok::<_, Infallible>)))).into_response()
}

fn json_event(name: &str, value: &impl serde::Serialize) -> Event {
    Event::default().event(name).data(serde_json::to_string(value).unwrap_or_else(|e| json!({ "error": e.to_string() }).to_string()))
}

/// The description `job` makes, with its own text's feature for the capture's text token.
async fn with_feature(job: impl Future<Output = Result<Description, DescribeError>>, text: Arc<TextFeatures>) -> Result<Description, DescribeError> {
    let mut description = job.await?;
    description.feature = text.feature_of_own_text(&description.text).await;
    Ok(description)
}

/// `POST /api/describe`.
pub async fn describe(State(state): State<AppState>, body: Result<Bytes, BytesRejection>) -> Result<Response, ApiError> {
    let describer = describer(&state)?;
    let request: DescribeBody = json_body(&state, body)?;
    describer.check(&request.windows)?;
    let length = describer.lengths_allowed(request.max_tokens, request.min_tokens)?;
    let ticket = describer.admit()?;
    if !request.stream {
        let job = describer.describe(ticket, request.windows, length, None);
        return Ok(Json(with_feature(job, state.text.clone()).await?).into_response());
    }
    let (pieces, received) = mpsc::unbounded_channel();
    let job = with_feature(describer.describe(ticket, request.windows, length, Some(pieces)), state.text.clone());
    Ok(event_stream(job, received, |item| match item {
        Streamed::Piece(text) => vec![json_event("token", &json!({ "text": text }))],
        Streamed::End(Ok(description)) => vec![json_event("done", &description)],
        Streamed::End(Err(error)) => vec![json_event("error", &json!({ "error": error.message() }))],
    }))
}

#[derive(Deserialize)]
struct ChatMessage {
    role: String,
    content: Value,
}

/// What `/v1/chat/completions` reads; other OpenAI fields (temperature and the like) are
/// accepted and ignored: generation is greedy.
#[derive(Deserialize)]
struct ChatBody {
    messages: Vec<ChatMessage>,
    #[serde(default)]
    stream: bool,
    max_tokens: Option<usize>,
    max_completion_tokens: Option<usize>,
}

/// Characters a conversation may hold: the prompt is read before the deadline is first checked,
/// so its length bounds how long a request can hold a worker (about 1,000 tokens, seconds).
const MAX_CHAT_CHARS: usize = 4000;

fn chat_turns(messages: Vec<ChatMessage>) -> Result<Vec<(ChatRole, String)>, ApiError> {
    if messages.is_empty() {
        return Err(ApiError::new(StatusCode::BAD_REQUEST, "messages is empty"));
    }
    let length: usize = messages.iter().map(|m| m.content.as_str().map_or(0, |c| c.chars().count())).sum();
    if length > MAX_CHAT_CHARS {
        return Err(ApiError::new(StatusCode::BAD_REQUEST, format!("the messages hold {length} characters; this server reads at most {MAX_CHAT_CHARS}")));
    }
    messages
        .into_iter()
        .enumerate()
        .map(|(i, message)| {
            let role = match message.role.as_str() {
                "system" | "developer" => ChatRole::System,
                "user" => ChatRole::User,
                "assistant" => ChatRole::Assistant,
                other => return Err(ApiError::new(StatusCode::BAD_REQUEST, format!("messages[{i}].role {other:?}: system, user or assistant"))),
            };
            let Value::String(content) = message.content else {
                return Err(ApiError::new(StatusCode::BAD_REQUEST, format!("messages[{i}].content must be a string")));
            };
            Ok((role, content))
        })
        .collect()
}

/// `POST /v1/chat/completions`, OpenAI's shape.
pub async fn chat_completions(State(state): State<AppState>, body: Result<Bytes, BytesRejection>) -> Result<Response, ApiError> {
    let describer = describer(&state)?;
    let request: ChatBody = json_body(&state, body)?;
    let turns = chat_turns(request.messages)?;
    let max_tokens = describer.tokens_allowed(request.max_completion_tokens.or(request.max_tokens))?;
    let ticket = describer.admit()?;
    let created = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let id = format!("chatcmpl-{created}-{}", rand::random::<u32>());
    let model = describer.model.clone();
    if !request.stream {
        let generation = describer.chat(ticket, turns, max_tokens, None).await?;
        let completion = json!({
            "id": id,
            "object": "chat.completion",
            "created": created,
            "model": model,
            "choices": [{ "index": 0, "message": { "role": "assistant", "content": generation.text }, "finish_reason": finish_reason(generation.stop) }],
            "usage": { "prompt_tokens": generation.prompt_positions, "completion_tokens": generation.tokens.len(), "total_tokens": generation.prompt_positions + generation.tokens.len() },
        });
        return Ok(Json(completion).into_response());
    }
    let (pieces, received) = mpsc::unbounded_channel();
    let job = describer.chat(ticket, turns, max_tokens, Some(pieces));
    let chunk = move |delta: Value, finish: Option<&str>| {
        let chunk = json!({ "id": id, "object": "chat.completion.chunk", "created": created, "model": model, "choices": [{ "index": 0, "delta": delta, "finish_reason": finish }] });
        Event::default().data(chunk.to_string())
    };
    Ok(event_stream(job, received, move |item| match item {
        Streamed::Piece(text) => vec![chunk(json!({ "content": text }), None)],
        // OpenAI's streams end with a chunk that says why, then `[DONE]`.
        Streamed::End(Ok(generation)) => vec![chunk(json!({}), Some(finish_reason(generation.stop))), Event::default().data("[DONE]")],
        Streamed::End(Err(error)) => vec![Event::default().data(json!({ "error": { "message": error.message() } }).to_string()), Event::default().data("[DONE]")],
    }))
}
