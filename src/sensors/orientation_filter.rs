//! Orientation from an accelerometer and a gyroscope alone (Mahony's complementary filter), for
//! devices and recordings without an orientation channel such as `sp-sw-har`: the gyroscope is
//! integrated and the accelerometer's gravity pulls the tilt back; with no magnetometer the
//! heading is relative to the first sample.

use glam::{Quat, Vec3};

use super::stream::GRAVITY;
use crate::{Error, Result};

#[derive(Clone, Debug)]
pub struct OrientationFilter {
    /// Device-to-earth rotation (earth Z up).
    orientation: Option<Quat>,
    last_ms: f64,
    /// How fast the tilt follows gravity, 1/s.
    gain: f32,
}

impl Default for OrientationFilter {
    fn default() -> Self {
        Self { orientation: None, last_ms: 0.0, gain: 1.0 }
    }
}

impl OrientationFilter {
    /// Takes a sample (acceleration with gravity in m/s^2, angular rate in rad/s, both in the
    /// device frame) and returns the device-to-earth rotation.
    pub fn update(&mut self, time_ms: f64, acceleration: Vec3, rate: Vec3) -> Result<Quat> {
        if !(time_ms.is_finite() && acceleration.is_finite() && rate.is_finite()) {
            return Err(Error::Stream("the orientation filter got NaN or an infinite value".into()));
        }
        let Some(orientation) = self.orientation else {
            let up = acceleration.try_normalize().ok_or_else(|| Error::Stream("the first accelerometer sample is zero; gravity is needed".into()))?;
            let start = Quat::from_rotation_arc(up, Vec3::Z);
            (self.orientation, self.last_ms) = (Some(start), time_ms);
            return Ok(start);
        };
        if time_ms < self.last_ms {
            return Err(Error::Stream(format!("timestamp {time_ms} ms is before {} ms", self.last_ms)));
        }
        let dt = ((time_ms - self.last_ms) / 1000.0).min(0.5) as f32;
        self.last_ms = time_ms;
        // Only a device near 1 g is measuring gravity rather than its own motion.
        let correction = match (acceleration.length() - GRAVITY).abs() < 2.0 {
            true => acceleration.normalize().cross(orientation.inverse() * Vec3::Z) * self.gain,
            false => Vec3::ZERO,
        };
        let turn = (rate + correction) * dt;
        let updated = (orientation * Quat::from_scaled_axis(turn)).normalize();
        self.orientation = Some(updated);
        Ok(updated)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn a_turning_tilted_device_is_tracked() {
        // Tilted 30 degrees about X, then turning about the earth's vertical at 1 rad/s for 5 s.
        let tilt = Quat::from_rotation_x(30f32.to_radians());
        let truth = |t: f32| Quat::from_rotation_z(t) * tilt;
        let mut filter = OrientationFilter::default();
        let mut estimate = Quat::IDENTITY;
        for i in 0..=500 {
            let t = i as f32 / 100.0;
            let device_to_earth = truth(t);
            let felt = device_to_earth.inverse() * (Vec3::Z * GRAVITY);
            // The earth-frame rate (0, 0, 1) in the device's axes.
            let rate = device_to_earth.inverse() * Vec3::Z;
            estimate = filter.update(t as f64 * 1000.0, felt, rate).unwrap();
        }
        let error = (estimate.inverse() * truth(5.0)).angle_between(Quat::IDENTITY).to_degrees();
        assert!(error < 2.0, "{error} degrees off after 5 s");
        // The tilt itself: the device's idea of up.
        let up_error = (estimate.inverse() * Vec3::Z).angle_between(truth(5.0).inverse() * Vec3::Z).to_degrees();
        assert!(up_error < 1.0, "{up_error} degrees of tilt error");
        assert!(filter.update(4000.0, Vec3::Z, Vec3::ZERO).is_err(), "time must move forward");
    }
}
