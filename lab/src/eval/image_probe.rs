//! `eval image-probe`: how much of the body a rendered head-camera view tells the image
//! encoder's features, measured by a linear (ridge) probe from a window's view to its hands,
//! elbows, knees, ankles and pelvis relative to the head (in the body's heading frame, as the
//! capture needs them), beside predicting the training mean. It is fitted twice: on the map's
//! global average (1280 numbers, the image token's feature until this probe showed what it
//! loses), and on the map averaged over a coarse grid, which keeps where in the view things are;
//! then the grid probe once more, fitted to the error of a capture from one configuration's IMUs:
//! what a view could add to the devices. The ridge strength is chosen on windows held out of the
//! fit; the validation sets are only scored.

use std::path::PathBuf;
use std::time::Instant;

use ego4o::capture::CaptureModel;
use ego4o::image::{Frame, ImageEncoder, PixelLayout};
use ego4o::motion::representation::{facing, recover_joints};
use ego4o::motion::window::MOTION_FPS;
use ego4o::sensors::Slot;
use ego4o::sensors::slot::parse_configuration;
use ego4o::sensors::virtual_imu::{VirtualImuOptions, synthesise_window};
use glam::Vec3;
use serde::Serialize;

use crate::Result;
use crate::data::dataset::{WindowSet, load_windows};
use crate::data::manifest::{DEFAULT_MANIFEST, Manifest, parse_parts};
use crate::data::read_file;
use crate::linear::cholesky_solve;
use crate::render::VIEW_SIZE;
use crate::render::features::{real_frames, set_seed, view_seed};
use crate::render::style::PITCH_DEGREES;
use crate::render::window::{view_frame, window_view_pitched};
use crate::report::{command, table, write_report};

/// Also its flags.
#[derive(Clone, Debug, clap::Args)]
pub struct ImageProbeOptions {
    #[arg(long, default_value = DEFAULT_MANIFEST)]
    pub manifest: PathBuf,
    /// The camera's pitch below the horizon, degrees, drawn per view between these (the image
    /// token's views use the default): how much more a camera looking further down shows.
    #[arg(long, default_value_t = PITCH_DEGREES.start)]
    pub pitch_min: f32,
    #[arg(long, default_value_t = PITCH_DEGREES.end)]
    pub pitch_max: f32,
    /// The windows the probe is fitted on (every 8 frames, not mirrored), spread evenly.
    #[arg(long, default_value = "bandai:train,hdm05:train")]
    pub train: String,
    #[arg(long, default_value_t = 6000)]
    pub train_windows: usize,
    /// Of those, held out of the fit to choose the ridge strength.
    #[arg(long, default_value_t = 1000)]
    pub held_out: usize,
    /// Scored, each on its own (every window, as the encoder's validation).
    #[arg(long, default_value = "bandai:val,hdm05:val")]
    pub val: String,
    #[arg(long, default_value = "weights/image-efficientnet-lite0.bin")]
    pub image_model: PathBuf,
    /// The grid's cells a side.
    #[arg(long, default_value_t = 2)]
    pub cells: usize,
    /// Ridge strengths tried, per fitted window, on the standardised features.
    #[arg(long, value_delimiter = ',', default_value = "0.1,1,10,100,1000")]
    pub ridges: Vec<f64>,
    /// The encoder whose capture's error the second probe predicts (what a view would have to
    /// add), with the VQ-VAE it was trained against, from the devices of `--configuration`.
    #[arg(long, default_value = "weights/encoder-cpu.bin")]
    pub encoder: PathBuf,
    #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
    pub prior: PathBuf,
    #[arg(long, default_value = "RW")]
    pub configuration: String,
    #[arg(long, default_value = "reports")]
    pub reports: PathBuf,
    #[arg(long, default_value = "image-probe")]
    pub name: String,
}

/// The probed joints by group (SMPL-22 indices).
const GROUPS: [(&str, &[usize]); 3] = [("arms", &[18, 19, 20, 21]), ("legs", &[4, 5, 7, 8]), ("pelvis", &[0])];
const HEAD: usize = 15;

fn probed_joints() -> impl Iterator<Item = usize> {
    GROUPS.iter().flat_map(|(_, joints)| joints.iter().copied())
}

/// Mean joint error (mm) of each group.
#[derive(Clone, Debug, Serialize)]
pub struct GroupErrors {
    pub arms_mm: f64,
    pub legs_mm: f64,
    pub pelvis_mm: f64,
}

/// A probe's fit: its features, their width, the chosen ridge and the held-out error there.
#[derive(Clone, Debug, Serialize)]
pub struct ProbeFit {
    pub features: String,
    pub width: usize,
    pub ridge: f64,
    /// Mean error over every probed joint of the held-out train windows at each ridge tried.
    pub held_out_mm: Vec<(f64, f64)>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ProbeScores {
    pub features: String,
    pub errors: GroupErrors,
    /// Coefficient of determination over the probed coordinates (1 is exact, 0 the set's mean).
    pub r2: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct SetScores {
    pub set: String,
    pub windows: usize,
    /// Predicting the fitted windows' mean.
    pub train_mean: ProbeScores,
    pub probes: Vec<ProbeScores>,
    /// The capture's pose, then corrected by the fitted windows' mean error, then by the grid
    /// probe fitted to its error (R² over that error).
    pub capture: Vec<ProbeScores>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ImageProbeReport {
    pub command: String,
    pub image_model: String,
    pub train: String,
    pub fit_windows: usize,
    pub held_out_windows: usize,
    pub fits: Vec<ProbeFit>,
    pub sets: Vec<SetScores>,
    /// The capture whose error is probed: encoder file and configuration, without optimisation.
    pub capture_encoder: String,
    pub capture_configuration: String,
    /// The range the views' camera pitch was drawn from, degrees below the horizon.
    pub pitch_degrees: [f32; 2],
    pub seconds: f64,
}

/// One window's two feature vectors, its target (the probed joints relative to the head) and
/// the same of the pose captured from its IMUs.
struct Sample {
    features: [Vec<f32>; 2],
    target: Vec<f64>,
    captured: Vec<f64>,
}

impl Sample {
    /// This window with the capture's error (truth minus captured) as its target.
    fn capture_error(&self) -> Sample {
        let target = self.target.iter().zip(&self.captured).map(|(t, c)| t - c).collect();
        Sample { features: self.features.clone(), target, captured: vec![0.0; self.captured.len()] }
    }
}

/// Capture of windows from the devices of one configuration, without optimisation.
struct ProbedCapture<'a> {
    model: &'a CaptureModel,
    slots: Vec<Slot>,
}

/// The probed joints of `pose` relative to its head, in its heading frame (sideways, up,
/// forward), metres.
fn target(pose: &[Vec3]) -> Vec<f64> {
    let forward = facing(pose);
    let side = Vec3::Y.cross(forward);
    probed_joints()
        .flat_map(|joint| {
            let offset = pose[joint] - pose[HEAD];
            [offset.dot(side), offset.y, offset.dot(forward)].map(f64::from)
        })
        .collect()
}

/// How the probed views are made and read.
struct Viewing<'a> {
    encoder: &'a ImageEncoder,
    cells: usize,
    pitch_degrees: std::ops::Range<f32>,
}

/// The samples of `count` windows spread over `set` (all of them when `count` is larger), seen
/// in looks seeded by `name`.
fn samples(set: &WindowSet, name: &str, count: usize, viewing: &Viewing, capture: &ProbedCapture) -> Result<Vec<Sample>> {
    let Viewing { encoder, cells, .. } = *viewing;
    let (seed, total) = (set_seed(name), set.windows.len());
    let count = count.min(total);
    let started = Instant::now();
    let mut out = Vec::with_capacity(count);
    for k in 0..count {
        let index = k * total / count;
        let joints = real_frames(set, index)?;
        let frame = view_frame(&joints);
        let view = window_view_pitched(&joints, view_seed(seed, index), viewing.pitch_degrees.clone());
        let map = encoder.feature_map(Frame { bytes: &view.rgba, width: VIEW_SIZE, height: VIEW_SIZE, layout: PixelLayout::Rgba })?;
        let signals = synthesise_window(&recover_joints(&set.windows[index], MOTION_FPS)?, &capture.slots, VirtualImuOptions::default())?;
        let captured = capture.model.capture(&[signals])?.remove(0).joints;
        out.push(Sample { features: [map.grid(1), map.grid(cells)], target: target(joints.frame(frame)), captured: target(captured.frame(frame)) });
        if (k + 1) % 500 == 0 {
            println!("{name}: {} of {count} views ({:.1} views/s)", k + 1, (k + 1) as f64 / started.elapsed().as_secs_f64());
        }
    }
    Ok(out)
}

/// A fitted linear map from standardised features to targets.
struct Probe {
    mean: Vec<f64>,
    scale: Vec<f64>,
    target_mean: Vec<f64>,
    weights: Vec<f64>,
}

impl Probe {
    fn predict(&self, features: &[f32]) -> Vec<f64> {
        let width = self.target_mean.len();
        let mut out = self.target_mean.clone();
        for (i, value) in features.iter().enumerate() {
            let x = (*value as f64 - self.mean[i]) * self.scale[i];
            if x != 0.0 {
                for (o, w) in out.iter_mut().zip(&self.weights[i * width..(i + 1) * width]) {
                    *o += x * w;
                }
            }
        }
        out
    }
}

/// Fits the probe on feature `kind` of `fit` at each ridge in `ridges`, keeping the one with the
/// lowest mean joint error on `held_out`.
fn fit_probe(fit: &[Sample], held_out: &[Sample], kind: usize, ridges: &[f64]) -> Result<(Probe, Vec<(f64, f64)>)> {
    let n = fit[0].features[kind].len();
    let width = fit[0].target.len();
    let count = fit.len() as f64;
    let mut mean = vec![0.0; n];
    let mut target_mean = vec![0.0; width];
    for sample in fit {
        mean.iter_mut().zip(&sample.features[kind]).for_each(|(m, x)| *m += *x as f64 / count);
        target_mean.iter_mut().zip(&sample.target).for_each(|(m, y)| *m += y / count);
    }
    let mut variance = vec![0.0; n];
    for sample in fit {
        variance.iter_mut().zip(&sample.features[kind]).zip(&mean).for_each(|((v, x), m)| *v += (*x as f64 - m).powi(2) / count);
    }
    // A feature that never varies over the fit says nothing: it is left out (scale 0).
    let scale: Vec<f64> = variance.iter().map(|v| if *v > 1e-12 { 1.0 / v.sqrt() } else { 0.0 }).collect();
    let mut gram = vec![0.0; n * n];
    let mut cross = vec![0.0; n * width];
    let mut x = vec![0.0; n];
    for sample in fit {
        for (i, value) in sample.features[kind].iter().enumerate() {
            x[i] = (*value as f64 - mean[i]) * scale[i];
        }
        for i in 0..n {
            if x[i] == 0.0 {
                continue;
            }
            let xi = x[i];
            for (g, xj) in gram[i * n + i..(i + 1) * n].iter_mut().zip(&x[i..]) {
                *g += xi * xj;
            }
            for (c, (y, m)) in cross[i * width..(i + 1) * width].iter_mut().zip(sample.target.iter().zip(&target_mean)) {
                *c += xi * (y - m);
            }
        }
    }
    for i in 0..n {
        for j in 0..i {
            gram[i * n + j] = gram[j * n + i];
        }
    }
    let mut tried = Vec::new();
    let mut best: Option<(f64, Probe)> = None;
    for &ridge in ridges {
        let mut a = gram.clone();
        for i in 0..n {
            a[i * n + i] += ridge * count;
        }
        let weights = cholesky_solve(&a, &cross, n, width).ok_or("the probe's normal equations are not positive definite")?;
        let probe = Probe { mean: mean.clone(), scale: scale.clone(), target_mean: target_mean.clone(), weights };
        let error = mean_joint_error(held_out.iter().map(|s| (probe.predict(&s.features[kind]), &s.target)), &(0..probed_joints().count()).collect::<Vec<_>>());
        println!("probe on {n} features, ridge {ridge}: held-out {:.1} mm", error * 1000.0);
        tried.push((ridge, error * 1000.0));
        if best.as_ref().is_none_or(|(e, _)| error < *e) {
            best = Some((error, probe));
        }
    }
    let (_, probe) = best.ok_or("no ridge strength to try")?;
    Ok((probe, tried))
}

/// Mean Euclidean error (metres) over the probed joints at positions `slots` of the target.
fn mean_joint_error<'a>(pairs: impl Iterator<Item = (Vec<f64>, &'a Vec<f64>)>, slots: &[usize]) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for (predicted, truth) in pairs {
        for &slot in slots {
            let d: f64 = (0..3).map(|c| (predicted[slot * 3 + c] - truth[slot * 3 + c]).powi(2)).sum();
            sum += d.sqrt();
            count += 1;
        }
    }
    sum / count.max(1) as f64
}

fn group_errors(predictions: &[Vec<f64>], samples: &[Sample]) -> GroupErrors {
    let mut first = 0;
    let errors: Vec<f64> = GROUPS
        .iter()
        .map(|(_, joints)| {
            let slots: Vec<usize> = (first..first + joints.len()).collect();
            first += joints.len();
            mean_joint_error(predictions.iter().cloned().zip(samples.iter().map(|s| &s.target)), &slots) * 1000.0
        })
        .collect();
    GroupErrors { arms_mm: errors[0], legs_mm: errors[1], pelvis_mm: errors[2] }
}

/// 1 - residual / total sum of squares over every probed coordinate of `samples`.
fn r_squared(predictions: &[Vec<f64>], samples: &[Sample]) -> f64 {
    let width = samples[0].target.len();
    let count = samples.len() as f64;
    let means: Vec<f64> = (0..width).map(|c| samples.iter().map(|s| s.target[c]).sum::<f64>() / count).collect();
    let residual: f64 = predictions.iter().zip(samples).map(|(p, s)| p.iter().zip(&s.target).map(|(a, b)| (a - b).powi(2)).sum::<f64>()).sum();
    let total: f64 = samples.iter().map(|s| s.target.iter().zip(&means).map(|(a, m)| (a - m).powi(2)).sum::<f64>()).sum();
    1.0 - residual / total
}

pub fn run(options: &ImageProbeOptions) -> Result<ImageProbeReport> {
    let started = Instant::now();
    if options.held_out >= options.train_windows {
        return Err(format!("--held-out {} leaves no window of --train-windows {} to fit on", options.held_out, options.train_windows).into());
    }
    let manifest = Manifest::load(&options.manifest)?;
    if !(0.0..=90.0).contains(&options.pitch_min) || !(options.pitch_min < options.pitch_max && options.pitch_max <= 90.0) {
        return Err(format!("--pitch-min {} and --pitch-max {} must be degrees with 0 <= min < max <= 90", options.pitch_min, options.pitch_max).into());
    }
    let encoder = ImageEncoder::from_bytes(&read_file(&options.image_model)?)?;
    let viewing = Viewing { encoder: &encoder, cells: options.cells, pitch_degrees: options.pitch_min..options.pitch_max };
    let model = CaptureModel::from_bytes(&read_file(&options.encoder)?, &read_file(&options.prior)?)?;
    let capture = ProbedCapture { model: &model, slots: parse_configuration(&options.configuration)? };
    let kinds = ["pooled".to_string(), format!("grid {0}x{0}", options.cells)];
    let train_set = load_windows(&manifest.files_of(&parse_parts(&options.train)?)?, 8, false)?;
    println!("probe train {}: {}", options.train, train_set.summary());
    let mut train = samples(&train_set, &format!("probe train {}", options.train), options.train_windows, &viewing, &capture)?;
    // Every k-th window is held out, so both halves spread over the set.
    let stride = train.len() / options.held_out.max(1);
    let (mut fit, mut held_out) = (Vec::new(), Vec::new());
    for (k, sample) in train.drain(..).enumerate() {
        match k % stride == 0 && held_out.len() < options.held_out {
            true => held_out.push(sample),
            false => fit.push(sample),
        }
    }
    let mut probes = Vec::new();
    let mut fits = Vec::new();
    for (kind, name) in kinds.iter().enumerate() {
        let (probe, tried) = fit_probe(&fit, &held_out, kind, &options.ridges)?;
        let chosen = tried.iter().min_by(|a, b| a.1.total_cmp(&b.1)).map_or(0.0, |t| t.0);
        fits.push(ProbeFit { features: name.clone(), width: fit[0].features[kind].len(), ridge: chosen, held_out_mm: tried });
        probes.push(probe);
    }
    // The grid probe again, fitted to the capture's error: what of the pose a view could add.
    let (fit_errors, held_out_errors): (Vec<Sample>, Vec<Sample>) = (fit.iter().map(Sample::capture_error).collect(), held_out.iter().map(Sample::capture_error).collect());
    let (error_probe, tried) = fit_probe(&fit_errors, &held_out_errors, 1, &options.ridges)?;
    let chosen = tried.iter().min_by(|a, b| a.1.total_cmp(&b.1)).map_or(0.0, |t| t.0);
    fits.push(ProbeFit { features: format!("{} on the capture's error", kinds[1]), width: fit[0].features[1].len(), ridge: chosen, held_out_mm: tried });
    let train_mean = probes[0].target_mean.clone();
    let mut sets = Vec::new();
    for part in parse_parts(&options.val)? {
        let set = manifest.scoring_windows(&part)?;
        let name = part.to_string();
        let scored = samples(&set, &name, set.windows.len(), &viewing, &capture)?;
        let constant = vec![train_mean.clone(); scored.len()];
        let probe_scores = kinds
            .iter()
            .enumerate()
            .map(|(kind, features)| {
                let predictions: Vec<Vec<f64>> = scored.iter().map(|s| probes[kind].predict(&s.features[kind])).collect();
                ProbeScores { features: features.clone(), errors: group_errors(&predictions, &scored), r2: r_squared(&predictions, &scored) }
            })
            .collect();
        let train_mean = ProbeScores { features: "training mean".into(), errors: group_errors(&constant, &scored), r2: r_squared(&constant, &scored) };
        let errors: Vec<Sample> = scored.iter().map(Sample::capture_error).collect();
        let corrected = |correction: &dyn Fn(&Sample) -> Vec<f64>| -> Vec<Vec<f64>> {
            scored.iter().map(|s| s.captured.iter().zip(correction(s)).map(|(c, e)| c + e).collect()).collect()
        };
        let score = |features: String, predictions: Vec<Vec<f64>>| {
            // R² over the capture's error: the same residual against the error's own spread.
            let as_error: Vec<Vec<f64>> = predictions.iter().zip(&scored).map(|(p, s)| p.iter().zip(&s.captured).map(|(a, c)| a - c).collect()).collect();
            ProbeScores { features, errors: group_errors(&predictions, &scored), r2: r_squared(&as_error, &errors) }
        };
        let capture_scores = vec![
            score(format!("captured from {}", options.configuration), corrected(&|s| vec![0.0; s.captured.len()])),
            score("captured + the mean error".into(), corrected(&|_| error_probe.target_mean.clone())),
            score(format!("captured + probe on {}", kinds[1]), corrected(&|s| error_probe.predict(&s.features[1]))),
        ];
        sets.push(SetScores { set: name, windows: scored.len(), train_mean, probes: probe_scores, capture: capture_scores });
    }
    let report = ImageProbeReport {
        command: format!(
            "{} --train-windows {} --held-out {} --cells {} --configuration {} --pitch-min {} --pitch-max {}",
            command("eval", "image-probe"),
            options.train_windows,
            options.held_out,
            options.cells,
            options.configuration,
            options.pitch_min,
            options.pitch_max
        ),
        image_model: options.image_model.display().to_string(),
        train: options.train.clone(),
        fit_windows: fit.len(),
        held_out_windows: held_out.len(),
        fits,
        sets,
        capture_encoder: options.encoder.display().to_string(),
        capture_configuration: options.configuration.clone(),
        pitch_degrees: [options.pitch_min, options.pitch_max],
        seconds: started.elapsed().as_secs_f64(),
    };
    write_report(&options.reports, &options.name, &report, &markdown(&report))?;
    println!("{}", markdown(&report));
    Ok(report)
}

fn markdown(report: &ImageProbeReport) -> String {
    let mut out = format!(
        "# What a head camera's view tells the image features\n\nGenerated by `{}`.\n\nA ridge probe from the features of a window's rendered view (its middle real frame, a random look, the camera pitched {}-{} degrees below the horizon) to the hands, elbows, knees, ankles and pelvis relative to the head, in the body's heading frame; fitted on {} windows of `{}`, its strength chosen on {} more held out. `pooled` is the map's global average (1280 numbers, the image token's feature until this probe); the grid averages it over regions of the view, so it keeps where things are (a frame's feature now: `image::FEATURE_GRID`). Mean joint error, mm (lower is better), beside predicting the fitted windows' mean.\n",
        report.command, report.pitch_degrees[0], report.pitch_degrees[1], report.fit_windows, report.train, report.held_out_windows
    );
    for set in &report.sets {
        out += &format!("\n## {} ({} windows)\n\n", set.set, set.windows);
        let row = |name: String, p: &ProbeScores| {
            let e = &p.errors;
            vec![name, format!("{:.1}", e.arms_mm), format!("{:.1}", e.legs_mm), format!("{:.1}", e.pelvis_mm), format!("{:.3}", p.r2)]
        };
        let mut rows = vec![row(set.train_mean.features.clone(), &set.train_mean)];
        rows.extend(set.probes.iter().map(|p| row(format!("probe on {}", p.features), p)));
        out += &table(&["predictor", "arms", "legs", "pelvis", "R²"], &rows);
        out += &format!("\nThe capture's pose (`{}` from `{}` alone, no optimisation) and the same corrected by what the view predicts of its error (R² over that error):\n\n", report.capture_encoder, report.capture_configuration);
        let rows: Vec<Vec<String>> = set.capture.iter().map(|p| row(p.features.clone(), p)).collect();
        out += &table(&["pose", "arms", "legs", "pelvis", "R² of the error"], &rows);
    }
    out += "\n## The fits\n\n";
    let rows: Vec<Vec<String>> = report
        .fits
        .iter()
        .map(|f| vec![f.features.clone(), f.width.to_string(), f.held_out_mm.iter().map(|(r, e)| format!("{r}: {e:.1}")).collect::<Vec<_>>().join(", "), f.ridge.to_string()])
        .collect();
    out += &table(&["features", "width", "held-out error (mm) by ridge", "chosen"], &rows);
    out
}
