//! What the evaluations read: the test motion (the Bandai split or any folder) cut into windows,
//! the virtual sensors of each window, and the shipped capture model's weight files.

use std::path::PathBuf;

use ego4o::capture::{CaptureModel, Pipeline};
use ego4o::motion::JointSequence;
use ego4o::motion::representation::{Features, recover_joints};
use ego4o::motion::window::{MOTION_FPS, WINDOW_FRAMES};
use ego4o::sensors::ImuWindow;
use ego4o::sensors::virtual_imu::sensed_window;

use crate::Result;
use crate::baselines::mean_pose::MeanPose;
use crate::data::dataset::{WindowSet, bandai_split, folder_files, load_windows};
use crate::data::read_file;

/// Which rows of the split are scored: `val` to choose settings without looking at the test set.
// No doc comments on the variants: clap would print them in `--help`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SplitPart {
    Test,
    Val,
}

impl SplitPart {
    /// The split file's name for these rows.
    pub fn name(self) -> &'static str {
        match self {
            SplitPart::Test => "test",
            SplitPart::Val => "val",
        }
    }
}

/// Where test motion comes from.
///
/// Also the `eval` commands' flags for it (flattened into each): every BVH / `.npy` under
/// `folder`, else the `part` rows of the Bandai split file `split` over the data in `data`.
#[derive(Clone, Debug, clap::Args)]
pub struct Source {
    /// Evaluate every BVH / `.npy` under this folder instead of the Bandai test split.
    #[arg(long)]
    pub folder: Option<PathBuf>,
    /// Unpacked Bandai data (see `scripts/unpack-data`).
    #[arg(long, default_value = "data/bandai")]
    pub data: PathBuf,
    #[arg(long, default_value = "../shared/data/bandai-namco/split.tsv")]
    pub split: PathBuf,
    /// Which rows of the split: `test`, or `val` to choose settings without looking at the test set.
    #[arg(long, value_enum, default_value = "test")]
    pub part: SplitPart,
}

impl Source {
    /// The windows scored (hop 64, no mirroring) and a description of where they came from.
    pub fn scored_windows(&self) -> Result<(WindowSet, String)> {
        let (files, source) = match &self.folder {
            Some(folder) => (folder_files(folder)?, folder.display().to_string()),
            None => (bandai_split(&self.data, &self.split, self.part.name())?, format!("Bandai {} split", self.part.name())),
        };
        let windows = load_windows(&files, WINDOW_FRAMES, false)?;
        println!("{} windows from {source} ({} clips too short)", windows.windows.len(), windows.skipped.len());
        Ok((windows, source))
    }

    /// [`Self::scored_windows`], or `count` of them spread evenly over the split (so a quick run
    /// sees every kind of motion, not the first clips only; the description says so).
    pub fn spread_windows(&self, count: Option<usize>) -> Result<(WindowSet, String)> {
        let (mut test, mut source) = self.scored_windows()?;
        if let Some(count) = count.filter(|&c| c > 0 && c < test.windows.len()) {
            let total = test.windows.len();
            test.windows = (0..count).map(|i| test.windows[i * total / count].clone()).collect();
            source += &format!(" ({count} of its {total} windows, evenly spread)");
        }
        Ok((test, source))
    }

    /// The mean pose of the Bandai train split's windows (hop 8, mirrored): the same windows the
    /// learned models saw.
    pub fn train_mean_pose(&self) -> Result<MeanPose> {
        let train_set = load_windows(&bandai_split(&self.data, &self.split, "train")?, 8, true)?;
        let train_joints = train_set.windows.iter().map(|w| recover_joints(w, MOTION_FPS)).collect::<ego4o::Result<Vec<_>>>()?;
        Ok(MeanPose::fit(&train_joints)?)
    }
}

/// Ground-truth joints and clean signals of all five slots for each window.
pub fn sensed(windows: &[Features]) -> Result<(Vec<JointSequence>, Vec<ImuWindow>)> {
    let mut truth = Vec::with_capacity(windows.len());
    let mut signals = Vec::with_capacity(windows.len());
    for window in windows {
        let (joints, window_signals) = sensed_window(window)?;
        truth.push(joints);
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
