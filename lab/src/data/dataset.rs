//! Motion clips from a folder (BVH, ASF/AMC or `.npy`) or a data set of the manifest, cut into
//! canonical windows; clips shorter than a window are padded by holding their last pose.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use super::augment::{Augmentation, BONE_PERTURBATION_DEGREES, SEATED_EVERY, TIME_WARPS, calm_arms, perturbed_bones, seated, time_warped, with_arms_of};
use super::files::{load_amc, load_bvh, load_joints};
use super::manifest::DEFAULT_AMC_FPS;
use ego4o::motion::JointSequence;
use ego4o::motion::representation::Features;
use ego4o::motion::window::{MOTION_FPS, PaddedWindow, WINDOW_FRAMES, padded_windows};
use crate::data::read_file;
use crate::data::utd_mhad::Trial;
use ego4o::{Error, Result};

/// How a data set's files hold motion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MotionFormat {
    /// BVH, ASF/AMC or HumanML3D-style `.npy` joints, told by their extension.
    #[default]
    Files,
    /// UTD-MHAD's Kinect skeletons (`skeleton/*.npy`, timed by the IMU file of the same name).
    UtdMhad,
}

/// One motion file, how it holds its motion and, for AMC, the frame rate it was captured at.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionFile {
    /// The file stem: the clip's name.
    pub name: String,
    pub path: PathBuf,
    pub format: MotionFormat,
    pub amc_fps: f32,
}

/// How a window relates to the clip it is named after.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WindowOrigin {
    /// The clip as recorded, or time-warped or perturbed: its labels hold.
    Recorded,
    /// The clip mirrored left to right: labels naming a side name the other one.
    Mirrored,
    /// Arms of one window on another's body: no one clip's labels hold.
    Recombined,
    /// The clip's upper body on a seated lower body (mirrored or not): its labels (walking,
    /// running, a style) no longer hold.
    Seated,
}

/// Windows of one split with what was skipped and a hash of the source files.
#[derive(Debug, Default)]
pub struct WindowSet {
    pub windows: Vec<Features>,
    /// How many leading frames of each window are real motion (the rest hold the last pose).
    pub valid: Vec<usize>,
    /// Clip name of each window.
    pub clips: Vec<String>,
    /// How each window relates to its clip (what its clip's labels say of it).
    pub origins: Vec<WindowOrigin>,
    /// Clips shorter than one window, padded to one.
    pub padded: Vec<String>,
    /// Clips too short to use at all (under `MIN_PADDED_FRAMES` at 20 fps).
    pub skipped: Vec<String>,
    /// SHA-256 over the names and bytes of the files read.
    pub data_hash: String,
    /// What training draws from: window indices, a part's windows repeated by its weight (empty:
    /// every window once).
    pub sampling: Vec<usize>,
}

impl WindowSet {
    /// Keeps the windows at `indices`, in that order.
    pub fn select(&mut self, indices: &[usize]) {
        self.windows = indices.iter().map(|&i| self.windows[i].clone()).collect();
        self.valid = indices.iter().map(|&i| self.valid[i]).collect();
        self.clips = indices.iter().map(|&i| self.clips[i].clone()).collect();
        self.origins = indices.iter().map(|&i| self.origins[i]).collect();
    }

    /// Appends `other`, whose windows training draws `repeat` times as often as once each.
    pub fn append(&mut self, other: WindowSet, repeat: usize) {
        if self.sampling.is_empty() {
            self.sampling = (0..self.windows.len()).collect();
        }
        let start = self.windows.len();
        for _ in 0..repeat.max(1) {
            self.sampling.extend(start..start + other.windows.len());
        }
        self.windows.extend(other.windows);
        self.valid.extend(other.valid);
        self.clips.extend(other.clips);
        self.origins.extend(other.origins);
        self.padded.extend(other.padded);
        self.skipped.extend(other.skipped);
        let mut hash = Sha256::new();
        hash.update(self.data_hash.as_bytes());
        hash.update(other.data_hash.as_bytes());
        self.data_hash = format!("{:x}", hash.finalize());
    }

    /// Part recombination for the windows `from..to` (one part's): each also with the arms of a
    /// random window of the whole set, and its arms on a random window's body; the new windows
    /// join that part (drawn `repeat` times as often as once each).
    pub fn recombine_arms(&mut self, from: usize, to: usize, repeat: usize, rng: &mut SmallRng) -> Result<()> {
        let mut extra = WindowSet::default();
        for i in from..to {
            for (body, donor) in [(i, rng.random_range(0..self.windows.len())), (rng.random_range(0..self.windows.len()), i)] {
                extra.windows.push(with_arms_of(&self.windows[body], &self.windows[donor])?);
                extra.valid.push(self.valid[body].min(self.valid[donor]));
                extra.clips.push(format!("{}+arms:{}", self.clips[body], self.clips[donor]));
                extra.origins.push(WindowOrigin::Recombined);
            }
        }
        let hash = self.data_hash.clone();
        self.append(extra, repeat);
        self.data_hash = hash;
        Ok(())
    }

    /// A training draw: a window index, by [`Self::sampling`].
    pub fn draw(&self, rng: &mut impl rand::Rng) -> usize {
        match self.sampling.is_empty() {
            true => rng.random_range(0..self.windows.len()),
            false => self.sampling[rng.random_range(0..self.sampling.len())],
        }
    }

    /// Every window as often as training draws it (by [`Self::sampling`]).
    pub fn draws(&self) -> impl Iterator<Item = &Features> {
        let every: Box<dyn Iterator<Item = usize>> = match self.sampling.is_empty() {
            true => Box::new(0..self.windows.len()),
            false => Box::new(self.sampling.iter().copied()),
        };
        every.map(|i| &self.windows[i])
    }

    /// A line for logs and reports: windows, clips padded and skipped.
    pub fn summary(&self) -> String {
        format!(
            "{} windows ({} clips shorter than a window padded, {} too short to use)",
            self.windows.len(),
            self.padded.len(),
            self.skipped.len()
        )
    }
}

/// Every `.bvh`, `.amc` and `.npy` file under `root` (UTD-MHAD: under its `skeleton/`), by file
/// stem; AMC files at `amc_fps`.
pub fn motion_files(root: &Path, format: MotionFormat, amc_fps: f32) -> Result<HashMap<String, MotionFile>> {
    let mut found = HashMap::new();
    let mut pending = vec![match format {
        MotionFormat::Files => root.to_path_buf(),
        MotionFormat::UtdMhad => root.join("skeleton"),
    }];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir).map_err(|e| Error::from(e).in_file(&dir))? {
            let path = entry?.path();
            if path.is_dir() {
                pending.push(path);
            } else if matches!(path.extension().and_then(|e| e.to_str()), Some("bvh" | "npy" | "amc")) {
                let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
                found.insert(name.clone(), MotionFile { name, path, format, amc_fps });
            }
        }
    }
    Ok(found)
}

/// Joints at 20 fps from a BVH (any rate), an AMC (with its ASF), a HumanML3D-style `.npy`
/// (already 20 fps) or a UTD-MHAD trial's Kinect skeleton.
pub fn load_motion(file: &MotionFile) -> Result<JointSequence> {
    let path = &file.path;
    if file.format == MotionFormat::UtdMhad {
        let motion = Trial::at(path).and_then(|trial| trial.load()).and_then(|recording| recording.smpl_motion());
        return motion.map_err(|e| Error::Shape(format!("{}: {e}", path.display())));
    }
    let joints = match path.extension().and_then(|e| e.to_str()) {
        Some("npy") => load_joints(path, MOTION_FPS)?,
        Some("amc") => load_amc(path, file.amc_fps)?,
        _ => load_bvh(path)?,
    };
    joints.resample(MOTION_FPS).map_err(|e| e.in_file(path))
}

/// One clip's windows, mirrored copies after them when `mirror` is set, and those of the clip's
/// time-warped, perturbed and calmed copies that `augment` asks for (seeded by the clip's name);
/// `None` when the clip is too short to use.
fn clip_windows(file: &MotionFile, hop: usize, mirror: bool, augment: &[Augmentation]) -> Result<Option<Vec<(PaddedWindow, WindowOrigin)>>> {
    let joints = load_motion(file)?;
    let mut clips = vec![joints.clone()];
    // Seeds each clip's random copies by its name.
    let name_hash = file.name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
    if augment.contains(&Augmentation::TimeWarp) {
        for pace in TIME_WARPS {
            clips.push(time_warped(&joints, pace)?);
        }
    }
    if augment.contains(&Augmentation::BonePerturbation) {
        clips.push(perturbed_bones(&joints, BONE_PERTURBATION_DEGREES, &mut SmallRng::seed_from_u64(name_hash))?);
    }
    if augment.contains(&Augmentation::CalmArms) {
        clips.push(calm_arms(&joints, &mut SmallRng::seed_from_u64(name_hash ^ 0xca1))?);
    }
    let mut clips: Vec<(JointSequence, WindowOrigin)> = clips.into_iter().map(|c| (c, WindowOrigin::Recorded)).collect();
    if augment.contains(&Augmentation::Seated) && name_hash % SEATED_EVERY == 0 {
        clips.push((seated(&joints, &mut SmallRng::seed_from_u64(name_hash ^ 0x5eed))?, WindowOrigin::Seated));
    }
    if mirror {
        let mirrored_origin = |origin: WindowOrigin| if origin == WindowOrigin::Recorded { WindowOrigin::Mirrored } else { origin };
        clips.extend(clips.iter().map(|(c, origin)| (c.mirrored(), mirrored_origin(*origin))).collect::<Vec<_>>());
    }
    let mut cut = Vec::new();
    for (clip, origin) in &clips {
        match padded_windows(clip, WINDOW_FRAMES, hop) {
            Ok(windows) => cut.extend(windows.into_iter().map(|w| (w, *origin))),
            Err(Error::TooShort { .. }) if cut.is_empty() => return Ok(None),
            // A warped copy may fall under the shortest clip; the others stay.
            Err(Error::TooShort { .. }) => {}
            Err(e) => return Err(e.in_file(&file.path)),
        }
    }
    Ok(Some(cut))
}

/// Loads `files` and cuts windows every `hop` frames, with mirrored copies when `mirror` is set.
/// Two threads, since the machine has two cores.
pub fn load_windows(files: &[MotionFile], hop: usize, mirror: bool) -> Result<WindowSet> {
    load_augmented_windows(files, hop, mirror, &[])
}

/// [`load_windows`] with the clip-level augmentations of `augment` (time warps, bone
/// perturbations, seated copies); part recombination works on windows ([`WindowSet::recombine_arms`]).
pub fn load_augmented_windows(files: &[MotionFile], hop: usize, mirror: bool, augment: &[Augmentation]) -> Result<WindowSet> {
    let middle = files.len() / 2;
    let results: Vec<Result<Vec<(&MotionFile, Option<Vec<(PaddedWindow, WindowOrigin)>>, Vec<u8>)>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = [&files[..middle], &files[middle..]]
            .into_iter()
            .map(|part| {
                scope.spawn(move || {
                    part.iter()
                        .map(|file| Ok((file, clip_windows(file, hop, mirror, augment)?, read_file(&file.path)?)))
                        .collect::<Result<Vec<_>>>()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("loader thread")).collect()
    });
    let mut set = WindowSet::default();
    let mut hash = Sha256::new();
    for result in results {
        for (file, cut, bytes) in result? {
            hash.update(file.name.as_bytes());
            hash.update(&bytes);
            let Some(cut) = cut else {
                set.skipped.push(file.name.clone());
                continue;
            };
            if cut.iter().any(|(w, _)| w.valid < WINDOW_FRAMES) {
                set.padded.push(file.name.clone());
            }
            for (window, origin) in cut {
                set.clips.push(file.name.clone());
                set.origins.push(origin);
                set.valid.push(window.valid);
                set.windows.push(window.features);
            }
        }
    }
    set.data_hash = format!("{:x}", hash.finalize());
    Ok(set)
}

/// Every motion file under a folder, sorted by name (AMC files at 120 fps, CMU's and HDM05's rate).
pub fn folder_files(folder: &Path) -> Result<Vec<MotionFile>> {
    let mut files: Vec<_> = motion_files(folder, MotionFormat::Files, DEFAULT_AMC_FPS)?.into_values().collect();
    files.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(files)
}
