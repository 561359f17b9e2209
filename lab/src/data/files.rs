//! Motion (BVH, ASF/AMC, `.npy`) and weight files on disk: the library parses bytes and text; the lab reads them here,
//! and every failure names the file.

use std::path::Path;

use ego4o::motion::JointSequence;
use ego4o::motion::io::amc::Amc;
use ego4o::motion::io::asf::Asf;
use ego4o::motion::io::bvh::{Bvh, LengthUnit};
use ego4o::motion::io::joint_map::JointMap;
use ego4o::motion::io::npy::{Array, read_array, read_joints};
use ego4o::{Error, Result};

/// Parses the bytes of `path`; any failure, reading or parsing, names the file.
fn parse_file<T>(path: &Path, parse: impl FnOnce(Vec<u8>) -> Result<T>) -> Result<T> {
    std::fs::read(path).map_err(Error::from).and_then(parse).map_err(|e| e.in_file(path))
}

/// The bytes of a file; a failure names the file.
pub fn read_file(path: impl AsRef<Path>) -> Result<Vec<u8>> {
    parse_file(path.as_ref(), Ok)
}

/// Reads a BVH file into SMPL-22 joints, picking the built-in joint map that fits.
pub fn load_bvh(path: impl AsRef<Path>) -> Result<JointSequence> {
    parse_file(path.as_ref(), |bytes| {
        let bvh = Bvh::parse(&text(&bytes))?;
        bvh.to_joints(&bvh.joint_map()?, LengthUnit::Auto)
    })
}

/// Text formats' bytes as text; bytes that are not UTF-8 (HDM05's Latin-1 comment lines) become
/// replacement characters, which fail to parse with a line number if they are anywhere else.
fn text(bytes: &[u8]) -> std::borrow::Cow<'_, str> {
    String::from_utf8_lossy(bytes)
}

/// The ASF skeleton of an AMC file: in the AMC's folder, its parent or the parent's `asf/`, the
/// `.asf` whose name is the longest start of the AMC's (`HDM_bd.asf` for `HDM_bd_squat1Reps_001_120.amc`,
/// `01.asf` for CMU's `01_02.amc`).
pub fn skeleton_for(amc: &Path) -> Result<std::path::PathBuf> {
    let stem = amc.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
    let folder = amc.parent().unwrap_or(Path::new("."));
    let mut folders = vec![folder.to_path_buf()];
    if let Some(parent) = folder.parent() {
        folders.extend([parent.to_path_buf(), parent.join("asf")]);
    }
    let best = folders
        .iter()
        .filter_map(|dir| std::fs::read_dir(dir).ok())
        .flatten()
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.extension().and_then(|e| e.to_str()) == Some("asf"))
        .filter(|path| path.file_stem().and_then(|s| s.to_str()).is_some_and(|s| stem.starts_with(s)))
        .max_by_key(|path| path.file_stem().map_or(0, |s| s.len()));
    best.ok_or_else(|| {
        let looked: Vec<String> = folders.iter().map(|f| f.display().to_string()).collect();
        Error::Shape(format!("no .asf skeleton whose name starts '{stem}' in {}", looked.join(", "))).in_file(amc)
    })
}

/// Reads an AMC file and its ASF skeleton ([`skeleton_for`]) into SMPL-22 joints at `fps`.
pub fn load_amc(path: impl AsRef<Path>, fps: f32) -> Result<JointSequence> {
    let path = path.as_ref();
    let skeleton_path = skeleton_for(path)?;
    let skeleton = parse_file(&skeleton_path, |bytes| Asf::parse(&text(&bytes)))?;
    parse_file(path, |bytes| Amc::parse(&text(&bytes), &skeleton)?.to_joints(&skeleton, &JointMap::acclaim(), fps))
}

/// Reads a `.npy` joint file (HumanML3D clips are at 20 fps).
pub fn load_joints(path: impl AsRef<Path>, fps: f32) -> Result<JointSequence> {
    parse_file(path.as_ref(), |bytes| read_joints(&bytes, fps))
}

/// Reads any `.npy` float array from a file.
pub fn load_array(path: impl AsRef<Path>) -> Result<Array> {
    parse_file(path.as_ref(), |bytes| read_array(&bytes))
}
