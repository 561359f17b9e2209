//! One egocentric view per motion window, as the image token reads it: the head camera at the
//! window's middle real frame (the frame a page keeps for that window), the floor under the
//! window's lowest joint, and a look drawn from a seed, so a window's view is reproducible.

use ego4o::motion::JointSequence;
use rand::SeedableRng;
use rand::rngs::SmallRng;

use std::ops::Range;

use super::style::{PITCH_DEGREES, ViewStyle};
use super::{EgoView, render};

/// The floor below the lowest joint of a window (metres): the toe and ankle joints sit inside
/// the foot, above the sole.
const SOLE: f32 = 0.02;

/// The frame of a window's `joints` (its real frames) the view is taken at.
pub fn view_frame(joints: &JointSequence) -> usize {
    joints.frames() / 2
}

/// The view of `joints` (one window's real frames) in the look drawn from `seed`.
pub fn window_view(joints: &JointSequence, seed: u64) -> EgoView {
    window_view_pitched(joints, seed, PITCH_DEGREES)
}

/// [`window_view`] with the camera pitched within `pitch_degrees` below the horizon.
pub fn window_view_pitched(joints: &JointSequence, seed: u64, pitch_degrees: Range<f32>) -> EgoView {
    let floor = joints.positions().iter().map(|p| p.y).fold(f32::MAX, f32::min) - SOLE;
    let style = ViewStyle::random_pitched(&mut SmallRng::seed_from_u64(seed), pitch_degrees);
    render(joints.frame(view_frame(joints)), floor, &style)
}
