//! Reconstruction quality of the VQ-VAE on test windows (MPJPE, PA-MPJPE, per-part error and
//! codebook usage) and the `vqvae` report of both variants.

use std::collections::HashSet;
use std::path::PathBuf;

use serde::{Serialize, Serializer};

use super::inputs::{ScoredSet, Source};
use super::metrics::{mean_over, pa_mpjpe, per_joint_errors, root_error};
use crate::data::read_file;
use crate::plot::grouped_bars;
use crate::report::{command, table, write_plot, write_report};
use ego4o::Result;
use ego4o::prior::{VqVaeBundle, VqVaeConfig};
use ego4o::motion::representation::{BodyPart, Features, recover_joints};
use ego4o::motion::skeleton::JOINT_COUNT;
use ego4o::motion::window::{MOTION_FPS, WINDOW_FRAMES};

#[derive(Clone, Debug, Serialize)]
pub struct ReconstructionScores {
    pub mpjpe_mm: f64,
    pub pa_mpjpe_mm: f64,
    /// Fraction of all codes chosen at least once over the test windows.
    pub codebook_usage: f64,
    /// Mean root-relative error of each part's joints (the root part: pelvis drift), mm; written
    /// as an object keyed by the part's name.
    #[serde(serialize_with = "by_part_name")]
    pub per_part_mm: Vec<(BodyPart, f64)>,
    #[serde(skip)]
    pub windows: usize,
}

fn by_part_name<S: Serializer>(errors: &[(BodyPart, f64)], serializer: S) -> std::result::Result<S::Ok, S::Error> {
    serializer.collect_map(errors.iter().map(|(part, e)| (part.name(), e)))
}

/// Reconstruction scores over the real frames of each window (`valid[i]` of window i).
pub fn score_reconstruction(bundle: &VqVaeBundle, windows: &[Features], valid: &[usize]) -> Result<ReconstructionScores> {
    let (mut total, mut total_pa) = (0.0, 0.0);
    let mut parts = vec![0.0; BodyPart::ALL.len()];
    let books = bundle.model.codebooks.len();
    let mut used: Vec<HashSet<u32>> = vec![HashSet::new(); books];
    for (chunk, valid) in windows.chunks(64).zip(valid.chunks(64)) {
        let reconstructions = bundle.reconstruct(chunk)?;
        for codes in bundle.encode_codes(chunk)? {
            for (book, tokens) in codes.into_iter().enumerate() {
                used[book].extend(tokens);
            }
        }
        for ((truth, recon), &valid) in chunk.iter().zip(&reconstructions).zip(valid) {
            let (truth, recon) = (recover_joints(truth, MOTION_FPS)?, recover_joints(recon, MOTION_FPS)?);
            let (truth, recon) = (truth.slice(0, valid), recon.slice(0, valid));
            let joints = per_joint_errors(&recon, &truth);
            total += mean_over(&joints, 0..JOINT_COUNT);
            total_pa += pa_mpjpe(&recon, &truth);
            for (p, part) in BodyPart::ALL.iter().enumerate() {
                parts[p] += match part {
                    BodyPart::Root => root_error(&recon, &truth),
                    _ => mean_over(&joints, part.joints().iter().copied()),
                };
            }
        }
    }
    let n = windows.len().max(1) as f64;
    let codes_total: usize = bundle.model.codebooks.iter().map(|b| b.size()).sum();
    Ok(ReconstructionScores {
        mpjpe_mm: total / n * 1000.0,
        pa_mpjpe_mm: total_pa / n * 1000.0,
        codebook_usage: used.iter().map(|u| u.len()).sum::<usize>() as f64 / codes_total as f64,
        per_part_mm: BodyPart::ALL
            .iter()
            .zip(parts)
            .map(|(part, e)| (*part, e / n * 1000.0))
            .collect(),
        windows: windows.len(),
    })
}

/// What `eval vqvae` scores: the two variants' weight files on the windows of `source`.
///
/// Also its flags.
#[derive(Clone, Debug, clap::Args)]
pub struct VqvaeOptions {
    #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
    pub part_aware: PathBuf,
    #[arg(long, default_value = "weights/vqvae-holistic-cpu.bin")]
    pub holistic: PathBuf,
    #[command(flatten)]
    pub source: Source,
    #[arg(long, default_value = "reports")]
    pub reports: PathBuf,
    #[arg(long, default_value = "vqvae")]
    pub name: String,
}

/// One value for each VQ-VAE variant.
#[derive(Clone, Debug, Serialize)]
pub struct PerVariant<T> {
    pub part_aware: T,
    pub holistic: T,
}

impl<T> PerVariant<T> {
    /// Both, with the names the tables give them.
    pub fn labelled(&self) -> [(&'static str, &T); 2] {
        [("part-aware", &self.part_aware), ("holistic", &self.holistic)]
    }
}

/// `reports/vqvae.json`.
#[derive(Clone, Debug, Serialize)]
pub struct VqvaeReport {
    #[serde(flatten)]
    pub scored: ScoredSet,
    pub window_frames: usize,
    /// The part-aware weight file's size.
    pub weights_bytes: usize,
    pub holistic_weights_bytes: usize,
    /// Over every window, padded ones on their real frames.
    pub test: PerVariant<ReconstructionScores>,
    /// Over the windows of clips at least one window long (the figures before short clips
    /// counted).
    pub test_full_windows: PerVariant<ReconstructionScores>,
    /// Motion from another lab (`--ood`), absent for a folder.
    pub ood: Option<OodReconstruction>,
    pub configs: PerVariant<VqVaeConfig>,
}

/// Reconstruction of the out-of-distribution set.
#[derive(Clone, Debug, Serialize)]
pub struct OodReconstruction {
    #[serde(flatten)]
    pub scored: ScoredSet,
    pub test: PerVariant<ReconstructionScores>,
    /// Out-of-distribution MPJPE over the in-distribution `test` MPJPE.
    pub mpjpe_ratio_to_in_distribution: PerVariant<f64>,
}

/// Scores both variants on the test windows and writes `<name>.json`, `.md` and `.svg`.
pub fn run(options: &VqvaeOptions) -> crate::Result<VqvaeReport> {
    let load = |path: &PathBuf| -> crate::Result<(usize, VqVaeBundle)> {
        let bytes = read_file(path)?;
        let bundle = VqVaeBundle::from_bytes(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok((bytes.len(), bundle))
    };
    let (weights_bytes, part_aware) = load(&options.part_aware)?;
    let (holistic_weights_bytes, holistic) = load(&options.holistic)?;
    let score = |windows: &[Features], valid: &[usize], what: &str| -> crate::Result<PerVariant<ReconstructionScores>> {
        let started = std::time::Instant::now();
        let scores = PerVariant {
            part_aware: score_reconstruction(&part_aware, windows, valid)?,
            holistic: score_reconstruction(&holistic, windows, valid)?,
        };
        for (key, s) in scores.labelled() {
            println!("{what}, {key}: MPJPE {:.2} mm, PA-MPJPE {:.2} mm, usage {:.3}", s.mpjpe_mm, s.pa_mpjpe_mm, s.codebook_usage);
        }
        println!("({:.0} s)", started.elapsed().as_secs_f64());
        Ok(scores)
    };
    let (test, source) = options.source.scored_windows()?;
    let scores = score(&test.windows, &test.valid, &source)?;
    let full: Vec<usize> = (0..test.windows.len()).filter(|&i| test.valid[i] == WINDOW_FRAMES).collect();
    let full_windows: Vec<Features> = full.iter().map(|&i| test.windows[i].clone()).collect();
    let test_full_windows = score(&full_windows, &vec![WINDOW_FRAMES; full.len()], "full windows")?;
    let ood = match options.source.ood_windows()? {
        None => None,
        Some((set, ood_source)) => {
            let ood_scores = score(&set.windows, &set.valid, &ood_source)?;
            Some(OodReconstruction {
                scored: ScoredSet::of(&set, ood_source),
                mpjpe_ratio_to_in_distribution: PerVariant {
                    part_aware: ood_scores.part_aware.mpjpe_mm / scores.part_aware.mpjpe_mm,
                    holistic: ood_scores.holistic.mpjpe_mm / scores.holistic.mpjpe_mm,
                },
                test: ood_scores,
            })
        }
    };
    let report = VqvaeReport {
        scored: ScoredSet::of(&test, source),
        window_frames: WINDOW_FRAMES,
        weights_bytes,
        holistic_weights_bytes,
        test: scores,
        test_full_windows,
        ood,
        configs: PerVariant { part_aware: part_aware.config.clone(), holistic: holistic.config.clone() },
    };
    write_plot(&options.reports, &options.name, &report.plot())?;
    write_report(&options.reports, &options.name, &report, &report.markdown(&options.name))?;
    println!("wrote {}", options.reports.join(format!("{}.json", options.name)).display());
    Ok(report)
}

impl VqvaeReport {
    fn bytes(&self) -> PerVariant<usize> {
        PerVariant { part_aware: self.weights_bytes, holistic: self.holistic_weights_bytes }
    }

    /// Per-part error of both variants.
    pub fn plot(&self) -> String {
        let parts: Vec<String> = self.test.part_aware.per_part_mm.iter().map(|(p, _)| p.name().to_string()).collect();
        let series: Vec<(String, Vec<f64>)> =
            self.test.labelled().iter().map(|(label, s)| (label.to_string(), s.per_part_mm.iter().map(|(_, e)| *e).collect())).collect();
        grouped_bars("VQ-VAE reconstruction error per body part (root: pelvis drift)", "mm", &parts, &series)
    }

    /// The report's tables; `name` is the report's, whose `.svg` it shows.
    pub fn markdown(&self, name: &str) -> String {
        let bytes = self.bytes();
        let rows_of = |set: &str, scores: &PerVariant<ReconstructionScores>| -> Vec<Vec<String>> {
            scores
                .labelled()
                .iter()
                .zip(bytes.labelled())
                .map(|((label, s), (_, bytes))| {
                    vec![
                        set.to_string(),
                        label.to_string(),
                        format!("{:.2}", s.mpjpe_mm),
                        format!("{:.2}", s.pa_mpjpe_mm),
                        format!("{:.3}", s.codebook_usage),
                        format!("{:.2}", *bytes as f64 / 1e6),
                    ]
                })
                .collect()
        };
        let mut rows = rows_of(&format!("{} (every clip)", self.scored.source), &self.test);
        rows.extend(rows_of(&format!("{} (clips of a window or more)", self.scored.source), &self.test_full_windows));
        let ood_line = match &self.ood {
            Some(ood) => {
                rows.extend(rows_of(&format!("{} (out of distribution)", ood.scored.source), &ood.test));
                format!(
                    "Out of distribution: {} windows from {} ({} clips padded, {} too short); its MPJPE is {:.2}x the \
                     in-distribution figure (part-aware), {:.2}x (holistic).\n",
                    ood.scored.windows,
                    ood.scored.source,
                    ood.scored.padded_clips,
                    ood.scored.skipped_clips,
                    ood.mpjpe_ratio_to_in_distribution.part_aware,
                    ood.mpjpe_ratio_to_in_distribution.holistic
                )
            }
            None => String::new(),
        };
        let part_rows: Vec<Vec<String>> = self
            .test
            .part_aware
            .per_part_mm
            .iter()
            .enumerate()
            .map(|(i, (part, _))| {
                let mut row = vec![part.name().to_string()];
                row.extend(self.test.labelled().iter().map(|(_, s)| format!("{:.2}", s.per_part_mm[i].1)));
                row
            })
            .collect();
        format!(
            "# VQ-VAE reconstruction\n\nGenerated by `{}`.\n\
             {} windows of {WINDOW_FRAMES} frames (hop {WINDOW_FRAMES}) from {}; {} clips shorter than a window scored on their\n\
             real frames in one window padded by holding the last pose, {} too short to use.\n{ood_line}\
             Errors in mm after decode(quantise(encode(x))); MPJPE is root-relative, PA-MPJPE per-frame Procrustes.\n\n{}\n\
             ## Per body part (mm, {}, every clip)\n\n{}\n![per-part error]({name}.svg)\n",
            command("eval", "vqvae"),
            self.scored.windows,
            self.scored.source,
            self.scored.padded_clips,
            self.scored.skipped_clips,
            table(&["windows", "variant", "MPJPE", "PA-MPJPE", "codebook usage", "weights (MB)"], &rows),
            self.scored.source,
            table(&["part", "part-aware", "holistic"], &part_rows),
        )
    }
}
