//! Evaluates shipped models and writes `reports/<name>.json` and `.md`.
//!
//! `cargo run --release --features native --bin eval -- vqvae`

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};
use ego4o::evaluation::plot::grouped_bars;
use ego4o::evaluation::report::{table, write_report};
use ego4o::evaluation::vqvae::{ReconstructionScores, score_reconstruction};
use ego4o::models::vqvae::VqVaeBundle;
use ego4o::motion::window::WINDOW_FRAMES;
use ego4o::train::dataset::{bandai_split, folder_files, load_windows};
use serde_json::json;

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    report: Report,
}

#[derive(Subcommand)]
enum Report {
    /// Reconstruction of test windows by both VQ-VAE variants.
    Vqvae {
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        part_aware: PathBuf,
        #[arg(long, default_value = "weights/vqvae-holistic-cpu.bin")]
        holistic: PathBuf,
        /// Evaluate every BVH / `.npy` under this folder instead of the Bandai test split.
        #[arg(long)]
        folder: Option<PathBuf>,
        #[arg(long, default_value = "data/bandai")]
        data: PathBuf,
        #[arg(long, default_value = "../shared/data/bandai-namco/split.tsv")]
        split: PathBuf,
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
        #[arg(long, default_value = "vqvae")]
        name: String,
    },
    /// The codes of the first test window and their decoded joints, for the wasm parity test.
    DecodeReference {
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        weights: PathBuf,
        #[arg(long, default_value = "data/bandai")]
        data: PathBuf,
        #[arg(long, default_value = "../shared/data/bandai-namco/split.tsv")]
        split: PathBuf,
        #[arg(long, default_value = "tests/fixtures/vqvae-decode-reference.json")]
        out: PathBuf,
    },
}

fn decode_reference(weights: &Path, data: &Path, split: &Path, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let bundle = VqVaeBundle::from_bytes(&std::fs::read(weights)?)?;
    let files = bandai_split(data, split, "test")?;
    let window = load_windows(&files[..1], WINDOW_FRAMES, false)?.windows.remove(0);
    let tokens = WINDOW_FRAMES / bundle.config.downsampling();
    let codes: Vec<u32> = bundle.encode_codes(&[window])?.remove(0).into_iter().flatten().collect();
    let joints = bundle.decode_joints(&codes, tokens)?.to_flat();
    let reference = json!({ "clip": files[0].0, "tokens": tokens, "codes": codes, "joints": joints });
    std::fs::write(out, serde_json::to_string(&reference)? + "\n")?;
    println!("wrote {}", out.display());
    Ok(())
}

fn scores_json(s: &ReconstructionScores) -> serde_json::Value {
    json!({
        "mpjpe_mm": s.mpjpe_mm,
        "pa_mpjpe_mm": s.pa_mpjpe_mm,
        "codebook_usage": s.codebook_usage,
        "per_part_mm": s.per_part_mm.iter().map(|(k, v)| (k.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (part_aware, holistic, folder, data, split, reports, name) = match Cli::parse().report {
        Report::DecodeReference { weights, data, split, out } => return decode_reference(&weights, &data, &split, &out),
        Report::Vqvae { part_aware, holistic, folder, data, split, reports, name } => {
            (part_aware, holistic, folder, data, split, reports, name)
        }
    };
    let (files, source) = match &folder {
        Some(folder) => (folder_files(folder)?, folder.display().to_string()),
        None => (bandai_split(&data, &split, "test")?, "Bandai test split".to_string()),
    };
    let test = load_windows(&files, WINDOW_FRAMES, false)?;
    println!("{} test windows from {} clips ({} too short)", test.windows.len(), files.len(), test.skipped.len());
    let mut results = Vec::new();
    for (key, path) in [("part_aware", &part_aware), ("holistic", &holistic)] {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let bundle = VqVaeBundle::from_bytes(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        let started = std::time::Instant::now();
        let scores = score_reconstruction(&bundle, &test.windows)?;
        println!("{key}: MPJPE {:.2} mm, PA-MPJPE {:.2} mm, usage {:.3} ({:.0} s)", scores.mpjpe_mm, scores.pa_mpjpe_mm, scores.codebook_usage, started.elapsed().as_secs_f64());
        results.push((key, bytes.len(), bundle.config.clone(), scores));
    }
    let report = json!({
        "source": source,
        "windows": test.windows.len(),
        "skipped_clips": test.skipped.len(),
        "window_frames": WINDOW_FRAMES,
        "weights_bytes": results[0].1,
        "holistic_weights_bytes": results[1].1,
        "test": results.iter().map(|(k, _, _, s)| (k.to_string(), scores_json(s))).collect::<serde_json::Map<_, _>>(),
        "configs": results.iter().map(|(k, _, c, _)| (k.to_string(), json!(c))).collect::<serde_json::Map<_, _>>(),
    });
    let rows: Vec<Vec<String>> = results
        .iter()
        .map(|(k, bytes, _, s)| {
            vec![
                k.replace('_', "-"),
                format!("{:.2}", s.mpjpe_mm),
                format!("{:.2}", s.pa_mpjpe_mm),
                format!("{:.3}", s.codebook_usage),
                format!("{:.2}", *bytes as f64 / 1e6),
            ]
        })
        .collect();
    let parts: Vec<String> = results[0].3.per_part_mm.iter().map(|(p, _)| p.clone()).collect();
    let plot = grouped_bars(
        "VQ-VAE reconstruction error per body part (root: pelvis drift)",
        "mm",
        &parts,
        &results
            .iter()
            .map(|(k, _, _, s)| (k.replace('_', "-"), s.per_part_mm.iter().map(|(_, e)| *e).collect()))
            .collect::<Vec<_>>(),
    );
    std::fs::create_dir_all(&reports)?;
    std::fs::write(reports.join(format!("{name}.svg")), plot)?;
    let part_rows: Vec<Vec<String>> = parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut row = vec![p.clone()];
            row.extend(results.iter().map(|(_, _, _, s)| format!("{:.2}", s.per_part_mm[i].1)));
            row
        })
        .collect();
    let markdown = format!(
        "# VQ-VAE reconstruction\n\nGenerated by `cargo run --release --features native --bin eval -- vqvae`.\n\
         {} windows of {WINDOW_FRAMES} frames (hop {WINDOW_FRAMES}) from {source}; {} clips shorter than a window skipped.\n\
         Errors in mm after decode(quantise(encode(x))); MPJPE is root-relative, PA-MPJPE per-frame Procrustes.\n\n{}\n\
         ## Per body part (mm)\n\n{}\n![per-part error]({name}.svg)\n",
        test.windows.len(),
        test.skipped.len(),
        table(&["variant", "MPJPE", "PA-MPJPE", "codebook usage", "weights (MB)"], &rows),
        table(&["part", "part-aware", "holistic"], &part_rows),
    );
    write_report(&reports, &name, &report, &markdown)?;
    println!("wrote {}", reports.join(format!("{name}.json")).display());
    Ok(())
}
