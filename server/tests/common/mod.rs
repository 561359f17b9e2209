//! A client that speaks just enough HTTP/1.1 to read what the server sends, chunked or not.
//! Each test binary uses part of it.
#![allow(dead_code)]

use std::net::SocketAddr;
use std::time::Duration;

use serde_json::Value;
use tokio::io::{AsyncBufRead, AsyncBufReadExt, AsyncReadExt, AsyncWriteExt, BufReader};
use tokio::net::TcpStream;
use tokio::time::timeout;

/// Longest any single read from the server may take before the test fails.
pub const PATIENCE: Duration = Duration::from_secs(10);

pub struct Reply {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
}

impl Reply {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers.iter().find(|(key, _)| key.eq_ignore_ascii_case(name)).map(|(_, value)| value.as_str())
    }

    pub fn json(&self) -> Value {
        assert_eq!(self.header("content-type"), Some("application/json"), "status {}", self.status);
        serde_json::from_slice(&self.body).unwrap()
    }

    /// The `error` of a JSON error reply, after checking its status.
    pub fn error(&self, status: u16) -> String {
        assert_eq!(self.status, status, "{}", String::from_utf8_lossy(&self.body));
        self.json()["error"].as_str().unwrap().to_owned()
    }
}

/// Reads a status line and headers.
pub async fn read_head(reader: &mut (impl AsyncBufRead + Unpin)) -> (u16, Vec<(String, String)>) {
    let mut line = String::new();
    reader.read_line(&mut line).await.unwrap();
    let status = line.split(' ').nth(1).unwrap().parse().unwrap();
    let mut headers = Vec::new();
    loop {
        line.clear();
        reader.read_line(&mut line).await.unwrap();
        let line = line.trim_end();
        if line.is_empty() {
            return (status, headers);
        }
        let (name, value) = line.split_once(':').unwrap();
        headers.push((name.to_ascii_lowercase(), value.trim().to_owned()));
    }
}

/// One chunk of a chunked body; empty at its end.
pub async fn read_chunk(reader: &mut (impl AsyncBufRead + Unpin)) -> Vec<u8> {
    let mut size = String::new();
    reader.read_line(&mut size).await.unwrap();
    let size = usize::from_str_radix(size.trim(), 16).unwrap();
    let mut chunk = vec![0; size + 2];
    reader.read_exact(&mut chunk).await.unwrap();
    chunk.truncate(size);
    chunk
}

pub async fn request(addr: SocketAddr, method: &str, path: &str, headers: &[(&str, &str)], body: &[u8]) -> Reply {
    let stream = TcpStream::connect(addr).await.unwrap();
    let mut head =
        format!("{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: {}\r\n", body.len());
    for (name, value) in headers {
        head.push_str(&format!("{name}: {value}\r\n"));
    }
    head.push_str("\r\n");
    let (read, mut write) = stream.into_split();
    let mut sent = head.into_bytes();
    sent.extend_from_slice(body);
    // Written beside the read: a server may answer (413) before it has taken the whole body. The
    // write half is handed back, not dropped, so the connection is not half-closed meanwhile.
    let writer = tokio::spawn(async move {
        let _ = write.write_all(&sent).await;
        write
    });
    let reply = timeout(PATIENCE, read_reply(BufReader::new(read))).await.expect("reply in time");
    writer.abort();
    reply
}

pub async fn read_reply(mut reader: impl AsyncBufRead + Unpin) -> Reply {
    let (status, headers) = read_head(&mut reader).await;
    let mut reply = Reply { status, headers, body: Vec::new() };
    if reply.header("transfer-encoding") == Some("chunked") {
        loop {
            let chunk = read_chunk(&mut reader).await;
            if chunk.is_empty() {
                break;
            }
            reply.body.extend(chunk);
        }
    } else if let Some(length) = reply.header("content-length") {
        reply.body = vec![0; length.parse().unwrap()];
        reader.read_exact(&mut reply.body).await.unwrap();
    } else {
        reader.read_to_end(&mut reply.body).await.unwrap();
    }
    reply
}

pub async fn get(addr: SocketAddr, path: &str) -> Reply {
    request(addr, "GET", path, &[], b"").await
}

pub async fn post(addr: SocketAddr, path: &str, body: &[u8]) -> Reply {
    request(addr, "POST", path, &[("Content-Type", "application/json")], body).await
}


/// The events of a whole event-stream body: `(event, data)` in order.
pub fn events_of(body: &[u8]) -> Vec<(Option<String>, String)> {
    let text = std::str::from_utf8(body).unwrap();
    text.split("\n\n")
        .filter_map(|block| {
            let (mut kind, mut data) = (None, Vec::new());
            for line in block.lines() {
                match line.split_once(':') {
                    Some(("event", value)) => kind = Some(value.trim().to_owned()),
                    Some(("data", value)) => data.push(value.strip_prefix(' ').unwrap_or(value).to_owned()),
                    _ => {}
                }
            }
            (!data.is_empty()).then(|| (kind, data.join("\n")))
        })
        .collect()
}
