//! Calibration (`shared/docs/sensors-and-devices.md`): held still in a known pose, each device's
//! mean orientation becomes its reference, so its bone reads as that pose; the heading the body
//! faced becomes the world's +Z, in each device's own world (an orientation filter without a
//! magnetometer has a heading of its own).

use glam::{Mat3, Quat, Vec3};

use super::ingest::Ingest;
use crate::motion::representation::rotation_between;
use crate::motion::skeleton::rest_direction;
use crate::sensors::calibration::{Calibration, mean_rotation};
use crate::sensors::mounting::Mounting;
use crate::sensors::{PerSlot, Slot};
use crate::sensors::resample::WorldSample;
use crate::sensors::stream::{GRAVITY, StreamFormat};
use crate::{Error, Result};

/// Raw samples kept for calibration, milliseconds.
pub(super) const CALIBRATION_MEMORY_MS: f64 = 5000.0;

/// What a calibration assumed the body was doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pose {
    /// Standing still, arms hanging, facing forward.
    Standing,
    /// The rest T-pose: arms out to the sides.
    TPose,
    /// Seated upright on a chair facing forward, hands on the thighs, the thighs sloping down to
    /// the knees as people sit ([`SEATED_THIGH_FROM_HANGING_DEG`]).
    Seated,
}

/// What a calibration found: each device's offset from its bone, and the turn from each
/// device's earth-derived world to the body's (a turn about Y).
#[derive(Clone, Debug, Default)]
pub(super) struct BodyFrame {
    pub calibration: Calibration,
    pub facing: PerSlot<Quat>,
}

/// A seated thigh's angle from hanging, degrees: not level (90) but sloping down to the knee.
/// Measured on UTD-MHAD's adaptation subjects (1-4): their thigh sensor turns by a median 76
/// degrees (63-81 over 16 trials) from sitting to standing, from the accelerometer's gravity
/// alone.
pub const SEATED_THIGH_FROM_HANGING_DEG: f32 = 76.0;

/// The device orientation a calibration pose gives each bone (the virtual IMUs' convention:
/// the rotation from the bone's rest direction).
fn pose_bone(slot: Slot, pose: Pose) -> Mat3 {
    let child = slot.bone().1;
    let along = |direction: Vec3| Mat3::from_quat(rotation_between(rest_direction(child), direction));
    match (pose, slot) {
        (Pose::TPose, Slot::LeftWrist) => along(Vec3::X),
        (Pose::TPose, Slot::RightWrist) => along(Vec3::NEG_X),
        (Pose::Seated, Slot::LeftWrist | Slot::RightWrist) => along(Vec3::Z),
        (Pose::Seated, Slot::LeftHip | Slot::RightHip) => {
            let angle = SEATED_THIGH_FROM_HANGING_DEG.to_radians();
            along(Vec3::new(0.0, -angle.cos(), angle.sin()))
        }
        _ => Mat3::IDENTITY,
    }
}

/// Yaw (about Y) that turns +Z to the horizontal direction of `direction`.
fn yaw_of(direction: Vec3) -> f32 {
    direction.x.atan2(direction.z)
}

/// Calibrates every worn device from its last `seconds` of samples, held in `pose`; `facing` is
/// the compass heading (degrees) the body faces when the devices share the earth's north, or
/// `None` to take each device's heading from how it is worn (`mounting`).
pub(super) fn calibrate(ingest: &Ingest, pose: Pose, seconds: f64, facing: Option<f32>, mounting: &PerSlot<Mounting>) -> Result<BodyFrame> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds * 1000.0 <= CALIBRATION_MEMORY_MS) {
        return Err(Error::Stream(format!("calibrate over 0 to {} s, not {seconds}", CALIBRATION_MEMORY_MS / 1000.0)));
    }
    let compass = match facing {
        Some(degrees) if degrees.is_finite() => {
            // Clockwise from north, north being the world's -Z.
            let radians = degrees.to_radians();
            Some(Quat::from_rotation_y(-yaw_of(Vec3::new(radians.sin(), 0.0, -radians.cos()))))
        }
        Some(degrees) => return Err(Error::Stream(format!("facing {degrees} is not a heading in degrees"))),
        None => None,
    };
    let mut body = BodyFrame::default();
    for &slot in ingest.slots() {
        let buffer = ingest.buffer(slot);
        let last = buffer.last_time_ms().ok_or_else(|| Error::Stream(format!("slot {} has no samples to calibrate from", slot.code())))?;
        let samples: Vec<&WorldSample> = buffer.since(last - seconds * 1000.0).collect();
        if samples.len() < 5 {
            return Err(Error::Stream(format!("slot {} has {} samples in the last {seconds} s; hold still longer", slot.code(), samples.len())));
        }
        check_still(slot, &samples, ingest.format(slot))?;
        let orientations: Vec<Mat3> = samples.iter().map(|s| Mat3::from_quat(s.orientation)).collect();
        let device = mean_rotation(&orientations)?;
        let bone = pose_bone(slot, pose);
        let turn = compass.unwrap_or_else(|| heading_matching(device, bone * mounting[slot].device_in_bone(slot)));
        body.calibration.calibrate(slot, &[Mat3::from_quat(turn) * device], bone)?;
        body.facing[slot] = turn;
    }
    Ok(body)
}

/// The turn about Y that brings `device` (an orientation in its filter's world) closest to
/// `expected` (the same device in the body's world): the tilt is measured, only the heading is
/// chosen, so a device worn a little off its mounting still calibrates its tilt exactly.
fn heading_matching(device: Mat3, expected: Mat3) -> Quat {
    // The yaw maximising trace(Y(yaw)^T T), T = expected * device^-1.
    let t = expected * device.transpose();
    let yaw = (t.z_axis.x - t.x_axis.z).atan2(t.x_axis.x + t.z_axis.z);
    Quat::from_rotation_y(yaw)
}

/// Refuses a calibration segment that is not held still, or whose accelerations show the wrong
/// unit or gravity setting: the mistakes that otherwise give a wrong body silently.
fn check_still(slot: Slot, samples: &[&WorldSample], format: &StreamFormat) -> Result<()> {
    let count = samples.len() as f32;
    let mean = samples.iter().map(|s| s.acceleration).sum::<Vec3>() / count;
    let spread = (samples.iter().map(|s| (s.acceleration - mean).length_squared()).sum::<f32>() / count).sqrt();
    let offset = mean.length();
    let code = slot.code();
    // Motion first: a device moved during the segment also averages away from rest, which is not
    // a unit mistake.
    if spread > 2.0 {
        return Err(Error::Stream(format!("slot {code}: the device moved during calibration ({spread:.1} m/s^2 spread); hold still")));
    }
    if offset > 3.0 {
        let about_gravity = (offset - GRAVITY).abs() < 0.5;
        let hint = match (about_gravity, mean.y > 0.0, format.includes_gravity) {
            (true, true, false) => "gravity is still in: set includesGravity true",
            (true, false, true) => "gravity was removed twice: set includesGravity false",
            _ => "check the unit (m/s2 or g) and the frame (device or earth)",
        };
        return Err(Error::Stream(format!("slot {code}: at rest the acceleration reads {offset:.1} m/s^2 without gravity; {hint}")));
    }
    Ok(())
}
