//! What each fuzz target does with a mutated file: the whole path a user's file takes, from bytes
//! to the 263-dim features (or to a loaded model), so a bound missing anywhere on it shows.

use std::path::Path;

use ego4o::capture::CaptureModel;
use ego4o::motion::io::amc::Amc;
use ego4o::motion::io::asf::Asf;
use ego4o::motion::io::bvh::{Bvh, LengthUnit};
use ego4o::motion::io::joint_map::JointMap;
use ego4o::motion::io::npy::read_joints;
use ego4o::motion::representation::extract_features;
use ego4o::motion::window::MOTION_FPS;
use ego4o::motion::JointSequence;
use ego4o::prior::VqVaeBundle;

use crate::Result;
use crate::data::sp_sw_har::parse_device;

/// The file formats fuzzed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Target {
    Bvh,
    Asf,
    Amc,
    Npy,
    /// The VQ-VAE weight file.
    PriorWeights,
    /// The sensor encoder's weight file (loaded with the shipped prior).
    EncoderWeights,
    /// sp-sw-har's phone and watch CSV.
    SensorCsv,
}

impl Target {
    pub const ALL: [Target; 7] = [Target::Bvh, Target::Asf, Target::Amc, Target::Npy, Target::PriorWeights, Target::EncoderWeights, Target::SensorCsv];

    pub fn key(self) -> &'static str {
        match self {
            Target::Bvh => "bvh",
            Target::Asf => "asf",
            Target::Amc => "amc",
            Target::Npy => "npy",
            Target::PriorWeights => "prior_weights",
            Target::EncoderWeights => "encoder_weights",
            Target::SensorCsv => "sensor_csv",
        }
    }
}

/// The real files mutations start from, cut to a few seconds so that a case is quick, and what
/// a target needs beside its file (the ASF of an AMC, the prior of an encoder).
pub struct Seeds {
    files: Vec<(Target, Vec<u8>)>,
    skeleton: Asf,
    prior: Vec<u8>,
}

/// The first `keep` lines after the line starting with `marker` are kept (the header whole).
fn head_of(text: &str, marker: &str, keep: usize) -> String {
    let at = text.find(marker).map_or(text.len(), |i| i + text[i..].find('\n').map_or(0, |n| n + 1));
    let (header, rest) = text.split_at(at);
    let body: String = rest.lines().take(keep).map(|line| format!("{line}\n")).collect();
    format!("{header}{body}")
}

impl Seeds {
    /// From the data folder (`data/`, unpacked by `scripts/unpack-data`), the HumanML3D sample in
    /// `../shared/data` and the shipped weights.
    pub fn load(root: &Path) -> Result<Self> {
        let read = |path: &Path| std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()));
        let text = |path: &Path| -> Result<String> { Ok(String::from_utf8_lossy(&read(path)?).into_owned()) };
        let bandai = root.join("data/bandai/Bandai-Namco-Research-Motiondataset-1/data");
        let first_bvh = std::fs::read_dir(&bandai)
            .map_err(|e| format!("{}: {e}", bandai.display()))?
            .filter_map(|entry| entry.ok().map(|e| e.path()))
            .filter(|path| path.extension().is_some_and(|e| e == "bvh"))
            .min()
            .ok_or_else(|| format!("no BVH under {}", bandai.display()))?;
        // 30 frames, the count rewritten to match.
        let bvh: String = head_of(&text(&first_bvh)?, "Frame Time:", 30)
            .lines()
            .map(|line| if line.starts_with("Frames:") { "Frames: 30\n".to_string() } else { format!("{line}\n") })
            .collect();
        let asf_path = root.join("data/hdm05/asf/HDM_bd.asf");
        let asf = text(&asf_path)?;
        let skeleton = Asf::parse(&asf)?;
        let amc = text(&root.join("data/hdm05/amc/HDM_bd_squat1Reps_001_120.amc"))?;
        // An AMC frame is a number line and one line per bone.
        let amc = head_of(&amc, ":DEGREES", 30 * (skeleton.bone_names().count() + 1));
        let npy = read(&root.join("../shared/data/humanml3d-reference/new_joints/012314.npy"))?;
        let csv = head_of(&text(&root.join("data/sp-sw-har/DATA/s11/s11_03_sp.csv"))?, "", 200);
        let prior = read(&root.join("weights/vqvae-part_aware-cpu.f16.bin"))?;
        let encoder = read(&root.join("weights/encoder-cpu.f16.bin"))?;
        let files = vec![
            (Target::Bvh, bvh.into_bytes()),
            (Target::Asf, asf.into_bytes()),
            (Target::Amc, amc.into_bytes()),
            (Target::Npy, npy),
            (Target::PriorWeights, prior.clone()),
            (Target::EncoderWeights, encoder),
            (Target::SensorCsv, csv.into_bytes()),
        ];
        Ok(Self { files, skeleton, prior })
    }

    /// The seed of `target`, and the seed of another target for splicing.
    pub fn of(&self, target: Target) -> &[u8] {
        self.files.iter().find(|(t, _)| *t == target).map_or(&[], |(_, bytes)| bytes)
    }

    pub fn other_than(&self, target: Target, pick: usize) -> &[u8] {
        let others: Vec<&Vec<u8>> = self.files.iter().filter(|(t, _)| *t != target).map(|(_, b)| b).collect();
        others[pick % others.len()]
    }

    /// Runs one case; `Err` is the parser's refusal (the expected outcome for most mutants).
    pub fn run(&self, target: Target, bytes: &[u8]) -> Result<()> {
        let text = || String::from_utf8_lossy(bytes);
        match target {
            Target::Bvh => {
                let bvh = Bvh::parse(&text())?;
                features_of(bvh.to_joints(&bvh.joint_map()?, LengthUnit::Auto)?)
            }
            Target::Asf => Asf::parse(&text()).map(drop).map_err(Into::into),
            Target::Amc => features_of(Amc::parse(&text(), &self.skeleton)?.to_joints(&self.skeleton, &JointMap::acclaim(), 120.0)?),
            Target::Npy => features_of(read_joints(bytes, 30.0)?),
            Target::PriorWeights => VqVaeBundle::from_bytes(bytes).map(drop).map_err(Into::into),
            Target::EncoderWeights => CaptureModel::from_bytes(bytes, &self.prior).map(drop).map_err(Into::into),
            Target::SensorCsv => parse_device(&text(), "fuzz.csv").map(drop),
        }
    }
}

/// A clip at the motion's rate and its features, as loading a data set does.
fn features_of(joints: JointSequence) -> Result<()> {
    let joints = joints.resample(MOTION_FPS)?;
    if joints.frames() >= 2 {
        extract_features(&joints)?;
    }
    Ok(())
}
