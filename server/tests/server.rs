//! The relay server over real TCP on an ephemeral port: sessions, pushes, server-sent events with
//! replay and lag, every error as JSON, static files with the content types browsers need.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use ego4o_server::{AppState, Delivery, Relay, ServerConfig, serve};
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt, AsyncWriteExt, BufReader};
use tokio::net::{TcpListener, TcpStream};

use tokio::time::timeout;

mod common;
use common::{PATIENCE, get, post, read_chunk, read_head, request};

async fn start(config: ServerConfig) -> SocketAddr {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(serve(listener, AppState::new(config)));
    addr
}

/// A session's id and its push and events paths, each with its key.
struct Session {
    id: String,
    push: String,
    events: String,
}

async fn create_session(addr: SocketAddr) -> Session {
    let reply = post(addr, "/api/sessions", b"").await;
    assert_eq!(reply.status, 201);
    let session = reply.json();
    let field = |name: &str| session[name].as_str().unwrap().to_owned();
    Session { id: field("id"), push: field("push"), events: field("events") }
}

/// A Sensor Logger push of `samples` wristmotion entries.
fn sensor_logger_push(message_id: u64, samples: u64) -> Value {
    let payload: Vec<Value> = (0..samples)
        .map(|sample| {
            json!({
                "name": "wristmotion",
                "time": 1_722_000_000_000_000_000u64 + (message_id * samples + sample) * 10_000_000,
                "values": {"accelerationX": 0.01, "accelerationY": -0.02, "accelerationZ": 0.5,
                           "quaternionW": 1.0, "quaternionX": 0, "quaternionY": 0, "quaternionZ": 0},
            })
        })
        .collect();
    json!({"messageId": message_id, "sessionId": "phone-session", "deviceId": "watch-1", "payload": payload})
}

async fn push(addr: SocketAddr, session: &Session, message: &Value) {
    let reply = post(addr, &session.push, message.to_string().as_bytes()).await;
    assert_eq!(reply.status, 200, "{}", String::from_utf8_lossy(&reply.body));
    assert_eq!(reply.json(), json!({"accepted": message["payload"].as_array().unwrap().len()}));
}

#[derive(Debug)]
struct SseEvent {
    id: Option<u64>,
    kind: Option<String>,
    data: Value,
}

struct EventStream {
    reader: BufReader<TcpStream>,
    unread: String,
}

impl EventStream {
    /// Opens a session's events path; when this returns the server has subscribed.
    async fn open(addr: SocketAddr, session: &Session, last_event_id: Option<u64>) -> EventStream {
        let path = &session.events;
        let mut stream = TcpStream::connect(addr).await.unwrap();
        let resume = last_event_id.map(|seq| format!("Last-Event-ID: {seq}\r\n")).unwrap_or_default();
        let head =
            format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\nAccept: text/event-stream\r\n{resume}\r\n");
        stream.write_all(head.as_bytes()).await.unwrap();
        let mut reader = BufReader::new(stream);
        let (status, headers) = timeout(PATIENCE, read_head(&mut reader)).await.unwrap();
        assert_eq!(status, 200);
        let content_type = headers.iter().find(|(name, _)| name == "content-type").map(|(_, value)| value.as_str());
        assert_eq!(content_type, Some("text/event-stream"));
        EventStream { reader, unread: String::new() }
    }

    /// The next event, skipping keep-alive comments.
    async fn next(&mut self) -> SseEvent {
        loop {
            if let Some(end) = self.unread.find("\n\n") {
                let block: String = self.unread.drain(..end + 2).collect();
                let (mut id, mut kind, mut data) = (None, None, None);
                for line in block.lines() {
                    match line.split_once(':') {
                        Some(("id", value)) => id = Some(value.trim().parse().unwrap()),
                        Some(("event", value)) => kind = Some(value.trim().to_owned()),
                        Some(("data", value)) => data = Some(serde_json::from_str(value.trim()).unwrap()),
                        _ => {}
                    }
                }
                if let Some(data) = data {
                    return SseEvent { id, kind, data };
                }
                continue;
            }
            let chunk = timeout(PATIENCE, read_chunk(&mut self.reader)).await.expect("an event in time");
            assert!(!chunk.is_empty(), "the event stream ended");
            self.unread.push_str(std::str::from_utf8(&chunk).unwrap());
        }
    }

    /// The next event, which must be the relayed push with sequence number `seq`.
    async fn expect_push(&mut self, seq: u64, sent: &Value) {
        let event = self.next().await;
        assert_eq!(event.kind, None);
        assert_eq!(event.id, Some(seq));
        let mut expected = sent.clone();
        expected["seq"] = json!(seq);
        assert_eq!(event.data, expected);
    }
}

#[tokio::test]
async fn health_counts_open_sessions() {
    let addr = start(ServerConfig::default()).await;
    let health = get(addr, "/health").await;
    assert_eq!(health.status, 200);
    let health = health.json();
    assert_eq!(health["status"], "ok");
    assert_eq!(health["sessions"], 0);
    assert!(health["uptimeS"].is_u64(), "{health}");
    create_session(addr).await;
    create_session(addr).await;
    assert_eq!(get(addr, "/health").await.json()["sessions"], 2);
}

#[tokio::test]
async fn a_new_session_names_its_urls() {
    let addr = start(ServerConfig::default()).await;
    let reply = post(addr, "/api/sessions", b"").await;
    assert_eq!(reply.status, 201);
    let session = reply.json();
    let id = session["id"].as_str().unwrap();
    assert!(id.len() >= 12, "{id}");
    assert!(id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_'), "{id}");
    let (push, events) = (session["push"].as_str().unwrap(), session["events"].as_str().unwrap());
    let push_key = push.strip_prefix(&format!("/api/push/{id}?key=")).unwrap();
    let view_key = events.strip_prefix(&format!("/api/events/{id}?key=")).unwrap();
    assert!(push_key.len() >= 12 && view_key.len() >= 12 && push_key != view_key, "{push} {events}");
    assert_ne!(create_session(addr).await.id, id);
}

#[tokio::test]
async fn pushes_reach_every_subscriber_in_order() {
    let addr = start(ServerConfig::default()).await;
    let session = create_session(addr).await;
    let mut first = EventStream::open(addr, &session, None).await;
    let mut second = EventStream::open(addr, &session, None).await;
    let messages: Vec<Value> = (0..5).map(|message_id| sensor_logger_push(message_id * 7, 10)).collect();
    for message in &messages {
        push(addr, &session, message).await;
    }
    for (seq, message) in (1..).zip(&messages) {
        first.expect_push(seq, message).await;
        second.expect_push(seq, message).await;
    }
}

#[tokio::test]
async fn the_sequence_number_is_the_servers() {
    let addr = start(ServerConfig::default()).await;
    let session = create_session(addr).await;
    let mut events = EventStream::open(addr, &session, None).await;
    let mut message = sensor_logger_push(3, 1);
    message["seq"] = json!(99);
    let error = post(addr, &session.push, message.to_string().as_bytes()).await.error(400);
    assert!(error.contains("seq is the relay's own field"), "{error}");
    message.as_object_mut().unwrap().remove("seq");
    push(addr, &session, &message).await;
    events.expect_push(1, &message).await;
}

#[tokio::test]
async fn last_event_id_replays_what_was_missed() {
    let addr = start(ServerConfig::default()).await;
    let session = create_session(addr).await;
    let messages: Vec<Value> = (0..6).map(|message_id| sensor_logger_push(message_id, 3)).collect();
    for message in &messages[..5] {
        push(addr, &session, message).await;
    }
    let mut events = EventStream::open(addr, &session, Some(2)).await;
    for seq in 3..=5 {
        events.expect_push(seq, &messages[seq as usize - 1]).await;
    }
    push(addr, &session, &messages[5]).await;
    events.expect_push(6, &messages[5]).await;
}

#[tokio::test]
async fn replay_from_before_the_buffer_reports_the_gap() {
    let addr = start(ServerConfig { buffer_messages: 4, ..ServerConfig::default() }).await;
    let session = create_session(addr).await;
    let messages: Vec<Value> = (0..10).map(|message_id| sensor_logger_push(message_id, 1)).collect();
    for message in &messages {
        push(addr, &session, message).await;
    }
    let mut events = EventStream::open(addr, &session, Some(1)).await;
    let lagged = events.next().await;
    assert_eq!(lagged.kind.as_deref(), Some("lagged"));
    // Kept: 7..=10; seen: 1; never to be seen: 2..=6.
    assert_eq!(lagged.data, json!({"skipped": 5}));
    for seq in 7..=10 {
        events.expect_push(seq, &messages[seq as usize - 1]).await;
    }
}

/// A relay on its own, for what is hard to time over TCP.
fn relay(config: ServerConfig) -> Arc<Relay> {
    Arc::new(Relay::new(&config))
}

fn assert_message(delivery: Option<Delivery>, seq: u64, data: &str) {
    match delivery {
        Some(Delivery::Message(message)) => assert_eq!((message.seq, &*message.data), (seq, data)),
        other => panic!("expected message {seq}, got {other:?}"),
    }
}

#[tokio::test]
async fn a_subscriber_that_falls_behind_is_told_and_continues() {
    let relay = relay(ServerConfig { buffer_messages: 4, ..ServerConfig::default() });
    let id = relay.create().unwrap().id;
    let mut subscription = relay.subscribe(&id, None).unwrap();
    for _ in 0..10 {
        relay.publish(&id, |seq| seq.to_string()).unwrap();
    }
    assert!(matches!(subscription.next().await, Some(Delivery::Lagged { skipped: 6 })));
    for seq in 7..=10 {
        assert_message(subscription.next().await, seq, &seq.to_string());
    }
    // Caught up, it waits (the yield lets it start waiting) and wakes for the next push.
    let waiting = tokio::spawn(async move { subscription.next().await });
    tokio::task::yield_now().await;
    relay.publish(&id, |_| "eleventh".into()).unwrap();
    assert_message(timeout(PATIENCE, waiting).await.unwrap().unwrap(), 11, "eleventh");
}

#[tokio::test]
async fn the_ring_also_keeps_to_its_byte_budget() {
    let relay = relay(ServerConfig { buffer_messages: 100, buffer_bytes: 10, ..ServerConfig::default() });
    let id = relay.create().unwrap().id;
    for seq in 1..=5 {
        relay.publish(&id, |_| format!("msg{seq}")).unwrap();
    }
    // Four bytes each: the last two fit in ten.
    let mut replay = relay.subscribe(&id, Some(0)).unwrap();
    assert!(matches!(replay.next().await, Some(Delivery::Lagged { skipped: 3 })));
    assert_message(replay.next().await, 4, "msg4");
    assert_message(replay.next().await, 5, "msg5");
    // One message over the budget is kept on its own.
    relay.publish(&id, |_| "a message of more than ten bytes".into()).unwrap();
    assert_message(replay.next().await, 6, "a message of more than ten bytes");
}

#[tokio::test]
async fn sessions_without_pushes_are_dropped_watched_or_not_and_their_streams_end() {
    let relay = relay(ServerConfig::default());
    let watched = relay.create().unwrap().id;
    relay.create().unwrap();
    let mut subscription = relay.subscribe(&watched, None).unwrap();
    assert_eq!(relay.drop_idle(Duration::from_secs(60)), 0);
    // Found by a hostile test: sessions held by idle event streams were never swept, so 256
    // watched sessions locked everyone else out.
    assert_eq!(relay.drop_idle(Duration::ZERO), 2);
    assert_eq!(relay.count(), 0);
    assert!(timeout(PATIENCE, subscription.next()).await.unwrap().is_none(), "the stream ends");
}

#[tokio::test]
async fn too_many_sessions_is_503() {
    let addr = start(ServerConfig { max_sessions: 2, ..ServerConfig::default() }).await;
    create_session(addr).await;
    create_session(addr).await;
    let error = post(addr, "/api/sessions", b"").await.error(503);
    assert!(error.contains("--max-sessions"), "{error}");
}

#[tokio::test]
async fn unknown_sessions_are_404() {
    let addr = start(ServerConfig::default()).await;
    let body = sensor_logger_push(1, 1).to_string();
    let error = post(addr, "/api/push/nosuchsession?key=x", body.as_bytes()).await.error(404);
    assert_eq!(error, "unknown session nosuchsession: create one with POST /api/sessions");
    let error = get(addr, "/api/events/nosuchsession?key=x").await.error(404);
    assert_eq!(error, "unknown session nosuchsession: create one with POST /api/sessions");
}

#[tokio::test]
async fn malformed_pushes_are_400_naming_the_field() {
    let addr = start(ServerConfig::default()).await;
    let session = create_session(addr).await;
    let path = session.push.clone();
    let entry = |time: Value, values: Value| json!({"name": "accelerometer", "time": time, "values": values});
    let push_of = |payload: Value| json!({"messageId": 1, "payload": payload}).to_string();
    let cases = [
        ("not json at all".to_owned(), "body is not JSON"),
        ("[1, 2]".to_owned(), "body must be a JSON object"),
        (json!({"payload": []}).to_string(), "messageId must be an integer"),
        (json!({"messageId": 1, "deviceId": 7, "payload": []}).to_string(), "deviceId must be a string"),
        (push_of(json!({"name": "x"})), "payload must be an array"),
        (push_of(json!(["x"])), "payload[0] must be an object"),
        (push_of(json!([entry(json!(1.5), json!({}))])), "payload[0].time must be an integer"),
        (
            push_of(json!([entry(json!(1), json!({})), entry(json!("2"), json!({}))])),
            "payload[1].time must be an integer",
        ),
        (push_of(json!([entry(json!(1), json!([0.1, 0.2]))])), "payload[0].values must be an object"),
    ];
    for (body, expected) in cases {
        let error = post(addr, &path, body.as_bytes()).await.error(400);
        assert!(error.starts_with(expected), "{expected:?} for {body}: got {error:?}");
    }
    // Nothing above reached the session.
    let mut events = EventStream::open(addr, &session, Some(0)).await;
    let valid = sensor_logger_push(1, 2);
    push(addr, &session, &valid).await;
    events.expect_push(1, &valid).await;
}

#[tokio::test]
async fn oversized_bodies_are_413_and_the_server_stays_up() {
    let addr = start(ServerConfig::default()).await;
    let session = create_session(addr).await;
    let mut huge = sensor_logger_push(1, 1).to_string();
    huge.insert_str(1, &format!("\"padding\":\"{}\",", "x".repeat(2 << 20)));
    let error = post(addr, &session.push, huge.as_bytes()).await.error(413);
    assert!(error.contains(&(1 << 20).to_string()), "{error}");
    assert_eq!(get(addr, "/health").await.json()["status"], "ok");
}

#[tokio::test]
async fn other_api_paths_and_methods_are_json_errors() {
    let addr = start(ServerConfig::default()).await;
    assert_eq!(get(addr, "/api/nothing/here").await.error(404), "not found");
    assert_eq!(get(addr, "/api/sessions").await.error(405), "method not allowed on this path");
}

#[tokio::test]
async fn a_server_without_its_models_says_so_for_descriptions_and_text() {
    let addr = start(ServerConfig::default()).await;
    let health = get(addr, "/health").await.json();
    assert!(health["describe"].is_null() && health["text"].is_null(), "{health}");
    assert!(post(addr, "/api/describe", br#"{"windows": []}"#).await.error(503).contains("not loaded"));
    assert!(post(addr, "/api/embed-text", br#"{"text": "hi"}"#).await.error(503).contains("not loaded"));
}

/// A fresh folder under the system's temporary one.
fn scratch_folder(name: &str) -> PathBuf {
    let folder = std::env::temp_dir().join(format!("ego4o-server-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).unwrap();
    folder
}

#[tokio::test]
async fn static_files_carry_the_types_browsers_need() {
    let www = scratch_folder("www");
    let pkg = scratch_folder("pkg");
    std::fs::write(www.join("index.html"), "<!doctype html><title>ego4o</title>").unwrap();
    std::fs::write(www.join("app.webmanifest"), "{}").unwrap();
    std::fs::write(www.join("main.js"), "export {};").unwrap();
    std::fs::write(pkg.join("ego4o_bg.wasm"), b"\0asm\x01\0\0\0").unwrap();
    std::fs::write(pkg.join("ego4o.mjs"), "export {};").unwrap();
    let addr = start(ServerConfig { www: www.clone(), pkg: pkg.clone(), ..ServerConfig::default() }).await;

    let index = get(addr, "/").await;
    assert_eq!((index.status, index.body.as_slice()), (200, b"<!doctype html><title>ego4o</title>".as_slice()));
    assert_eq!(index.header("content-type"), Some("text/html"));
    for (path, content_type) in [
        ("/app.webmanifest", "application/manifest+json"),
        ("/main.js", "text/javascript"),
        ("/pkg/ego4o_bg.wasm", "application/wasm"),
        ("/pkg/ego4o.mjs", "text/javascript"),
    ] {
        let reply = get(addr, path).await;
        assert_eq!((reply.status, reply.header("content-type")), (200, Some(content_type)), "{path}");
    }
    assert_eq!(get(addr, "/pkg/ego4o_bg.wasm").await.body, b"\0asm\x01\0\0\0");
    assert_eq!(get(addr, "/missing.html").await.error(404), "not found");
    assert_eq!(get(addr, "/pkg/missing.wasm").await.error(404), "not found");
    std::fs::remove_dir_all(www).unwrap();
    std::fs::remove_dir_all(pkg).unwrap();
}

#[tokio::test]
async fn pushing_and_watching_each_need_their_own_key() {
    let addr = start(ServerConfig::default()).await;
    let session = create_session(addr).await;
    let body = sensor_logger_push(1, 1).to_string();
    let id = &session.id;
    let view_key = session.events.rsplit_once("key=").unwrap().1;
    let push_key = session.push.rsplit_once("key=").unwrap().1;
    // Found by a hostile test: the id alone let anyone push and read.
    for path in [format!("/api/push/{id}"), format!("/api/push/{id}?key={view_key}")] {
        let error = post(addr, &path, body.as_bytes()).await.error(403);
        assert!(error.contains("use the push URL"), "{error}");
    }
    for path in [format!("/api/events/{id}"), format!("/api/events/{id}?key={push_key}")] {
        let error = get(addr, &path).await.error(403);
        assert!(error.contains("use the events URL"), "{error}");
    }
    let mut events = EventStream::open(addr, &session, None).await;
    let message = sensor_logger_push(2, 1);
    push(addr, &session, &message).await;
    events.expect_push(1, &message).await;
}

#[tokio::test]
async fn the_api_takes_json_from_its_own_pages_only() {
    let addr = start(ServerConfig { allow_origin: Some("https://partner.example".into()), ..ServerConfig::default() }).await;
    // Found by a hostile test: any content type was taken, so any page could post cross-origin
    // without a preflight.
    let error = request(addr, "POST", "/api/sessions", &[("Content-Type", "text/plain")], b"{}").await.error(415);
    assert!(error.contains("application/json"), "{error}");
    let foreign = [("Content-Type", "application/json"), ("Origin", "https://stranger.example")];
    assert!(request(addr, "POST", "/api/sessions", &foreign, b"").await.error(403).contains("cross-origin"));
    let own_origin = format!("http://{addr}");
    let own = [("Content-Type", "application/json"), ("Origin", own_origin.as_str())];
    assert_eq!(request(addr, "POST", "/api/sessions", &own, b"").await.status, 201);
    let partner = [("Content-Type", "application/json"), ("Origin", "https://partner.example")];
    let reply = request(addr, "POST", "/api/sessions", &partner, b"").await;
    assert_eq!((reply.status, reply.header("access-control-allow-origin")), (201, Some("https://partner.example")));
    let preflight = request(addr, "OPTIONS", "/api/sessions", &[("Origin", "https://partner.example")], b"").await;
    assert_eq!(preflight.status, 204);
    assert!(preflight.header("access-control-allow-headers").is_some_and(|h| h.contains("content-type")));
    assert_eq!(reply.header("x-content-type-options"), Some("nosniff"));
    assert_eq!(reply.header("referrer-policy"), Some("no-referrer"));
}

#[tokio::test]
async fn session_creation_and_pushes_are_rate_limited_per_address() {
    let addr = start(ServerConfig { sessions_per_minute: 3, pushes_per_second: 2, ..ServerConfig::default() }).await;
    let session = create_session(addr).await;
    create_session(addr).await;
    create_session(addr).await;
    // Found by a hostile test: 1,000 sessions in 0.6 s.
    let refused = post(addr, "/api/sessions", b"").await;
    assert!(refused.header("retry-after").is_some_and(|s| s.parse::<u64>().unwrap() >= 1));
    assert!(refused.error(429).contains("too many sessions"));
    let body = sensor_logger_push(1, 1).to_string();
    let statuses: Vec<u16> = futures_util::future::join_all((0..8).map(|_| post(addr, &session.push, body.as_bytes()))).await.iter().map(|r| r.status).collect();
    assert!(statuses.contains(&200) && statuses.contains(&429), "{statuses:?}");
}

#[tokio::test]
async fn a_session_takes_a_bounded_number_of_event_streams() {
    let addr = start(ServerConfig { max_subscribers: 2, ..ServerConfig::default() }).await;
    let session = create_session(addr).await;
    let _first = EventStream::open(addr, &session, None).await;
    let _second = EventStream::open(addr, &session, None).await;
    assert!(get(addr, &session.events).await.error(429).contains("--max-subscribers"));
}

#[tokio::test]
async fn slow_and_surplus_connections_cannot_freeze_the_server() {
    let addr = start(ServerConfig { max_connections: 8, header_timeout_s: 1, ..ServerConfig::default() }).await;
    // Found by a hostile test: connections trickling a byte a second stayed open for ever, and
    // enough of them made /health time out.
    let mut slow = TcpStream::connect(addr).await.unwrap();
    slow.write_all(b"GET /health HTTP/1.1\r\nHost: x\r\n").await.unwrap();
    let mut idle = Vec::new();
    for _ in 0..20 {
        idle.push(TcpStream::connect(addr).await.unwrap());
    }
    let mut rest = Vec::new();
    let closed = timeout(Duration::from_secs(5), slow.read_to_end(&mut rest)).await;
    assert!(closed.is_ok(), "a client that does not finish its headers is cut off");
    drop(idle);
    // The cap's surplus was closed at once and the idle ones time out: the server answers again.
    let answered = timeout(Duration::from_secs(5), async {
        loop {
            if let Ok(Ok(reply)) = timeout(Duration::from_millis(500), tokio::spawn(get(addr, "/health"))).await {
                break reply.status;
            }
        }
    });
    assert_eq!(answered.await.unwrap(), 200);
}

#[tokio::test]
async fn a_session_stores_what_was_sent_not_a_larger_rewrite() {
    let relay_config = ServerConfig { buffer_bytes: 4096, ..ServerConfig::default() };
    let addr = start(relay_config).await;
    let session = create_session(addr).await;
    // Found by a hostile test: numbers written 1e15 were re-serialised 3.8 times larger, past the
    // byte budget. The body is relayed as sent (line breaks as spaces).
    let body = "{\"messageId\": 1,\r\n \"payload\": [{\"name\": \"x\", \"time\": 1, \"values\": {\"a\": 1e15, \"b\": 1e15}}]}";
    let mut events = EventStream::open(addr, &session, None).await;
    assert_eq!(post(addr, &session.push, body.as_bytes()).await.status, 200);
    let event = events.next().await;
    assert_eq!(event.data["payload"][0]["values"]["a"], json!(1e15));
    assert_eq!(event.data["seq"], json!(1));
}

#[tokio::test]
async fn static_files_do_not_follow_links_out_of_their_folder() {
    let www = scratch_folder("www-links");
    let outside = scratch_folder("outside");
    std::fs::write(outside.join("secret.txt"), "private").unwrap();
    std::fs::write(www.join("index.html"), "<!doctype html><script type=\"importmap\">{}</script>").unwrap();
    std::os::unix::fs::symlink(outside.join("secret.txt"), www.join("linked.txt")).unwrap();
    std::os::unix::fs::symlink(&outside, www.join("linked-folder")).unwrap();
    let addr = start(ServerConfig { www: www.clone(), ..ServerConfig::default() }).await;
    assert_eq!(get(addr, "/linked.txt").await.error(404), "not found");
    assert_eq!(get(addr, "/linked-folder/secret.txt").await.error(404), "not found");
    assert_eq!(get(addr, "/linked%2Dfolder/secret.txt").await.error(404), "not found");
    let index = get(addr, "/").await;
    assert_eq!(index.status, 200);
    // The page's policy allows its inline import map by hash: SHA-256 of "{}".
    let policy = index.header("content-security-policy").unwrap();
    assert!(policy.contains("'sha256-RBNvo1WzZ4oRRq0W9+hknpT7T8If536DEMBg9hyq/4o='") && policy.contains("'wasm-unsafe-eval'"), "{policy}");
    std::fs::remove_dir_all(www).unwrap();
    std::fs::remove_dir_all(outside).unwrap();
}

#[tokio::test]
async fn mutated_sensor_logger_pushes_get_an_answer_and_never_break_a_session() {
    let addr = start(ServerConfig { pushes_per_second: 100_000, ..ServerConfig::default() }).await;
    let session = create_session(addr).await;
    let seed = sensor_logger_push(1, 4).to_string().into_bytes();
    // A small deterministic generator: flips, cuts, repeats and extreme numbers, as `fuzz` does
    // for the parsers.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move |below: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % below as u64) as usize
    };
    let mut accepted = 0;
    for _ in 0..300 {
        let mut body = seed.clone();
        for _ in 0..1 + next(3) {
            let at = next(body.len());
            match next(5) {
                0 => body[at] ^= 1 << next(8),
                1 => body.truncate(at),
                2 => {
                    let copy = body[at..(at + 40).min(body.len())].to_vec();
                    let repeats = copy.len() * (1 + next(50));
                    body.splice(at..at, copy.into_iter().cycle().take(repeats));
                }
                3 => {
                    let extreme: &[u8] = [b"1e308".as_slice(), b"-1", b"18446744073709551616", b"null", b"{\"seq\":"][next(5)];
                    body.splice(at..at, extreme.iter().copied());
                }
                _ => {
                    body.splice(at..at, std::iter::repeat_n(b'[', next(200)));
                }
            }
            if body.is_empty() {
                body.push(b'{');
            }
        }
        let reply = post(addr, &session.push, &body).await;
        assert!([200, 400, 413].contains(&reply.status), "status {} for {}", reply.status, String::from_utf8_lossy(&body));
        accepted += usize::from(reply.status == 200);
    }
    // The session still relays a good push to a new subscriber, in order after what was accepted.
    let mut events = EventStream::open(addr, &session, None).await;
    let good = sensor_logger_push(9, 2);
    push(addr, &session, &good).await;
    events.expect_push(accepted as u64 + 1, &good).await;
    assert_eq!(get(addr, "/health").await.json()["status"], "ok");
}
