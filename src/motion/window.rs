//! Fixed-length windows of motion, each canonicalised on its own as the evaluation protocol asks.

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
