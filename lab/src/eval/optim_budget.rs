//! The `optim-budget` report: test-time optimisation at several L-BFGS budgets and latent-anchor
//! weights, its error, residuals and time per window against the encoder alone.

use std::path::PathBuf;

use serde::Serialize;

use ego4o::optimise::{EnergyWeights, OptimiseOptions};
use ego4o::sensors::noise::NoiseModel;

use super::capture::{CaptureScores, Method, MethodKey, MethodScores, evaluate_capture};
use super::ego4o_imu::{OptimisedCapture, thread_pipelines};
use super::inputs::{CaptureWeights, Source, sensed};
use crate::Result;
use crate::report::{command, table, write_report};

/// What `eval optim-budget` tries (in the order of its flags).
#[derive(Clone, Debug)]
pub struct BudgetOptions {
    pub weights: CaptureWeights,
    /// L-BFGS iterations tried at the default energy weights.
    pub budgets: Vec<usize>,
    /// Test windows, spread evenly over the split.
    pub windows: usize,
    /// Latent-anchor weights tried at the default budget.
    pub anchors: Vec<f64>,
    pub source: Source,
    pub seed: u64,
    pub reports: PathBuf,
    pub name: String,
}

/// `reports/optim-budget.json`.
#[derive(Clone, Debug, Serialize)]
pub struct BudgetReport {
    pub source: String,
    pub windows: usize,
    pub threads: usize,
    pub default_iterations: usize,
    /// The encoder alone on the same windows.
    pub plain: MethodScores,
    pub budgets: Vec<BudgetRow>,
}

/// Ego4o-IMU at one budget and anchor weight.
#[derive(Clone, Debug, Serialize)]
pub struct BudgetRow {
    pub iterations: usize,
    pub latent_anchor: f64,
    pub scores: MethodScores,
    pub window_ms_median: f64,
    pub window_ms_p95: f64,
}

/// Runs the sweep and writes `<name>.json` and `.md`.
pub fn run(options: &BudgetOptions) -> Result<BudgetReport> {
    let ego4o = options.weights.model()?;
    let pipelines = thread_pipelines(&options.weights)?;
    let (test, source) = options.source.spread_windows(Some(options.windows))?;
    let (truth, signals) = sensed(&test)?;
    let noise = NoiseModel::consumer_devices();
    let plain_method = [Method { key: MethodKey::Ego4oImuNoOptim, capturer: &ego4o }];
    let plain = evaluate_capture(&plain_method, &truth, &signals, &noise, options.seed)?.average_where(|_| true);
    let default = OptimiseOptions::default();
    let budgets = options.budgets.iter().map(|&iterations| OptimiseOptions { iterations, ..default });
    let anchored = options.anchors.iter().map(|&latent_anchor| OptimiseOptions {
        weights: EnergyWeights { latent_anchor, ..default.weights },
        ..default
    });
    let mut rows = Vec::new();
    for optimise in budgets.chain(anchored) {
        let optimised = OptimisedCapture::new(&pipelines, optimise);
        let method = [Method { key: MethodKey::Ego4oImu, capturer: &optimised }];
        let scores = evaluate_capture(&method, &truth, &signals, &noise, options.seed)?.average_where(|_| true);
        let timing = optimised.latency().ok_or("no window was optimised")?;
        println!(
            "{} iterations, anchor {}: MPJPE {:.1} mm, {:.0} ms per window",
            optimise.iterations,
            optimise.weights.latent_anchor,
            scores.of(MethodKey::Ego4oImu.clean()).mpjpe_mm,
            timing.median_ms
        );
        rows.push(BudgetRow {
            iterations: optimise.iterations,
            latent_anchor: optimise.weights.latent_anchor,
            scores,
            window_ms_median: timing.median_ms,
            window_ms_p95: timing.p95_ms,
        });
    }
    let report = BudgetReport {
        source,
        windows: test.windows.len(),
        threads: pipelines.len(),
        default_iterations: default.iterations,
        plain,
        budgets: rows,
    };
    write_report(&options.reports, &options.name, &report, &report.markdown())?;
    println!("wrote {}", options.reports.join(format!("{}.json", options.name)).display());
    Ok(report)
}

impl BudgetReport {
    pub fn markdown(&self) -> String {
        let default = OptimiseOptions::default();
        // Clean and noisy MPJPE, then the clean residuals and jitter, of one method.
        let scores_cells = |scores: &MethodScores, method: MethodKey| {
            let (clean, noisy): (CaptureScores, CaptureScores) = (scores.of(method.clean()), scores.of(method.noisy()));
            vec![
                format!("{:.1}", clean.mpjpe_mm),
                format!("{:.1}", noisy.mpjpe_mm),
                format!("{:.1}", clean.orientation_residual),
                format!("{:.2}", clean.acceleration_residual),
                format!("{:.3}", clean.jitter_km_s3),
            ]
        };
        let mut plain_row = vec!["0 (encoder only)".to_string(), "-".into()];
        plain_row.extend(scores_cells(&self.plain, MethodKey::Ego4oImuNoOptim));
        plain_row.push("-".into());
        let mut table_rows = vec![plain_row];
        for row in &self.budgets {
            let mut cells = vec![row.iterations.to_string(), row.latent_anchor.to_string()];
            cells.extend(scores_cells(&row.scores, MethodKey::Ego4oImu));
            cells.push(format!("{:.0} / {:.0}", row.window_ms_median, row.window_ms_p95));
            table_rows.push(cells);
        }
        format!(
            "# Test-time optimisation budget\n\nGenerated by `{}`.\n\
             {} windows from {}, each on all 24 configurations; two refiner threads share the machine,\n\
             so a window's time is that of one core under a parallel neighbour. The library's default is {} iterations\n\
             with a latent anchor of {}; the rows at that budget with other anchors are the term's ablation.\n\n{}",
            command("eval", "optim-budget"),
            self.windows,
            self.source,
            self.default_iterations,
            default.weights.latent_anchor,
            table(
                &[
                    "L-BFGS iterations",
                    "latent anchor",
                    "MPJPE clean",
                    "MPJPE noisy",
                    "orientation residual (deg)",
                    "acceleration residual (m/s^2)",
                    "jitter (km/s^3)",
                    "ms per window (median / p95)"
                ],
                &table_rows
            ),
        )
    }
}
