//! Benchmarks that back the README's speed claims; each writes `reports/<name>.json` and `.md`.
//!
//! `cargo run --release --features native --bin bench -- backends`: burn's Flex and NdArray CPU
//! backends on the shipped VQ-VAE (decode latency, a training step).
//! `cargo run --release --features native --bin bench -- capture`: capture of one window with and
//! without test-time optimisation, native and wasm (Node) in one run, package size, peak memory.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use clap::{Parser, Subcommand};
use ego4o::evaluation::report::{table, write_report};
use ego4o::evaluation::timing::{Latency, latency};
use ego4o::evaluation::wasm_bench::time_in_node;
use ego4o::models::capture::CaptureModel;
use ego4o::models::vqvae::{VqVae, VqVaeBundle};
use ego4o::optimisation::{OptimiseOptions, Refiner};
use ego4o::sensors::ImuWindow;
use ego4o::sensors::calibration::Calibration;
use ego4o::motion::representation::FEATURE_DIM;
use ego4o::motion::window::WINDOW_FRAMES;
use serde_json::json;

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    bench: Bench,
}

#[derive(Subcommand)]
enum Bench {
    /// Capture latency native and in wasm (builds `pkg/` with `scripts/build-wasm` first).
    Capture {
        #[arg(long, default_value_t = 50)]
        runs: usize,
        #[arg(long, default_value_t = 20)]
        optimised_runs: usize,
        /// L-BFGS iterations of the optimised runs (the library's default unless given).
        #[arg(long)]
        iterations: Option<usize>,
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
    },
    /// Flex against NdArray on the shipped part-aware VQ-VAE.
    Backends {
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        weights: PathBuf,
        #[arg(long, default_value_t = 50)]
        runs: usize,
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
    },
}

fn time_runs(runs: usize, warmup: usize, mut work: impl FnMut()) -> Latency {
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

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| info.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    format!("{cpu}, {} CPU threads available", std::thread::available_parallelism().map_or(0, |n| n.get()))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    match Cli::parse().bench {
        Bench::Backends { weights, runs, reports } => backends(&weights, runs, &reports),
        Bench::Capture { runs, optimised_runs, iterations, reports } => {
            capture(runs, optimised_runs, iterations.unwrap_or(OptimiseOptions::default().iterations), &reports)
        }
    }
}

/// Peak resident memory of this process (Linux `VmHWM`), bytes.
fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

#[derive(serde::Deserialize)]
struct Fixture {
    fps: f32,
    slots: String,
    acceleration: Vec<f32>,
    orientation: Vec<f32>,
}

fn side_json(plain: &Latency, optimised: &Latency, peak: Option<u64>) -> serde_json::Value {
    json!({
        "window_ms_median": plain.median_ms,
        "window_ms_p95": plain.p95_ms,
        "frame_ms_median": plain.median_ms / WINDOW_FRAMES as f64,
        "window_optim_ms_median": optimised.median_ms,
        "window_optim_ms_p95": optimised.p95_ms,
        "frame_optim_ms_median": optimised.median_ms / WINDOW_FRAMES as f64,
        "peak_memory_bytes": peak,
    })
}

fn capture(runs: usize, optimised_runs: usize, iterations: usize, reports: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let fixture: Fixture = serde_json::from_str(&std::fs::read_to_string("tests/fixtures/capture-reference.json")?)?;
    let window = ImuWindow::from_flat(fixture.fps, &fixture.slots, &fixture.acceleration, &fixture.orientation)?;
    // The f16 copies the package embeds, so both sides compute the same numbers (with other
    // weights, the line search of the optimised runs takes other steps).
    let model = CaptureModel::from_bytes(&std::fs::read("weights/encoder-cpu.f16.bin")?, &std::fs::read("weights/vqvae-part_aware-cpu.f16.bin")?)?;
    let refiner = Refiner::new(&model.prior);
    let options = OptimiseOptions { iterations, ..OptimiseOptions::default() };
    let capture_once = || model.capture(std::slice::from_ref(&window)).expect("capture").remove(0);
    let native_plain = time_runs(runs, 3, || {
        capture_once();
    });
    let native_optimised = time_runs(optimised_runs, 3, || {
        let capture = capture_once();
        refiner.refine(&capture, &window, &Calibration::default(), &options).expect("refine");
    });
    println!("native: {:.1} ms per window, {:.1} ms optimised", native_plain.median_ms, native_optimised.median_ms);
    let wasm = time_in_node(runs, optimised_runs, iterations)?;
    let (wasm_plain, wasm_optimised) = (latency(wasm.window_ms).ok_or("no wasm runs")?, latency(wasm.window_optim_ms).ok_or("no wasm runs")?);
    println!("wasm: {:.1} ms per window, {:.1} ms optimised", wasm_plain.median_ms, wasm_optimised.median_ms);
    let machine = machine();
    let (package_bytes, package_bytes_gzip) = (wasm.package_bytes, wasm.package_bytes_gzip);
    let report = json!({
        "machine": machine,
        "node": wasm.node,
        "window_frames": WINDOW_FRAMES,
        "slots": fixture.slots,
        "iterations": iterations,
        "runs": runs,
        "optimised_runs": optimised_runs,
        "native": side_json(&native_plain, &native_optimised, peak_memory_bytes()),
        "wasm": side_json(&wasm_plain, &wasm_optimised, Some(wasm.peak_rss_bytes)),
        "wasm_to_native_ratio": wasm_plain.median_ms / native_plain.median_ms,
        "wasm_to_native_ratio_optim": wasm_optimised.median_ms / native_optimised.median_ms,
        "package_bytes": package_bytes,
        "package_bytes_gzip": package_bytes_gzip,
        "wasm_bytes": wasm.wasm_bytes,
    });
    let row = |name: &str, plain: &Latency, optimised: &Latency| {
        vec![
            name.to_string(),
            format!("{:.1} / {:.1}", plain.median_ms, plain.p95_ms),
            format!("{:.2}", plain.median_ms / WINDOW_FRAMES as f64),
            format!("{:.1} / {:.1}", optimised.median_ms, optimised.p95_ms),
            format!("{:.2}", optimised.median_ms / WINDOW_FRAMES as f64),
        ]
    };
    let markdown = format!(
        "# Capture speed, native and wasm\n\nGenerated by `cargo run --release --features native --bin bench -- capture` on {machine}, Node {}.\n\
         One {WINDOW_FRAMES}-frame window ({}) through encoder and decoder, then with {iterations} L-BFGS iterations\n\
         (encoder included); {runs} and {optimised_runs} runs after 3 warm-up, one thread each, both with the\n\
         package's f16 copies of the weights, computed in f32 (native reads `weights/*.f16.bin`, wasm has them embedded).\n\n{}\n\
         wasm / native: {:.2} without optimisation, {:.2} with. npm package (its files; the wasm embeds the weights): {:.2} MB, {:.2} MB gzip.\n\
         Peak memory: native {:.0} MB (whole benchmark process), Node {:.0} MB (resident set).\n",
        wasm.node,
        fixture.slots,
        table(&["", "window ms (median / p95)", "ms per frame", "optimised window ms (median / p95)", "optimised ms per frame"], &[
            row("native", &native_plain, &native_optimised),
            row("wasm (Node)", &wasm_plain, &wasm_optimised),
        ]),
        wasm_plain.median_ms / native_plain.median_ms,
        wasm_optimised.median_ms / native_optimised.median_ms,
        package_bytes as f64 / 1e6,
        package_bytes_gzip as f64 / 1e6,
        peak_memory_bytes().unwrap_or(0) as f64 / 1e6,
        wasm.peak_rss_bytes as f64 / 1e6,
    );
    write_report(reports, "bench", &report, &markdown)?;
    println!("wrote {}", reports.join("bench.json").display());
    Ok(())
}

// NdArray is deprecated in burn 0.22; it is measured here because the design card names it.
#[allow(deprecated)]
fn backends(weights: &Path, runs: usize, reports: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let bytes = ego4o::read_file(weights)?;
    let mut rows = Vec::new();
    let mut results = serde_json::Map::new();
    for (name, device) in [("flex", Device::flex()), ("ndarray", Device::ndarray())] {
        let bundle = VqVaeBundle::from_bytes_on(&bytes, device.clone())?;
        let tokens = WINDOW_FRAMES / bundle.config.downsampling();
        let codes: Vec<u32> = (0..bundle.model.codebooks.len() * tokens).map(|i| (i * 37 % 500) as u32).collect();
        let decode = time_runs(runs, 5, || {
            bundle.decode_joints(&codes, tokens).expect("decode");
        });
        let train_device = device.autodiff();
        let mut model: VqVae = bundle.model.clone().to_device(&train_device).train();
        let mut optimizer = AdamConfig::new().init();
        let batch = 16;
        let input = Tensor::<3>::random(
            [batch, WINDOW_FRAMES, FEATURE_DIM],
            burn::tensor::Distribution::Normal(0.0, 1.0),
            &train_device,
        );
        let train_step = time_runs(runs.div_ceil(5), 2, || {
            let output = model.forward(input.clone());
            let loss = (output.reconstruction - input.clone()).abs().mean() + output.commitment;
            let grads = GradientsParams::from_grads(loss.backward(), &model);
            model = optimizer.step(1e-5, model.clone(), grads);
        });
        println!(
            "{name}: decode median {:.2} ms p95 {:.2} ms; train step (batch {batch}) median {:.1} ms",
            decode.median_ms, decode.p95_ms, train_step.median_ms
        );
        rows.push(vec![
            name.to_string(),
            format!("{:.2}", decode.median_ms),
            format!("{:.2}", decode.p95_ms),
            format!("{:.1}", train_step.median_ms),
            format!("{:.1}", train_step.p95_ms),
        ]);
        results.insert(name.into(), json!({ "decode_window": decode, "train_step_batch16": train_step }));
    }
    let machine = machine();
    let report = json!({ "machine": machine, "backends": results, "weights": weights.display().to_string() });
    let markdown = format!(
        "# CPU backends\n\nGenerated by `cargo run --release --features native --bin bench -- backends` on {machine}.\n\
         Decode: codes of one {WINDOW_FRAMES}-frame window to joints, {runs} runs after 5 warm-up. \
         Train step: forward, backward and Adam on a batch of 16 windows.\n\n{}",
        table(&["backend", "decode median (ms)", "decode p95 (ms)", "train step median (ms)", "train step p95 (ms)"], &rows)
    );
    write_report(reports, "backends", &report, &markdown)?;
    Ok(())
}
