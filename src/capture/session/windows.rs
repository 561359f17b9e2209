//! The model's input cut from the frames: a window turned to the heading the body has at its
//! start, as the model saw canonical windows in training, with bone orientations and smoothed
//! accelerations as the virtual IMUs give them.

use glam::{Mat3, Vec3};

use super::frames::{Frame, Frames};
use crate::Result;
use crate::motion::representation::rotation_between;
use crate::motion::skeleton::rest_direction;
use crate::motion::window::{MOTION_FPS, WINDOW_FRAMES};
use crate::sensors::calibration::Calibration;
use crate::sensors::virtual_imu::{VirtualImuOptions, moving_average};
use crate::sensors::{ImuSignal, ImuWindow, PerSlot, Slot};

/// The window starting at absolute frame `start`, and the heading it was turned from (past the
/// last frame made, [`Frames::held`]).
pub(super) fn window_at(frames: &Frames, slots: &[Slot], calibration: &Calibration, start: usize) -> Result<(ImuWindow, f32)> {
    let frames: Vec<&Frame> = (start..start + WINDOW_FRAMES).map(|f| frames.held(f)).collect();
    let heading = heading(slots, calibration, &frames[..4]);
    let unturn = Mat3::from_rotation_y(-heading);
    let mut signals: PerSlot<Option<ImuSignal>> = Default::default();
    for (i, &slot) in slots.iter().enumerate() {
        let child = slot.bone().1;
        let mut signal = ImuSignal { acceleration: Vec::with_capacity(WINDOW_FRAMES), orientation: Vec::with_capacity(WINDOW_FRAMES) };
        for frame in &frames {
            let (acceleration, device) = frame[i];
            let bone = unturn * calibration.bone_orientation(slot, Mat3::from_quat(device));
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
    Ok((window, heading))
}

/// The body's heading over `frames`: the horizontal left-right axis of the calibrated bones, the
/// thighs and head first (a hanging forearm turns freely).
fn heading(slots: &[Slot], calibration: &Calibration, frames: &[&Frame]) -> f32 {
    let mut lateral = Vec3::ZERO;
    for (i, &slot) in slots.iter().enumerate() {
        let weight = match slot {
            Slot::LeftHip | Slot::RightHip | Slot::Head => 1.0,
            Slot::LeftWrist | Slot::RightWrist => 0.05,
        };
        for frame in frames {
            let bone = calibration.bone_orientation(slot, Mat3::from_quat(frame[i].1));
            let axis = bone * Vec3::X;
            lateral += weight * Vec3::new(axis.x, 0.0, axis.z).normalize_or_zero();
        }
    }
    // A turn by h takes +X to (cos h, 0, -sin h).
    (-lateral.z).atan2(lateral.x)
}
