//! Latency statistics for benchmarks: median and 95th percentile of repeated runs.

use serde::Serialize;

#[derive(Clone, Debug, Serialize)]
pub struct Latency {
    pub median_ms: f64,
    pub p95_ms: f64,
    pub runs: usize,
}

/// Statistics of `samples` (milliseconds); `None` when there are none.
pub fn latency(mut samples: Vec<f64>) -> Option<Latency> {
    if samples.is_empty() {
        return None;
    }
    samples.sort_by(f64::total_cmp);
    let at = |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize];
    Some(Latency { median_ms: at(0.5), p95_ms: at(0.95), runs: samples.len() })
}
