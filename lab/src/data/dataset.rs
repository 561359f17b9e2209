//! Motion clips from a folder (BVH or `.npy`) or the Bandai split, cut into canonical windows.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::data::files::{load_bvh, load_joints};
use ego4o::motion::representation::Features;
use ego4o::motion::window::{MOTION_FPS, WINDOW_FRAMES, windows};
use ego4o::motion::JointSequence;
use crate::data::read_file;
use ego4o::{Error, Result};

/// Windows of one split with what was skipped and a hash of the source files.
#[derive(Debug, Default)]
pub struct WindowSet {
    pub windows: Vec<Features>,
    /// Clip name of each window.
    pub clips: Vec<String>,
    /// Clips shorter than one window.
    pub skipped: Vec<String>,
    /// SHA-256 over the names and bytes of the files read.
    pub data_hash: String,
}

/// The clip names of one split in a `clip<TAB>split` file.
pub fn split_clips(split_file: &Path, split: &str) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(split_file).map_err(|e| Error::from(e).in_file(split_file))?;
    Ok(text
        .lines()
        .skip(1)
        .filter_map(|line| line.split_once('\t'))
        .filter(|(_, s)| s.trim() == split)
        .map(|(clip, _)| clip.to_string())
        .collect())
}

/// Every `.bvh` and `.npy` file under `root`, by file stem.
pub fn motion_files(root: &Path) -> Result<HashMap<String, PathBuf>> {
    let mut found = HashMap::new();
    let mut pending = vec![root.to_path_buf()];
    while let Some(dir) = pending.pop() {
        for entry in std::fs::read_dir(&dir).map_err(|e| Error::from(e).in_file(&dir))? {
            let path = entry?.path();
            if path.is_dir() {
                pending.push(path);
            } else if matches!(path.extension().and_then(|e| e.to_str()), Some("bvh" | "npy")) {
                let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
                found.insert(stem, path);
            }
        }
    }
    Ok(found)
}

/// Joints at 20 fps from a BVH (any rate) or a HumanML3D-style `.npy` (already 20 fps).
pub fn load_motion(path: &Path) -> Result<JointSequence> {
    let joints = match path.extension().and_then(|e| e.to_str()) {
        Some("npy") => load_joints(path, MOTION_FPS)?,
        _ => load_bvh(path)?,
    };
    joints.resample(MOTION_FPS).map_err(|e| e.in_file(path))
}

/// Loads `files` (name, path) and cuts windows every `hop` frames, with mirrored copies when
/// `mirror` is set. Two threads, since the machine has two cores.
pub fn load_windows(files: &[(String, PathBuf)], hop: usize, mirror: bool) -> Result<WindowSet> {
    let halves: Vec<&[(String, PathBuf)]> = {
        let middle = files.len() / 2;
        vec![&files[..middle], &files[middle..]]
    };
    let results: Vec<Result<Vec<(String, Option<Vec<Features>>, Vec<u8>)>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = halves
            .into_iter()
            .map(|part| {
                scope.spawn(move || {
                    part.iter()
                        .map(|(name, path)| {
                            let bytes = read_file(path)?;
                            let joints = load_motion(path)?;
                            let mut cut = match windows(&joints, WINDOW_FRAMES, hop) {
                                Ok(cut) => cut,
                                Err(Error::TooShort { .. }) => return Ok((name.clone(), None, bytes)),
                                Err(e) => return Err(e.in_file(path)),
                            };
                            if mirror {
                                cut.extend(windows(&joints.mirrored(), WINDOW_FRAMES, hop).map_err(|e| e.in_file(path))?);
                            }
                            Ok((name.clone(), Some(cut), bytes))
                        })
                        .collect::<Result<Vec<_>>>()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("loader thread")).collect()
    });
    let mut set = WindowSet::default();
    let mut hash = Sha256::new();
    for result in results {
        for (name, cut, bytes) in result? {
            hash.update(name.as_bytes());
            hash.update(&bytes);
            match cut {
                Some(cut) => {
                    set.clips.extend(std::iter::repeat_n(name, cut.len()));
                    set.windows.extend(cut);
                }
                None => set.skipped.push(name),
            }
        }
    }
    set.data_hash = format!("{:x}", hash.finalize());
    Ok(set)
}

/// The files of one split of the Bandai data set (`split.tsv` beside the unpacked folders).
pub fn bandai_split(data_dir: &Path, split_file: &Path, split: &str) -> Result<Vec<(String, PathBuf)>> {
    let available = motion_files(data_dir)?;
    split_clips(split_file, split)?
        .into_iter()
        .map(|clip| {
            let path = available.get(&clip).cloned().ok_or_else(|| {
                Error::Shape(format!("clip {clip} of split '{split}' is not under {}", data_dir.display()))
            })?;
            Ok((clip, path))
        })
        .collect()
}

/// Every motion file under a folder, sorted by name.
pub fn folder_files(folder: &Path) -> Result<Vec<(String, PathBuf)>> {
    let mut files: Vec<_> = motion_files(folder)?.into_iter().collect();
    files.sort();
    Ok(files)
}
