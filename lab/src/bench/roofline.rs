//! `bench roofline`: what bounds the wasm / native ratio. The matrix products of one window's
//! capture (the shapes the model's configs list) through `gemm` as burn-flex calls it, and the
//! peak rate of the vector arithmetic, natively and in Node in one run (`tools/roofline`, the
//! same code compiled both ways).

use std::path::PathBuf;
use std::process::Command;

use serde::{Deserialize, Serialize};

use ego4o::prior::config::MatrixProduct;
use ego4o_roofline::{self as roofline, Probe};

use super::machine;
use crate::Result;
use crate::data::read_file;
use crate::report::{OrderedMap, command, table, write_report};
use crate::timing::time_runs;

/// What `bench roofline` times.
#[derive(Clone, Debug)]
pub struct RooflineOptions {
    /// Timed samples per shape and probe (the median is reported).
    pub samples: usize,
    pub reports: PathBuf,
}

/// `reports/roofline.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RooflineReport {
    pub machine: String,
    pub node: String,
    pub window_gemm_mflop: f64,
    pub window_gemm_ms: Sides,
    pub window_gemm_ratio: f64,
    pub shapes: Vec<ShapeTiming>,
    /// Per probe, by its name.
    pub peak: OrderedMap<&'static str, PeakRate>,
    #[serde(skip)]
    pub samples: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct Sides {
    pub native: f64,
    pub wasm: f64,
}

/// One product of the window, timed both ways.
#[derive(Clone, Debug, Serialize)]
pub struct ShapeTiming {
    pub what: String,
    pub m: usize,
    pub k: usize,
    pub n: usize,
    pub count: usize,
    pub native_ms: f64,
    pub wasm_ms: f64,
    pub native_gflops: f64,
    pub wasm_gflops: f64,
    pub native_max_error: f64,
    pub wasm_max_error: f64,
}

/// A probe's GFLOP/s; `None` where the target lacks its instructions.
#[derive(Clone, Debug, Serialize)]
pub struct PeakRate {
    pub native_gflops: Option<f64>,
    pub wasm_gflops: Option<f64>,
}

/// What `scripts/roofline.mjs` prints.
#[derive(Deserialize)]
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
fn reps_for(product: &MatrixProduct) -> u32 {
    (2e-3 * 60e9 / (2 * product.m * product.k * product.n) as f64).ceil().max(1.0) as u32
}

const PROBE_ITERATIONS: u32 = 1_000_000;

/// The shipped model's products for one window (the package's f16 copies, as `bench capture`).
pub fn shipped_window_products() -> Result<Vec<MatrixProduct>> {
    let model = ego4o::capture::CaptureModel::from_bytes(
        &read_file("weights/encoder-cpu.f16.bin")?,
        &read_file("weights/vqvae-part_aware-cpu.f16.bin")?,
    )?;
    Ok(model.config.window_products(&model.prior.config))
}

/// Times the products and probes natively, then in Node (building `tools/roofline` for wasm32
/// first), and writes `roofline.json` and `.md`.
pub fn run(options: &RooflineOptions) -> Result<RooflineReport> {
    let samples = options.samples;
    let products = shipped_window_products()?;
    let native_ms: Vec<f64> = products
        .iter()
        .map(|p| {
            median_per_call(samples, reps_for(p), |reps| {
                std::hint::black_box(roofline::gemm_repeated(p.m, p.k, p.n, reps));
            })
        })
        .collect();
    let native_error: Vec<f64> = products.iter().map(|p| roofline::gemm_error(p.m, p.k, p.n) as f64).collect();
    let native_peak: Vec<Option<f64>> = Probe::ALL
        .iter()
        .map(|probe| {
            roofline::peak(*probe, 1)?;
            let ms = median_per_call(samples, PROBE_ITERATIONS, |iterations| {
                std::hint::black_box(roofline::peak(*probe, iterations));
            });
            Some(probe.flops_per_iteration() / (ms * 1e6))
        })
        .collect();
    let wasm = time_in_wasm(&products, samples)?;
    for (i, p) in products.iter().enumerate() {
        let tolerance = 1e-5 * p.k as f64;
        if native_error[i] > tolerance || wasm.gemm_error[i] > tolerance {
            return Err(format!("{}: gemm differs from the plain product by {} natively, {} in wasm", p.what, native_error[i], wasm.gemm_error[i]).into());
        }
    }

    let gflops = |p: &MatrixProduct, ms: f64| p.flops() / p.count as f64 / (ms * 1e6);
    let (mut native_total, mut wasm_total, mut flops) = (0.0, 0.0, 0.0);
    let mut shapes = Vec::new();
    for (i, p) in products.iter().enumerate() {
        let (native, in_wasm) = (native_ms[i], wasm.gemm_ms[i]);
        native_total += native * p.count as f64;
        wasm_total += in_wasm * p.count as f64;
        flops += p.flops();
        shapes.push(ShapeTiming {
            what: p.what.clone(),
            m: p.m,
            k: p.k,
            n: p.n,
            count: p.count,
            native_ms: native,
            wasm_ms: in_wasm,
            native_gflops: gflops(p, native),
            wasm_gflops: gflops(p, in_wasm),
            native_max_error: native_error[i],
            wasm_max_error: wasm.gemm_error[i],
        });
    }
    let peak = Probe::ALL
        .iter()
        .enumerate()
        .map(|(i, probe)| (probe.name(), PeakRate { native_gflops: native_peak[i], wasm_gflops: wasm.peak_gflops[i] }))
        .collect();
    let report = RooflineReport {
        machine: machine(),
        node: wasm.node,
        window_gemm_mflop: flops / 1e6,
        window_gemm_ms: Sides { native: native_total, wasm: wasm_total },
        window_gemm_ratio: wasm_total / native_total,
        shapes,
        peak,
        samples,
    };
    write_report(&options.reports, "roofline", &report, &report.markdown())?;
    println!("window gemm: native {native_total:.2} ms, wasm {wasm_total:.2} ms (x{:.2})", wasm_total / native_total);
    println!("wrote {}", options.reports.join("roofline.json").display());
    Ok(report)
}

/// Builds `tools/roofline` for wasm32 and times the same products and probes in Node.
fn time_in_wasm(products: &[MatrixProduct], samples: usize) -> Result<WasmRoofline> {
    let status = Command::new("cargo")
        .args(["build", "--release", "--target", "wasm32-unknown-unknown", "-p", "ego4o-roofline"])
        .status()?;
    if !status.success() {
        return Err(format!("building tools/roofline for wasm32 failed: {status}").into());
    }
    let spec = serde_json::json!({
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
    Ok(serde_json::from_slice(&output.stdout)?)
}

impl RooflineReport {
    pub fn markdown(&self) -> String {
        let rows: Vec<Vec<String>> = self
            .shapes
            .iter()
            .map(|s| {
                vec![
                    s.what.clone(),
                    format!("{} x {} x {}", s.m, s.k, s.n),
                    s.count.to_string(),
                    format!("{:.1}", s.native_gflops),
                    format!("{:.1}", s.wasm_gflops),
                    format!("{:.2}", s.wasm_ms / s.native_ms),
                ]
            })
            .collect();
        let shown = |v: Option<f64>| v.map_or("-".to_string(), |g| format!("{g:.1}"));
        let peak_rows: Vec<Vec<String>> =
            self.peak.iter().map(|(name, rate)| vec![name.to_string(), shown(rate.native_gflops), shown(rate.wasm_gflops)]).collect();
        format!(
            "# Roofline: what bounds wasm against native\n\nGenerated by `{}` on {}, Node {}\n\
             (with `--experimental-wasm-relaxed-simd`, which only the relaxed probe needs). One thread each; medians of {} samples.\n\n\
             ## The window's matrix products through `gemm` (what burn-flex calls)\n\n{}\n\
             One window (encoder, code selection, decoder; no optimisation): {:.1} MFLOP of matrix products, \
             {:.2} ms natively and {:.2} ms in wasm (x{:.2}).\n\n\
             ## Peak vector arithmetic (GFLOP/s: independent multiply-add chains of 4 or 8 lanes; '-': the target lacks the instructions)\n\n{}",
            command("bench", "roofline"),
            self.machine,
            self.node,
            self.samples,
            table(&["product", "m x k x n", "per window", "native GFLOP/s", "wasm GFLOP/s", "wasm / native time"], &rows),
            self.window_gemm_mflop,
            self.window_gemm_ms.native,
            self.window_gemm_ms.wasm,
            self.window_gemm_ratio,
            table(&["probe", "native", "wasm (Node)"], &peak_rows),
        )
    }
}
