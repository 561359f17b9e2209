//! `bench describe`: descriptions end to end through the server's `/api/describe`, one request at
//! a time, from the true codes of Bandai validation windows: milliseconds per description (p50,
//! p95), then per description of a fixed length (the turn held open to it), tokens per second,
//! and the server's resident memory with the model loaded. The server
//! is this repository's `serve` binary (built first), run as a child so its memory is its own.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use ego4o_language::describe::DESCRIPTION_TOKENS;
use serde::Serialize;
use serde_json::{Value, json};

use super::{machine, process_memory_bytes};
use crate::Result;
use crate::data::described::window_codes;
use crate::data::manifest::{DEFAULT_MANIFEST, Manifest, Part, Split};
use crate::eval::inputs::spread;
use crate::report::{command, table, write_report};
use crate::timing::latency;

#[derive(Clone, Debug, clap::Args)]
pub struct DescribeBenchOptions {
    /// Descriptions timed, each of a different window (after one untimed).
    #[arg(long, default_value_t = 20)]
    pub runs: usize,
    /// The token limit each request asks for.
    #[arg(long, default_value_t = DESCRIPTION_TOKENS)]
    pub max_tokens: usize,
    /// Then each window again, described in exactly this many tokens (the turn held open): the
    /// time of a description of that length, measured rather than extrapolated.
    #[arg(long, default_value_t = 30)]
    pub fixed_tokens: usize,
    #[arg(long, default_value = "weights/describe-cpu.safetensors")]
    pub embedding: PathBuf,
    #[arg(long, default_value = DEFAULT_MANIFEST)]
    pub manifest: PathBuf,
    #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
    pub prior: PathBuf,
    #[arg(long, default_value = "reports")]
    pub reports: PathBuf,
}

/// `reports/describe-speed.json`; its `speed` is also `reports/describe.json`'s.
#[derive(Clone, Debug, Serialize)]
pub struct DescribeSpeedReport {
    pub command: String,
    pub machine: String,
    pub speed: DescribeSpeed,
}

#[derive(Clone, Debug, Serialize)]
pub struct DescribeSpeed {
    /// Tokens generated over the time of the descriptions (prompt reading included).
    pub tokens_per_s: f64,
    /// One description through the endpoint, request sent to answer read.
    pub describe_ms_p50: f64,
    pub describe_ms_p95: f64,
    pub tokens_mean: f64,
    /// One description of exactly `fixed_length_tokens` tokens through the endpoint.
    pub fixed_length_tokens: usize,
    pub fixed_length_ms_p50: f64,
    pub fixed_length_ms_p95: f64,
    /// The server's peak resident memory after loading and describing (`VmHWM`).
    pub rss_bytes: u64,
    /// Its resident memory once loaded, before any request (`VmRSS`).
    pub rss_loaded_bytes: u64,
    pub load_s: f64,
    pub runs: usize,
    pub max_tokens: usize,
}

/// The `serve` child, stopped when dropped.
struct Server {
    child: Child,
    addr: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start_server(options: &DescribeBenchOptions) -> Result<(Server, f64)> {
    let status = Command::new("cargo").args(["build", "--release", "-p", "ego4o-server"]).status()?;
    if !status.success() {
        return Err("cargo build -p ego4o-server failed".into());
    }
    let started = Instant::now();
    let mut child = Command::new("target/release/serve")
        .args(["--addr", "127.0.0.1:0", "--describe-workers", "1", "--describe-max-tokens", &options.max_tokens.max(options.fixed_tokens).to_string()])
        .arg("--motion-embedding")
        .arg(&options.embedding)
        .arg("--prior")
        .arg(&options.prior)
        .stdout(Stdio::piped())
        .spawn()?;
    let stdout = child.stdout.take().ok_or("no stdout from serve")?;
    let mut server = Server { child, addr: String::new() };
    for line in BufReader::new(stdout).lines() {
        let line = line?;
        if let Some(url) = line.strip_prefix("listening on http://") {
            server.addr = url.trim().to_string();
            break;
        }
    }
    if server.addr.is_empty() {
        return Err("serve stopped before it listened (see its warnings above)".into());
    }
    Ok((server, started.elapsed().as_secs_f64()))
}

/// One `POST /api/describe` of at least `min_tokens` and at most `max_tokens` tokens, and its JSON
/// answer.
fn describe_request(addr: &str, codes: &[u32], min_tokens: usize, max_tokens: usize) -> Result<Value> {
    let body = json!({ "windows": [codes], "minTokens": min_tokens, "maxTokens": max_tokens }).to_string();
    let mut stream = TcpStream::connect(addr)?;
    stream.set_read_timeout(Some(Duration::from_secs(60)))?;
    write!(stream, "POST /api/describe HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}", body.len())?;
    let mut reply = String::new();
    stream.read_to_string(&mut reply)?;
    let (head, body) = reply.split_once("\r\n\r\n").ok_or("no HTTP reply")?;
    if !head.starts_with("HTTP/1.1 200") {
        return Err(format!("describe answered {head}: {body}").into());
    }
    Ok(serde_json::from_str(body)?)
}

/// One description of each window in turn, of `min_tokens` to `max_tokens` tokens: the time of
/// each (ms) and the tokens of all.
fn time_descriptions(addr: &str, windows: &[Vec<u32>], min_tokens: usize, max_tokens: usize) -> Result<(Vec<f64>, u64)> {
    let (mut samples, mut tokens) = (Vec::with_capacity(windows.len()), 0u64);
    for window in windows {
        let started = Instant::now();
        let answer = describe_request(addr, window, min_tokens, max_tokens)?;
        samples.push(started.elapsed().as_secs_f64() * 1000.0);
        tokens += answer["tokens"].as_u64().unwrap_or(0);
    }
    Ok((samples, tokens))
}

/// The server's memory line `field`, bytes.
fn memory_of(pid: u32, field: &str) -> Result<u64> {
    Ok(process_memory_bytes(&pid.to_string(), field).ok_or_else(|| format!("no {field} in /proc/{pid}/status"))?)
}

pub fn run(options: &DescribeBenchOptions) -> Result<DescribeSpeedReport> {
    let manifest = Manifest::load(&options.manifest)?;
    let prior = ego4o::prior::bundle::VqVaeBundle::from_bytes(&crate::data::read_file(&options.prior)?)?;
    let part = Part { dataset: "bandai".into(), split: Split::Val };
    let (set, _) = spread(manifest.scoring_windows(&part)?, part.to_string(), Some(options.runs + 1));
    let codes = window_codes(&set.windows, &prior)?;
    let (server, load_s) = start_server(options)?;
    let pid = server.child.id();
    let rss_loaded_bytes = memory_of(pid, "VmRSS:")?;
    describe_request(&server.addr, &codes[0], 0, options.max_tokens)?;
    let (samples, tokens) = time_descriptions(&server.addr, &codes[1..], 0, options.max_tokens)?;
    let (fixed_samples, fixed_tokens) = time_descriptions(&server.addr, &codes[1..], options.fixed_tokens, options.fixed_tokens)?;
    if fixed_tokens != (options.fixed_tokens * fixed_samples.len()) as u64 {
        return Err(format!("descriptions held to {} tokens came back with {fixed_tokens} in all", options.fixed_tokens).into());
    }
    let fixed = latency(fixed_samples).ok_or("no runs")?;
    let rss_bytes = memory_of(pid, "VmHWM:")?;
    drop(server);
    let total_s = samples.iter().sum::<f64>() / 1000.0;
    let runs = samples.len();
    let timing = latency(samples).ok_or("no runs")?;
    let speed = DescribeSpeed {
        tokens_per_s: tokens as f64 / total_s,
        describe_ms_p50: timing.median_ms,
        describe_ms_p95: timing.p95_ms,
        tokens_mean: tokens as f64 / runs as f64,
        fixed_length_tokens: options.fixed_tokens,
        fixed_length_ms_p50: fixed.median_ms,
        fixed_length_ms_p95: fixed.p95_ms,
        rss_bytes,
        rss_loaded_bytes,
        load_s,
        runs,
        max_tokens: options.max_tokens,
    };
    let report = DescribeSpeedReport { command: command("bench", "describe"), machine: machine(), speed };
    write_report(&options.reports, "describe-speed", &report, &markdown(&report))?;
    merge_into_describe_report(&options.reports, &report.speed)?;
    Ok(report)
}

/// Sets `speed` in `reports/describe.json`, which `eval describe` writes.
fn merge_into_describe_report(reports: &Path, speed: &DescribeSpeed) -> Result<()> {
    let path = reports.join("describe.json");
    let Ok(text) = std::fs::read_to_string(&path) else { return Ok(()) };
    let mut report: Value = serde_json::from_str(&text)?;
    report["speed"] = serde_json::to_value(speed)?;
    std::fs::write(&path, serde_json::to_string_pretty(&report)? + "\n")?;
    Ok(())
}

fn markdown(report: &DescribeSpeedReport) -> String {
    let s = &report.speed;
    let mib = |bytes: u64| format!("{:.0} MiB", bytes as f64 / (1u64 << 20) as f64);
    let rows = vec![
        vec!["one description, p50".into(), format!("{:.0} ms", s.describe_ms_p50)],
        vec!["one description, p95".into(), format!("{:.0} ms", s.describe_ms_p95)],
        vec!["tokens a description (mean)".into(), format!("{:.1}", s.tokens_mean)],
        vec!["tokens per second".into(), format!("{:.1}", s.tokens_per_s)],
        vec![format!("a description of exactly {} tokens, p50", s.fixed_length_tokens), format!("{:.0} ms", s.fixed_length_ms_p50)],
        vec![format!("a description of exactly {} tokens, p95", s.fixed_length_tokens), format!("{:.0} ms", s.fixed_length_ms_p95)],
        vec!["server memory once loaded (RSS)".into(), mib(s.rss_loaded_bytes)],
        vec!["server peak memory (VmHWM)".into(), mib(s.rss_bytes)],
        vec!["model load".into(), format!("{:.1} s", s.load_s)],
    ];
    format!(
        "# Description speed\n\n`{}` on {}: {} descriptions of Bandai validation windows (true codes), one at a time through `POST /api/describe` of the `serve` binary (one worker, at most {} tokens; then each again in exactly {} tokens).\n\n{}",
        report.command,
        report.machine,
        s.runs,
        s.max_tokens,
        s.fixed_length_tokens,
        table(&["measure", "value"], &rows)
    )
}
