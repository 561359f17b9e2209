//! `bench capture`: one window's capture with and without test-time optimisation, natively
//! through [`Pipeline`] and in wasm under Node, with the package's size and peak memory.

use std::path::PathBuf;

use serde::Serialize;

use ego4o::capture::Pipeline;
use ego4o::motion::window::WINDOW_FRAMES;
use ego4o::optimise::OptimiseOptions;

use super::node::time_in_node;
use super::{machine, peak_memory_bytes};
use crate::Result;
use crate::data::read_file;
use crate::eval::fixtures::CaptureReference;
use crate::report::{command, table, write_report};
use crate::timing::{Latency, latency, time_runs};

/// The fixture window both sides capture.
pub const FIXTURE: &str = "tests/fixtures/capture-reference.json";

/// What `bench capture` times.
#[derive(Clone, Debug)]
pub struct CaptureBenchOptions {
    pub runs: usize,
    pub optimised_runs: usize,
    /// L-BFGS iterations of the optimised runs.
    pub iterations: usize,
    pub reports: PathBuf,
}

/// `reports/bench.json`.
#[derive(Clone, Debug, Serialize)]
pub struct CaptureSpeedReport {
    pub machine: String,
    pub node: String,
    pub window_frames: usize,
    pub slots: String,
    pub iterations: usize,
    pub runs: usize,
    pub optimised_runs: usize,
    pub native: SideTiming,
    pub wasm: SideTiming,
    pub wasm_to_native_ratio: f64,
    pub wasm_to_native_ratio_optim: f64,
    pub package_bytes: u64,
    pub package_bytes_gzip: u64,
    pub wasm_bytes: u64,
}

/// One side's times per window and frame, plain and optimised, and its peak memory.
#[derive(Clone, Debug, Serialize)]
pub struct SideTiming {
    pub window_ms_median: f64,
    pub window_ms_p95: f64,
    pub frame_ms_median: f64,
    pub window_optim_ms_median: f64,
    pub window_optim_ms_p95: f64,
    pub frame_optim_ms_median: f64,
    pub peak_memory_bytes: Option<u64>,
}

impl SideTiming {
    fn new(plain: &Latency, optimised: &Latency, peak_memory_bytes: Option<u64>) -> Self {
        Self {
            window_ms_median: plain.median_ms,
            window_ms_p95: plain.p95_ms,
            frame_ms_median: plain.median_ms / WINDOW_FRAMES as f64,
            window_optim_ms_median: optimised.median_ms,
            window_optim_ms_p95: optimised.p95_ms,
            frame_optim_ms_median: optimised.median_ms / WINDOW_FRAMES as f64,
            peak_memory_bytes,
        }
    }
}

/// Times both sides and writes `bench.json` and `.md`.
pub fn run(options: &CaptureBenchOptions) -> Result<CaptureSpeedReport> {
    let (runs, optimised_runs, iterations) = (options.runs, options.optimised_runs, options.iterations);
    let fixture = CaptureReference::read(FIXTURE)?;
    let window = fixture.window()?;
    // The f16 copies the package embeds, so both sides compute the same numbers (with other
    // weights, the line search of the optimised runs takes other steps).
    let pipeline = Pipeline::from_bytes(&read_file("weights/encoder-cpu.f16.bin")?, &read_file("weights/vqvae-part_aware-cpu.f16.bin")?)?;
    let optimise = OptimiseOptions { iterations, ..OptimiseOptions::default() };
    let capture = |optimise: Option<&OptimiseOptions>| {
        pipeline.capture_window(&window, optimise).expect("capture");
    };
    let native_plain = time_runs(runs, 3, || capture(None));
    let native_optimised = time_runs(optimised_runs, 3, || capture(Some(&optimise)));
    println!("native: {:.1} ms per window, {:.1} ms optimised", native_plain.median_ms, native_optimised.median_ms);
    let wasm = time_in_node(runs, optimised_runs, iterations)?;
    let (wasm_plain, wasm_optimised) = (latency(wasm.window_ms).ok_or("no wasm runs")?, latency(wasm.window_optim_ms).ok_or("no wasm runs")?);
    println!("wasm: {:.1} ms per window, {:.1} ms optimised", wasm_plain.median_ms, wasm_optimised.median_ms);
    let report = CaptureSpeedReport {
        machine: machine(),
        node: wasm.node,
        window_frames: WINDOW_FRAMES,
        slots: fixture.slots,
        iterations,
        runs,
        optimised_runs,
        native: SideTiming::new(&native_plain, &native_optimised, peak_memory_bytes()),
        wasm: SideTiming::new(&wasm_plain, &wasm_optimised, Some(wasm.peak_rss_bytes)),
        wasm_to_native_ratio: wasm_plain.median_ms / native_plain.median_ms,
        wasm_to_native_ratio_optim: wasm_optimised.median_ms / native_optimised.median_ms,
        package_bytes: wasm.package_bytes,
        package_bytes_gzip: wasm.package_bytes_gzip,
        wasm_bytes: wasm.wasm_bytes,
    };
    write_report(&options.reports, "bench", &report, &report.markdown())?;
    println!("wrote {}", options.reports.join("bench.json").display());
    Ok(report)
}

impl CaptureSpeedReport {
    pub fn markdown(&self) -> String {
        let row = |name: &str, side: &SideTiming| {
            vec![
                name.to_string(),
                format!("{:.1} / {:.1}", side.window_ms_median, side.window_ms_p95),
                format!("{:.2}", side.frame_ms_median),
                format!("{:.1} / {:.1}", side.window_optim_ms_median, side.window_optim_ms_p95),
                format!("{:.2}", side.frame_optim_ms_median),
            ]
        };
        format!(
            "# Capture speed, native and wasm\n\nGenerated by `{}` on {}, Node {}.\n\
             One {WINDOW_FRAMES}-frame window ({}) through encoder and decoder, then with {} L-BFGS iterations\n\
             (encoder included); {} and {} runs after 3 warm-up, one thread each, both with the\n\
             package's f16 copies of the weights, computed in f32 (native reads `weights/*.f16.bin`, wasm has them embedded).\n\n{}\n\
             wasm / native: {:.2} without optimisation, {:.2} with. npm package (its files; the wasm embeds the weights): {:.2} MB, {:.2} MB gzip.\n\
             Peak memory: native {:.0} MB (whole benchmark process), Node {:.0} MB (resident set).\n",
            command("bench", "capture"),
            self.machine,
            self.node,
            self.slots,
            self.iterations,
            self.runs,
            self.optimised_runs,
            table(
                &["", "window ms (median / p95)", "ms per frame", "optimised window ms (median / p95)", "optimised ms per frame"],
                &[row("native", &self.native), row("wasm (Node)", &self.wasm)]
            ),
            self.wasm_to_native_ratio,
            self.wasm_to_native_ratio_optim,
            self.package_bytes as f64 / 1e6,
            self.package_bytes_gzip as f64 / 1e6,
            self.native.peak_memory_bytes.unwrap_or(0) as f64 / 1e6,
            self.wasm.peak_memory_bytes.unwrap_or(0) as f64 / 1e6,
        )
    }
}
