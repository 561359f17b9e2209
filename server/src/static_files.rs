//! The web page (`www/` at `/`) and the npm package (`pkg/` at `/pkg/`).

use std::path::{Path, PathBuf};

use axum::Router;
use axum::extract::{Request, State};
use axum::handler::HandlerWithoutStateExt;
use axum::http::HeaderValue;
use axum::http::header::CONTENT_TYPE;
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use tower_http::services::ServeDir;

use super::config::ServerConfig;
use super::error;

pub fn static_routes(config: &ServerConfig) -> Router {
    let not_found = error::not_found.into_service();
    let roots = Roots { www: config.www.clone(), pkg: config.pkg.clone() };
    Router::new()
        .nest_service("/pkg", ServeDir::new(&config.pkg).fallback(not_found.clone()))
        .fallback_service(ServeDir::new(&config.www).fallback(not_found))
        .layer(middleware::from_fn(web_content_types))
        .layer(middleware::from_fn_with_state(roots, confined))
}

/// The two folders served.
#[derive(Clone)]
struct Roots {
    www: PathBuf,
    pkg: PathBuf,
}

/// Whether the file a request path names is reached without a symbolic link (one could point
/// anywhere on the machine) or a `..`.
fn inside(root: &Path, request_path: &str) -> bool {
    let decoded = percent_encoding::percent_decode_str(request_path).decode_utf8_lossy();
    let mut path = root.to_path_buf();
    for part in decoded.split('/').filter(|part| !part.is_empty() && *part != ".") {
        if part == ".." || part.contains('\\') {
            return false;
        }
        path.push(part);
        if std::fs::symlink_metadata(&path).is_ok_and(|meta| meta.file_type().is_symlink()) {
            return false;
        }
    }
    true
}

/// Answers 404 for a path that would leave its folder.
async fn confined(State(roots): State<Roots>, request: Request, next: Next) -> Response {
    let path = request.uri().path();
    let (root, rest) = match path.strip_prefix("/pkg/") {
        Some(rest) => (&roots.pkg, rest),
        None => (&roots.www, path),
    };
    if inside(root, rest) { next.run(request).await } else { error::not_found().await.into_response() }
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
