//! Descriptions from any OpenAI-compatible server (`--describe-backend openai --base-url URL
//! --model NAME`): the facts measured from the codes, asked as text (the `facts_prompt` route of
//! `eval describe`), so the language model can live elsewhere and scale apart from the relay.
//! Plain `http://` only: a TLS endpoint goes behind a local proxy.

use std::time::Instant;

use axum::body::Bytes;
use axum::http::{Request, StatusCode, Uri, header};
use ego4o_language::generate::Stop;
use http_body_util::{BodyExt, Full, Limited};
use hyper_util::client::legacy::Client;
use hyper_util::client::legacy::connect::HttpConnector;
use hyper_util::rt::TokioExecutor;
use serde_json::{Value, json};

/// Largest answer read from the other server.
const MAX_ANSWER_BYTES: usize = 1 << 20;

pub struct OpenAiClient {
    client: Client<HttpConnector, Full<Bytes>>,
    endpoint: Uri,
    model: String,
}

/// What the other server answered.
pub struct Completion {
    pub text: String,
    pub tokens: usize,
    pub stop: Stop,
}

impl OpenAiClient {
    /// `base_url` as OpenAI names it, the part before `/chat/completions`
    /// (`http://host:port/v1`).
    pub fn new(base_url: &str, model: String) -> Result<Self, String> {
        let endpoint: Uri = format!("{}/chat/completions", base_url.trim_end_matches('/')).parse().map_err(|e| format!("--base-url {base_url}: {e}"))?;
        if endpoint.scheme_str() != Some("http") || endpoint.host().is_none() {
            return Err(format!("--base-url {base_url}: give an http://host:port/v1 URL (put a TLS endpoint behind a local proxy)"));
        }
        let client = Client::builder(TokioExecutor::new()).build_http();
        Ok(Self { client, endpoint, model })
    }

    pub fn model(&self) -> &str {
        &self.model
    }

    /// The answer to one user turn, greedy, within `max_tokens` and by `deadline`.
    pub async fn complete(&self, question: String, max_tokens: usize, deadline: Instant) -> Result<Completion, String> {
        let body = json!({
            "model": self.model,
            "messages": [{ "role": "user", "content": question }],
            "max_tokens": max_tokens,
            "temperature": 0,
        });
        let request = Request::post(self.endpoint.clone())
            .header(header::CONTENT_TYPE, "application/json")
            .body(Full::new(Bytes::from(body.to_string())))
            .map_err(|e| e.to_string())?;
        let exchange = async {
            let response = self.client.request(request).await.map_err(|e| format!("{}: {e}", self.endpoint))?;
            let status = response.status();
            let body = Limited::new(response.into_body(), MAX_ANSWER_BYTES).collect().await.map_err(|e| format!("{}: {e}", self.endpoint))?.to_bytes();
            Ok::<_, String>((status, body))
        };
        let (status, body) = tokio::time::timeout_at(deadline.into(), exchange).await.map_err(|_| format!("{} did not answer in time", self.endpoint))??;
        if status != StatusCode::OK {
            return Err(format!("{} answered {status}: {}", self.endpoint, String::from_utf8_lossy(&body[..body.len().min(200)])));
        }
        parse_completion(&body).ok_or_else(|| format!("{} answered no chat completion", self.endpoint))
    }
}

fn parse_completion(body: &[u8]) -> Option<Completion> {
    let answer: Value = serde_json::from_slice(body).ok()?;
    let choice = answer.get("choices")?.get(0)?;
    let text = choice.get("message")?.get("content")?.as_str()?.to_string();
    let stop = if choice.get("finish_reason").and_then(Value::as_str) == Some("length") { Stop::TokenLimit } else { Stop::EndOfTurn };
    let tokens = answer.pointer("/usage/completion_tokens").and_then(Value::as_u64).unwrap_or(0) as usize;
    Some(Completion { text, tokens, stop })
}
