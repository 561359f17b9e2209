//! What every request passes: the API's origin and content-type rules (the CORS policy) and the
//! security headers of every response.

use std::sync::Arc;

use axum::extract::{Request, State};
use axum::http::header::{
    ACCESS_CONTROL_ALLOW_HEADERS, ACCESS_CONTROL_ALLOW_METHODS, ACCESS_CONTROL_ALLOW_ORIGIN, ACCESS_CONTROL_MAX_AGE, CONTENT_SECURITY_POLICY,
    CONTENT_TYPE, HOST, ORIGIN, REFERRER_POLICY, VARY, X_CONTENT_TYPE_OPTIONS, X_FRAME_OPTIONS,
};
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use base64::Engine;
use sha2::{Digest, Sha256};

use super::config::ServerConfig;
use super::error::ApiError;

/// Whether a request's `Origin` (absent for Sensor Logger and other apps) may use the API: this
/// server's own pages, or the one `--allow-origin`.
fn origin_allowed(headers: &HeaderMap, config: &ServerConfig) -> bool {
    let Some(origin) = headers.get(ORIGIN).and_then(|o| o.to_str().ok()) else { return true };
    let host = headers.get(HOST).and_then(|h| h.to_str().ok()).unwrap_or_default();
    let same_site = origin.strip_prefix("http://").or_else(|| origin.strip_prefix("https://")) == Some(host);
    same_site || config.allow_origin.as_deref() == Some(origin)
}

/// The API's rules: a cross-origin request from another site is 403 (a preflight gets no CORS
/// headers, so the browser stops there), and a POST must say its body is JSON (a cross-site form
/// or `text/plain` post, which browsers send without a preflight, is 415).
pub async fn api_requests(State(config): State<Arc<ServerConfig>>, request: Request, next: Next) -> Response {
    if !origin_allowed(request.headers(), &config) {
        let message = "cross-origin requests to the API are refused (the server's --allow-origin names the one site allowed)";
        return ApiError::new(StatusCode::FORBIDDEN, message).into_response();
    }
    let allowed_origin = config.allow_origin.as_deref().filter(|allowed| request.headers().get(ORIGIN).is_some_and(|o| o == allowed));
    let cors = |mut response: Response| {
        if let Some(origin) = allowed_origin.and_then(|o| HeaderValue::from_str(o).ok()) {
            let headers = response.headers_mut();
            headers.insert(ACCESS_CONTROL_ALLOW_ORIGIN, origin);
            headers.insert(VARY, HeaderValue::from_static("Origin"));
        }
        response
    };
    if request.method() == Method::OPTIONS {
        let mut response = StatusCode::NO_CONTENT.into_response();
        if allowed_origin.is_some() {
            let headers = response.headers_mut();
            headers.insert(ACCESS_CONTROL_ALLOW_METHODS, HeaderValue::from_static("GET, POST"));
            headers.insert(ACCESS_CONTROL_ALLOW_HEADERS, HeaderValue::from_static("content-type, last-event-id"));
            headers.insert(ACCESS_CONTROL_MAX_AGE, HeaderValue::from_static("600"));
        }
        return cors(response);
    }
    let json = request.headers().get(CONTENT_TYPE).and_then(|t| t.to_str().ok()).is_some_and(|t| t.trim_start().starts_with("application/json"));
    if request.method() == Method::POST && !json {
        let error = ApiError::new(StatusCode::UNSUPPORTED_MEDIA_TYPE, "send the body as Content-Type: application/json");
        return cors(error.into_response());
    }
    cors(next.run(request).await)
}

/// The headers every response carries.
#[derive(Clone)]
pub struct Headers {
    content_security_policy: HeaderValue,
}

impl Headers {
    /// The page's policy: its own scripts, styles, wasm and connections only (and the video file
    /// or camera stream the user picks for the image token), plus the inline
    /// import map of `index.html`, allowed by its hash, read when the server starts.
    pub fn for_site(config: &ServerConfig) -> Self {
        let index = std::fs::read_to_string(config.www.join("index.html")).unwrap_or_default();
        let import_map = inline_import_map(&index)
            .map(|map| format!(" 'sha256-{}'", base64::engine::general_purpose::STANDARD.encode(Sha256::digest(map.as_bytes()))))
            .unwrap_or_default();
        let policy = format!(
            "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'{import_map}; style-src 'self'; img-src 'self' data: blob:; media-src 'self' blob: mediastream:; \
             connect-src 'self'; worker-src 'self'; object-src 'none'; base-uri 'none'; frame-ancestors 'none'; form-action 'self'"
        );
        // Ours and ASCII; the fallback is only for the impossible case.
        let content_security_policy = HeaderValue::from_str(&policy).unwrap_or(HeaderValue::from_static("default-src 'self'"));
        Self { content_security_policy }
    }
}

/// The text of `<script type="importmap">...</script>`, exactly as the browser hashes it.
fn inline_import_map(html: &str) -> Option<&str> {
    let start = html.find("<script type=\"importmap\">")? + "<script type=\"importmap\">".len();
    let length = html[start..].find("</script>")?;
    Some(&html[start..start + length])
}

pub async fn security_headers(State(site): State<Headers>, request: Request, next: Next) -> Response {
    let mut response = next.run(request).await;
    let headers = response.headers_mut();
    headers.insert(X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    // Push and events URLs carry keys: no page may pass them on as a referrer.
    headers.insert(REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    headers.insert(X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    headers.insert(CONTENT_SECURITY_POLICY, site.content_security_policy);
    response
}
