//! Virtual IMUs from motion: the acceleration of the joint a device sits on and the orientation
//! of the bone it rides on, both in the motion's (canonical) world frame.
//!
//! With joints only, a bone's orientation is the shortest rotation from its rest direction to
//! its current direction (no twist about the bone): what the paper's orientation term and the
//! limb direction M R [0,1,0] need, not a full device attitude.

use glam::{Mat3, Vec3};

use rand::Rng;

use super::{PerSlot, Slot};
use super::noise::NoiseModel;
use crate::motion::JointSequence;
use crate::motion::representation::{Features, recover_joints, rotation_between};
use crate::motion::window::MOTION_FPS;
use crate::motion::skeleton::rest_direction;
use crate::{Error, Result};

/// One device's samples at the motion's frame rate.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuSignal {
    /// m/s^2, gravity removed, world frame.
    pub acceleration: Vec<Vec3>,
    /// Device-to-world rotation per frame.
    pub orientation: Vec<Mat3>,
}

/// Signals of the slots present over one window.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuWindow {
    pub fps: f32,
    pub frames: usize,
    /// Indexed by [`Slot::index`]; `None` where no device is worn.
    pub signals: PerSlot<Option<ImuSignal>>,
}

impl ImuWindow {
    pub fn slots(&self) -> Vec<Slot> {
        Slot::ALL.into_iter().filter(|s| self.signals[*s].is_some()).collect()
    }

    /// The signals of `slots` only (each must be present), optionally through a noise model.
    pub fn keep(&self, slots: &[Slot], noise: Option<&NoiseModel>, rng: &mut impl Rng) -> Result<ImuWindow> {
        let mut kept = ImuWindow { fps: self.fps, frames: self.frames, signals: Default::default() };
        for &slot in slots {
            let signal = self.signals[slot]
                .as_ref()
                .ok_or_else(|| Error::Shape(format!("slot {} has no signal to keep", slot.code())))?;
            kept.signals[slot] = Some(match noise {
                Some(model) => model.apply(signal, rng),
                None => signal.clone(),
            });
        }
        Ok(kept)
    }

    /// A window from flat arrays, as they come from JS: `slots` such as `"LW+RP"`, then per frame
    /// and per listed slot (in that order) an acceleration `[x, y, z]` (m/s^2, gravity removed,
    /// world frame) and an orientation quaternion `[x, y, z, w]` (device to world).
    pub fn from_flat(fps: f32, slots: &str, acceleration: &[f32], orientation: &[f32]) -> Result<ImuWindow> {
        let slots = super::slot::parse_configuration(slots)?;
        if !(fps.is_finite() && fps > 0.0) {
            return Err(Error::Shape(format!("frame rate {fps} is not a positive number")));
        }
        let (n, rows) = (slots.len(), acceleration.len() / (3 * slots.len()));
        if acceleration.len() != rows * n * 3 || orientation.len() != rows * n * 4 {
            return Err(Error::Shape(format!(
                "{} acceleration and {} orientation values for {n} slot(s): need frames x {n} x 3 and frames x {n} x 4",
                acceleration.len(),
                orientation.len()
            )));
        }
        let mut signals: PerSlot<Option<ImuSignal>> = Default::default();
        for (i, slot) in slots.iter().enumerate() {
            let mut signal = ImuSignal { acceleration: Vec::with_capacity(rows), orientation: Vec::with_capacity(rows) };
            for frame in 0..rows {
                let a = &acceleration[(frame * n + i) * 3..][..3];
                let q = &orientation[(frame * n + i) * 4..][..4];
                let quaternion = glam::Quat::from_xyzw(q[0], q[1], q[2], q[3]);
                let length = quaternion.length();
                if (length - 1.0).abs() > 0.1 {
                    return Err(Error::Shape(format!(
                        "slot {} frame {frame}: quaternion of length {length}; give unit [x, y, z, w]",
                        slot.code()
                    )));
                }
                signal.acceleration.push(Vec3::from_slice(a));
                signal.orientation.push(Mat3::from_quat(quaternion / length));
            }
            signals[*slot] = Some(signal);
        }
        let window = ImuWindow { fps, frames: rows, signals };
        window.validate()?;
        Ok(window)
    }

    /// The inverse of [`Self::from_flat`]: the worn slots' name and flat arrays.
    pub fn to_flat(&self) -> (String, Vec<f32>, Vec<f32>) {
        let slots = self.slots();
        let name = super::slot::configuration_name(&slots);
        let (mut acceleration, mut orientation) = (Vec::new(), Vec::new());
        for frame in 0..self.frames {
            for slot in &slots {
                let signal = self.signals[*slot].as_ref().expect("listed slots are present");
                acceleration.extend(signal.acceleration[frame].to_array());
                orientation.extend(glam::Quat::from_mat3(&signal.orientation[frame]).to_array());
            }
        }
        (name, acceleration, orientation)
    }

    /// Checks every signal for length and finite values.
    pub fn validate(&self) -> Result<()> {
        if self.slots().is_empty() {
            return Err(Error::Shape("no sensor slot has data; give 1 to 3".into()));
        }
        for slot in self.slots() {
            let signal = self.signals[slot].as_ref().expect("present");
            if signal.acceleration.len() != self.frames || signal.orientation.len() != self.frames {
                return Err(Error::Shape(format!(
                    "slot {} has {} acceleration and {} orientation samples for a window of {}",
                    slot.code(),
                    signal.acceleration.len(),
                    signal.orientation.len(),
                    self.frames
                )));
            }
            let bad = signal.acceleration.iter().position(|a| !a.is_finite()).or_else(|| {
                signal.orientation.iter().position(|r| !r.is_finite())
            });
            if let Some(frame) = bad {
                return Err(Error::Shape(format!("slot {} has a non-finite sample at frame {frame}", slot.code())));
            }
        }
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirtualImuOptions {
    /// Centred moving average over this many frames (IMUPoser smooths with 5 taps).
    pub smoothing_taps: usize,
}

impl Default for VirtualImuOptions {
    fn default() -> Self {
        Self { smoothing_taps: 5 }
    }
}

/// A centred moving average of `taps` frames, the ends clamped: the virtual IMUs' smoothing, which
/// the streaming session gives real devices' frames too.
pub fn moving_average(values: &[Vec3], taps: usize) -> Vec<Vec3> {
    if taps <= 1 {
        return values.to_vec();
    }
    let half = (taps / 2) as isize;
    let last = values.len() as isize - 1;
    (0..values.len() as isize)
        .map(|t| {
            let window = (t - half..=t + half).map(|s| values[s.clamp(0, last) as usize]);
            window.sum::<Vec3>() / (2 * half + 1) as f32
        })
        .collect()
}

/// The signal a device in `slot` would give for `joints` (at least 3 frames).
pub fn synthesise(joints: &JointSequence, slot: Slot, options: VirtualImuOptions) -> Result<ImuSignal> {
    let frames = joints.frames();
    if frames < 3 {
        return Err(Error::TooShort { frames, needed: 3 });
    }
    let fps2 = joints.fps * joints.fps;
    let position = |t: usize| joints.frame(t)[slot.joint()];
    // Second differences at the true frame rate; the ends repeat their neighbours.
    let raw: Vec<Vec3> = (0..frames)
        .map(|t| {
            let t = t.clamp(1, frames - 2);
            (position(t + 1) - 2.0 * position(t) + position(t - 1)) * fps2
        })
        .collect();
    let (parent, child) = slot.bone();
    let orientation = (0..frames)
        .map(|t| {
            let pose = joints.frame(t);
            let bone = (pose[child] - pose[parent]).normalize_or(rest_direction(child));
            Mat3::from_quat(rotation_between(rest_direction(child), bone))
        })
        .collect();
    Ok(ImuSignal { acceleration: moving_average(&raw, options.smoothing_taps), orientation })
}

/// Virtual signals of `slots` over a window of joints.
pub fn synthesise_window(joints: &JointSequence, slots: &[Slot], options: VirtualImuOptions) -> Result<ImuWindow> {
    let mut signals: PerSlot<Option<ImuSignal>> = Default::default();
    for &slot in slots {
        signals[slot] = Some(synthesise(joints, slot, options)?);
    }
    Ok(ImuWindow { fps: joints.fps, frames: joints.frames(), signals })
}

/// The joints of a canonical feature window and the clean virtual signals of all five slots:
/// the ground truth and sensor input of training and evaluation alike.
pub fn sensed_window(window: &Features) -> Result<(JointSequence, ImuWindow)> {
    let joints = recover_joints(window, MOTION_FPS)?;
    let signals = synthesise_window(&joints, &Slot::ALL, VirtualImuOptions::default())?;
    Ok((joints, signals))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::skeleton::{JOINT_COUNT, rest_pose};
    use glam::Quat;
    use wasm_bindgen_test::wasm_bindgen_test;

    fn moving_pose(frames: usize, fps: f32, path: impl Fn(f32) -> Vec3, turn: impl Fn(f32) -> Quat) -> JointSequence {
        let rest = rest_pose();
        let positions = (0..frames)
            .flat_map(|t| {
                let time = t as f32 / fps;
                let (offset, rotation) = (path(time), turn(time));
                (0..JOINT_COUNT).map(move |j| rotation * rest[j] + offset).collect::<Vec<_>>()
            })
            .collect();
        JointSequence::new(fps, positions).unwrap()
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn constant_acceleration_is_measured_at_the_true_frame_rate() {
        for fps in [20.0, 30.0, 60.0] {
            let a = Vec3::new(1.5, -0.5, 2.0);
            let joints = moving_pose(40, fps, |t| 0.5 * a * t * t, |_| Quat::IDENTITY);
            let signal = synthesise(&joints, Slot::RightWrist, VirtualImuOptions::default()).unwrap();
            for measured in &signal.acceleration {
                assert!((*measured - a).length() < 1e-2, "{fps} fps: {measured} vs {a}");
            }
        }
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn sinusoidal_acceleration_follows_the_analytic_value() {
        let (amplitude, omega) = (0.1f32, 2.0f32);
        let joints = moving_pose(60, 20.0, |t| Vec3::new(amplitude * (omega * t).sin(), 0.0, 0.0), |_| Quat::IDENTITY);
        let options = VirtualImuOptions { smoothing_taps: 1 };
        let signal = synthesise(&joints, Slot::Head, options).unwrap();
        for t in 1..59 {
            let expected = -amplitude * omega * omega * (omega * t as f32 / 20.0).sin();
            assert!((signal.acceleration[t].x - expected).abs() < 5e-3, "frame {t}");
        }
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn orientation_of_a_known_rotation_maps_the_bone() {
        let turn = Quat::from_axis_angle(Vec3::Z, 0.8);
        let joints = moving_pose(5, 20.0, |_| Vec3::ZERO, |_| turn);
        for slot in Slot::ALL {
            let signal = synthesise(&joints, slot, VirtualImuOptions::default()).unwrap();
            let (_, child) = slot.bone();
            let expected = turn * rest_direction(child);
            let measured = signal.orientation[2] * rest_direction(child);
            assert!((measured - expected).length() < 1e-5, "{slot:?}");
        }
        // A turn about an axis across the (downward) forearm is recovered exactly.
        let signal = synthesise(&joints, Slot::LeftWrist, VirtualImuOptions::default()).unwrap();
        assert!(Quat::from_mat3(&signal.orientation[0]).angle_between(turn) < 1e-3);
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn windows_report_bad_signals() {
        let joints = moving_pose(10, 20.0, |_| Vec3::ZERO, |_| Quat::IDENTITY);
        let mut window = synthesise_window(&joints, &[Slot::Head], VirtualImuOptions::default()).unwrap();
        assert!(window.validate().is_ok());
        window.signals[Slot::Head].as_mut().unwrap().acceleration[3].x = f32::NAN;
        assert!(window.validate().unwrap_err().to_string().contains("frame 3"));
        let empty = ImuWindow { fps: 20.0, frames: 10, signals: Default::default() };
        assert!(empty.validate().is_err());
    }
}
