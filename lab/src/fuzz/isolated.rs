//! `fuzz run`: each target's cases in a child process (`fuzz worker`), which reports each case as
//! it starts and ends on its standard output. A child that dies mid-case has aborted on that case;
//! one silent past the hang limit is killed and counted hung; either way a new child goes on from
//! the next case. The child's peak resident memory is read from `/proc` as it runs.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use super::{Outcome, Target, TargetFigures};
use crate::Result;

/// A line of the worker's protocol.
pub fn started_line(case: u64) -> String {
    format!("start {case}")
}

pub fn finished_line(case: u64, outcome: Outcome, took: Duration) -> String {
    let outcome = match outcome {
        Outcome::Accepted => "accepted",
        Outcome::Refused => "refused",
        Outcome::Panicked => "panicked",
    };
    format!("done {case} {outcome} {}", took.as_secs_f64() * 1e3)
}

enum Line {
    Started(u64),
    Finished(u64, Outcome, Duration),
}

fn parse_line(line: &str) -> Option<Line> {
    let mut words = line.split_whitespace();
    match (words.next()?, words.next()?.parse().ok()?) {
        ("start", case) => Some(Line::Started(case)),
        ("done", case) => {
            let outcome = match words.next()? {
                "accepted" => Outcome::Accepted,
                "refused" => Outcome::Refused,
                _ => Outcome::Panicked,
            };
            let ms: f64 = words.next()?.parse().ok()?;
            Some(Line::Finished(case, outcome, Duration::from_secs_f64(ms / 1e3)))
        }
        _ => None,
    }
}

/// The peak resident memory of a running process, from `/proc/<pid>/status`.
fn peak_rss_bytes(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|line| line.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

fn spawn_worker(exe: &Path, root: &Path, target: Target, seed: u64, from: u64, cases: u64) -> Result<Child> {
    let target_name = target.key().replace('_', "-");
    Ok(Command::new(exe)
        .args(["worker", "--target", &target_name, "--seed", &seed.to_string(), "--from", &from.to_string(), "--to", &cases.to_string()])
        .arg("--root")
        .arg(root)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()?)
}

/// Cases `0..cases` of `target`, children of `exe` (the `fuzz` binary) reading seeds under `root`.
pub fn run_isolated(exe: &Path, root: &Path, target: Target, seed: u64, cases: u64, hang_after: Duration) -> Result<TargetFigures> {
    let mut figures = TargetFigures::default();
    let mut next = 0;
    while next < cases {
        let mut child = spawn_worker(exe, root, target, seed, next, cases)?;
        let pid = child.id();
        let stdout = child.stdout.take().ok_or("the worker has no standard output")?;
        let (send, receive) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(std::io::Result::ok) {
                if send.send(line).is_err() {
                    return;
                }
            }
        });
        let mut running: Option<u64> = None;
        loop {
            match receive.recv_timeout(hang_after) {
                Ok(line) => {
                    if let Some(rss) = peak_rss_bytes(pid) {
                        figures.peak_rss_bytes = Some(figures.peak_rss_bytes.unwrap_or(0).max(rss));
                    }
                    match parse_line(&line) {
                        Some(Line::Started(case)) => running = Some(case),
                        Some(Line::Finished(case, outcome, took)) => {
                            figures.count(case, outcome, took);
                            running = None;
                            next = case + 1;
                        }
                        None => {}
                    }
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    let _ = child.kill();
                    let _ = child.wait();
                    let case = running.unwrap_or(next);
                    figures.cases += 1;
                    figures.hangs += 1;
                    figures.findings.push(case);
                    next = case + 1;
                    break;
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    let status = child.wait()?;
                    if status.success() {
                        return Ok(figures);
                    }
                    if let Some(case) = running {
                        figures.cases += 1;
                        figures.aborts += 1;
                        figures.findings.push(case);
                        next = case + 1;
                    } else {
                        return Err(format!("the {} worker failed before its first case ({status})", target.key()).into());
                    }
                    break;
                }
            }
        }
    }
    Ok(figures)
}
