//! What the evaluations read: the test motion (a data set's split, the out-of-distribution one
//! beside it, or any folder) cut into windows,
//! the virtual sensors of each window, and the shipped capture model's weight files.

use std::path::PathBuf;

use ego4o::capture::{CaptureModel, Pipeline};
use ego4o::motion::JointSequence;
use ego4o::motion::representation::recover_joints;
use ego4o::motion::window::{MOTION_FPS, WINDOW_FRAMES};
use ego4o::sensors::ImuWindow;
use ego4o::sensors::virtual_imu::sensed_window;

use crate::Result;
use crate::baselines::mean_pose::MeanPose;
use crate::data::dataset::{WindowSet, folder_files, load_windows};
use crate::data::manifest::{DEFAULT_MANIFEST, Manifest, Part, Split, parse_parts};
use crate::data::read_file;

/// Where test motion comes from.
///
/// Also the `eval` commands' flags for it (flattened into each): every motion file under
/// `folder`, else the `part` split of the in-distribution data set of the manifest, and of the
/// out-of-distribution one beside it.
#[derive(Clone, Debug, clap::Args)]
pub struct Source {
    /// Evaluate every BVH / AMC / `.npy` under this folder instead of the data sets.
    #[arg(long)]
    pub folder: Option<PathBuf>,
    /// The data set manifest: where each is unpacked, its splits and licence.
    #[arg(long, default_value = DEFAULT_MANIFEST)]
    pub manifest: PathBuf,
    /// Which split: `test`, or `val` to choose settings without looking at the test set.
    #[arg(long, value_enum, default_value = "test")]
    pub part: Split,
    /// The in-distribution data set.
    #[arg(long, default_value = "bandai")]
    pub dataset: String,
    /// The out-of-distribution data set, scored beside it (`none` to skip).
    #[arg(long, default_value = "hdm05")]
    pub ood: String,
    /// The motion whose mean pose is the sensorless reference: the models' training data.
    #[arg(long, default_value = "bandai:train")]
    pub mean_pose_from: String,
}

impl Source {
    fn manifest(&self) -> Result<Manifest> {
        Ok(Manifest::load(&self.manifest)?)
    }

    fn windows_of(&self, dataset: &str) -> Result<(WindowSet, String)> {
        let part = Part { dataset: dataset.to_string(), split: self.part };
        let windows = self.manifest()?.scoring_windows(&part)?;
        println!("{part}: {}", windows.summary());
        scoreable(windows, part.to_string())
    }

    /// The windows scored (hop 64, no mirroring) and a description of where they came from.
    pub fn scored_windows(&self) -> Result<(WindowSet, String)> {
        match &self.folder {
            Some(folder) => {
                let windows = load_windows(&folder_files(folder)?, WINDOW_FRAMES, false)?;
                println!("{}: {}", folder.display(), windows.summary());
                scoreable(windows, folder.display().to_string())
            }
            None => self.windows_of(&self.dataset),
        }
    }

    /// The out-of-distribution windows, unless a folder is scored or `--ood none`.
    pub fn ood_windows(&self) -> Result<Option<(WindowSet, String)>> {
        if self.folder.is_some() || self.ood == "none" {
            return Ok(None);
        }
        self.windows_of(&self.ood).map(Some)
    }

    /// [`Self::scored_windows`], or `count` of them spread evenly over the split (so a quick run
    /// sees every kind of motion, not the first clips only; the description says so).
    pub fn spread_windows(&self, count: Option<usize>) -> Result<(WindowSet, String)> {
        let (test, source) = self.scored_windows()?;
        Ok(spread(test, source, count))
    }

    /// The mean pose of the training windows (hop 8, mirrored) of `mean_pose_from`: the same
    /// windows the learned models saw.
    pub fn train_mean_pose(&self) -> Result<MeanPose> {
        let parts = parse_parts(&self.mean_pose_from)?;
        let train_set = load_windows(&self.manifest()?.files_of(&parts)?, 8, true)?;
        let train_joints = train_set.windows.iter().map(|w| recover_joints(w, MOTION_FPS)).collect::<ego4o::Result<Vec<_>>>()?;
        Ok(MeanPose::fit(&train_joints)?)
    }
}

/// The windows with their source, or an error when there are none: a report over nothing would
/// print an error of 0 mm.
fn scoreable(windows: WindowSet, source: String) -> Result<(WindowSet, String)> {
    if windows.windows.is_empty() {
        return Err(format!("{source}: no clip gives a window to score ({})", windows.summary()).into());
    }
    Ok((windows, source))
}

/// What a report scored: where the windows came from, how many, and the clips padded or too
/// short to use (flattened into each report's set).
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScoredSet {
    pub source: String,
    pub windows: usize,
    /// Clips shorter than a window, scored on their real frames in one padded window.
    pub padded_clips: usize,
    pub skipped_clips: usize,
}

impl ScoredSet {
    pub fn of(set: &WindowSet, source: String) -> Self {
        Self { source, windows: set.windows.len(), padded_clips: set.padded.len(), skipped_clips: set.skipped.len() }
    }
}

/// `count` windows spread evenly over `set` (all of them without a count); the description says so.
pub fn spread(mut set: WindowSet, mut source: String, count: Option<usize>) -> (WindowSet, String) {
    if let Some(count) = count.filter(|&c| c > 0 && c < set.windows.len()) {
        let total = set.windows.len();
        set.select(&(0..count).map(|i| i * total / count).collect::<Vec<_>>());
        source += &format!(" ({count} of its {total} windows, evenly spread)");
    }
    (set, source)
}

/// Ground-truth joints (the real frames only) and clean signals of all five slots for each window.
pub fn sensed(set: &WindowSet) -> Result<(Vec<JointSequence>, Vec<ImuWindow>)> {
    let mut truth = Vec::with_capacity(set.windows.len());
    let mut signals = Vec::with_capacity(set.windows.len());
    for (window, &valid) in set.windows.iter().zip(&set.valid) {
        let (joints, window_signals) = sensed_window(window)?;
        truth.push(joints.slice(0, valid.min(joints.frames())));
        signals.push(window_signals);
    }
    Ok((truth, signals))
}

/// The shipped capture model: the sensor encoder and the VQ-VAE it was trained against.
///
/// Also the `eval` commands' flags for their weight files (the shipped ones by default).
#[derive(Clone, Debug, clap::Args)]
pub struct CaptureWeights {
    #[arg(long, default_value = "weights/encoder-cpu.bin")]
    pub encoder: PathBuf,
    #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
    pub prior: PathBuf,
}

impl CaptureWeights {
    pub fn model(&self) -> Result<CaptureModel> {
        Ok(CaptureModel::from_bytes(&read_file(&self.encoder)?, &read_file(&self.prior)?)?)
    }

    /// The model with its refiner, for capture with test-time optimisation.
    pub fn pipeline(&self) -> Result<Pipeline> {
        Ok(Pipeline::new(self.model()?))
    }

    /// Both files' size on disk, bytes.
    pub fn bytes(&self) -> Result<u64> {
        Ok(std::fs::metadata(&self.encoder)?.len() + std::fs::metadata(&self.prior)?.len())
    }
}
