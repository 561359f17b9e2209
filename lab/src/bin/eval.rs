//! Evaluates shipped models and writes `reports/<name>.json` and `.md`.
//!
//! `cargo run --release -p ego4o-lab --bin eval -- vqvae`
//! `cargo run --release -p ego4o-lab --bin eval -- capture`
//! `cargo run --release -p ego4o-lab --bin eval -- half-precision`
//! `cargo run --release -p ego4o-lab --bin eval -- real`
//! `cargo run --release -p ego4o-lab --bin eval -- noise`
//! `cargo run --release -p ego4o-lab --bin eval -- describe`
//! `cargo run --release -p ego4o-lab --bin eval -- static-text`
//! `cargo run --release -p ego4o-lab --bin eval -- image-probe`

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use ego4o_lab::eval::augmentations::{self, AblationOptions};
use ego4o_lab::eval::capture_report::{self, CaptureOptions, ViewOptions, Feedback};
use ego4o_lab::eval::feedback::GenerationFlags;
use ego4o_lab::eval::fixtures::{self, CaptureReferenceOptions, DecodeReferenceOptions};
use ego4o_lab::eval::describe::{self, DescribeEvalOptions};
use ego4o_lab::eval::half_precision::{self, HalfPrecisionOptions};
use ego4o_lab::eval::image_probe::{self, ImageProbeOptions};
use ego4o_lab::eval::inputs::{CaptureWeights, Source};
use ego4o_lab::eval::optim_budget::{self, BudgetOptions};
use ego4o_lab::eval::real::noise::{self, NoiseOptions};
use ego4o_lab::eval::real::{self, RealOptions};
use ego4o_lab::eval::static_text::{self, StaticTextOptions};
use ego4o_lab::eval::vqvae::{self, VqvaeOptions};

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    report: Report,
}

#[derive(Subcommand)]
enum Report {
    /// Reconstruction of test windows by both VQ-VAE variants.
    Vqvae(VqvaeOptions),
    /// Capture from virtual IMUs on all 24 configurations: Ego4o-IMU with and without test-time
    /// optimisation, the IMUPoser-style baseline and the mean pose, clean and noisy.
    Capture {
        #[command(flatten)]
        weights: CaptureWeights,
        #[arg(long, default_value = "weights/imuposer-cpu.bin")]
        imuposer: PathBuf,
        #[command(flatten)]
        source: Source,
        /// Seed of the noisy column's noise.
        #[arg(long, default_value_t = 2025)]
        seed: u64,
        /// L-BFGS iterations of the optimised rows (the library's default unless given).
        #[arg(long)]
        iterations: Option<usize>,
        /// The optimised rows' lambda_a (the library's default unless given).
        #[arg(long)]
        acceleration_weight: Option<f64>,
        /// The optimised rows' lambda_r (the library's default unless given).
        #[arg(long)]
        orientation_weight: Option<f64>,
        /// Score this many test windows spread evenly over the split (quick checks; reports say so).
        #[arg(long)]
        windows: Option<usize>,
        /// Optimised captures timed in wasm under Node for `timing.optim.wasm` (0 skips the build).
        #[arg(long, default_value_t = 10)]
        wasm_runs: usize,
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
        #[arg(long, default_value = "capture")]
        name: String,
        /// The sentence encoder of the reference descriptions, for an encoder that reads text.
        #[arg(long, default_value = ego4o_text::DEFAULT_MODEL_DIR)]
        text_model: PathBuf,
        /// Adds the feedback loop's rows: each window and configuration's Ego4o-IMU codes
        /// described by E_M through SmolLM2 and given back (about 0.8 s a description: use
        /// --windows).
        #[arg(long)]
        generated: bool,
        #[command(flatten)]
        generation: GenerationFlags,
        /// With --generated: the encoder fine-tuned on generated descriptions, for the `_tuned` rows.
        #[arg(long, requires = "generated")]
        tuned_encoder: Option<PathBuf>,
        /// With --generated: keep the generated texts in this file, and read those already there
        /// (from a run with the same encoder and language models).
        #[arg(long, requires = "generated")]
        descriptions_cache: Option<PathBuf>,
        /// For an encoder that reads images: the rows with each window's rendered view.
        #[command(flatten)]
        views: ViewOptions,
    },
    /// Test-time optimisation at several iteration budgets: error, residuals and time per window.
    OptimBudget {
        #[command(flatten)]
        weights: CaptureWeights,
        #[arg(long, value_delimiter = ',', default_value = "5,10,20,40")]
        budgets: Vec<usize>,
        /// Test windows, spread evenly over the split, scored at each budget (all 24
        /// configurations each).
        #[arg(long, default_value_t = 32)]
        windows: usize,
        /// Latent-anchor weights tried at the default budget: the ablation of that extra term.
        #[arg(long, value_delimiter = ',', default_value = "0,100,10000")]
        anchors: Vec<f64>,
        #[command(flatten)]
        source: Source,
        #[arg(long, default_value_t = 2025)]
        seed: u64,
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
        #[arg(long, default_value = "optim-budget")]
        name: String,
    },
    /// The codes, joints and refined joints captured from the first test window's LW+RP sensors,
    /// for the wasm parity tests.
    CaptureReference(CaptureReferenceOptions),
    /// The f16 copies the npm package embeds (`train half-precision`) against the f32 weights:
    /// Ego4o-IMU on every test window and configuration, clean sensors.
    HalfPrecision {
        #[command(flatten)]
        weights: CaptureWeights,
        #[arg(long, default_value = "weights/encoder-cpu.f16.bin")]
        half_encoder: PathBuf,
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.f16.bin")]
        half_prior: PathBuf,
        #[command(flatten)]
        source: Source,
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
    },
    /// The VQ-VAE's augmentation ablation on the validation sets: each augmented fine-tune
    /// against the control.
    Augmentations(AblationOptions),
    /// Real IMU streams through the streaming session: UTD-MHAD against its Kinect skeleton,
    /// sp-sw-har against its activity labels.
    Real(RealOptions),
    /// Real devices at rest: still stretches of UTD-MHAD (subjects 1-4) and sp-sw-har measured for
    /// the training noise model, and the orientation filter's heading drift over them.
    Noise(NoiseOptions),
    /// Motion descriptions by four routes (motion tokens through SmolLM2, retrieval, no motion,
    /// the facts as a prompt) from true and captured codes, against held-out references.
    Describe(DescribeEvalOptions),
    /// The codes of the first test window and their decoded joints, for the wasm parity test.
    DecodeReference(DecodeReferenceOptions),
    /// The offline text table against MiniLM: cosine on held-out descriptions and the capture
    /// figures each gives; writes the wasm test's fixture.
    StaticText(StaticTextOptions),
    /// What the rendered head-camera views tell the image features of the body: a linear probe
    /// to the limbs from the pooled feature and from a grid of the map before the pool.
    ImageProbe(ImageProbeOptions),
}

fn main() -> ego4o_lab::Result<()> {
    match Cli::parse().report {
        Report::Vqvae(options) => vqvae::run(&options).map(drop),
        Report::Capture { weights, imuposer, source, seed, iterations, acceleration_weight, orientation_weight, windows, wasm_runs, reports, name, text_model, generated, generation, tuned_encoder, descriptions_cache, views } => {
            let optimise = capture_report::optimise_options(iterations, acceleration_weight, orientation_weight);
            let generated = generated.then_some(Feedback { generation, tuned_encoder, cache: descriptions_cache });
            capture_report::run(&CaptureOptions { weights, imuposer, source, seed, optimise, windows, wasm_runs, reports, name, text_model, generated, views }).map(drop)
        }
        Report::OptimBudget { weights, budgets, anchors, windows, source, seed, reports, name } => {
            optim_budget::run(&BudgetOptions { weights, budgets, windows, anchors, source, seed, reports, name }).map(drop)
        }
        Report::CaptureReference(options) => fixtures::capture_reference(&options).map(drop),
        Report::DecodeReference(options) => fixtures::decode_reference(&options).map(drop),
        Report::StaticText(options) => static_text::run(&options).map(drop),
        Report::ImageProbe(options) => image_probe::run(&options).map(drop),
        Report::Augmentations(options) => augmentations::run(&options).map(drop),
        Report::Real(options) => real::run(&options).map(drop),
        Report::Noise(options) => noise::run(&options).map(drop),
        Report::Describe(options) => match &options.folder {
            Some(folder) => describe::folder::run(folder, &options).map(drop),
            None => describe::run(&options).map(drop),
        },
        Report::HalfPrecision { weights, half_encoder, half_prior, source, reports } => {
            let half = CaptureWeights { encoder: half_encoder, prior: half_prior };
            half_precision::run(&HalfPrecisionOptions { full: weights, half, source, reports }).map(drop)
        }
    }
}
