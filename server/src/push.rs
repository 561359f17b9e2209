//! `POST /api/push/{id}?key=PUSH_KEY`: a Sensor Logger "HTTP Push" body, validated, relayed to the
//! session's subscribers with its sequence number added.

use axum::Json;
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, PathRejection};
use axum::extract::{ConnectInfo, Path, RawQuery, State};
use axum::http::StatusCode;
use serde::de::DeserializeOwned;
use serde_json::{Value, json};

use super::error::ApiError;
use super::sessions::Role;
use super::{AppState, Peer};

pub async fn push(
    State(state): State<AppState>,
    ConnectInfo(peer): ConnectInfo<Peer>,
    id: Result<Path<String>, PathRejection>,
    RawQuery(query): RawQuery,
    body: Result<Bytes, BytesRejection>,
) -> Result<Json<Value>, ApiError> {
    let Path(id) = id?;
    state.pushes.take(peer.ip()).map_err(|wait| ApiError::too_many("pushes from this address", wait))?;
    // A wrong push URL is the likelier mistake, so it is reported before anything about the body.
    state.relay.check(&id, Role::Push, super::key_of(query.as_deref())).map_err(|refusal| ApiError::refused(&id, refusal))?;
    let body = body.map_err(|rejection| body_error(rejection, state.config.max_body_bytes))?;
    let entries = parse_push(&body).map_err(|message| ApiError::new(StatusCode::BAD_REQUEST, message))?;
    // The body is relayed as it came (validated JSON, so valid UTF-8): a re-serialised one could
    // be several times larger (numbers such as 1e15), and the ring's budget counts what it keeps.
    // Line breaks in valid JSON lie outside strings, so spaces can stand in for them (an SSE
    // event's data may not hold a carriage return).
    let text = std::str::from_utf8(&body).map_err(|_| ApiError::new(StatusCode::BAD_REQUEST, "body is not UTF-8"))?;
    let fields = text.trim_start().strip_prefix('{').unwrap_or(text).replace(['\r', '\n'], " ");
    state
        .relay
        .publish(&id, |seq| format!("{{\"seq\":{seq},{fields}"))
        .ok_or_else(|| ApiError::unknown_session(&id))?;
    Ok(Json(json!({ "accepted": entries })))
}

pub(crate) fn body_error(rejection: BytesRejection, max_body_bytes: usize) -> ApiError {
    if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("body is larger than {max_body_bytes} bytes (the server's --max-body-bytes)"),
        )
    } else {
        ApiError::new(rejection.status(), rejection.body_text())
    }
}

/// A request's JSON body as `T`: 413 past `--max-body-bytes`, 400 naming what is wrong.
pub(crate) fn json_body<T: DeserializeOwned>(state: &AppState, body: Result<Bytes, BytesRejection>) -> Result<T, ApiError> {
    let body = body.map_err(|rejection| body_error(rejection, state.config.max_body_bytes))?;
    serde_json::from_slice(&body).map_err(|error| ApiError::new(StatusCode::BAD_REQUEST, format!("body: {error}")))
}

/// Checks the shape the page relies on and returns the number of payload entries; the error names
/// the field that is wrong.
fn parse_push(body: &[u8]) -> Result<usize, String> {
    let value: Value = serde_json::from_slice(body).map_err(|error| format!("body is not JSON: {error}"))?;
    let Value::Object(object) = value else {
        return Err("body must be a JSON object".into());
    };
    if object.contains_key("seq") {
        return Err("seq is the relay's own field (each session's count); leave it out".into());
    }
    if !object.get("messageId").is_some_and(is_integer) {
        return Err("messageId must be an integer".into());
    }
    for field in ["sessionId", "deviceId"] {
        if object.get(field).is_some_and(|value| !value.is_string()) {
            return Err(format!("{field} must be a string"));
        }
    }
    let Some(Value::Array(payload)) = object.get("payload") else {
        return Err("payload must be an array".into());
    };
    for (index, entry) in payload.iter().enumerate() {
        check_entry(entry).map_err(|problem| format!("payload[{index}]{problem}"))?;
    }
    Ok(payload.len())
}

/// One payload entry: `{"name": string, "time": integer ns, "values": {...}}`. The values are
/// relayed as they are: Sensor Logger sends text for some sensors (battery state, annotations),
/// and the page reads only the numbers it knows.
fn check_entry(entry: &Value) -> Result<(), String> {
    let Value::Object(entry) = entry else {
        return Err(" must be an object".into());
    };
    if !entry.get("name").is_some_and(Value::is_string) {
        return Err(".name must be a string".into());
    }
    if !entry.get("time").is_some_and(is_integer) {
        return Err(".time must be an integer (nanoseconds since the epoch)".into());
    }
    if !entry.get("values").is_some_and(Value::is_object) {
        return Err(".values must be an object".into());
    }
    Ok(())
}

fn is_integer(value: &Value) -> bool {
    value.is_i64() || value.is_u64()
}
