//! Orientation from an accelerometer and a gyroscope alone (Mahony's complementary filter), for
//! devices and recordings without an orientation channel such as `sp-sw-har`: the gyroscope is
//! integrated and the accelerometer's gravity pulls the tilt back; with no magnetometer the
//! heading is relative to the first sample. While the device holds still, the gyroscope's bias is
//! learnt and taken off: real phones, watches and UTD-MHAD's IMU read 0.03-0.06 rad/s at rest
//! (`reports/noise.md`), which integrated alone would turn the heading by 2-3 degrees a second.

use glam::{Quat, Vec3};

use super::stream::GRAVITY;
use crate::{Error, Result};

/// A first sample below this is not a device feeling gravity in m/s^2 (in g it reads about 1;
/// with gravity removed, about 0).
const MIN_FIRST_ACCELERATION: f32 = 3.0;
/// Wearable gyroscopes measure up to about 2,000 degrees/s (35 rad/s): more is degrees taken for
/// radians.
const MAX_RATE: f32 = 40.0;
/// Wearable accelerometers saturate at 16 to 32 g: beyond 100 g a reading is a unit mistake or
/// corrupt (and squaring it in the filter would overflow).
const MAX_ACCELERATION: f32 = 100.0 * GRAVITY;
/// A device turning slower than this (after the bias is taken off) may be still, rad/s: above
/// the bias and noise of wearable gyroscopes, below a person's slowest deliberate turn.
const STILL_RATE: f32 = 0.15;
/// ...if its acceleration also stays within this of its recent average, m/s^2 (a level would
/// not do: accelerometers' scale errors put rest anywhere from 9.7 to 10.3).
const STILL_ACCELERATION_CHANGE: f32 = 0.5;
/// ...for at least this long, s, before the bias follows the rate.
const STILL_SECONDS: f32 = 0.5;
/// How fast the acceleration's recent average follows, s.
const ACCELERATION_AVERAGE_SECONDS: f32 = 0.2;
/// How fast the bias estimate follows the still device's rate, s.
const BIAS_SECONDS: f32 = 1.0;

#[derive(Clone, Debug)]
pub struct OrientationFilter {
    /// Device-to-earth rotation (earth Z up).
    orientation: Option<Quat>,
    last_ms: f64,
    /// How fast the tilt follows gravity, 1/s.
    gain: f32,
    /// The gyroscope's bias learnt while still, rad/s, device frame.
    bias: Vec3,
    /// The acceleration's recent average, m/s^2.
    average_acceleration: Vec3,
    /// How long the device has held still, s.
    still_seconds: f32,
    /// Whether the bias is learnt (off only to measure what learning it gains).
    learns_bias: bool,
}

impl Default for OrientationFilter {
    fn default() -> Self {
        Self { orientation: None, last_ms: 0.0, gain: 1.0, bias: Vec3::ZERO, average_acceleration: Vec3::ZERO, still_seconds: 0.0, learns_bias: true }
    }
}

impl OrientationFilter {
    /// A filter that integrates the gyroscope as it reads, bias and all: the reference that
    /// `eval noise` measures the bias learning against.
    pub fn without_bias_learning() -> Self {
        Self { learns_bias: false, ..Self::default() }
    }

    /// Takes a sample (acceleration with gravity in m/s^2, angular rate in rad/s, both in the
    /// device frame) and returns the device-to-earth rotation.
    pub fn update(&mut self, time_ms: f64, acceleration: Vec3, rate: Vec3) -> Result<Quat> {
        if !(time_ms.is_finite() && acceleration.is_finite() && rate.is_finite()) {
            return Err(Error::Stream("the orientation filter got NaN or an infinite value".into()));
        }
        if rate.length() > MAX_RATE {
            return Err(Error::Stream(format!(
                "an angular rate of {:.0} rad/s is beyond any wearable gyroscope: the filter takes rad/s (degrees/s times pi/180)",
                rate.length()
            )));
        }
        if acceleration.abs().max_element() > MAX_ACCELERATION {
            return Err(Error::Stream(format!(
                "an acceleration of {:.3e} m/s^2 is beyond any wearable accelerometer (at most 100 g)",
                acceleration.abs().max_element()
            )));
        }
        let Some(orientation) = self.orientation else {
            let felt = acceleration.length();
            if felt < MIN_FIRST_ACCELERATION {
                return Err(Error::Stream(format!(
                    "the first accelerometer sample reads {felt:.2} m/s^2, not gravity's 9.8: the filter takes acceleration with gravity in m/s^2 (g times 9.80665; accelerationIncludingGravity, not acceleration)"
                )));
            }
            let up = acceleration / felt;
            let start = Quat::from_rotation_arc(up, Vec3::Z);
            (self.orientation, self.last_ms, self.average_acceleration) = (Some(start), time_ms, acceleration);
            return Ok(start);
        };
        if time_ms < self.last_ms {
            return Err(Error::Stream(format!("timestamp {time_ms} ms is before {} ms", self.last_ms)));
        }
        let dt = ((time_ms - self.last_ms) / 1000.0).min(0.5) as f32;
        self.last_ms = time_ms;
        self.learn_bias(dt, acceleration, rate);
        let rate = rate - self.bias;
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

    /// The gyroscope bias learnt so far, rad/s in the device frame.
    pub fn gyroscope_bias(&self) -> Vec3 {
        self.bias
    }

    /// Follows the rate with the bias estimate once the device has held still for
    /// [`STILL_SECONDS`].
    fn learn_bias(&mut self, dt: f32, acceleration: Vec3, rate: Vec3) {
        let steady = (acceleration - self.average_acceleration).length() < STILL_ACCELERATION_CHANGE;
        self.average_acceleration += (acceleration - self.average_acceleration) * (dt / ACCELERATION_AVERAGE_SECONDS).min(1.0);
        if !(self.learns_bias && steady && (rate - self.bias).length() < STILL_RATE) {
            self.still_seconds = 0.0;
            return;
        }
        self.still_seconds += dt;
        if self.still_seconds >= STILL_SECONDS {
            self.bias += (rate - self.bias) * (dt / BIAS_SECONDS).min(1.0);
        }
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

    /// The heading after `seconds` of a device lying still whose gyroscope reads `bias`, degrees.
    fn heading_drift(filter: &mut OrientationFilter, bias: Vec3, seconds: usize) -> f32 {
        let mut estimate = Quat::IDENTITY;
        for i in 0..=seconds * 100 {
            estimate = filter.update(i as f64 * 10.0, Vec3::Z * GRAVITY, bias).unwrap();
        }
        estimate.angle_between(Quat::IDENTITY).to_degrees()
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn a_still_device_does_not_turn_with_its_gyroscope_bias() {
        // A phone's bias at rest (sp-sw-har's median is about 0.035 rad/s, mostly about one axis).
        let bias = Vec3::new(0.004, -0.006, 0.032);
        let mut filter = OrientationFilter::default();
        let drift = heading_drift(&mut filter, bias, 60);
        // Integrated alone the bias turns it 110 degrees in a minute.
        assert!(drift < 5.0, "{drift} degrees after a minute still");
        assert!((filter.gyroscope_bias() - bias).length() < 1e-3, "learnt {:?}", filter.gyroscope_bias());
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn a_turning_device_keeps_its_turn() {
        // Turning about the vertical at 0.5 rad/s for 10 s, flat, gravity steady: the rate is
        // above what stillness allows, so none of it is taken for bias.
        let mut filter = OrientationFilter::default();
        let mut estimate = Quat::IDENTITY;
        for i in 0..=1000 {
            estimate = filter.update(i as f64 * 10.0, Vec3::Z * GRAVITY, Vec3::Z * 0.5).unwrap();
        }
        let turned = estimate.to_scaled_axis().z;
        assert!((turned - 5.0).abs() < 0.05, "turned {turned} rad of 5");
        assert_eq!(filter.gyroscope_bias(), Vec3::ZERO);
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn accelerations_in_g_and_rates_in_degrees_are_refused() {
        let mut filter = OrientationFilter::default();
        let in_g = filter.update(0.0, Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO).unwrap_err().to_string();
        assert!(in_g.contains("g times 9.80665"), "{in_g}");
        let in_degrees = filter.update(0.0, Vec3::Z * GRAVITY, Vec3::new(0.0, 90.0, 0.0)).unwrap_err().to_string();
        assert!(in_degrees.contains("rad/s"), "{in_degrees}");
        // Nothing was kept: the same filter starts on the first good sample.
        let start = filter.update(0.0, Vec3::Z * GRAVITY, Vec3::ZERO).unwrap();
        assert!(start.angle_between(Quat::IDENTITY) < 1e-4);
        // Found by fuzzing: a rate of 1e38 rad/s, or an acceleration of 1e38, gave NaN forever after.
        assert!(filter.update(10.0, Vec3::Z * GRAVITY, Vec3::new(1e38, 0.0, 0.0)).is_err());
        assert!(filter.update(10.0, Vec3::new(1e38, 0.0, 0.0), Vec3::ZERO).is_err());
        let next = filter.update(20.0, Vec3::Z * GRAVITY, Vec3::ZERO).unwrap();
        assert!(next.is_finite() && next.angle_between(Quat::IDENTITY) < 1e-3);
    }
}
