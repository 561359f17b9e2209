//! Device-to-bone calibration (the paper's M^i): the constant rotation between a device and the
//! bone it rides on, estimated from a short segment held in a known pose (the T-pose step of
//! TransPose and MobilePoser, `shared/docs/sensors-and-devices.md`).
//!
//! Convention: a device reports `R_device = R_bone * M`, so `R_bone = R_device * M^-1`, and the
//! bone direction the optimiser compares against is `R_bone * rest_direction(child)`.

use glam::{Mat3, Quat};

use super::{PerSlot, Slot};
use crate::{Error, Result};

/// One device-to-bone rotation per slot, identity where nothing was calibrated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    pub device_to_bone: PerSlot<Mat3>,
}

impl Default for Calibration {
    fn default() -> Self {
        Self { device_to_bone: PerSlot::filled(Mat3::IDENTITY) }
    }
}

impl Calibration {
    /// The bone's orientation from what the device in `slot` reports.
    pub fn bone_orientation(&self, slot: Slot, device: Mat3) -> Mat3 {
        device * self.device_to_bone[slot].transpose()
    }

    /// Sets `slot`'s rotation from orientation samples held while the bone's orientation was
    /// `expected_bone` (the identity in the rest T-pose, by the virtual IMUs' convention).
    pub fn calibrate(&mut self, slot: Slot, samples: &[Mat3], expected_bone: Mat3) -> Result<()> {
        let mean = mean_rotation(samples)?;
        self.device_to_bone[slot] = expected_bone.transpose() * mean;
        Ok(())
    }
}

/// The normalised mean of the samples' quaternions (each turned to the first one's hemisphere),
/// which is the rotation mean to first order for the small spread of a held pose.
pub fn mean_rotation(samples: &[Mat3]) -> Result<Mat3> {
    let first = samples.first().ok_or_else(|| Error::Shape("no orientation samples to calibrate from".into()))?;
    if let Some(bad) = samples.iter().position(|r| !r.is_finite()) {
        return Err(Error::Shape(format!("orientation sample {bad} is not finite")));
    }
    let reference = Quat::from_mat3(first);
    let sum = samples.iter().map(Quat::from_mat3).fold(Quat::from_xyzw(0.0, 0.0, 0.0, 0.0), |sum, q| {
        sum + if q.dot(reference) < 0.0 { -q } else { q }
    });
    Ok(Mat3::from_quat(sum.normalize()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::JointSequence;
    use crate::motion::skeleton::rest_pose;
    use crate::sensors::noise::NoiseModel;
    use crate::sensors::virtual_imu::{VirtualImuOptions, synthesise};
    use glam::Vec3;
    use rand::SeedableRng;
    use rand::rngs::SmallRng;
    use wasm_bindgen_test::wasm_bindgen_test;

    fn angle_between(a: Mat3, b: Mat3) -> f32 {
        Quat::from_mat3(&(a.transpose() * b)).angle_between(Quat::IDENTITY).to_degrees()
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn a_known_device_offset_is_recovered_from_a_noisy_t_pose() {
        // Three seconds of T-pose at 20 fps, each device mounted with a known 25-degree offset
        // and reporting through orientation noise.
        let pose = rest_pose();
        let joints = JointSequence::new(20.0, (0..60).flat_map(|_| pose).collect()).unwrap();
        let noise = NoiseModel { orientation_noise_deg: 3.0, ..NoiseModel::none() };
        let mut rng = SmallRng::seed_from_u64(5);
        for (i, slot) in Slot::ALL.into_iter().enumerate() {
            let offset = Mat3::from_axis_angle(Vec3::new(1.0, 2.0, i as f32 - 2.0).normalize(), 25f32.to_radians());
            let clean = synthesise(&joints, slot, VirtualImuOptions::default()).unwrap();
            let mut mounted = noise.apply(&clean, &mut rng);
            for r in &mut mounted.orientation {
                *r *= offset;
            }
            let mut calibration = Calibration::default();
            calibration.calibrate(slot, &mounted.orientation, Mat3::IDENTITY).unwrap();
            let error = angle_between(calibration.device_to_bone[slot], offset);
            assert!(error < 5.0, "slot {} off by {error} degrees", slot.code());
            let bone = calibration.bone_orientation(slot, mounted.orientation[30]);
            assert!(angle_between(bone, clean.orientation[30]) < 10.0);
        }
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn calibrating_from_nothing_or_nan_is_an_error() {
        let mut calibration = Calibration::default();
        assert!(calibration.calibrate(Slot::Head, &[], Mat3::IDENTITY).unwrap_err().to_string().contains("no orientation"));
        let bad = [Mat3::IDENTITY, Mat3::from_cols_array(&[f32::NAN; 9])];
        assert!(calibration.calibrate(Slot::Head, &bad, Mat3::IDENTITY).unwrap_err().to_string().contains("sample 1"));
        assert_eq!(calibration, Calibration::default());
    }
}
