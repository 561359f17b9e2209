//! Benchmarks that back the README's speed claims; each writes `reports/<name>.json` and `.md`.
//!
//! `cargo run --release -p ego4o-lab --bin bench -- backends`: burn's Flex and NdArray CPU
//! backends on the shipped VQ-VAE (decode latency, a training step).
//! `cargo run --release -p ego4o-lab --bin bench -- capture`: capture of one window with and
//! without test-time optimisation, native and wasm (Node) in one run, package size, peak memory.
//! `cargo run --release -p ego4o-lab --bin bench -- image`: rendering a view (natively) and a
//! frame's image features native and wasm (Node) in one run, the add-on's size.
//! `cargo run --release -p ego4o-lab --bin bench -- roofline`: the matrix products of one
//! window and the vector arithmetic's peak rate, native and wasm (Node) in one run: what bounds
//! the wasm / native ratio.
//! `cargo run --release -p ego4o-lab --bin bench -- describe`: descriptions through the server's
//! `/api/describe`, one at a time: milliseconds per description, tokens per second, the server's
//! memory (the server only, so natively only).

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use ego4o::optimise::OptimiseOptions;
use ego4o_lab::bench::backends::{self, BackendsOptions};
use ego4o_lab::bench::capture::{self, CaptureBenchOptions};
use ego4o_lab::bench::describe::{self, DescribeBenchOptions};
use ego4o_lab::bench::image::{self, ImageBenchOptions};
use ego4o_lab::bench::roofline::{self, RooflineOptions};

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
    /// Rendering a view natively, and a frame's image features native and in wasm (builds `pkg/`).
    Image {
        #[arg(long, default_value_t = 30)]
        renders: usize,
        #[arg(long, default_value_t = 20)]
        runs: usize,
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
    /// Descriptions end to end through the `serve` binary (built first).
    Describe(DescribeBenchOptions),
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

fn main() -> ego4o_lab::Result<()> {
    match Cli::parse().bench {
        Bench::Backends { weights, runs, reports } => backends::run(&BackendsOptions { weights, runs, reports }).map(drop),
        Bench::Capture { runs, optimised_runs, iterations, reports } => {
            let iterations = iterations.unwrap_or(OptimiseOptions::default().iterations);
            capture::run(&CaptureBenchOptions { runs, optimised_runs, iterations, reports }).map(drop)
        }
        Bench::Image { renders, runs, reports } => image::run(&ImageBenchOptions { renders, runs, reports }).map(drop),
        Bench::Describe(options) => describe::run(&options).map(drop),
        Bench::Roofline { samples, reports } => roofline::run(&RooflineOptions { samples, reports }).map(drop),
    }
}
