//! A noise model for real devices, used to augment virtual IMUs in training and for the
//! evaluation's "noisy" column: white noise, a constant bias, orientation jitter, a constant
//! device-to-bone rotation offset, a heading (yaw) offset of the whole device frame and its drift
//! (a gyroscope without a magnetometer), and dropped samples (a dropped sample repeats the
//! previous one, as a resampler holding the last value would).

use glam::{Mat3, Quat, Vec3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::ImuSignal;
use crate::motion::window::MOTION_FPS;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct NoiseModel {
    /// Std of white noise on each acceleration axis, m/s^2.
    pub acceleration_noise: f32,
    /// Std of a constant bias on each acceleration axis, m/s^2.
    pub acceleration_bias: f32,
    /// Std of the angle of a random rotation applied to each orientation sample, degrees.
    pub orientation_noise_deg: f32,
    /// Largest angle of the constant device-to-bone rotation (uniform, random axis), degrees.
    pub device_offset_deg: f32,
    /// Largest heading error (uniform in +-), degrees.
    pub heading_offset_deg: f32,
    /// Probability that a sample is lost.
    pub drop_probability: f32,
    /// Largest rate at which the heading turns over a signal (uniform in +-), degrees/s.
    #[serde(default)]
    pub heading_drift_deg_s: f32,
    /// The range (uniform, low to high) a signal's accelerations are scaled by: how hard a
    /// device is shaken for the same motion differs with the person and how it is worn (a real
    /// watch reads half the acceleration Bandai's virtual wrist does over strides). `[1, 1]`:
    /// none.
    #[serde(default = "unit_gain")]
    pub acceleration_gain: [f32; 2],
}

fn unit_gain() -> [f32; 2] {
    [1.0, 1.0]
}

impl NoiseModel {
    pub fn none() -> Self {
        Self {
            acceleration_noise: 0.0,
            acceleration_bias: 0.0,
            orientation_noise_deg: 0.0,
            device_offset_deg: 0.0,
            heading_offset_deg: 0.0,
            drop_probability: 0.0,
            heading_drift_deg_s: 0.0,
            acceleration_gain: unit_gain(),
        }
    }

    /// Phone/watch-grade sensors after a heading reset: the evaluation's noisy column.
    pub fn consumer_devices() -> Self {
        Self {
            acceleration_noise: 0.3,
            acceleration_bias: 0.2,
            orientation_noise_deg: 2.0,
            device_offset_deg: 10.0,
            heading_offset_deg: 10.0,
            drop_probability: 0.02,
            heading_drift_deg_s: 0.0,
            acceleration_gain: unit_gain(),
        }
    }

    /// Fitted to real devices at rest (`eval noise`, `reports/noise.md`: UTD-MHAD's IMU, a phone
    /// in a pocket and a watch); the offsets no still segment shows are
    /// [`consumer_devices`](Self::consumer_devices)'.
    pub fn real_devices() -> Self {
        Self { acceleration_noise: 0.09, acceleration_bias: 0.26, orientation_noise_deg: 0.25, heading_drift_deg_s: 0.5, ..Self::consumer_devices() }
    }

    pub fn apply(&self, signal: &ImuSignal, rng: &mut impl Rng) -> ImuSignal {
        let heading_at_start = rng.random_range(-1.0..=1.0) * self.heading_offset_deg.to_radians();
        // Drawn only where there is drift, so models without it draw the sequence they always did
        // (the reports' noisy columns stay reproducible).
        let drift_per_frame = match self.heading_drift_deg_s > 0.0 {
            true => rng.random_range(-1.0..=1.0) * self.heading_drift_deg_s.to_radians() / MOTION_FPS,
            false => 0.0,
        };
        let offset_angle = rng.random_range(0.0..=1.0) * self.device_offset_deg.to_radians();
        let offset = Mat3::from_quat(random_rotation(rng, offset_angle));
        let bias = gaussian_vec(rng) * self.acceleration_bias;
        // Drawn only where there is a range, as the drift is.
        let [low, high] = self.acceleration_gain;
        let gain = if low < high { rng.random_range(low..=high) } else { low };
        let mut acceleration = Vec::with_capacity(signal.acceleration.len());
        let mut orientation = Vec::with_capacity(signal.orientation.len());
        for (t, (a, r)) in signal.acceleration.iter().zip(&signal.orientation).enumerate() {
            let heading = Mat3::from_rotation_y(heading_at_start + drift_per_frame * t as f32);
            if t > 0 && rng.random::<f32>() < self.drop_probability {
                acceleration.push(acceleration[t - 1]);
                orientation.push(orientation[t - 1]);
                continue;
            }
            acceleration.push(heading * *a * gain + bias + gaussian_vec(rng) * self.acceleration_noise);
            let jitter_angle = gaussian(rng) * self.orientation_noise_deg.to_radians();
            let jitter = Mat3::from_quat(random_rotation(rng, jitter_angle));
            orientation.push(heading * *r * offset * jitter);
        }
        ImuSignal { acceleration, orientation }
    }
}

/// A standard normal sample (Box-Muller).
fn gaussian(rng: &mut impl Rng) -> f32 {
    let u: f32 = rng.random_range(f32::EPSILON..1.0);
    let v: f32 = rng.random();
    (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
}

fn gaussian_vec(rng: &mut impl Rng) -> Vec3 {
    Vec3::new(gaussian(rng), gaussian(rng), gaussian(rng))
}

/// A rotation by `angle` about a uniformly random axis.
fn random_rotation(rng: &mut impl Rng, angle: f32) -> Quat {
    let axis = gaussian_vec(rng).normalize_or(Vec3::Y);
    Quat::from_axis_angle(axis, angle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::SmallRng;
    use wasm_bindgen_test::wasm_bindgen_test;

    fn still_signal(frames: usize) -> ImuSignal {
        ImuSignal { acceleration: vec![Vec3::ZERO; frames], orientation: vec![Mat3::IDENTITY; frames] }
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn a_gain_scales_each_signal_s_accelerations_within_its_range() {
        let signal = ImuSignal { acceleration: vec![Vec3::new(0.0, 2.0, 0.0); 40], orientation: vec![Mat3::IDENTITY; 40] };
        let model = NoiseModel { acceleration_gain: [0.4, 1.2], ..NoiseModel::none() };
        let gains: Vec<f32> = (0..200u64).map(|seed| model.apply(&signal, &mut SmallRng::seed_from_u64(seed)).acceleration[7].y / 2.0).collect();
        assert!(gains.iter().all(|g| (0.4 - 1e-6..=1.2 + 1e-6).contains(g)), "{gains:?}");
        let spread = gains.iter().cloned().fold(f32::MIN, f32::max) - gains.iter().cloned().fold(f32::MAX, f32::min);
        assert!(spread > 0.6, "the gains cover the range: {spread}");
        let one = model.apply(&signal, &mut SmallRng::seed_from_u64(1));
        assert!(one.acceleration.iter().all(|a| (*a - one.acceleration[0]).length() < 1e-6), "one gain a signal");
        let without = NoiseModel::none().apply(&signal, &mut SmallRng::seed_from_u64(1));
        assert_eq!(without.acceleration, signal.acceleration, "no range, no gain");
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn no_noise_changes_nothing() {
        let signal = still_signal(50);
        let mut rng = SmallRng::seed_from_u64(1);
        assert_eq!(NoiseModel::none().apply(&signal, &mut rng), signal);
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn noise_has_the_stated_size() {
        let model = NoiseModel { acceleration_noise: 0.5, ..NoiseModel::none() };
        let mut rng = SmallRng::seed_from_u64(2);
        let noisy = model.apply(&still_signal(20_000), &mut rng);
        let variance: f32 = noisy.acceleration.iter().map(|a| a.x * a.x).sum::<f32>() / 20_000.0;
        assert!((variance.sqrt() - 0.5).abs() < 0.02, "std {}", variance.sqrt());
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn the_heading_drifts_at_most_at_its_rate() {
        let model = NoiseModel { heading_drift_deg_s: 2.0, ..NoiseModel::none() };
        let mut rng = SmallRng::seed_from_u64(4);
        let mut largest = 0.0f32;
        for _ in 0..50 {
            // Ten seconds at 20 fps.
            let noisy = model.apply(&still_signal(201), &mut rng);
            let turned = Quat::from_mat3(&noisy.orientation[200]).angle_between(Quat::IDENTITY).to_degrees();
            assert!(turned <= 20.0 + 1e-2, "{turned} degrees in 10 s");
            largest = largest.max(turned);
        }
        assert!(largest > 15.0, "the drift never came near its bound: {largest}");
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn offsets_stay_within_their_bounds() {
        let model = NoiseModel { device_offset_deg: 10.0, heading_offset_deg: 5.0, ..NoiseModel::none() };
        let mut rng = SmallRng::seed_from_u64(3);
        for _ in 0..100 {
            let noisy = model.apply(&still_signal(3), &mut rng);
            let angle = Quat::from_mat3(&noisy.orientation[0]).angle_between(Quat::IDENTITY).to_degrees();
            assert!(angle <= 15.0 + 1e-3, "{angle}");
        }
    }
}
