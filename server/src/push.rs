//! `POST /api/push/{id}`: a Sensor Logger "HTTP Push" body, validated, relayed to the session's
//! subscribers with its sequence number added.

use axum::Json;
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, PathRejection};
use axum::extract::{Path, State};
use axum::http::StatusCode;
use serde_json::{Map, Value, json};

use super::AppState;
use super::error::ApiError;

pub async fn push(
    State(state): State<AppState>,
    id: Result<Path<String>, PathRejection>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Json<Value>, ApiError> {
    let Path(id) = id?;
    // A wrong push URL is the likelier mistake, so it is reported before anything about the body.
    if !state.relay.contains(&id) {
        return Err(ApiError::unknown_session(&id));
    }
    let body = body.map_err(|rejection| body_error(rejection, state.config.max_body_bytes))?;
    let push = parse_push(&body).map_err(|message| ApiError::new(StatusCode::BAD_REQUEST, message))?;
    let Push { mut object, entries } = push;
    // The session's own count is the one subscribers go by.
    object.remove("seq");
    let object = Value::Object(object).to_string();
    // The object still has messageId and payload, so after its `{` come fields and `}`.
    let fields = &object[1..];
    state
        .relay
        .publish(&id, |seq| format!("{{\"seq\":{seq},{fields}"))
        .ok_or_else(|| ApiError::unknown_session(&id))?;
    Ok(Json(json!({ "accepted": entries })))
}

fn body_error(rejection: BytesRejection, max_body_bytes: usize) -> ApiError {
    if rejection.status() == StatusCode::PAYLOAD_TOO_LARGE {
        ApiError::new(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("body is larger than {max_body_bytes} bytes (the server's --max-body-bytes)"),
        )
    } else {
        ApiError::new(rejection.status(), rejection.body_text())
    }
}

/// A push that has the Sensor Logger shape: the object as sent and its number of payload entries.
struct Push {
    object: Map<String, Value>,
    entries: usize,
}

/// Checks the shape the page relies on; the error names the field that is wrong.
fn parse_push(body: &[u8]) -> Result<Push, String> {
    let value: Value = serde_json::from_slice(body).map_err(|error| format!("body is not JSON: {error}"))?;
    let Value::Object(object) = value else {
        return Err("body must be a JSON object".into());
    };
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
    let entries = payload.len();
    Ok(Push { object, entries })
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
