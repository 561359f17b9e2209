//! The augmentation ablation of the VQ-VAE: each augmented fine-tune against the control (the
//! same fine-tune without augmentation), on the two validation sets only. An augmentation is kept
//! when it lowers the out-of-distribution validation error without raising the in-distribution
//! one by more than 5%.

use std::path::PathBuf;

use serde::Serialize;

use super::capture_report::ModelFacts;
use super::vqvae::score_reconstruction;
use crate::Result;
use crate::data::dataset::WindowSet;
use crate::data::manifest::{DEFAULT_MANIFEST, Manifest, Part, Split};
use crate::data::read_file;
use crate::report::{OrderedMap, command, table, write_report};
use ego4o::prior::VqVaeBundle;

/// How much the in-distribution validation error may rise for an augmentation to be kept.
pub const IN_DISTRIBUTION_TOLERANCE: f64 = 1.05;

/// What `eval augmentations` compares.
///
/// Also its flags.
#[derive(Clone, Debug, clap::Args)]
pub struct AblationOptions {
    /// The shipped weights the runs started from, for reference.
    #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
    pub shipped: PathBuf,
    /// The control: the same fine-tune without augmentation.
    #[arg(long)]
    pub control: PathBuf,
    /// An augmented run's weights, `<augmentation>=<path>` (repeatable).
    #[arg(long = "candidate", value_parser = parse_candidate)]
    pub candidates: Vec<(String, PathBuf)>,
    #[arg(long, default_value = DEFAULT_MANIFEST)]
    pub manifest: PathBuf,
    #[arg(long, default_value = "bandai")]
    pub dataset: String,
    #[arg(long, default_value = "hdm05")]
    pub ood: String,
    #[arg(long, default_value = "reports")]
    pub reports: PathBuf,
    #[arg(long, default_value = "augmentations")]
    pub name: String,
}

fn parse_candidate(text: &str) -> std::result::Result<(String, PathBuf), String> {
    text.split_once('=').map(|(name, path)| (name.to_string(), PathBuf::from(path))).ok_or_else(|| format!("'{text}' is not <augmentation>=<weights>"))
}

/// One set of weights on both validation sets.
#[derive(Clone, Debug, Serialize)]
pub struct RunScores {
    pub weights: String,
    /// The training command from the weights' record.
    pub command: Option<String>,
    pub in_distribution_mm: f64,
    pub ood_mm: f64,
}

/// An augmented run against the control.
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    #[serde(flatten)]
    pub scores: RunScores,
    /// Its errors over the control's.
    pub in_distribution_ratio: f64,
    pub ood_ratio: f64,
    pub kept: bool,
}

/// `reports/augmentations.json`.
#[derive(Clone, Debug, Serialize)]
pub struct AblationReport {
    pub in_distribution: String,
    pub ood: String,
    pub in_distribution_tolerance: f64,
    pub shipped: RunScores,
    pub control: RunScores,
    pub candidates: OrderedMap<String, Candidate>,
}

/// Scores every run on both validation sets and writes `<name>.json` and `.md`.
pub fn run(options: &AblationOptions) -> Result<AblationReport> {
    let manifest = Manifest::load(&options.manifest)?;
    let validation = |dataset: &str| -> Result<(String, WindowSet)> {
        let part = Part { dataset: dataset.to_string(), split: Split::Val };
        Ok((part.to_string(), manifest.scoring_windows(&part)?))
    };
    let ((in_name, in_set), (ood_name, ood_set)) = (validation(&options.dataset)?, validation(&options.ood)?);
    let score = |path: &PathBuf| -> Result<RunScores> {
        let bytes = read_file(path)?;
        let bundle = VqVaeBundle::from_bytes(&bytes)?;
        let scores = RunScores {
            weights: path.display().to_string(),
            // A run without its record is still scored.
            command: ModelFacts::of(path, bytes.len()).ok().and_then(|facts| facts.command),
            in_distribution_mm: score_reconstruction(&bundle, &in_set.windows, &in_set.valid)?.mpjpe_mm,
            ood_mm: score_reconstruction(&bundle, &ood_set.windows, &ood_set.valid)?.mpjpe_mm,
        };
        println!("{}: {in_name} {:.2} mm, {ood_name} {:.2} mm", scores.weights, scores.in_distribution_mm, scores.ood_mm);
        Ok(scores)
    };
    let (shipped, control) = (score(&options.shipped)?, score(&options.control)?);
    let candidates = options
        .candidates
        .iter()
        .map(|(name, path)| {
            let scores = score(path)?;
            let in_distribution_ratio = scores.in_distribution_mm / control.in_distribution_mm;
            let ood_ratio = scores.ood_mm / control.ood_mm;
            let kept = ood_ratio < 1.0 && in_distribution_ratio <= IN_DISTRIBUTION_TOLERANCE;
            Ok((name.clone(), Candidate { scores, in_distribution_ratio, ood_ratio, kept }))
        })
        .collect::<Result<Vec<_>>>()?;
    let report = AblationReport {
        in_distribution: in_name,
        ood: ood_name,
        in_distribution_tolerance: IN_DISTRIBUTION_TOLERANCE,
        shipped,
        control,
        candidates: OrderedMap(candidates),
    };
    write_report(&options.reports, &options.name, &report, &report.markdown())?;
    println!("wrote {}", options.reports.join(format!("{}.json", options.name)).display());
    Ok(report)
}

impl AblationReport {
    pub fn markdown(&self) -> String {
        let row = |name: &str, s: &RunScores, ratios: Option<(f64, f64, bool)>| {
            let mut row = vec![name.to_string(), format!("{:.2}", s.in_distribution_mm), format!("{:.2}", s.ood_mm)];
            row.extend(match ratios {
                Some((a, b, kept)) => [format!("{a:.3}"), format!("{b:.3}"), if kept { "kept" } else { "dropped" }.to_string()],
                None => [String::new(), String::new(), String::new()],
            });
            row
        };
        let mut rows = vec![row("shipped (start of every run)", &self.shipped, None), row("control (no augmentation)", &self.control, None)];
        rows.extend(self.candidates.iter().map(|(name, c)| row(name, &c.scores, Some((c.in_distribution_ratio, c.ood_ratio, c.kept)))));
        let commands: Vec<String> = std::iter::once(("control", &self.control))
            .chain(self.candidates.iter().map(|(n, c)| (n.as_str(), &c.scores)))
            .map(|(name, s)| format!("- {name}: `{}`", s.command.as_deref().unwrap_or("(no record)")))
            .collect();
        format!(
            "# Augmentation ablation of the VQ-VAE\n\nGenerated by `{}`.\n\
             Part-aware VQ-VAE reconstruction MPJPE (mm) on the validation sets only ({} and {}, every clip).\n\
             An augmentation is kept when its {} error is below the control's and its {} error at most\n\
             {:.2}x the control's.\n\n{}\nRuns:\n\n{}\n",
            command("eval", "augmentations"),
            self.in_distribution,
            self.ood,
            self.ood,
            self.in_distribution,
            self.in_distribution_tolerance,
            table(&["run", &self.in_distribution, &self.ood, "in-distribution / control", "out-of-distribution / control", "decision"], &rows),
            commands.join("\n"),
        )
    }
}
