//! Device samples as pages and apps deliver them, converted at the boundary into the model's
//! world: acceleration in m/s^2 with gravity removed, and device-to-world rotations, in a world
//! with Y up. Every convention peers trip over (g or m/s^2, gravity in or out, device or earth
//! frame, quaternion order) is stated by the caller; the defaults follow `DeviceMotionEvent` and
//! `DeviceOrientationEvent`.

use glam::{Mat3, Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Standard gravity, m/s^2.
pub const GRAVITY: f32 = 9.80665;

/// Accelerations above this (about 50 g) are not a worn device moving; they are a unit mix-up.
const IMPLAUSIBLE_ACCELERATION: f32 = 500.0;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum AccelerationUnit {
    #[default]
    #[serde(rename = "m/s2")]
    MetresPerSecondSquared,
    /// Standard gravities (Apple Watch and AirPods in Sensor Logger).
    #[serde(rename = "g")]
    G,
}

/// The frame the acceleration's axes are in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AccelerationFrame {
    /// The device's own axes (DeviceMotionEvent, Sensor Logger's raw files).
    #[default]
    Device,
    /// Earth axes: X east, Y north, Z up.
    Earth,
}

/// How an orientation arrives; each describes the rotation from the device's axes to the earth
/// frame (X east, Y north, Z up).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OrientationFormat {
    /// `[alpha, beta, gamma]` in degrees, intrinsic Z-X'-Y'' (DeviceOrientationEvent).
    #[default]
    EulerDegrees,
    /// `[x, y, z, w]` (Generic Sensor API's `quaternion`).
    QuaternionXyzw,
    /// `[w, x, y, z]` (Sensor Logger's `quaternionW/X/Y/Z` in that order).
    QuaternionWxyz,
    /// Nine values, row-major.
    Matrix,
}

impl OrientationFormat {
    /// Values one orientation takes.
    pub fn values(self) -> usize {
        match self {
            OrientationFormat::EulerDegrees => 3,
            OrientationFormat::QuaternionXyzw | OrientationFormat::QuaternionWxyz => 4,
            OrientationFormat::Matrix => 9,
        }
    }
}

/// The conventions of one device's samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", default, deny_unknown_fields)]
pub struct StreamFormat {
    pub acceleration_unit: AccelerationUnit,
    pub acceleration_frame: AccelerationFrame,
    /// True for `accelerationIncludingGravity` and raw accelerometers: a device at rest reads
    /// +1 g upwards.
    pub includes_gravity: bool,
    pub orientation: OrientationFormat,
}

/// Earth (X east, Y north, Z up) to the model's world (Y up): a quarter turn about X.
pub fn earth_to_world() -> Quat {
    Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2)
}

impl StreamFormat {
    /// One sample in the model's world: (linear acceleration in m/s^2, device-to-world rotation).
    pub fn convert(&self, acceleration: &[f32], orientation: &[f32]) -> Result<(Vec3, Quat)> {
        if acceleration.len() != 3 {
            return Err(Error::Stream(format!("an acceleration has 3 values, not {}", acceleration.len())));
        }
        let wanted = self.orientation.values();
        if orientation.len() != wanted {
            return Err(Error::Stream(format!(
                "an orientation in {:?} format has {wanted} values, not {}",
                self.orientation,
                orientation.len()
            )));
        }
        if acceleration.iter().chain(orientation).any(|v| !v.is_finite()) {
            return Err(Error::Stream("a sample holds NaN or an infinite value".into()));
        }
        let device_to_earth = match self.orientation {
            OrientationFormat::EulerDegrees => {
                let [alpha, beta, gamma] = [orientation[0], orientation[1], orientation[2]].map(f32::to_radians);
                Quat::from_rotation_z(alpha) * Quat::from_rotation_x(beta) * Quat::from_rotation_y(gamma)
            }
            OrientationFormat::QuaternionXyzw | OrientationFormat::QuaternionWxyz => {
                let q = match self.orientation {
                    OrientationFormat::QuaternionXyzw => Quat::from_xyzw(orientation[0], orientation[1], orientation[2], orientation[3]),
                    _ => Quat::from_xyzw(orientation[1], orientation[2], orientation[3], orientation[0]),
                };
                let length = q.length();
                if (length - 1.0).abs() > 0.1 {
                    return Err(Error::Stream(format!("quaternion of length {length}: give a unit quaternion in {:?} order", self.orientation)));
                }
                q / length
            }
            OrientationFormat::Matrix => {
                let m = Mat3::from_cols_slice(orientation).transpose();
                if (m.determinant() - 1.0).abs() > 0.05 || !(m * m.transpose()).abs_diff_eq(Mat3::IDENTITY, 0.05) {
                    return Err(Error::Stream("the orientation matrix is not a rotation (row-major, orthonormal, determinant 1)".into()));
                }
                Quat::from_mat3(&m).normalize()
            }
        };
        let scale = match self.acceleration_unit {
            AccelerationUnit::MetresPerSecondSquared => 1.0,
            AccelerationUnit::G => GRAVITY,
        };
        let measured = Vec3::from_slice(acceleration) * scale;
        if measured.length() > IMPLAUSIBLE_ACCELERATION {
            return Err(Error::Stream(format!(
                "an acceleration of {:.0} m/s^2 is not a worn device; check the unit (m/s2 or g)",
                measured.length()
            )));
        }
        let in_earth = match self.acceleration_frame {
            AccelerationFrame::Device => device_to_earth * measured,
            AccelerationFrame::Earth => measured,
        };
        let gravity = if self.includes_gravity { Vec3::Y * GRAVITY } else { Vec3::ZERO };
        Ok((earth_to_world() * in_earth - gravity, earth_to_world() * device_to_earth))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn a_phone_flat_on_a_table_is_still_and_faces_up() {
        // Screen up, top of the phone to the north: DeviceOrientation (0, 0, 0); at rest the
        // accelerometer with gravity reads +1 g along the screen's normal.
        let format = StreamFormat { includes_gravity: true, ..StreamFormat::default() };
        let (acceleration, rotation) = format.convert(&[0.0, 0.0, GRAVITY], &[0.0, 0.0, 0.0]).unwrap();
        assert!(acceleration.length() < 1e-5, "{acceleration}");
        // The screen's normal points up in the model's world, the phone's top to -Z (north).
        assert!((rotation * Vec3::Z - Vec3::Y).length() < 1e-6);
        assert!((rotation * Vec3::Y - Vec3::NEG_Z).length() < 1e-6);
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn every_orientation_format_gives_the_same_rotation() {
        let device_to_earth = Quat::from_rotation_z(0.7) * Quat::from_rotation_x(0.3) * Quat::from_rotation_y(-0.4);
        let euler = [0.7f32.to_degrees(), 0.3f32.to_degrees(), -0.4f32.to_degrees()];
        let [x, y, z, w] = device_to_earth.to_array();
        let matrix = Mat3::from_quat(device_to_earth).transpose().to_cols_array();
        let rotations: Vec<Quat> = [
            (OrientationFormat::EulerDegrees, euler.to_vec()),
            (OrientationFormat::QuaternionXyzw, vec![x, y, z, w]),
            (OrientationFormat::QuaternionWxyz, vec![w, x, y, z]),
            (OrientationFormat::Matrix, matrix.to_vec()),
        ]
        .into_iter()
        .map(|(orientation, values)| StreamFormat { orientation, ..StreamFormat::default() }.convert(&[0.0; 3], &values).unwrap().1)
        .collect();
        for rotation in &rotations {
            assert!(rotation.angle_between(rotations[0]) < 1e-3, "{rotation} vs {}", rotations[0]);
        }
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn units_and_frames_are_converted_and_bad_values_refused() {
        let in_g = StreamFormat { acceleration_unit: AccelerationUnit::G, acceleration_frame: AccelerationFrame::Earth, ..StreamFormat::default() };
        let (acceleration, _) = in_g.convert(&[0.0, 1.0, 0.0], &[90.0, 0.0, 0.0]).unwrap();
        // One g northwards is one g along the world's -Z, whatever the device's heading.
        assert!((acceleration - Vec3::NEG_Z * GRAVITY).length() < 1e-4, "{acceleration}");
        let format = StreamFormat::default();
        assert!(format.convert(&[f32::NAN, 0.0, 0.0], &[0.0; 3]).unwrap_err().to_string().contains("NaN"));
        assert!(format.convert(&[0.0; 2], &[0.0; 3]).unwrap_err().to_string().contains("3 values"));
        assert!(format.convert(&[0.0; 3], &[0.0; 4]).unwrap_err().to_string().contains("3 values, not 4"));
        assert!(format.convert(&[9000.0, 0.0, 0.0], &[0.0; 3]).unwrap_err().to_string().contains("unit"));
        let quaternion = StreamFormat { orientation: OrientationFormat::QuaternionXyzw, ..StreamFormat::default() };
        assert!(quaternion.convert(&[0.0; 3], &[0.0; 4]).unwrap_err().to_string().contains("length 0"));
        let matrix = StreamFormat { orientation: OrientationFormat::Matrix, ..StreamFormat::default() };
        assert!(matrix.convert(&[0.0; 3], &[2.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]).is_err());
    }
}
