//! Fixed-length windows of motion, each canonicalised on its own as the evaluation protocol asks;
//! motion shorter than a window is padded by holding its last pose, and says how much is real.

use super::JointSequence;
use super::representation::{Features, extract_features};
use crate::{Error, Result};

/// The protocol's window: 64 feature frames (3.2 s at 20 fps), cut from 65 joint frames.
pub const WINDOW_FRAMES: usize = 64;
pub const MOTION_FPS: f32 = 20.0;

/// Windows of `length` feature frames every `hop` frames; each takes `length + 1` joint frames,
/// since features are differences of consecutive frames.
pub fn windows(joints: &JointSequence, length: usize, hop: usize) -> Result<Vec<Features>> {
    let needed = length + 1;
    if joints.frames() < needed {
        return Err(Error::TooShort { frames: joints.frames(), needed });
    }
    (0..=joints.frames() - needed)
        .step_by(hop.max(1))
        .map(|start| extract_features(&joints.slice(start, start + needed)))
        .collect()
}

/// A window of features of which the first `valid` frames are real motion; the rest hold the
/// last real pose.
#[derive(Clone, Debug)]
pub struct PaddedWindow {
    pub features: Features,
    pub valid: usize,
}

/// The shortest motion a padded window is made of (0.4 s at 20 fps): enough frames for the
/// metrics' third differences.
pub const MIN_PADDED_FRAMES: usize = 8;

/// [`windows`], or for motion shorter than one window (but at least [`MIN_PADDED_FRAMES`]) one
/// window padded by holding the last frame, so that short clips are scored and trained on their
/// real frames.
pub fn padded_windows(joints: &JointSequence, length: usize, hop: usize) -> Result<Vec<PaddedWindow>> {
    if joints.frames() > length {
        return Ok(windows(joints, length, hop)?.into_iter().map(|features| PaddedWindow { features, valid: length }).collect());
    }
    if joints.frames() < MIN_PADDED_FRAMES {
        return Err(Error::TooShort { frames: joints.frames(), needed: MIN_PADDED_FRAMES });
    }
    let features = extract_features(&joints.held_to(length + 1))?;
    Ok(vec![PaddedWindow { features, valid: joints.frames() - 1 }])
}
