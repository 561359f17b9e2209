//! Latency statistics for benchmarks: median and 95th percentile of repeated runs.

use std::time::Instant;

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

/// `runs` timed calls of `work` after `warmup` untimed ones (at least one run).
pub fn time_runs(runs: usize, warmup: usize, mut work: impl FnMut()) -> Latency {
    for _ in 0..warmup {
        work();
    }
    let samples = (0..runs)
        .map(|_| {
            let started = Instant::now();
            work();
            started.elapsed().as_secs_f64() * 1000.0
        })
        .collect();
    latency(samples).expect("at least one run")
}
