//! Evaluates shipped models and writes `reports/<name>.json` and `.md`.
//!
//! `cargo run --release --features native --bin eval -- vqvae`
//! `cargo run --release --features native --bin eval -- capture`
//! `cargo run --release --features native --bin eval -- half-precision`

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};
use ego4o::evaluation::capture::{CaptureEvaluation, CaptureScores, Capturer, Method, evaluate_capture, sensor_count};
use ego4o::evaluation::timing::latency;
use ego4o::evaluation::wasm_bench::time_in_node;
use ego4o::optimisation::energy::EnergyWeights;
use ego4o::optimisation::{OptimiseOptions, Refiner};
use ego4o::sensors::calibration::Calibration;
use ego4o::evaluation::plot::grouped_bars;
use ego4o::evaluation::metrics::{max_joint_distance, mpjpe};
use ego4o::evaluation::report::{table, write_report};
use ego4o::evaluation::vqvae::{ReconstructionScores, score_reconstruction};
use ego4o::models::capture::{CaptureModel, CodeSelection};
use ego4o::models::imuposer::ImuPoserBundle;
use ego4o::models::mean_pose::MeanPose;
use ego4o::models::vqvae::VqVaeBundle;
use ego4o::motion::JointSequence;
use ego4o::motion::representation::{Features, recover_joints};
use ego4o::motion::window::{MOTION_FPS, WINDOW_FRAMES};
use ego4o::sensors::noise::NoiseModel;
use ego4o::sensors::slot::{CONFIGURATIONS, parse_configuration};
use ego4o::sensors::virtual_imu::sensed_window;
use ego4o::sensors::ImuWindow;
use ego4o::train::dataset::{WindowSet, bandai_split, folder_files, load_windows};
use ego4o::read_file;
use rand::SeedableRng;
use rand::rngs::SmallRng;
use serde_json::json;

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    report: Report,
}

/// Where test motion comes from.
#[derive(Args)]
struct Source {
    /// Evaluate every BVH / `.npy` under this folder instead of the Bandai test split.
    #[arg(long)]
    folder: Option<PathBuf>,
    /// Unpacked Bandai data (see `scripts/unpack-data`).
    #[arg(long, default_value = "data/bandai")]
    data: PathBuf,
    #[arg(long, default_value = "../shared/data/bandai-namco/split.tsv")]
    split: PathBuf,
    /// Which rows of the split: `test`, or `val` to choose settings without looking at the test set.
    #[arg(long, default_value = "test", value_parser = ["test", "val"])]
    part: String,
}

/// The shipped capture model: the sensor encoder and the VQ-VAE it was trained against.
#[derive(Args)]
struct CaptureWeights {
    #[arg(long, default_value = "weights/encoder-cpu.bin")]
    encoder: PathBuf,
    #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
    prior: PathBuf,
}

impl CaptureWeights {
    fn load(&self) -> Result<CaptureModel, Box<dyn std::error::Error>> {
        Ok(CaptureModel::from_bytes(&read_file(&self.encoder)?, &read_file(&self.prior)?)?)
    }
}

#[derive(Subcommand)]
enum Report {
    /// Reconstruction of test windows by both VQ-VAE variants.
    Vqvae {
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        part_aware: PathBuf,
        #[arg(long, default_value = "weights/vqvae-holistic-cpu.bin")]
        holistic: PathBuf,
        #[command(flatten)]
        source: Source,
        #[arg(long, default_value = "reports")]
        reports: PathBuf,
        #[arg(long, default_value = "vqvae")]
        name: String,
    },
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
    CaptureReference {
        #[command(flatten)]
        weights: CaptureWeights,
        #[command(flatten)]
        source: Source,
        #[arg(long, default_value = "tests/fixtures/capture-reference.json")]
        out: PathBuf,
    },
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
    /// The codes of the first test window and their decoded joints, for the wasm parity test.
    DecodeReference {
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        weights: PathBuf,
        #[command(flatten)]
        source: Source,
        #[arg(long, default_value = "tests/fixtures/vqvae-decode-reference.json")]
        out: PathBuf,
    },
}

fn decode_reference(weights: &Path, source: Source, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let bundle = VqVaeBundle::from_bytes(&read_file(weights)?)?;
    let (mut test, _) = source.scored_windows()?;
    let window = test.windows.swap_remove(0);
    let tokens = WINDOW_FRAMES / bundle.config.downsampling();
    let codes: Vec<u32> = bundle.encode_codes(&[window])?.remove(0).into_iter().flatten().collect();
    let joints = bundle.decode_joints(&codes, tokens)?.to_flat();
    let reference = json!({ "clip": test.clips[0], "tokens": tokens, "codes": codes, "joints": joints });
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

impl Source {
    /// The windows scored (hop 64, no mirroring) and a description of where they came from.
    fn scored_windows(&self) -> Result<(WindowSet, String), Box<dyn std::error::Error>> {
        let (files, source) = match &self.folder {
            Some(folder) => (folder_files(folder)?, folder.display().to_string()),
            None => (bandai_split(&self.data, &self.split, &self.part)?, format!("Bandai {} split", self.part)),
        };
        let windows = load_windows(&files, WINDOW_FRAMES, false)?;
        println!("{} windows from {source} ({} clips too short)", windows.windows.len(), windows.skipped.len());
        Ok((windows, source))
    }

    /// [`Self::scored_windows`], or `count` of them spread evenly over the split (so a quick run
    /// sees every kind of motion, not the first clips only; the description says so).
    fn spread_windows(&self, count: Option<usize>) -> Result<(WindowSet, String), Box<dyn std::error::Error>> {
        let (mut test, mut source) = self.scored_windows()?;
        if let Some(count) = count.filter(|&c| c > 0 && c < test.windows.len()) {
            let total = test.windows.len();
            test.windows = (0..count).map(|i| test.windows[i * total / count].clone()).collect();
            source += &format!(" ({count} of its {total} windows, evenly spread)");
        }
        Ok((test, source))
    }
}

fn vqvae_report(part_aware: &Path, holistic: &Path, source: Source, reports: &Path, name: &str) -> Result<(), Box<dyn std::error::Error>> {
    let (test, source) = source.scored_windows()?;
    let mut results = Vec::new();
    for (key, path) in [("part_aware", part_aware), ("holistic", holistic)] {
        let bytes = read_file(path)?;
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
    std::fs::create_dir_all(reports)?;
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
    write_report(reports, name, &report, &markdown)?;
    println!("wrote {}", reports.join(format!("{name}.json")).display());
    Ok(())
}

/// Ground-truth joints and clean signals of all five slots for each window.
fn sensed(windows: &[Features]) -> Result<(Vec<JointSequence>, Vec<ImuWindow>), Box<dyn std::error::Error>> {
    let mut truth = Vec::with_capacity(windows.len());
    let mut signals = Vec::with_capacity(windows.len());
    for window in windows {
        let (joints, window_signals) = sensed_window(window)?;
        truth.push(joints);
        signals.push(window_signals);
    }
    Ok((truth, signals))
}

/// Size, training time and steps of a shipped model, from its `.json` record.
fn model_facts(path: &Path, bytes: usize) -> Result<serde_json::Value, Box<dyn std::error::Error>> {
    let record_path = path.with_extension("json");
    let record: serde_json::Value = serde_json::from_slice(&read_file(&record_path)?)?;
    Ok(json!({
        "weights": path.display().to_string(),
        "weights_bytes": bytes,
        "train_seconds": record["seconds"],
        "steps": record["steps_done"],
        "command": record["command"],
    }))
}

fn scores_row(scores: &CaptureScores) -> serde_json::Value {
    json!({
        "mpjpe_mm": scores.mpjpe_mm,
        "arms_mm": scores.arms_mm,
        "legs_mm": scores.legs_mm,
        "pa_mpjpe_mm": scores.pa_mpjpe_mm,
        "root_mm": scores.root_mm,
        "jitter_km_s3": scores.jitter_km_s3,
        "orientation_residual": scores.orientation_residual,
        "acceleration_residual": scores.acceleration_residual,
    })
}

fn methods_json(rows: &[(String, CaptureScores)]) -> serde_json::Value {
    rows.iter().map(|(k, s)| (k.clone(), scores_row(s))).collect::<serde_json::Map<_, _>>().into()
}

struct CaptureArgs {
    weights: CaptureWeights,
    imuposer: PathBuf,
    seed: u64,
    optimise: OptimiseOptions,
    windows: Option<usize>,
    wasm_runs: usize,
    reports: PathBuf,
    name: String,
}

/// Ego4o-IMU decoded the other way than it was trained for: the selection's ablation row.
struct OtherSelection<'a>(&'a CaptureModel, CodeSelection);

impl<'a> OtherSelection<'a> {
    fn of(model: &'a CaptureModel) -> (&'static str, Self) {
        match model.config.selection {
            CodeSelection::Argmax => ("ego4o_imu_expected", Self(model, CodeSelection::Expected)),
            CodeSelection::Expected => ("ego4o_imu_argmax", Self(model, CodeSelection::Argmax)),
        }
    }
}

impl Capturer for OtherSelection<'_> {
    fn capture_joints(&self, windows: &[ImuWindow]) -> ego4o::Result<Vec<JointSequence>> {
        Ok(self.0.capture_with(windows, self.1)?.into_iter().map(|c| c.joints).collect())
    }
}

/// Ego4o-IMU with test-time optimisation; each batch of windows is split over two threads, one
/// refiner each, since the machine has two cores.
struct OptimisedCapture<'a> {
    model: &'a CaptureModel,
    refiners: [std::sync::Mutex<Refiner>; 2],
    options: OptimiseOptions,
    milliseconds: std::sync::Mutex<Vec<f64>>,
}

impl<'a> OptimisedCapture<'a> {
    fn new(model: &'a CaptureModel, options: OptimiseOptions) -> Self {
        let refiners = [(); 2].map(|_| std::sync::Mutex::new(Refiner::new(&model.prior)));
        Self { model, refiners, options, milliseconds: Default::default() }
    }

    fn latency(&self) -> Option<ego4o::evaluation::timing::Latency> {
        latency(self.milliseconds.lock().expect("timing lock").clone())
    }
}

impl Capturer for OptimisedCapture<'_> {
    fn capture_joints(&self, windows: &[ImuWindow]) -> ego4o::Result<Vec<JointSequence>> {
        let captures = self.model.capture(windows)?;
        let middle = windows.len().div_ceil(2);
        let halves = std::thread::scope(|scope| {
            let handles: Vec<_> = [(0..middle), (middle..windows.len())]
                .into_iter()
                .zip(&self.refiners)
                .map(|(range, refiner)| {
                    let (captures, windows) = (&captures[range.clone()], &windows[range]);
                    scope.spawn(move || {
                        let refiner = refiner.lock().expect("refiner lock");
                        captures
                            .iter()
                            .zip(windows)
                            .map(|(capture, window)| refiner.refine(capture, window, &Calibration::default(), &self.options))
                            .collect::<ego4o::Result<Vec<_>>>()
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().expect("refiner thread")).collect::<Vec<_>>()
        });
        let mut joints = Vec::with_capacity(windows.len());
        for half in halves {
            for refinement in half? {
                self.milliseconds.lock().expect("timing lock").push(refinement.milliseconds);
                joints.push(refinement.joints);
            }
        }
        Ok(joints)
    }
}

fn capture_report(args: CaptureArgs, source: Source) -> Result<(), Box<dyn std::error::Error>> {
    let (encoder_bytes, imuposer_bytes) = (read_file(&args.weights.encoder)?, read_file(&args.imuposer)?);
    let ego4o = args.weights.load()?;
    let imuposer = ImuPoserBundle::from_bytes(&imuposer_bytes)?;
    // The mean pose averages the same training windows the learned models saw.
    let train_set = load_windows(&bandai_split(&source.data, &source.split, "train")?, 8, true)?;
    let train_joints = train_set.windows.iter().map(|w| recover_joints(w, MOTION_FPS)).collect::<ego4o::Result<Vec<_>>>()?;
    let mean_pose = MeanPose::fit(&train_joints)?;
    drop((train_set, train_joints));
    let (test, source_name) = source.spread_windows(args.windows)?;
    let (truth, signals) = sensed(&test.windows)?;
    let optimised = OptimisedCapture::new(&ego4o, args.optimise);
    let (other_key, other_selection) = OtherSelection::of(&ego4o);
    let methods = [
        Method { key: "mean_pose", capturer: &mean_pose, reads_sensors: false },
        Method { key: "imuposer", capturer: &imuposer, reads_sensors: true },
        // The paper's Ego4o-IMU refines the encoder's latent; its "w/o optim" is the ablation.
        Method { key: "ego4o_imu_no_optim", capturer: &ego4o, reads_sensors: true },
        Method { key: "ego4o_imu", capturer: &optimised, reads_sensors: true },
        Method { key: other_key, capturer: &other_selection, reads_sensors: true },
    ];
    let noise = NoiseModel::consumer_devices();
    let started = std::time::Instant::now();
    let evaluation = evaluate_capture(&methods, &truth, &signals, &noise, args.seed)?;
    println!("scored {} configurations in {:.0} s", evaluation.configs.len(), started.elapsed().as_secs_f64());
    let average = evaluation.average_where(|_| true);
    let by_count: Vec<(usize, Vec<(String, CaptureScores)>)> =
        (1..=3).map(|n| (n, evaluation.average_where(|c| sensor_count(c) == n))).collect();
    let find = |rows: &[(String, CaptureScores)], key: &str| rows.iter().find(|(k, _)| k == key).map(|(_, s)| *s).expect("method");
    let below = |better: &str, worse: &str| {
        evaluation
            .configs
            .iter()
            .filter(|(c, _)| evaluation.scores(c, better).expect("scored").mpjpe_mm < evaluation.scores(c, worse).expect("scored").mpjpe_mm)
            .count()
    };
    // A method against IMUPoser, clean and noisy: the average MPJPE ratio and the configurations below it.
    let against_imuposer = |method: &str| {
        let noisy = format!("{method}_noisy");
        let ratio = |m: &str, baseline: &str| find(&average, m).mpjpe_mm / find(&average, baseline).mpjpe_mm;
        (
            [ratio(method, "imuposer"), ratio(&noisy, "imuposer_noisy")],
            [below(method, "imuposer"), below(&noisy, "imuposer_noisy")],
        )
    };
    let ([ratio, ratio_noisy], [configs_below, configs_below_noisy]) = against_imuposer("ego4o_imu");
    let ([ratio_no_optim, ratio_no_optim_noisy], [no_optim_below, no_optim_below_noisy]) = against_imuposer("ego4o_imu_no_optim");
    // One core in Node on the fixture window, encoder included, at the rows' budget.
    let wasm_optimised = match args.wasm_runs {
        0 => None,
        runs => latency(time_in_node(1, runs, args.optimise.iterations)?.window_optim_ms),
    };
    let report = json!({
        "source": source_name,
        "windows": test.windows.len(),
        "skipped_clips": test.skipped.len(),
        "window_frames": WINDOW_FRAMES,
        "noise": noise,
        "noise_seed": args.seed,
        "gt_jitter_km_s3": evaluation.gt_jitter_km_s3,
        "configs": evaluation.configs.iter().map(|(c, rows)| (c.clone(), methods_json(rows))).collect::<serde_json::Map<_, _>>(),
        "average": methods_json(&average),
        "by_sensor_count": by_count.iter().map(|(n, rows)| (n.to_string(), methods_json(rows))).collect::<serde_json::Map<_, _>>(),
        "comparison": {
            "mpjpe_ratio_ego4o_to_imuposer": ratio,
            "mpjpe_ratio_ego4o_to_imuposer_noisy": ratio_noisy,
            "configs_ego4o_below_imuposer": configs_below,
            "configs_ego4o_below_imuposer_noisy": configs_below_noisy,
            "configs_ego4o_below_mean_pose": below("ego4o_imu", "mean_pose"),
            "mpjpe_ratio_no_optim_to_imuposer": ratio_no_optim,
            "mpjpe_ratio_no_optim_to_imuposer_noisy": ratio_no_optim_noisy,
            "configs_no_optim_below_imuposer": no_optim_below,
            "configs_no_optim_below_imuposer_noisy": no_optim_below_noisy,
            "configs_optim_below_no_optim": below("ego4o_imu", "ego4o_imu_no_optim"),
            "configs_optim_below_no_optim_noisy": below("ego4o_imu_noisy", "ego4o_imu_no_optim_noisy"),
        },
        "optimisation": args.optimise,
        "timing": {
            "optim": {
                "native": optimised.latency().map(|l| json!({
                    "window_ms_median": l.median_ms,
                    "window_ms_p95": l.p95_ms,
                    "windows": l.runs,
                    "threads": 2,
                })),
                "wasm": wasm_optimised.map(|l| json!({
                    "window_ms_median": l.median_ms,
                    "window_ms_p95": l.p95_ms,
                    "windows": l.runs,
                    "threads": 1,
                    "encoder_included": true,
                })),
            },
        },
        "models": {
            "ego4o_imu": model_facts(&args.weights.encoder, encoder_bytes.len())?,
            "imuposer": model_facts(&args.imuposer, imuposer_bytes.len())?,
        },
    });
    let plot = grouped_bars(
        "Capture MPJPE per sensor configuration (clean virtual IMUs)",
        "mm",
        &evaluation.configs.iter().map(|(c, _)| c.clone()).collect::<Vec<_>>(),
        &["mean_pose", "imuposer", "ego4o_imu_no_optim", "ego4o_imu"]
            .map(|m| (m.to_string(), evaluation.configs.iter().map(|(c, _)| evaluation.scores(c, m).expect("scored").mpjpe_mm).collect())),
    );
    std::fs::create_dir_all(&args.reports)?;
    std::fs::write(args.reports.join(format!("{}.svg", args.name)), plot)?;
    let markdown = capture_markdown(&args.name, &evaluation, &average, &by_count, &report, &source_name);
    write_report(&args.reports, &args.name, &report, &markdown)?;
    println!(
        "average MPJPE: mean pose {:.1}, IMUPoser {:.1}, Ego4o-IMU {:.1} mm (ratio {ratio:.3}; noisy {ratio_noisy:.3}); Ego4o below IMUPoser on {configs_below} of 24",
        find(&average, "mean_pose").mpjpe_mm,
        find(&average, "imuposer").mpjpe_mm,
        find(&average, "ego4o_imu").mpjpe_mm,
    );
    println!(
        "without optimisation: {:.1} mm (ratio {ratio_no_optim:.3}; noisy {ratio_no_optim_noisy:.3}); below IMUPoser on {no_optim_below} of 24 ({no_optim_below_noisy} noisy)",
        find(&average, "ego4o_imu_no_optim").mpjpe_mm,
    );
    Ok(())
}

fn capture_markdown(
    name: &str,
    evaluation: &CaptureEvaluation,
    average: &[(String, CaptureScores)],
    by_count: &[(usize, Vec<(String, CaptureScores)>)],
    report: &serde_json::Value,
    source: &str,
) -> String {
    let methods = evaluation.methods();
    let mut header = vec!["configuration"];
    header.extend(methods.iter().map(|m| m.as_str()));
    let mpjpe_row = |label: String, rows: &[(String, CaptureScores)]| {
        let mut row = vec![label];
        row.extend(rows.iter().map(|(_, s)| format!("{:.1}", s.mpjpe_mm)));
        row
    };
    let mut config_rows: Vec<Vec<String>> = evaluation.configs.iter().map(|(c, rows)| mpjpe_row(c.clone(), rows)).collect();
    config_rows.push(mpjpe_row("**average**".into(), average));
    let count_rows: Vec<Vec<String>> = by_count.iter().map(|(n, rows)| mpjpe_row(format!("{n} sensor(s)"), rows)).collect();
    let average_rows: Vec<Vec<String>> = average
        .iter()
        .map(|(m, s)| {
            vec![
                m.clone(),
                format!("{:.1}", s.mpjpe_mm),
                format!("{:.1}", s.arms_mm),
                format!("{:.1}", s.legs_mm),
                format!("{:.1}", s.pa_mpjpe_mm),
                format!("{:.1}", s.root_mm),
                format!("{:.3}", s.jitter_km_s3),
                format!("{:.1}", s.orientation_residual),
                format!("{:.2}", s.acceleration_residual),
            ]
        })
        .collect();
    let comparison = &report["comparison"];
    let models = &report["models"];
    let model_rows: Vec<Vec<String>> = ["ego4o_imu", "imuposer"]
        .iter()
        .map(|m| {
            vec![
                m.to_string(),
                format!("{:.2}", models[m]["weights_bytes"].as_f64().unwrap_or(f64::NAN) / 1e6),
                format!("{:.0}", models[m]["train_seconds"].as_f64().unwrap_or(f64::NAN) / 60.0),
                models[m]["steps"].to_string(),
            ]
        })
        .collect();
    format!(
        "# Capture from virtual IMUs\n\nGenerated by `cargo run --release --features native --bin eval -- capture`.\n\
         {} windows of {WINDOW_FRAMES} frames (hop {WINDOW_FRAMES}) from {source}; {} clips shorter than a window skipped.\n\
         Each configuration keeps its slots of the window's virtual IMUs; `_noisy` columns pass them through\n\
         `NoiseModel::consumer_devices()` (seed {}). The mean pose reads no sensor, so it has no noisy column.\n\
         Ground-truth jitter: {:.3} km/s^3.\n\n\
         `ego4o_imu` is the paper's Ego4o-IMU: encoder, decoder, then test-time optimisation ({} L-BFGS\n\
         iterations); `ego4o_imu_no_optim` is its \"w/o optim\" ablation, the encoder and decoder alone.\n\n\
         Ego4o-IMU / IMUPoser average MPJPE: **{:.3}** clean, {:.3} noisy (the paper: 0.91); Ego4o-IMU is below\n\
         IMUPoser on {} of 24 configurations clean ({} noisy) and below the mean pose on {} of 24.\n\
         Without optimisation: {:.3} clean, {:.3} noisy; below IMUPoser on {} of 24 clean ({} noisy).\n\n\
         ## MPJPE (mm) per configuration\n\n{}\n![per-configuration MPJPE]({name}.svg)\n\n\
         ## By number of sensors (MPJPE, mm)\n\n{}\n## Averages over the 24 configurations\n\n{}\n\
         ## Models\n\n{}",
        report["windows"],
        report["skipped_clips"],
        report["noise_seed"],
        evaluation.gt_jitter_km_s3,
        report["optimisation"]["iterations"],
        comparison["mpjpe_ratio_ego4o_to_imuposer"].as_f64().unwrap_or(f64::NAN),
        comparison["mpjpe_ratio_ego4o_to_imuposer_noisy"].as_f64().unwrap_or(f64::NAN),
        comparison["configs_ego4o_below_imuposer"],
        comparison["configs_ego4o_below_imuposer_noisy"],
        comparison["configs_ego4o_below_mean_pose"],
        comparison["mpjpe_ratio_no_optim_to_imuposer"].as_f64().unwrap_or(f64::NAN),
        comparison["mpjpe_ratio_no_optim_to_imuposer_noisy"].as_f64().unwrap_or(f64::NAN),
        comparison["configs_no_optim_below_imuposer"],
        comparison["configs_no_optim_below_imuposer_noisy"],
        table(&header, &config_rows),
        table(&header, &count_rows),
        table(&["method", "MPJPE", "arms", "legs", "PA-MPJPE", "root", "jitter (km/s^3)", "orientation residual (deg)", "acceleration residual (m/s^2)"], &average_rows),
        table(&["model", "weights (MB)", "training (min)", "steps"], &model_rows),
    )
}

/// Ego4o-IMU with the f16 copies against the f32 weights on every test window and configuration.
fn half_precision_report(full: &CaptureWeights, half: &CaptureWeights, source: Source, reports: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let models = [full.load()?, half.load()?];
    let (test, split) = source.scored_windows()?;
    let (truth, signals) = sensed(&test.windows)?;
    let mut rng = SmallRng::seed_from_u64(0);
    let (mut error_m, mut apart_m, mut largest_m, mut pairs) = ([0.0f64; 2], 0.0f64, 0.0f32, 0usize);
    for config in CONFIGURATIONS {
        let slots = parse_configuration(config)?;
        let windows = signals.iter().map(|w| w.keep(&slots, None, &mut rng)).collect::<ego4o::Result<Vec<_>>>()?;
        let [full_joints, half_joints] = [&models[0], &models[1]].map(|m| m.capture_joints(&windows));
        for ((a, b), t) in full_joints?.iter().zip(&half_joints?).zip(&truth) {
            error_m[0] += mpjpe(a, t);
            error_m[1] += mpjpe(b, t);
            apart_m += mpjpe(a, b);
            largest_m = largest_m.max(max_joint_distance(a, b));
            pairs += 1;
        }
    }
    let [full_mm, half_mm, apart_mm] = [error_m[0], error_m[1], apart_m].map(|e| 1000.0 * e / pairs.max(1) as f64);
    let bytes = |w: &CaptureWeights| -> Result<u64, std::io::Error> { Ok(std::fs::metadata(&w.encoder)?.len() + std::fs::metadata(&w.prior)?.len()) };
    let (full_bytes, half_bytes) = (bytes(full)?, bytes(half)?);
    let report = json!({
        "split": split,
        "windows": truth.len(),
        "configurations": CONFIGURATIONS.len(),
        "f32": { "encoder": full.encoder.display().to_string(), "prior": full.prior.display().to_string(), "bytes": full_bytes, "mpjpe_mm": full_mm },
        "f16": { "encoder": half.encoder.display().to_string(), "prior": half.prior.display().to_string(), "bytes": half_bytes, "mpjpe_mm": half_mm },
        "mpjpe_change_mm": half_mm - full_mm,
        "mean_joint_difference_mm": apart_mm,
        "max_joint_difference_mm": largest_m as f64 * 1000.0,
    });
    let markdown = format!(
        "# f16 weights (the npm package's) against f32\n\nGenerated by `cargo run --release --features native --bin eval -- half-precision`: the encoder and decoder (no optimisation) on {} test windows x {} configurations, clean virtual IMUs.\n\n{}\nThe two give joints {apart_mm:.3} mm apart on average, {:.2} mm at most.\n",
        truth.len(),
        CONFIGURATIONS.len(),
        table(
            &["weights", "bytes (encoder + VQ-VAE)", "MPJPE (mm)"],
            &[
                vec!["f32".into(), full_bytes.to_string(), format!("{full_mm:.2}")],
                vec!["f16".into(), half_bytes.to_string(), format!("{half_mm:.2}")],
            ],
        ),
        largest_m * 1000.0,
    );
    write_report(reports, "half-precision", &report, &markdown)?;
    println!("f32 {full_mm:.2} mm, f16 {half_mm:.2} mm, joints {apart_mm:.3} mm apart on average, {:.2} mm at most", largest_m * 1000.0);
    Ok(())
}

/// L-BFGS iterations of the reference's refined joints.
const REFERENCE_ITERATIONS: usize = 10;

/// The first test window's LW+RP signals with what native capture and refinement make of them.
fn capture_reference(weights: &CaptureWeights, source: Source, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let model = weights.load()?;
    let (test, _) = source.scored_windows()?;
    let (_, signals) = sensed_window(&test.windows[0])?;
    let kept = signals.keep(&parse_configuration("LW+RP")?, None, &mut SmallRng::seed_from_u64(0))?;
    // Through the flat form JS hands over, so native and wasm start from the same numbers.
    let (slots, acceleration, orientation) = kept.to_flat();
    let window = ImuWindow::from_flat(kept.fps, &slots, &acceleration, &orientation)?;
    let capture = model.capture(std::slice::from_ref(&window))?.remove(0);
    let options = OptimiseOptions { iterations: REFERENCE_ITERATIONS, ..OptimiseOptions::default() };
    let refined = Refiner::new(&model.prior).refine(&capture, &window, &Calibration::default(), &options)?;
    let reference = json!({
        "clip": test.clips[0],
        "fps": window.fps,
        "slots": slots,
        "acceleration": acceleration,
        "orientation": orientation,
        "codes": capture.codes,
        "joints": capture.joints.to_flat(),
        "refined_iterations": REFERENCE_ITERATIONS,
        "refined_energy": refined.energy_after,
        "refined_joints": refined.joints.to_flat(),
    });
    std::fs::write(out, serde_json::to_string(&reference)? + "\n")?;
    println!("wrote {}", out.display());
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    match Cli::parse().report {
        Report::Vqvae { part_aware, holistic, source, reports, name } => vqvae_report(&part_aware, &holistic, source, &reports, &name),
        Report::Capture { weights, imuposer, source, seed, iterations, acceleration_weight, orientation_weight, windows, wasm_runs, reports, name } => {
            let mut optimise = OptimiseOptions::default();
            optimise.iterations = iterations.unwrap_or(optimise.iterations);
            optimise.weights.acceleration = acceleration_weight.unwrap_or(optimise.weights.acceleration);
            optimise.weights.orientation = orientation_weight.unwrap_or(optimise.weights.orientation);
            capture_report(CaptureArgs { weights, imuposer, seed, optimise, windows, wasm_runs, reports, name }, source)
        }
        Report::OptimBudget { weights, budgets, anchors, windows, source, seed, reports, name } => {
            budget_report(&weights, BudgetSweep { budgets, anchors, windows }, source, seed, &reports, &name)
        }
        Report::CaptureReference { weights, source, out } => capture_reference(&weights, source, &out),
        Report::DecodeReference { weights, source, out } => decode_reference(&weights, source, &out),
        Report::HalfPrecision { weights, half_encoder, half_prior, source, reports } => {
            let half = CaptureWeights { encoder: half_encoder, prior: half_prior };
            half_precision_report(&weights, &half, source, &reports)
        }
    }
}

/// What `optim-budget` tries.
struct BudgetSweep {
    budgets: Vec<usize>,
    anchors: Vec<f64>,
    windows: usize,
}

fn budget_report(
    weights: &CaptureWeights,
    sweep: BudgetSweep,
    source: Source,
    seed: u64,
    reports: &Path,
    name: &str,
) -> Result<(), Box<dyn std::error::Error>> {
    let ego4o = weights.load()?;
    let (test, source_name) = source.spread_windows(Some(sweep.windows))?;
    let (truth, signals) = sensed(&test.windows)?;
    let noise = NoiseModel::consumer_devices();
    let plain = evaluate_capture(&[Method { key: "ego4o_imu_no_optim", capturer: &ego4o, reads_sensors: true }], &truth, &signals, &noise, seed)?;
    let plain_average = plain.average_where(|_| true);
    let default = OptimiseOptions::default();
    let budgets = sweep.budgets.iter().map(|&iterations| OptimiseOptions { iterations, ..default });
    let anchored = sweep.anchors.iter().map(|&latent_anchor| OptimiseOptions {
        weights: EnergyWeights { latent_anchor, ..default.weights },
        ..default
    });
    let mut rows = Vec::new();
    for options in budgets.chain(anchored) {
        let optimised = OptimisedCapture::new(&ego4o, options);
        let method = [Method { key: "ego4o_imu", capturer: &optimised, reads_sensors: true }];
        let average = evaluate_capture(&method, &truth, &signals, &noise, seed)?.average_where(|_| true);
        let timing = optimised.latency().ok_or("no window was optimised")?;
        println!(
            "{} iterations, anchor {}: MPJPE {:.1} mm, {:.0} ms per window",
            options.iterations,
            options.weights.latent_anchor,
            average[0].1.mpjpe_mm,
            timing.median_ms
        );
        rows.push((options, average, timing));
    }
    let report = json!({
        "source": source_name,
        "windows": test.windows.len(),
        "threads": 2,
        "default_iterations": default.iterations,
        "plain": methods_json(&plain_average),
        "budgets": rows.iter().map(|(options, average, timing)| json!({
            "iterations": options.iterations,
            "latent_anchor": options.weights.latent_anchor,
            "scores": methods_json(average),
            "window_ms_median": timing.median_ms,
            "window_ms_p95": timing.p95_ms,
        })).collect::<Vec<_>>(),
    });
    let scores_cells = |average: &[(String, CaptureScores)]| {
        vec![
            format!("{:.1}", average[0].1.mpjpe_mm),
            format!("{:.1}", average[1].1.mpjpe_mm),
            format!("{:.1}", average[0].1.orientation_residual),
            format!("{:.2}", average[0].1.acceleration_residual),
            format!("{:.3}", average[0].1.jitter_km_s3),
        ]
    };
    let mut plain_row = vec!["0 (encoder only)".to_string(), "-".into()];
    plain_row.extend(scores_cells(&plain_average));
    plain_row.push("-".into());
    let mut table_rows = vec![plain_row];
    for (options, average, timing) in &rows {
        let mut row = vec![options.iterations.to_string(), options.weights.latent_anchor.to_string()];
        row.extend(scores_cells(average));
        row.push(format!("{:.0} / {:.0}", timing.median_ms, timing.p95_ms));
        table_rows.push(row);
    }
    let markdown = format!(
        "# Test-time optimisation budget\n\nGenerated by `cargo run --release --features native --bin eval -- optim-budget`.\n\
         {} windows from {source_name}, each on all 24 configurations; two refiner threads share the machine,\n\
         so a window's time is that of one core under a parallel neighbour. The library's default is {} iterations\n\
         with a latent anchor of {}; the rows at that budget with other anchors are the term's ablation.\n\n{}",
        test.windows.len(),
        default.iterations,
        default.weights.latent_anchor,
        table(
            &["L-BFGS iterations", "latent anchor", "MPJPE clean", "MPJPE noisy", "orientation residual (deg)", "acceleration residual (m/s^2)", "jitter (km/s^3)", "ms per window (median / p95)"],
            &table_rows
        ),
    );
    write_report(reports, name, &report, &markdown)?;
    println!("wrote {}", reports.join(format!("{name}.json")).display());
    Ok(())
}
