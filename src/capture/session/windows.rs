//! The model's input cut from the frames: a window turned to the heading the body has at its
//! start (the thighs' and head's; with wrists alone, the calibration's), as the model saw
//! canonical windows in training, with bone orientations and smoothed accelerations as the
//! virtual IMUs give them. Where a thigh is worn, each frame is also turned
//! back by the turn the body made since the window's start, as the thigh's device measures it,
//! and the captured frames are turned by it again ([`follow_turns`]): the model's motion faces
//! forward at a window's first frame and learnt no one who turns round and sits down, so before,
//! a body that turned and sat within a window stood.

use glam::{Mat3, Quat, Vec3};

use super::frames::{Frame, Frames};
use super::levelling::ThighLevelling;
use crate::Result;
use crate::motion::representation::rotation_between;
use crate::motion::skeleton::{JOINT_COUNT, rest_direction};
use crate::motion::window::{MOTION_FPS, WINDOW_FRAMES};
use crate::sensors::calibration::Calibration;
use crate::sensors::virtual_imu::{VirtualImuOptions, moving_average};
use crate::sensors::{ImuSignal, ImuWindow, PerSlot, Slot};

/// Frames on each side of a frame over which the thighs give the body's turn there (0.45 s in
/// all): a walking thigh rolls in and out with each step.
const TURN_SMOOTHING_FRAMES: usize = 4;

/// A window as the model reads it, and how to put what it captures back in the world.
pub(super) struct CutWindow {
    pub window: ImuWindow,
    /// The heading the window was turned from, radians (the body's at its first frames).
    pub heading: f32,
    /// Each frame's turn since the window's first frame, radians (about +Y), undone in the model's
    /// input: zero unless a thigh is worn.
    pub turns: Vec<f32>,
}

/// The window starting at absolute frame `start` (past the last frame made, [`Frames::held`]).
/// A seated calibration's thighs are levelled by `levelling` ([`ThighLevelling`]).
pub(super) fn window_at(frames: &Frames, slots: &[Slot], calibration: &Calibration, levelling: Option<&mut ThighLevelling>, start: usize) -> Result<CutWindow> {
    let frames: Vec<&Frame> = (start..start + WINDOW_FRAMES).map(|f| frames.held(f)).collect();
    // Each slot's calibrated bone at each frame, computed once for the headings and the input.
    let mut bones: Vec<Vec<Mat3>> = slots.iter().enumerate().map(|(i, &slot)| frames.iter().map(|frame| calibration.bone_orientation(slot, Mat3::from_quat(frame[i].1))).collect()).collect();
    let axes: Vec<Vec<Vec3>> = bones.iter().map(|slot_bones| slot_bones.iter().map(|&bone| lateral_axis(bone)).collect()).collect();
    if let Some(levelling) = levelling {
        levelling.level(slots, &axes, &mut bones);
    }
    // With wrists alone nothing tells which way the body faces (a forearm turns and twists with
    // every gesture, and the body turned with it): it keeps the calibration's heading.
    let heading = if slots.iter().any(|&slot| tells_body_heading(slot)) { heading(&lateral(slots, &axes, 0..4, body_heading_weight)) } else { 0.0 };
    let turns = turns(slots, &axes);
    let mut signals: PerSlot<Option<ImuSignal>> = Default::default();
    for (i, &slot) in slots.iter().enumerate() {
        let child = slot.bone().1;
        let mut signal = ImuSignal { acceleration: Vec::with_capacity(WINDOW_FRAMES), orientation: Vec::with_capacity(WINDOW_FRAMES) };
        for ((frame, turn), &calibrated) in frames.iter().zip(&turns).zip(&bones[i]) {
            let unturn = Mat3::from_rotation_y(-(heading + turn));
            let acceleration = frame[i].0;
            let bone = unturn * calibrated;
            // The virtual IMUs carry no twist about the bone: keep the limb's direction only.
            let direction = (bone * rest_direction(child)).normalize_or(rest_direction(child));
            signal.acceleration.push(unturn * acceleration);
            signal.orientation.push(Mat3::from_quat(rotation_between(rest_direction(child), direction)));
        }
        // Smoothed as the virtual IMUs the models learned from are (over the window, as
        // training synthesised them): real accelerometers are far rougher.
        signal.acceleration = moving_average(&signal.acceleration, VirtualImuOptions::default().smoothing_taps);
        signals[slot] = Some(signal);
    }
    let window = ImuWindow { fps: MOTION_FPS, frames: WINDOW_FRAMES, signals };
    window.validate()?;
    Ok(CutWindow { window, heading, turns })
}

/// Whether a slot's bone turns with the body: the thighs and head do, a forearm turns freely.
fn tells_body_heading(slot: Slot) -> bool {
    !matches!(slot, Slot::LeftWrist | Slot::RightWrist)
}

/// How much a slot's bone tells the body's heading: the thighs and head first.
fn body_heading_weight(slot: Slot) -> f32 {
    if tells_body_heading(slot) { 1.0 } else { 0.05 }
}

/// A body's turn is read from the thighs alone: a head turns to look about.
fn turn_weight(slot: Slot) -> f32 {
    match slot {
        Slot::LeftHip | Slot::RightHip => 1.0,
        Slot::LeftWrist | Slot::RightWrist | Slot::Head => 0.0,
    }
}

/// A calibrated bone's left-right axis, horizontal and of unit length (zero where it is vertical).
fn lateral_axis(bone: Mat3) -> Vec3 {
    let axis = bone * Vec3::X;
    Vec3::new(axis.x, 0.0, axis.z).normalize_or_zero()
}

/// The slots' left-right axes (`axes[slot][frame]`, [`lateral_axis`]) over `frames`, summed with
/// `weight`.
fn lateral(slots: &[Slot], axes: &[Vec<Vec3>], frames: std::ops::Range<usize>, weight: fn(Slot) -> f32) -> Vec3 {
    let mut lateral = Vec3::ZERO;
    for (&slot, slot_axes) in slots.iter().zip(axes) {
        for &axis in &slot_axes[frames.clone()] {
            lateral += weight(slot) * axis;
        }
    }
    lateral
}

/// The heading of a left-right axis: a turn by h takes +X to (cos h, 0, -sin h).
fn heading(lateral: &Vec3) -> f32 {
    (-lateral.z).atan2(lateral.x)
}

/// Each frame's turn since the first, as the worn thighs' axes (`axes[slot][frame]`) show it
/// (smoothed over [`TURN_SMOOTHING_FRAMES`] on each side, unwrapped past half a turn); zeros with
/// no thigh worn.
fn turns(slots: &[Slot], axes: &[Vec<Vec3>]) -> Vec<f32> {
    if !slots.iter().any(|&slot| turn_weight(slot) > 0.0) {
        return vec![0.0; WINDOW_FRAMES];
    }
    let around = |f: usize| f.saturating_sub(TURN_SMOOTHING_FRAMES)..(f + TURN_SMOOTHING_FRAMES + 1).min(WINDOW_FRAMES);
    let headings: Vec<f32> = (0..WINDOW_FRAMES).map(|f| heading(&lateral(slots, axes, around(f), turn_weight))).collect();
    let mut turned = 0.0;
    let mut turns = vec![0.0];
    for pair in headings.windows(2) {
        let step = pair[1] - pair[0];
        turned += step.sin().atan2(step.cos());
        turns.push(turned);
    }
    turns
}

/// Turns captured canonical joints (`frames x 22`) by each frame's `turns` about +Y: each pose
/// about its pelvis, and each step of the pelvis, so a body that walked forward in the model's
/// turn-free window walks along the turned path.
pub(super) fn follow_turns(positions: &mut [Vec3], turns: &[f32]) {
    let (mut previous_root, mut placed_root) = (Vec3::ZERO, Vec3::ZERO);
    for (k, (pose, &turn)) in positions.chunks_exact_mut(JOINT_COUNT).zip(turns).enumerate() {
        let (root, turn) = (pose[0], Quat::from_rotation_y(turn));
        placed_root = if k == 0 { root } else { placed_root + turn * (root - previous_root) };
        previous_root = root;
        for joint in pose.iter_mut() {
            *joint = placed_root + turn * (*joint - root);
        }
    }
}
