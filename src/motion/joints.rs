//! A sequence of SMPL-22 joint positions: metres, Y up, at a known frame rate.

use glam::Vec3;

use super::skeleton::{JOINT_COUNT, MIRROR};
use crate::{Error, Result};

/// The most frames a sequence may hold: an hour at 100 fps, 95 MB of positions. Bounds the memory
/// of any clip a file or a resampling can make, so a header's frame count or frame time cannot.
pub const MAX_FRAMES: usize = 360_000;

/// Joint positions, frame-major: `positions[frame * 22 + joint]`.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSequence {
    pub fps: f32,
    positions: Vec<Vec3>,
}

impl JointSequence {
    /// Checks that the positions are whole frames of finite values.
    pub fn new(fps: f32, positions: Vec<Vec3>) -> Result<Self> {
        if !(fps.is_finite() && fps > 0.0) {
            return Err(Error::Shape(format!("frame rate {fps} is not a positive number")));
        }
        if !positions.len().is_multiple_of(JOINT_COUNT) {
            return Err(Error::Shape(format!(
                "{} positions are not whole frames of {JOINT_COUNT} joints",
                positions.len()
            )));
        }
        if let Some(problem) = over_frame_limit(positions.len() / JOINT_COUNT) {
            return Err(Error::Shape(problem));
        }
        if let Some(index) = positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::NonFinite {
                frame: index / JOINT_COUNT,
                joint: index % JOINT_COUNT,
            });
        }
        Ok(Self { fps, positions })
    }

    /// From a flat `(T, 22, 3)` array.
    pub fn from_flat(fps: f32, values: &[f32]) -> Result<Self> {
        if !values.len().is_multiple_of(JOINT_COUNT * 3) {
            return Err(Error::Shape(format!(
                "{} values are not whole frames of {JOINT_COUNT}x3",
                values.len()
            )));
        }
        Self::new(fps, values.chunks_exact(3).map(Vec3::from_slice).collect())
    }

    pub fn frames(&self) -> usize {
        self.positions.len() / JOINT_COUNT
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    pub fn frame(&self, index: usize) -> &[Vec3] {
        &self.positions[index * JOINT_COUNT..(index + 1) * JOINT_COUNT]
    }

    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Flat `(T, 22, 3)` values, as typed arrays and `.npy` files hold them.
    pub fn to_flat(&self) -> Vec<f32> {
        self.positions.iter().flat_map(|p| p.to_array()).collect()
    }

    /// Frames `start..end` as a new sequence.
    pub fn slice(&self, start: usize, end: usize) -> Self {
        Self {
            fps: self.fps,
            positions: self.positions[start * JOINT_COUNT..end * JOINT_COUNT].to_vec(),
        }
    }

    /// The sequence extended to `frames` by holding its last frame (a recording that ends at rest);
    /// unchanged when it is already that long.
    pub fn held_to(&self, frames: usize) -> Self {
        let mut positions = self.positions.clone();
        if let Some(last) = self.positions.len().checked_sub(JOINT_COUNT).map(|at| self.positions[at..].to_vec()) {
            while positions.len() < frames * JOINT_COUNT {
                positions.extend_from_slice(&last);
            }
        }
        Self { fps: self.fps, positions }
    }

    /// Resamples to `fps` by linear interpolation of positions on the time axis.
    pub fn resample(&self, fps: f32) -> Result<Self> {
        if (fps - self.fps).abs() < 1e-6 {
            return Ok(self.clone());
        }
        let frames = self.frames();
        if frames < 2 {
            return Err(Error::TooShort { frames, needed: 2 });
        }
        if !(fps.is_finite() && fps > 0.0) {
            return Err(Error::Shape(format!("frame rate {fps} is not a positive number")));
        }
        let duration = (frames - 1) as f64 / self.fps as f64;
        let out_frames = (duration * fps as f64).floor() + 1.0;
        if out_frames > MAX_FRAMES as f64 {
            return Err(Error::Shape(format!(
                "{duration:.0} s at {fps} fps is {out_frames:.0} frames, more than the limit of {MAX_FRAMES}"
            )));
        }
        let out_frames = out_frames as usize;
        let mut positions = Vec::with_capacity(out_frames * JOINT_COUNT);
        for out in 0..out_frames {
            let source = out as f32 * self.fps / fps;
            let low = (source.floor() as usize).min(frames - 1);
            let high = (low + 1).min(frames - 1);
            let weight = source - low as f32;
            let (a, b) = (self.frame(low), self.frame(high));
            positions.extend((0..JOINT_COUNT).map(|j| a[j].lerp(b[j], weight)));
        }
        Self::new(fps, positions)
    }

    /// The mirror image: x negated and left and right joints swapped.
    pub fn mirrored(&self) -> Self {
        let positions = (0..self.frames())
            .flat_map(|frame| {
                let pose = self.frame(frame);
                MIRROR.map(|source| pose[source] * Vec3::new(-1.0, 1.0, 1.0))
            })
            .collect();
        Self { fps: self.fps, positions }
    }
}

/// What is wrong with a clip of `frames` frames, if it is over [`MAX_FRAMES`].
pub(crate) fn over_frame_limit(frames: usize) -> Option<String> {
    (frames > MAX_FRAMES).then(|| format!("{frames} frames, more than the limit of {MAX_FRAMES}"))
}
