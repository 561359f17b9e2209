//! Trains the models on the Bandai train split.
//!
//! `cargo run --release --features native --bin train -- vqvae --variant part-aware`
//! `cargo run --release --features native --bin train -- encoder`
//! `cargo run --release --features native --bin train -- imuposer`
//! `cargo run --release --features native --bin train -- half-precision` (f16 copies for the npm package)

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand, ValueEnum};
use ego4o::models::capture::{CaptureModel, CodeSelection};
use ego4o::models::weights::Precision;
use ego4o::read_file;
use ego4o::models::encoder::EncoderConfig;
use ego4o::models::imuposer::ImuPoserConfig;
use ego4o::models::vqvae::{Variant, VqVaeBundle, VqVaeConfig};
use ego4o::sensors::noise::NoiseModel;
use ego4o::train::dataset::{WindowSet, bandai_split, load_windows};
use ego4o::train::encoder::{self, EncoderTrainConfig};
use ego4o::train::imuposer::{self, ImuPoserTrainConfig};
use ego4o::train::record::TrainRecord;
use ego4o::train::vqvae::{TrainConfig, train};

#[derive(Clone, Copy, ValueEnum)]
enum VariantArg {
    PartAware,
    Holistic,
}

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    model: Model,
}

/// What every training run takes.
#[derive(Args)]
struct Run {
    /// Size: `cpu` (ships) or `paper` (for a GPU).
    #[arg(long, default_value = "cpu")]
    size: String,
    /// Optimiser steps (VQ-VAE 6,000, encoder 4,000 unless given).
    #[arg(long)]
    steps: Option<usize>,
    #[arg(long, default_value_t = 64)]
    batch: usize,
    /// Seed of initialisation and sampling (VQ-VAE 7, encoder 11 unless given).
    #[arg(long)]
    seed: Option<u64>,
    /// Unpacked Bandai data (see `scripts/unpack-data`).
    #[arg(long, default_value = "data/bandai")]
    data: PathBuf,
    #[arg(long, default_value = "../shared/data/bandai-namco/split.tsv")]
    split: PathBuf,
    /// Checkpoints go here; a run there is resumed.
    #[arg(long)]
    run_dir: Option<PathBuf>,
    /// The trained weights and their record (`<out>.bin`, `<out>.json`).
    #[arg(long)]
    out: Option<PathBuf>,
}

impl Run {
    /// Train windows every `hop` frames with mirrored copies, and validation windows.
    fn windows(&self, hop: usize) -> Result<(WindowSet, WindowSet), Box<dyn std::error::Error>> {
        let started = std::time::Instant::now();
        let train_set = load_windows(&bandai_split(&self.data, &self.split, "train")?, hop, true)?;
        let validation_set = load_windows(&bandai_split(&self.data, &self.split, "val")?, 64, false)?;
        println!(
            "{} train windows, {} validation windows, loaded in {:.0} s",
            train_set.windows.len(),
            validation_set.windows.len(),
            started.elapsed().as_secs_f64()
        );
        Ok((train_set, validation_set))
    }

    /// The run folder and output path, defaulting to `runs/<name>` and `weights/<name>`.
    fn paths(&self, name: &str) -> (PathBuf, PathBuf) {
        (
            self.run_dir.clone().unwrap_or_else(|| PathBuf::from(format!("runs/{name}"))),
            self.out.clone().unwrap_or_else(|| PathBuf::from(format!("weights/{name}"))),
        )
    }
}

/// The encoder's loss and how its codes reach the decoder.
#[derive(Args)]
struct EncoderLoss {
    /// Weight of the code classification.
    #[arg(long, default_value_t = 1.0)]
    classification_weight: f64,
    /// lambda: weight of the reconstruction against the code classification.
    #[arg(long, default_value_t = 0.5)]
    reconstruction_weight: f64,
    /// Extra weight on joint positions within the reconstruction.
    #[arg(long, default_value_t = 0.0)]
    position_weight: f64,
    #[arg(long, value_enum, default_value = "argmax")]
    selection: SelectionArg,
    /// Leave out the Gumbel noise (soft selection then trains the expected code exactly).
    #[arg(long)]
    no_gumbel_noise: bool,
    #[arg(long, default_value_t = 3e-4)]
    learning_rate: f64,
    /// Start from these encoder weights (a fine-tune) instead of a fresh initialisation.
    #[arg(long)]
    init: Option<PathBuf>,
    /// Fine-tune the decoder with the encoder (codebooks stay frozen); the encoder's weight
    /// file then carries it.
    #[arg(long)]
    tune_decoder: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum SelectionArg {
    Argmax,
    Expected,
}

#[derive(Subcommand)]
enum Model {
    /// The VQ-VAE motion prior (defaults: 6,000 steps, seed 7).
    Vqvae {
        #[arg(long, value_enum, default_value = "part-aware")]
        variant: VariantArg,
        #[command(flatten)]
        run: Run,
    },
    /// The sensor encoder, against the frozen part-aware VQ-VAE.
    Encoder {
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        prior: PathBuf,
        #[command(flatten)]
        loss: EncoderLoss,
        #[command(flatten)]
        run: Run,
    },
    /// The IMUPoser-style baseline, on the encoder's windows (the prior gives the normaliser).
    Imuposer {
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        prior: PathBuf,
        #[command(flatten)]
        run: Run,
    },
    /// No training: f16 copies of a trained encoder and its VQ-VAE (`<name>.f16.bin`, with a
    /// `.json` naming the source), which the npm package embeds.
    HalfPrecision {
        #[arg(long, default_value = "weights/encoder-cpu.bin")]
        encoder: PathBuf,
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        prior: PathBuf,
    },
}

fn train_imuposer(prior: PathBuf, run: Run, command: &str) -> Result<(), Box<dyn std::error::Error>> {
    let bundle = VqVaeBundle::from_bytes(&read_file(&prior)?)?;
    let model = match run.size.as_str() {
        "cpu" => ImuPoserConfig::cpu(),
        "paper" => ImuPoserConfig::paper(),
        other => return Err(format!("unknown size '{other}' (cpu, paper)").into()),
    };
    let config = ImuPoserTrainConfig {
        model,
        size: run.size.clone(),
        steps: run.steps.unwrap_or(4000),
        batch: run.batch,
        learning_rate: 1e-3,
        warmup_steps: 200,
        position_weight: 1.0,
        noisy_fraction: 0.5,
        noise: NoiseModel::consumer_devices(),
        seed: run.seed.unwrap_or(13),
        validate_every: 500,
        checkpoint_every: 250,
    };
    let (train_set, validation_set) = run.windows(8)?;
    let (train_data, validation_data) = (encoder::prepare(&train_set, &bundle)?, encoder::prepare(&validation_set, &bundle)?);
    let (run_dir, out) = run.paths(&format!("imuposer-{}", run.size));
    let data = "Bandai-Namco-Research-Motiondataset 1 and 2, train rows of split.tsv, mirrored, as virtual IMUs";
    let record = TrainRecord::new(config.clone(), command, data, &train_set);
    let (bytes, record) = imuposer::train(&config, bundle.normaliser.clone(), &train_data, &validation_data, &run_dir, record)?;
    write_weights(&out, &bytes, &record)
}

fn half_precision(encoder: &Path, prior: &Path, command: &str) -> Result<(), Box<dyn std::error::Error>> {
    let prior_bytes = read_file(prior)?;
    let model = CaptureModel::from_bytes(&read_file(encoder)?, &prior_bytes)?;
    // The prior as trained, not the capture model's copy (which may hold a tuned decoder).
    let copies = [
        (encoder, model.encoder_bytes(Precision::Half)?),
        (prior, VqVaeBundle::from_bytes(&prior_bytes)?.to_bytes_with(Precision::Half)?),
    ];
    for (source, bytes) in copies {
        let record = serde_json::json!({
            "precision": "f16",
            "source": source.display().to_string(),
            "source_sha256": format!("{:x}", <sha2::Sha256 as sha2::Digest>::digest(read_file(source)?)),
            "command": command,
            "data_and_licence": "as the source's .json: trained on Bandai-Namco-Research-Motiondataset (CC BY-NC 4.0)",
        });
        write_weights(&source.with_extension("f16.bin"), &bytes, &record)?;
    }
    Ok(())
}

fn write_weights(out: &Path, bytes: &[u8], record: &impl serde::Serialize) -> Result<(), Box<dyn std::error::Error>> {
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent)?;
    }
    std::fs::write(out.with_extension("bin"), bytes)?;
    std::fs::write(out.with_extension("json"), serde_json::to_string_pretty(record)? + "\n")?;
    println!("wrote {}", out.with_extension("bin").display());
    Ok(())
}

fn train_vqvae(variant: VariantArg, run: Run, command: &str) -> Result<(), Box<dyn std::error::Error>> {
    let (variant, name) = match variant {
        VariantArg::PartAware => (Variant::PartAware, "part_aware"),
        VariantArg::Holistic => (Variant::Holistic, "holistic"),
    };
    let model = VqVaeConfig::by_name(&run.size, variant).ok_or(format!("unknown size '{}' (cpu, paper)", run.size))?;
    let config = TrainConfig {
        model,
        size: run.size.clone(),
        steps: run.steps.unwrap_or(6000),
        batch: run.batch,
        learning_rate: 2e-4,
        warmup_steps: 200,
        commitment: 0.02,
        position_weight: 1.0,
        ema_decay: 0.99,
        dead_fraction: 0.1,
        seed: run.seed.unwrap_or(7),
        validate_every: 500,
        checkpoint_every: 250,
        hop: 4,
    };
    let (train_set, validation_set) = run.windows(config.hop)?;
    let (run_dir, out) = run.paths(&format!("vqvae-{name}-{}", run.size));
    let (bundle, record) = train(&config, &train_set, &validation_set, &run_dir, command)?;
    write_weights(&out, &bundle.to_bytes()?, &record)
}

fn train_encoder(prior: PathBuf, loss: EncoderLoss, run: Run, command: &str) -> Result<(), Box<dyn std::error::Error>> {
    let prior_bytes = read_file(&prior)?;
    let bundle = VqVaeBundle::from_bytes(&prior_bytes)?;
    let codebook_size = bundle.config.codebook_size;
    let mut model = match run.size.as_str() {
        "cpu" => EncoderConfig::cpu(codebook_size),
        "paper" => EncoderConfig::paper(codebook_size),
        other => return Err(format!("unknown size '{other}' (cpu, paper)").into()),
    };
    model.selection = match loss.selection {
        SelectionArg::Argmax => CodeSelection::Argmax,
        SelectionArg::Expected => CodeSelection::Expected,
    };
    let config = EncoderTrainConfig {
        model,
        size: run.size.clone(),
        steps: run.steps.unwrap_or(4000),
        batch: run.batch,
        learning_rate: loss.learning_rate,
        warmup_steps: 200,
        classification_weight: loss.classification_weight,
        reconstruction_weight: loss.reconstruction_weight,
        position_weight: loss.position_weight,
        init_from: loss.init.map(|p| p.display().to_string()),
        tune_decoder: loss.tune_decoder,
        gumbel_tau: 1.0,
        gumbel_noise: !loss.no_gumbel_noise,
        noisy_fraction: 0.5,
        noise: NoiseModel::consumer_devices(),
        seed: run.seed.unwrap_or(11),
        validate_every: 500,
        checkpoint_every: 250,
    };
    let (train_set, validation_set) = run.windows(8)?;
    let (run_dir, out) = run.paths(&format!("encoder-{}", run.size));
    let inputs = encoder::TrainInputs {
        prior: bundle,
        prior_path: &prior,
        prior_bytes: &prior_bytes,
        train_set: &train_set,
        validation_set: &validation_set,
    };
    let (bytes, record) = encoder::train(&config, inputs, &run_dir, command)?;
    write_weights(&out, &bytes, &record)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    match Cli::parse().model {
        Model::Vqvae { variant, run } => train_vqvae(variant, run, &command),
        Model::Encoder { prior, loss, run } => train_encoder(prior, loss, run, &command),
        Model::Imuposer { prior, run } => train_imuposer(prior, run, &command),
        Model::HalfPrecision { encoder, prior } => half_precision(&encoder, &prior, &command),
    }
}
