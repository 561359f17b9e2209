//! Trains the VQ-VAE motion prior on the Bandai train split.
//!
//! `cargo run --release --features native --bin train -- vqvae --variant part-aware`

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use ego4o::models::vqvae::{Variant, VqVaeConfig};
use ego4o::train::dataset::{bandai_split, load_windows};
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

#[derive(Subcommand)]
enum Model {
    /// The VQ-VAE motion prior.
    Vqvae {
        #[arg(long, value_enum, default_value = "part-aware")]
        variant: VariantArg,
        /// Size: `cpu` (ships) or `paper` (for a GPU).
        #[arg(long, default_value = "cpu")]
        size: String,
        #[arg(long, default_value_t = 6000)]
        steps: usize,
        #[arg(long, default_value_t = 64)]
        batch: usize,
        #[arg(long, default_value_t = 7)]
        seed: u64,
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
    },
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let Model::Vqvae { variant, size, steps, batch, seed, data, split, run_dir, out } = Cli::parse().model;
    let (variant, name) = match variant {
        VariantArg::PartAware => (Variant::PartAware, "part_aware"),
        VariantArg::Holistic => (Variant::Holistic, "holistic"),
    };
    let model = VqVaeConfig::by_name(&size, variant).ok_or(format!("unknown size '{size}' (cpu, paper)"))?;
    let config = TrainConfig {
        model,
        size: size.clone(),
        steps,
        batch,
        learning_rate: 2e-4,
        warmup_steps: 200,
        commitment: 0.02,
        position_weight: 1.0,
        ema_decay: 0.99,
        dead_fraction: 0.1,
        seed,
        validate_every: 500,
        checkpoint_every: 250,
        hop: 4,
    };
    let started = std::time::Instant::now();
    let train_set = load_windows(&bandai_split(&data, &split, "train")?, config.hop, true)?;
    let validation_set = load_windows(&bandai_split(&data, &split, "val")?, 64, false)?;
    println!(
        "{} train windows, {} validation windows, loaded in {:.0} s",
        train_set.windows.len(),
        validation_set.windows.len(),
        started.elapsed().as_secs_f64()
    );
    let run_dir = run_dir.unwrap_or_else(|| PathBuf::from(format!("runs/vqvae-{name}-{size}")));
    let out = out.unwrap_or_else(|| PathBuf::from(format!("weights/vqvae-{name}-{size}")));
    let (bundle, record) = train(&config, &train_set, &validation_set, &run_dir, &command)?;
    if let Some(parent) = out.parent() {
        std::fs::create_dir_all(parent)?;
    }
    std::fs::write(out.with_extension("bin"), bundle.to_bytes()?)?;
    std::fs::write(out.with_extension("json"), serde_json::to_string_pretty(&record)?)?;
    println!("wrote {}", out.with_extension("bin").display());
    Ok(())
}
