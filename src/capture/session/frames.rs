//! Samples resampled on their timestamps to the motion's 20 fps: one frame holds each worn slot's
//! linear acceleration (its mean over the frame's 50 ms) and device orientation, in the world of
//! the calibration (Y up, the body facing +Z). A hole no interpolation should bridge ends a run of
//! frames.

use std::collections::VecDeque;

use glam::{Quat, Vec3};

use super::ingest::Ingest;
use crate::motion::window::{MOTION_FPS, WINDOW_FRAMES};
use crate::sensors::PerSlot;
use crate::sensors::resample::AtTime;

/// One resampled frame, in the session's slot order.
pub(super) type Frame = Vec<(Vec3, Quat)>;

const FRAME_MS: f64 = 1000.0 / MOTION_FPS as f64;

/// How a call to [`Frames::resample`] ended.
#[derive(Debug, PartialEq, Eq)]
pub(super) enum Resampled {
    /// Every frame the samples cover is made.
    CaughtUp,
    /// A slot has a hole longer than the gap limit at the next frame: the frames in it are
    /// skipped, and frames go on after it (from [`Frames::end`]).
    Gap,
}

/// Frames by absolute index from `start`; where they end is the next frame to make.
#[derive(Debug, Default)]
pub(super) struct Frames {
    /// Time of frame 0, once every worn slot has a sample.
    origin_ms: Option<f64>,
    frames: VecDeque<Frame>,
    start: usize,
}

impl Frames {
    /// Frames start from `origin_ms`, or from when every worn slot has a sample.
    pub(super) fn starting_at(origin_ms: Option<f64>) -> Self {
        Self { origin_ms, ..Self::default() }
    }

    pub(super) fn end(&self) -> usize {
        self.start + self.frames.len()
    }

    /// Frames held (not yet forgotten).
    pub(super) fn len(&self) -> usize {
        self.frames.len()
    }

    pub(super) fn get(&self, index: usize) -> &Frame {
        &self.frames[index - self.start]
    }

    /// The frame at `index`, or past the last frame made the last one held (devices at rest):
    /// how a window over the end of a recording shorter than a window reads.
    pub(super) fn held(&self, index: usize) -> &Frame {
        self.get(index.min(self.end().saturating_sub(1)))
    }

    /// The time of the next frame, once the origin is known.
    pub(super) fn next_time_ms(&self) -> Option<f64> {
        self.time_ms(self.end())
    }

    fn time_ms(&self, index: usize) -> Option<f64> {
        self.origin_ms.map(|origin| origin + index as f64 * FRAME_MS)
    }

    /// The first frame index whose time is after `time_ms` (computed, not stepped to: a hole can
    /// be an hour of frames).
    fn first_frame_after(&self, time_ms: f64) -> usize {
        let Some(origin) = self.origin_ms else { return 0 };
        let mut index = ((time_ms - origin) / FRAME_MS).floor().max(0.0) as usize;
        // Rounding can land one frame short or one past.
        index = index.saturating_sub(1);
        while self.time_ms(index).is_some_and(|t| t <= time_ms) {
            index += 1;
        }
        index
    }

    /// Makes every frame the samples cover, each slot turned by its `facing`, stopping at a hole
    /// longer than `max_gap_ms`.
    pub(super) fn resample(&mut self, ingest: &Ingest, facing: &PerSlot<Quat>, max_gap_ms: f64) -> Resampled {
        if self.origin_ms.is_none() {
            self.origin_ms = ingest.common_start_ms();
        }
        while let Some(time) = self.next_time_ms() {
            let mut frame = Vec::with_capacity(ingest.slots().len());
            for &slot in ingest.slots() {
                match ingest.buffer(slot).over_frame(time, FRAME_MS, max_gap_ms) {
                    AtTime::NotYet => return Resampled::CaughtUp,
                    AtTime::Gap { to_ms, .. } => {
                        // The whole hole at once, so that one hole is one gap: frames resume at
                        // the first frame time after the sample that ends it.
                        self.start = self.first_frame_after(to_ms).max(self.end() + 1);
                        self.frames.clear();
                        return Resampled::Gap;
                    }
                    AtTime::Sample(sample) => frame.push((facing[slot] * sample.acceleration, facing[slot] * sample.orientation)),
                }
            }
            self.frames.push_back(frame);
        }
        Resampled::CaughtUp
    }

    /// Forgets frames before `index`, keeping at least one window of frames (the last window of
    /// a recording is taken over the newest frames).
    pub(super) fn forget_before(&mut self, index: usize) {
        while self.frames.len() > WINDOW_FRAMES && self.start < index {
            self.frames.pop_front();
            self.start += 1;
        }
    }
}
