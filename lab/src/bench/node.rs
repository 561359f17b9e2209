//! The wasm half of the speed figures: builds the npm package in `pkg/` (`scripts/build-wasm`)
//! and times its `MotionCapture`, with the embedded weights, in Node on the capture fixture
//! (`scripts/bench-wasm.mjs`), so every report that quotes a wasm time measured it the same way;
//! other benchmarks' Node halves run through [`run_in_node`].

use std::process::Command;

use serde::Deserialize;
use serde::de::DeserializeOwned;

use ego4o::{Error, Result};

/// What `scripts/bench-wasm.mjs` prints.
#[derive(Debug, Deserialize)]
pub struct WasmTimings {
    pub window_ms: Vec<f64>,
    pub window_optim_ms: Vec<f64>,
    pub peak_rss_bytes: u64,
    /// The files an install gets, raw and each gzipped (the wasm holds the weights).
    pub package_bytes: u64,
    pub package_bytes_gzip: u64,
    pub wasm_bytes: u64,
    pub node: String,
}

/// `runs` plain and `optimised_runs` optimised captures (at `iterations`) of the fixture window
/// in Node, after building the package.
pub fn time_in_node(runs: usize, optimised_runs: usize, iterations: usize) -> Result<WasmTimings> {
    run_in_node("scripts/bench-wasm.mjs", &[runs.to_string(), optimised_runs.to_string(), iterations.to_string()])
}

/// What the Node script `script` (given `args`) prints as one JSON object, after building the
/// package it times.
pub fn run_in_node<T: DeserializeOwned>(script: &str, args: &[String]) -> Result<T> {
    let failed = |what: &str, detail: String| Error::Model(format!("{what} failed: {detail}"));
    let status = Command::new("scripts/build-wasm").status().map_err(|e| failed("scripts/build-wasm", e.to_string()))?;
    if !status.success() {
        return Err(failed("scripts/build-wasm", status.to_string()));
    }
    let output = Command::new("node").arg(script).args(args).output().map_err(|e| failed("node", e.to_string()))?;
    if !output.status.success() {
        return Err(failed(&format!("node {script}"), String::from_utf8_lossy(&output.stderr).into_owned()));
    }
    serde_json::from_slice(&output.stdout).map_err(|e| failed(&format!("reading what {script} printed"), e.to_string()))
}
