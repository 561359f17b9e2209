//! The training commands: each model's training configuration from the command's options, the
//! Bandai windows it trains on, and its weights and record written side by side.

use std::path::{Path, PathBuf};

use ego4o::capture::{CaptureModel, CodeSelection};
use ego4o::encoder::EncoderConfig;
use ego4o::prior::{Variant, VqVaeBundle, VqVaeConfig};
use ego4o::sensors::noise::NoiseModel;
use ego4o::weights::Precision;

use super::encoder::{self, EncoderTrainConfig};
use super::imuposer::{self, ImuPoserTrainConfig};
use super::record::TrainRecord;
use super::vqvae::{self, TrainConfig};
use crate::Result;
use crate::baselines::imuposer::ImuPoserConfig;
use crate::data::dataset::{WindowSet, bandai_split, load_windows};
use crate::data::read_file;

/// What every training run takes.
///
/// Also the `train` commands' flags for it (flattened into each).
#[derive(Clone, Debug, clap::Args)]
pub struct RunOptions {
    /// Size: `cpu` (ships) or `paper` (for a GPU).
    #[arg(long, default_value = "cpu")]
    pub size: String,
    /// Optimiser steps (VQ-VAE 6,000, encoder 4,000 unless given).
    #[arg(long)]
    pub steps: Option<usize>,
    #[arg(long, default_value_t = 64)]
    pub batch: usize,
    /// Seed of initialisation and sampling (VQ-VAE 7, encoder 11 unless given).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Unpacked Bandai data (see `scripts/unpack-data`).
    #[arg(long, default_value = "data/bandai")]
    pub data: PathBuf,
    #[arg(long, default_value = "../shared/data/bandai-namco/split.tsv")]
    pub split: PathBuf,
    /// Checkpoints go here; a run there is resumed.
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// The trained weights and their record (`<out>.bin`, `<out>.json`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl RunOptions {
    /// Train windows every `hop` frames with mirrored copies, and validation windows.
    fn windows(&self, hop: usize) -> Result<(WindowSet, WindowSet)> {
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

    fn unknown_size(&self) -> Box<dyn std::error::Error> {
        format!("unknown size '{}' (cpu, paper)", self.size).into()
    }
}

/// The encoder's loss and how its codes reach the decoder.
#[derive(Clone, Debug)]
pub struct EncoderLoss {
    pub classification_weight: f64,
    /// lambda: weight of the reconstruction against the code classification.
    pub reconstruction_weight: f64,
    /// Extra weight on joint positions within the reconstruction.
    pub position_weight: f64,
    pub selection: CodeSelection,
    /// Leave out the Gumbel noise.
    pub no_gumbel_noise: bool,
    pub learning_rate: f64,
    /// Start from these encoder weights (a fine-tune) instead of a fresh initialisation.
    pub init: Option<PathBuf>,
    /// Fine-tune the decoder with the encoder (codebooks stay frozen).
    pub tune_decoder: bool,
}

/// Writes `<out>.bin` and its record `<out>.json`.
fn write_weights(out: &Path, bytes: &[u8], record: &impl serde::Serialize) -> Result<()> {
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent)?;
    }
    std::fs::write(out.with_extension("bin"), bytes)?;
    std::fs::write(out.with_extension("json"), serde_json::to_string_pretty(record)? + "\n")?;
    println!("wrote {}", out.with_extension("bin").display());
    Ok(())
}

/// Trains the VQ-VAE motion prior (defaults: 6,000 steps, seed 7); `command` goes in the record.
pub fn train_vqvae(variant: Variant, run: &RunOptions, command: &str) -> Result<()> {
    let name = match variant {
        Variant::PartAware => "part_aware",
        Variant::Holistic => "holistic",
    };
    let model = VqVaeConfig::by_name(&run.size, variant).ok_or_else(|| run.unknown_size())?;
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
    let (bundle, record) = vqvae::train(&config, &train_set, &validation_set, &run_dir, command)?;
    write_weights(&out, &bundle.to_bytes()?, &record)
}

/// Trains the sensor encoder against the frozen VQ-VAE in `prior` (defaults: 4,000 steps, seed 11).
pub fn train_encoder(prior: &Path, loss: &EncoderLoss, run: &RunOptions, command: &str) -> Result<()> {
    let prior_bytes = read_file(prior)?;
    let bundle = VqVaeBundle::from_bytes(&prior_bytes)?;
    let codebook_size = bundle.config.codebook_size;
    let mut model = match run.size.as_str() {
        "cpu" => EncoderConfig::cpu(codebook_size),
        "paper" => EncoderConfig::paper(codebook_size),
        _ => return Err(run.unknown_size()),
    };
    model.selection = loss.selection;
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
        init_from: loss.init.as_ref().map(|p| p.display().to_string()),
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
        prior_path: prior,
        prior_bytes: &prior_bytes,
        train_set: &train_set,
        validation_set: &validation_set,
    };
    let (bytes, record) = encoder::train(&config, inputs, &run_dir, command)?;
    write_weights(&out, &bytes, &record)
}

/// Trains the IMUPoser-style baseline on the encoder's windows, normalised by `prior`'s
/// normaliser (defaults: 4,000 steps, seed 13).
pub fn train_imuposer(prior: &Path, run: &RunOptions, command: &str) -> Result<()> {
    let bundle = VqVaeBundle::from_bytes(&read_file(prior)?)?;
    let model = match run.size.as_str() {
        "cpu" => ImuPoserConfig::cpu(),
        "paper" => ImuPoserConfig::paper(),
        _ => return Err(run.unknown_size()),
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

/// No training: f16 copies of a trained encoder and its VQ-VAE (`<name>.f16.bin`, with a `.json`
/// naming the source), which the npm package embeds.
pub fn half_precision(encoder: &Path, prior: &Path, command: &str) -> Result<()> {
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
