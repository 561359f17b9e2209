//! Descriptions over real TCP: `/api/describe` from the codes of a real Bandai window (the
//! fixture the decoder tests read), streamed and not; `/v1/chat/completions`; bad codes and
//! bodies as JSON errors; a burst past the queue refused with 429 while the relay keeps
//! answering; a stream whose reader leaves stopping; and a second server describing through the first as its OpenAI-compatible
//! backend; `/api/embed-text` and the feature each description carries. Needs what scripts/setup
//! and `train describe` provide: models/ and weights/describe-cpu.safetensors.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use clap::Parser;
use ego4o_server::{AppState, Descriptions, MOST_TEXT_CHARS, ServerConfig, TextFeatures, serve};
use serde_json::{Value, json};
use tokio::io::{AsyncBufReadExt, AsyncWriteExt, BufReader};
use tokio::net::TcpListener;

mod common;
use common::{Reply, events_of, get, post};

fn repository() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A server with the given extra flags, its paths from the repository root.
fn config(flags: &[&str]) -> ServerConfig {
    let root = repository();
    let path = |p: &str| root.join(p).display().to_string();
    let mut arguments = vec!["serve".to_string(), "--www".into(), path("www"), "--pkg".into(), path("pkg")];
    for (flag, file) in [("--prior", "weights/vqvae-part_aware-cpu.bin"), ("--language-model", ego4o_language_model()), ("--motion-embedding", "weights/describe-cpu.safetensors"), ("--text-model", "models/all-MiniLM-L6-v2")] {
        arguments.extend([flag.to_string(), path(file)]);
    }
    arguments.extend(flags.iter().map(|f| f.to_string()));
    ServerConfig::parse_from(arguments)
}

fn ego4o_language_model() -> &'static str {
    "models/SmolLM2-135M-Instruct.Q4_1.gguf"
}

/// Starts a server on a runtime of its own, so it outlives the test that started it.
fn start_serving(config: ServerConfig) -> SocketAddr {
    let descriptions = Descriptions::load(&config);
    if let Descriptions::Unavailable(why) = &descriptions {
        panic!("{why}");
    }
    let text = TextFeatures::load(&config);
    if let TextFeatures::Unavailable(why) = &text {
        panic!("{why}");
    }
    let (sender, receiver) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let runtime = tokio::runtime::Runtime::new().unwrap();
        runtime.block_on(async move {
            let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
            sender.send(listener.local_addr().unwrap()).unwrap();
            serve(listener, AppState::with_models(config, descriptions, text)).await.unwrap();
        });
    });
    receiver.recv().unwrap()
}

/// The server with SmolLM2 loaded that the tests share: one worker, room for every test's
/// requests to wait, short answers.
fn local_server() -> SocketAddr {
    static SERVER: OnceLock<SocketAddr> = OnceLock::new();
    *SERVER.get_or_init(|| start_serving(config(&["--describe-workers", "1", "--describe-queue", "8", "--describe-max-tokens", "24"])))
}

/// The codes of a real window (Bandai's dataset-1 "call", normal style), as the capture gives
/// them.
fn window_codes() -> Vec<u32> {
    let fixture: Value = serde_json::from_str(&std::fs::read_to_string(repository().join("tests/fixtures/vqvae-decode-reference.json")).unwrap()).unwrap();
    fixture["codes"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap() as u32).collect()
}

async fn describe(addr: SocketAddr, body: &Value) -> Reply {
    post(addr, "/api/describe", body.to_string().as_bytes()).await
}

#[tokio::test]
async fn a_window_of_codes_is_described_with_its_facts_streamed_or_not() {
    let addr = local_server();
    let health = get(addr, "/health").await.json();
    assert!(health["describe"].as_str().unwrap().contains("SmolLM2"), "{health}");
    let codes = window_codes();
    let reply = describe(addr, &json!({ "windows": [codes] })).await;
    assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
    let answer = reply.json();
    let text = answer["text"].as_str().unwrap();
    assert!(text.split_whitespace().count() >= 3, "{answer}");
    assert_eq!(answer["facts"].as_array().unwrap().len(), 1);
    assert!(answer["facts"][0]["speed_m_s"].as_f64().unwrap() >= 0.0);
    assert!(["end_of_turn", "token_limit", "deadline"].contains(&answer["stop"].as_str().unwrap()));
    assert!(answer["tokens"].as_u64().unwrap() <= 24);
    assert!(answer["ms"].as_u64().unwrap() > 0);
    // Streamed: token events that make the same text (greedy, so the same answer), then done.
    let streamed = describe(addr, &json!({ "windows": [codes], "stream": true })).await;
    assert_eq!(streamed.header("content-type"), Some("text/event-stream"));
    let events = events_of(&streamed.body);
    let (last, pieces) = events.split_last().unwrap();
    assert_eq!(last.0.as_deref(), Some("done"), "{events:?}");
    let done: Value = serde_json::from_str(&last.1).unwrap();
    let joined: String = pieces.iter().map(|(kind, data)| {
        assert_eq!(kind.as_deref(), Some("token"));
        serde_json::from_str::<Value>(data).unwrap()["text"].as_str().unwrap().to_owned()
    }).collect();
    assert!(pieces.len() >= 2, "{events:?}");
    assert_eq!(joined.trim(), done["text"].as_str().unwrap());
    assert_eq!(done["text"], answer["text"]);
    // Two windows read as one longer motion, with the facts of each.
    let two = describe(addr, &json!({ "windows": [codes, codes], "maxTokens": 4 })).await.json();
    assert_eq!((two["facts"].as_array().unwrap().len(), two["tokens"].as_u64()), (2, Some(4)));
    // A floor on the length runs past the turn's close (a benchmark's fixed length).
    let floor = (answer["tokens"].as_u64().unwrap() + 3).min(24);
    let held = describe(addr, &json!({ "windows": [codes], "maxTokens": floor, "minTokens": floor })).await.json();
    assert_eq!((held["tokens"].as_u64(), held["stop"].as_str()), (Some(floor), Some("token_limit")), "{held}");
    // Each answer carries its own text's feature, the one /api/embed-text gives that text.
    let own = features(&answer["feature"]);
    assert_eq!(own.len(), 384);
    assert_eq!(features(&done["feature"]), own);
    let embedded = embed(addr, text).await.json();
    assert_eq!(features(&embedded["feature"]), own);
}

async fn embed(addr: SocketAddr, text: &str) -> Reply {
    post(addr, "/api/embed-text", json!({ "text": text }).to_string().as_bytes()).await
}

fn features(value: &Value) -> Vec<f32> {
    value.as_array().unwrap_or_else(|| panic!("not an array: {value}")).iter().map(|x| x.as_f64().unwrap() as f32).collect()
}

#[tokio::test]
async fn a_text_gets_its_unit_length_feature_and_bad_texts_are_refused() {
    let addr = local_server();
    assert_eq!(get(addr, "/health").await.json()["text"], "all-MiniLM-L6-v2");
    let walk = embed(addr, "a person walks forward").await.json();
    assert_eq!(walk["model"], "all-MiniLM-L6-v2");
    let walk = features(&walk["feature"]);
    let norm: f32 = walk.iter().map(|x| x * x).sum::<f32>().sqrt();
    assert!((norm - 1.0).abs() < 1e-4, "{norm}");
    let cosine = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f32>();
    let near = features(&embed(addr, "someone walking ahead").await.json()["feature"]);
    let far = features(&embed(addr, "waving the left hand").await.json()["feature"]);
    assert!(cosine(&walk, &near) > cosine(&walk, &far), "similar texts lie closer");
    assert!(embed(addr, "   ").await.error(400).contains("empty"));
    assert!(embed(addr, &"a".repeat(MOST_TEXT_CHARS + 1)).await.error(400).contains(&format!("at most {MOST_TEXT_CHARS}")));
    assert!(post(addr, "/api/embed-text", br#"{"text": "hi", "lang": "en"}"#).await.error(400).contains("lang"));
    assert!(post(addr, "/api/embed-text", br#"{"text": 3}"#).await.error(400).contains("body"));
}

#[tokio::test]
async fn bad_codes_and_bodies_are_json_errors_naming_the_problem() {
    let addr = local_server();
    let codes = window_codes();
    let mut out_of_range = codes.clone();
    out_of_range[5] = 512;
    let cases = [
        (json!({ "windows": [codes[..95]] }), "95 codes"),
        (json!({ "windows": [out_of_range] }), "outside"),
        (json!({ "windows": [] }), "0 windows"),
        (json!({ "windows": vec![codes.clone(); 5] }), "5 windows"),
        (json!({ "windows": [[-1]] }), "body"),
        (json!({ "windows": [codes], "maxTokens": 0 }), "maxTokens"),
        (json!({ "windows": [codes], "maxTokens": 4, "minTokens": 5 }), "minTokens 5"),
        (json!({ "codes": [codes] }), "unknown field"),
    ];
    for (body, expected) in cases {
        let error = describe(addr, &body).await.error(400);
        assert!(error.contains(expected), "{body}: {error}");
    }
    assert!(post(addr, "/api/describe", b"{\"windows\": [[1, 2").await.error(400).contains("body"));
    let huge = format!("{{\"windows\": [[{}]]}}", vec!["1"; 600_000].join(","));
    assert!(post(addr, "/api/describe", huge.as_bytes()).await.error(413).contains("--max-body-bytes"));
    let chat = post(addr, "/v1/chat/completions", json!({ "messages": [{ "role": "robot", "content": "hi" }] }).to_string().as_bytes()).await;
    assert!(chat.error(400).contains("role"));
    let long = json!({ "messages": [{ "role": "user", "content": "word ".repeat(1000) }] });
    assert!(post(addr, "/v1/chat/completions", long.to_string().as_bytes()).await.error(400).contains("at most 4000"));
}

#[tokio::test]
async fn the_language_model_answers_as_an_openai_chat_model() {
    let addr = local_server();
    let question = json!({ "model": "any", "messages": [{ "role": "user", "content": "Which planet is the largest in the solar system?" }], "max_tokens": 12, "temperature": 0 });
    let completion = post(addr, "/v1/chat/completions", question.to_string().as_bytes()).await.json();
    assert_eq!(completion["object"], "chat.completion");
    let content = completion["choices"][0]["message"]["content"].as_str().unwrap();
    assert!(content.contains("Jupiter"), "{completion}");
    assert!(completion["usage"]["completion_tokens"].as_u64().unwrap() <= 12);
    let mut streaming = question.clone();
    streaming["stream"] = json!(true);
    let events = events_of(&post(addr, "/v1/chat/completions", streaming.to_string().as_bytes()).await.body);
    assert_eq!(events.last().map(|(_, data)| data.as_str()), Some("[DONE]"));
    let streamed: String = events[..events.len() - 1]
        .iter()
        .map(|(_, data)| serde_json::from_str::<Value>(data).unwrap()["choices"][0]["delta"]["content"].as_str().unwrap_or_default().to_owned())
        .collect();
    assert_eq!(streamed, content);
}

#[tokio::test]
async fn a_stream_whose_reader_leaves_frees_the_worker() {
    // A server of its own with one worker, so the generation that is left holds the only one,
    // and a stream held open to 1,024 tokens: tens of seconds of work if it ran on.
    let addr = start_serving(config(&["--describe-workers", "1", "--describe-max-tokens", "1024", "--describe-timeout-s", "120"]));
    let codes = window_codes();
    let body = json!({ "windows": [codes], "minTokens": 1024, "maxTokens": 1024, "stream": true }).to_string();
    let mut stream = tokio::net::TcpStream::connect(addr).await.unwrap();
    let head = format!("POST /api/describe HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}", body.len());
    stream.write_all(head.as_bytes()).await.unwrap();
    let mut reader = BufReader::new(stream);
    let mut line = String::new();
    while !line.starts_with("event: token") {
        line.clear();
        assert!(reader.read_line(&mut line).await.unwrap() > 0, "the stream ended before its first piece");
    }
    drop(reader);
    // The next request waits for the worker for a piece or two of the stream left, not for the
    // rest of its 1,024 tokens (which would outlast the client's patience).
    let next = describe(addr, &json!({ "windows": [codes], "maxTokens": 1 })).await.json();
    let waited = next["ms"].as_u64().unwrap();
    assert!(waited < 8_000, "the next request took {waited} ms");
}

#[tokio::test]
async fn a_burst_past_the_queue_is_refused_at_once_and_nothing_hangs() {
    // A server of its own, so the other tests' requests neither fill its queue nor meet it full;
    // its deadline well inside the client's patience, so a slow machine cannot make a queued
    // request look hung.
    let addr = start_serving(config(&["--describe-workers", "1", "--describe-queue", "2", "--describe-timeout-s", "5"]));
    let body = json!({ "windows": [window_codes()], "maxTokens": 8 });
    let started = Instant::now();
    let requests: Vec<_> = (0..20).map(|_| tokio::spawn({
        let body = body.clone();
        async move { describe(addr, &body).await }
    })).collect();
    // The relay keeps answering meanwhile.
    let health = get(addr, "/health").await;
    assert_eq!(health.status, 200);
    let mut statuses = Vec::new();
    for request in requests {
        let reply = request.await.unwrap();
        if reply.status == 429 {
            assert!(reply.header("retry-after").is_some());
        }
        statuses.push(reply.status);
    }
    let described = statuses.iter().filter(|&&s| s == 200).count();
    let refused = statuses.iter().filter(|&&s| s == 429).count();
    // A queued request whose deadline passes before a worker frees is told so (503).
    let waited = statuses.iter().filter(|&&s| s == 503).count();
    assert_eq!(described + refused + waited, 20, "{statuses:?}");
    assert!(described >= 1 && refused >= 10, "one worker and two waiting: {statuses:?}");
    assert!(started.elapsed() < Duration::from_secs(60));
}

#[tokio::test]
async fn a_second_server_describes_through_the_first_as_its_openai_backend() {
    let first = local_server();
    let base_url = format!("http://{first}/v1");
    let second = start_serving(config(&["--describe-backend", "openai", "--base-url", &base_url, "--model", "SmolLM2-135M-Instruct"]));
    let answer = describe(second, &json!({ "windows": [window_codes()] })).await.json();
    assert!(answer["model"].as_str().unwrap().contains(&base_url), "{answer}");
    assert!(answer["text"].as_str().unwrap().split_whitespace().count() >= 3, "{answer}");
    assert_eq!(answer["facts"].as_array().unwrap().len(), 1);
}
