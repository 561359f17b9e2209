//! `GET /api/events/{id}?key=VIEW_KEY`: a session's messages as server-sent events, `id:` the
//! sequence number. The stream ends when the session is dropped.

use std::convert::Infallible;
use std::time::Duration;

use axum::extract::rejection::PathRejection;
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use futures_util::stream;

use super::AppState;
use super::error::ApiError;
use super::sessions::{Delivery, Role};

/// A comment this often keeps proxies and phones from closing a quiet stream.
const KEEP_ALIVE: Duration = Duration::from_secs(15);

pub async fn events(
    State(state): State<AppState>,
    id: Result<Path<String>, PathRejection>,
    RawQuery(query): RawQuery,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let Path(id) = id?;
    let refused = |refusal| ApiError::refused(&id, refusal);
    state.relay.check(&id, Role::View, super::key_of(query.as_deref())).map_err(refused)?;
    let after = last_event_id(&headers)?;
    let subscription = state.relay.subscribe(&id, after).map_err(refused)?;
    let events = stream::unfold(subscription, |mut subscription| async move {
        let delivery = subscription.next().await?;
        Some((Ok::<_, Infallible>(event(delivery)), subscription))
    });
    Ok(Sse::new(events).keep_alive(KeepAlive::new().interval(KEEP_ALIVE)).into_response())
}

fn event(delivery: Delivery) -> Event {
    match delivery {
        Delivery::Message(message) => Event::default().id(message.seq.to_string()).data(&*message.data),
        Delivery::Lagged { skipped } => Event::default().event("lagged").data(format!("{{\"skipped\":{skipped}}}")),
    }
}

/// The sequence number a reconnecting `EventSource` last saw; absent or empty means none.
fn last_event_id(headers: &HeaderMap) -> Result<Option<u64>, ApiError> {
    let Some(value) = headers.get("last-event-id") else {
        return Ok(None);
    };
    let text = value.to_str().unwrap_or_default().trim();
    if text.is_empty() {
        return Ok(None);
    }
    text.parse().map(Some).map_err(|_| {
        ApiError::new(StatusCode::BAD_REQUEST, "Last-Event-ID must be a sequence number (a non-negative integer)")
    })
}
