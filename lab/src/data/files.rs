//! Motion and weight files on disk: the library parses bytes and text; the lab reads them here,
//! and every failure names the file.

use std::path::Path;

use ego4o::motion::JointSequence;
use ego4o::motion::io::bvh::{Bvh, JointMap, LengthUnit};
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
        let text = String::from_utf8(bytes).map_err(|e| Error::Io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
        let bvh = Bvh::parse(&text)?;
        bvh.to_joints(&JointMap::detect(&bvh)?, LengthUnit::Auto)
    })
}

/// Reads a `.npy` joint file (HumanML3D clips are at 20 fps).
pub fn load_joints(path: impl AsRef<Path>, fps: f32) -> Result<JointSequence> {
    parse_file(path.as_ref(), |bytes| read_joints(&bytes, fps))
}

/// Reads any `.npy` float array from a file.
pub fn load_array(path: impl AsRef<Path>) -> Result<Array> {
    parse_file(path.as_ref(), |bytes| read_array(&bytes))
}
