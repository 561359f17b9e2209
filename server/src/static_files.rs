//! The web page (`www/` at `/`) and the npm package (`pkg/` at `/pkg/`).

use axum::Router;
use axum::extract::Request;
use axum::handler::HandlerWithoutStateExt;
use axum::http::HeaderValue;
use axum::http::header::CONTENT_TYPE;
use axum::middleware::{self, Next};
use axum::response::Response;
use tower_http::services::ServeDir;

use super::config::ServerConfig;
use super::error;

pub fn static_routes(config: &ServerConfig) -> Router {
    let not_found = error::not_found.into_service();
    Router::new()
        .nest_service("/pkg", ServeDir::new(&config.pkg).fallback(not_found.clone()))
        .fallback_service(ServeDir::new(&config.www).fallback(not_found))
        .layer(middleware::from_fn(web_content_types))
}

/// The types browsers insist on (streaming wasm compilation, module scripts, the PWA manifest);
/// the extension table behind `ServeDir` calls `.mjs` `application/javascript`.
fn web_content_type(path: &str) -> Option<&'static str> {
    let extension = path.rsplit_once('.')?.1;
    match extension {
        "wasm" => Some("application/wasm"),
        "js" | "mjs" => Some("text/javascript"),
        "webmanifest" => Some("application/manifest+json"),
        _ => None,
    }
}

async fn web_content_types(request: Request, next: Next) -> Response {
    let content_type = web_content_type(request.uri().path());
    let mut response = next.run(request).await;
    if let Some(content_type) = content_type
        && response.status().is_success()
    {
        response.headers_mut().insert(CONTENT_TYPE, HeaderValue::from_static(content_type));
    }
    response
}
