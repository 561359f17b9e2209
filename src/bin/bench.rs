//! Benchmarks that back the README's speed claims; each writes `reports/<name>.json` and `.md`.
//!
//! `cargo run --release --features native --bin bench -- backends`: burn's Flex and NdArray CPU
//! backends on the shipped VQ-VAE (decode latency, a training step).
//! `cargo run --release --features native --bin bench -- capture`: capture of one window with and
//! without test-time optimisation, native and wasm (Node) in one run, package size, peak memory.
//! `cargo run --release --features native --bin bench -- roofline`: the matrix products of one
//! window and the vector arithmetic's peak rate, native and wasm (Node) in one run: what bounds
//! the wasm / native ratio.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use clap::{Parser, Subcommand};
use ego4o::evaluation::report::{table, write_report};
use ego4o::evaluation::timing::{Latency, latency};
use ego4o::evaluation::wasm_bench::time_in_node;
use ego4o::models::capture::CaptureModel;
use ego4o::models::encoder::config::CodeSelection;
use ego4o::models::encoder::{EncoderConfig, MODALITY_TOKENS, PART_ROWS};
use ego4o::models::vqvae::config::VqVaeConfig;
use ego4o::models::vqvae::{VqVae, VqVaeBundle};
use ego4o::optimisation::{OptimiseOptions, Refiner};
use ego4o::sensors::ImuWindow;
use ego4o::sensors::calibration::Calibration;
use ego4o::motion::representation::FEATURE_DIM;
use ego4o::motion::window::WINDOW_FRAMES;
use ego4o_roofline::{self as roofline, Probe};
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
    /// The window's matrix products through `gemm` and the peak vector arithmetic, native and wasm
    /// (builds `tools/roofline` for wasm32 first).
    Roofline {
        /// Timed samples per shape and probe (the median is reported).
        #[arg(long, default_value_t = 31)]
        samples: usize,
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
        Bench::Roofline { samples, reports } => roofline(samples, &reports),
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

/// One matrix product `[m x k] [k x n]` of a window's capture, made `count` times.
struct Product {
    what: String,
    m: usize,
    k: usize,
    n: usize,
    count: usize,
}

impl Product {
    fn flops(&self) -> f64 {
        (2 * self.m * self.k * self.n * self.count) as f64
    }
}

/// The matrix products of one window through encoder, code selection and decoder (no
/// optimisation), as burn runs them: linear layers as `[tokens x in] [in x out]`, attention per
/// head, convolutions as `[positions x in * kernel] [in * kernel x out]` after im2col.
fn window_products(encoder: &EncoderConfig, prior: &VqVaeConfig) -> Vec<Product> {
    let product = |what: &str, m, k, n, count| Product { what: what.to_string(), m, k, n, count };
    let (d, tokens) = (encoder.d_model, encoder.tokens);
    let sequence = PART_ROWS * tokens + MODALITY_TOKENS;
    let layers = encoder.trunk_layers + encoder.head_layers;
    let head_dim = d / encoder.heads;
    let mut products = vec![
        product("IMU projection", PART_ROWS * tokens, encoder.token_inputs(), d, 1),
        product("attention q, k, v, output", sequence, d, d, 4 * layers),
        product("attention scores (per head)", sequence, head_dim, sequence, encoder.heads * layers),
        product("attention context (per head)", sequence, sequence, head_dim, encoder.heads * layers),
    ];
    for (name, ff, count) in [("trunk", encoder.trunk_ff, encoder.trunk_layers), ("head", encoder.head_ff, encoder.head_layers)] {
        products.push(product(&format!("{name} feed-forward in"), sequence, d, ff, count));
        products.push(product(&format!("{name} feed-forward out"), sequence, ff, d, count));
    }
    products.push(product("code logits (per part)", tokens, d, encoder.codebook_size, PART_ROWS));
    if encoder.selection == CodeSelection::Expected {
        products.push(product("expected codes (per part)", tokens, encoder.codebook_size, prior.code_dim, PART_ROWS));
    }
    let width = prior.decoder_width;
    products.push(product("decoder input conv", tokens, 3 * prior.latent_dim(), width, 1));
    let mut frames = tokens;
    for block in 0..prior.down_blocks {
        products.push(product(&format!("decoder block {block} dilated convs"), frames, 3 * width, width, prior.res_blocks));
        products.push(product(&format!("decoder block {block} pointwise convs"), frames, width, width, prior.res_blocks));
        frames *= 2;
        products.push(product(&format!("decoder block {block} upsampled conv"), frames, 3 * width, width, 1));
    }
    products.push(product("decoder refine conv", frames, 3 * width, width, 1));
    products.push(product("decoder output conv", frames, 3 * width, FEATURE_DIM, 1));
    products
}

/// What `scripts/roofline.mjs` prints.
#[derive(serde::Deserialize)]
struct WasmRoofline {
    node: String,
    /// Per shape: median ms of one product, and its largest error against a plain loop.
    gemm_ms: Vec<f64>,
    gemm_error: Vec<f64>,
    /// Per probe (in `Probe::ALL` order): GFLOP/s, or null where wasm lacks it.
    peak_gflops: Vec<Option<f64>>,
}

/// Median of `samples` timings of `work`, each of `reps` calls, in ms per call.
fn median_per_call(samples: usize, reps: u32, mut work: impl FnMut(u32)) -> f64 {
    let latency = time_runs(samples, 1, || work(reps));
    latency.median_ms / reps as f64
}

/// Product repetitions that take about 2 ms natively.
fn reps_for(product: &Product) -> u32 {
    (2e-3 * 60e9 / (2 * product.m * product.k * product.n) as f64).ceil().max(1.0) as u32
}

const PROBE_ITERATIONS: u32 = 1_000_000;

fn roofline(samples: usize, reports: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let model = CaptureModel::from_bytes(&std::fs::read("weights/encoder-cpu.f16.bin")?, &std::fs::read("weights/vqvae-part_aware-cpu.f16.bin")?)?;
    let products = window_products(&model.config, &model.prior.config);
    let native_ms: Vec<f64> = products
        .iter()
        .map(|p| median_per_call(samples, reps_for(p), |reps| { std::hint::black_box(roofline::gemm_repeated(p.m, p.k, p.n, reps)); }))
        .collect();
    let native_error: Vec<f64> = products.iter().map(|p| roofline::gemm_error(p.m, p.k, p.n) as f64).collect();
    let native_peak: Vec<Option<f64>> = Probe::ALL
        .iter()
        .map(|probe| {
            roofline::peak(*probe, 1)?;
            let ms = median_per_call(samples, PROBE_ITERATIONS, |iterations| { std::hint::black_box(roofline::peak(*probe, iterations)); });
            Some(probe.flops_per_iteration() / (ms * 1e6))
        })
        .collect();

    let status = Command::new("cargo")
        .args(["build", "--release", "--target", "wasm32-unknown-unknown", "-p", "ego4o-roofline"])
        .status()?;
    if !status.success() {
        return Err(format!("building tools/roofline for wasm32 failed: {status}").into());
    }
    let spec = json!({
        "wasm": "target/wasm32-unknown-unknown/release/ego4o_roofline.wasm",
        "shapes": products.iter().map(|p| [p.m, p.k, p.n, reps_for(p) as usize]).collect::<Vec<_>>(),
        "probes": Probe::ALL.len(),
        "probe_iterations": PROBE_ITERATIONS,
        "samples": samples,
    });
    let output = Command::new("node").args(["--experimental-wasm-relaxed-simd", "scripts/roofline.mjs", &spec.to_string()]).output()?;
    if !output.status.success() {
        return Err(format!("node scripts/roofline.mjs failed: {}", String::from_utf8_lossy(&output.stderr)).into());
    }
    let wasm: WasmRoofline = serde_json::from_slice(&output.stdout)?;
    for (i, p) in products.iter().enumerate() {
        let tolerance = 1e-5 * p.k as f64;
        if native_error[i] > tolerance || wasm.gemm_error[i] > tolerance {
            return Err(format!("{}: gemm differs from the plain product by {} natively, {} in wasm", p.what, native_error[i], wasm.gemm_error[i]).into());
        }
    }

    let gflops = |p: &Product, ms: f64| p.flops() / p.count as f64 / (ms * 1e6);
    let (mut native_total, mut wasm_total, mut flops) = (0.0, 0.0, 0.0);
    let mut rows = Vec::new();
    let mut shapes = Vec::new();
    for (i, p) in products.iter().enumerate() {
        let (native, in_wasm) = (native_ms[i], wasm.gemm_ms[i]);
        native_total += native * p.count as f64;
        wasm_total += in_wasm * p.count as f64;
        flops += p.flops();
        rows.push(vec![
            p.what.clone(),
            format!("{} x {} x {}", p.m, p.k, p.n),
            p.count.to_string(),
            format!("{:.1}", gflops(p, native)),
            format!("{:.1}", gflops(p, in_wasm)),
            format!("{:.2}", in_wasm / native),
        ]);
        shapes.push(json!({
            "what": p.what, "m": p.m, "k": p.k, "n": p.n, "count": p.count,
            "native_ms": native, "wasm_ms": in_wasm,
            "native_gflops": gflops(p, native), "wasm_gflops": gflops(p, in_wasm),
            "native_max_error": native_error[i], "wasm_max_error": wasm.gemm_error[i],
        }));
    }
    let peak_json: serde_json::Map<String, serde_json::Value> = Probe::ALL
        .iter()
        .enumerate()
        .map(|(i, probe)| (probe.name().to_string(), json!({ "native_gflops": native_peak[i], "wasm_gflops": wasm.peak_gflops[i] })))
        .collect();
    let shown = |v: Option<f64>| v.map_or("-".to_string(), |g| format!("{g:.1}"));
    let peak_rows: Vec<Vec<String>> = Probe::ALL
        .iter()
        .enumerate()
        .map(|(i, probe)| vec![probe.name().to_string(), shown(native_peak[i]), shown(wasm.peak_gflops[i])])
        .collect();
    let machine = machine();
    let report = json!({
        "machine": machine,
        "node": wasm.node,
        "window_gemm_mflop": flops / 1e6,
        "window_gemm_ms": { "native": native_total, "wasm": wasm_total },
        "window_gemm_ratio": wasm_total / native_total,
        "shapes": shapes,
        "peak": peak_json,
    });
    let markdown = format!(
        "# Roofline: what bounds wasm against native\n\nGenerated by `cargo run --release --features native --bin bench -- roofline` on {machine}, Node {}\n\
         (with `--experimental-wasm-relaxed-simd`, which only the relaxed probe needs). One thread each; medians of {samples} samples.\n\n\
         ## The window's matrix products through `gemm` (what burn-flex calls)\n\n{}\n\
         One window (encoder, code selection, decoder; no optimisation): {:.1} MFLOP of matrix products, \
         {:.2} ms natively and {:.2} ms in wasm (x{:.2}).\n\n\
         ## Peak vector arithmetic (GFLOP/s: independent multiply-add chains of 4 or 8 lanes; '-': the target lacks the instructions)\n\n{}",
        wasm.node,
        table(&["product", "m x k x n", "per window", "native GFLOP/s", "wasm GFLOP/s", "wasm / native time"], &rows),
        flops / 1e6,
        native_total,
        wasm_total,
        wasm_total / native_total,
        table(&["probe", "native", "wasm (Node)"], &peak_rows),
    );
    write_report(reports, "roofline", &report, &markdown)?;
    println!("window gemm: native {native_total:.2} ms, wasm {wasm_total:.2} ms (x{:.2})", wasm_total / native_total);
    println!("wrote {}", reports.join("roofline.json").display());
    Ok(())
}
