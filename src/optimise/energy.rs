//! The paper's test-time energy over the worn sensors: lambda_a * L_a (joint acceleration by
//! second difference, at the window's frame rate and smoothed as the virtual IMUs are, against
//! the measured acceleration) + lambda_r * L_r (limb direction, child minus parent normalised,
//! against the calibrated bone orientation applied to the bone's rest direction).

use burn::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::motion::JointSequence;
use crate::motion::skeleton::rest_direction;
use crate::sensors::calibration::Calibration;
use crate::sensors::virtual_imu::{VirtualImuOptions, synthesise};
use crate::sensors::{ImuWindow, Slot};
use crate::{Error, Result};

/// Weights of the energy's terms.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnergyWeights {
    /// lambda_a: 0.0001, a hundredth of the paper's 0.01. The decoder's motion is smoother than
    /// a wrist's measured acceleration, so fitting that pulls the pose away from the truth: on
    /// 48 validation windows (`eval capture --part val --windows 48 --acceleration-weight A`) the
    /// optimised error fell from 36.2 mm at 0.01 to 35.1 at 0.001 and 34.6 at 0.0001, where it
    /// lowered the error on 17 of the 18 configurations with a wrist sensor; 0 scored the same.
    pub acceleration: f64,
    /// lambda_r of the paper (1).
    pub orientation: f64,
    /// An extra: mean squared distance of the latent from the encoder's, keeping the result near
    /// the latents the decoder was trained on. Without it the sensed limbs are fitted at the
    /// others' expense and the error rises after a few iterations (`reports/optim-budget.md`);
    /// 1,000 since the decoder is tuned to the encoder (100 before), whose latents are now the
    /// better guess.
    pub latent_anchor: f64,
}

impl Default for EnergyWeights {
    fn default() -> Self {
        Self { acceleration: 0.0001, orientation: 1.0, latent_anchor: 1000.0 }
    }
}

/// What the worn sensors of one window measured, as tensors.
pub struct SensorTargets {
    slots: Vec<Slot>,
    fps: f32,
    /// `[slots, frames, 3]` m/s^2.
    acceleration: Tensor<3>,
    /// `[slots, frames, 3]` unit bone directions.
    direction: Tensor<3>,
}

impl SensorTargets {
    pub fn new(window: &ImuWindow, calibration: &Calibration, device: &Device) -> Result<Self> {
        window.validate()?;
        let slots = window.slots();
        let mut acceleration = Vec::with_capacity(slots.len() * window.frames * 3);
        let mut direction = Vec::with_capacity(slots.len() * window.frames * 3);
        for &slot in &slots {
            let signal = window.signals[slot].as_ref().expect("listed slots are present");
            let rest = rest_direction(slot.bone().1);
            acceleration.extend(signal.acceleration.iter().flat_map(|a| a.to_array()));
            direction.extend(
                signal.orientation.iter().flat_map(|r| (calibration.bone_orientation(slot, *r) * rest).to_array()),
            );
        }
        let shape = [slots.len(), window.frames, 3];
        Ok(Self {
            fps: window.fps,
            acceleration: Tensor::from_data(TensorData::new(acceleration, shape), device),
            direction: Tensor::from_data(TensorData::new(direction, shape), device),
            slots,
        })
    }
}

/// Joints `[frames, joints, 3]` of the listed joint indices.
fn pick(joints: &Tensor<3>, indices: &[usize]) -> Tensor<3> {
    let device = joints.device();
    let indices: Vec<i64> = indices.iter().map(|&j| j as i64).collect();
    let count = indices.len();
    joints.clone().select(1, Tensor::<1, Int>::from_data(TensorData::new(indices, [count]), &device))
}

/// The virtual IMUs' acceleration of positions `[frames, n, 3]`: second differences times fps^2,
/// the ends repeating their neighbours, then a centred moving average with clamped ends.
fn acceleration_of(positions: Tensor<3>, fps: f32, taps: usize) -> Tensor<3> {
    let [frames, n, _] = positions.dims();
    let at = |range: std::ops::Range<usize>| positions.clone().slice([range, 0..n, 0..3]);
    let interior = (at(2..frames) - at(1..frames - 1).mul_scalar(2.0) + at(0..frames - 2)).mul_scalar(fps * fps);
    let edge = |t: usize| interior.clone().slice([t..t + 1, 0..n, 0..3]);
    let raw = Tensor::cat(vec![edge(0), interior.clone(), edge(frames - 3)], 0);
    let half = taps / 2;
    if half == 0 {
        return raw;
    }
    let first = raw.clone().slice([0..1, 0..n, 0..3]);
    let last = raw.clone().slice([frames - 1..frames, 0..n, 0..3]);
    let mut padded = vec![first; half];
    padded.push(raw);
    padded.extend(vec![last; half]);
    let padded = Tensor::cat(padded, 0);
    let window = (0..=2 * half)
        .map(|shift| padded.clone().slice([shift..shift + frames, 0..n, 0..3]))
        .reduce(|a, b| a + b)
        .expect("at least one tap");
    window.div_scalar((2 * half + 1) as f32)
}

/// L_a and L_r (means of squared norms over the worn slots and frames) of one window's joints
/// `[frames, 22, 3]`.
pub fn sensor_terms(joints: &Tensor<3>, targets: &SensorTargets) -> (Tensor<1>, Tensor<1>) {
    let slots = &targets.slots;
    let placed = pick(joints, &slots.iter().map(|s| s.joint()).collect::<Vec<_>>());
    let taps = VirtualImuOptions::default().smoothing_taps;
    let acceleration = acceleration_of(placed, targets.fps, taps).swap_dims(0, 1);
    let acceleration_term = (acceleration - targets.acceleration.clone()).powi_scalar(2).sum_dim(2).mean();
    let parents = pick(joints, &slots.iter().map(|s| s.bone().0).collect::<Vec<_>>());
    let children = pick(joints, &slots.iter().map(|s| s.bone().1).collect::<Vec<_>>());
    let bone = (children - parents).swap_dims(0, 1);
    let length = bone.clone().powi_scalar(2).sum_dim(2).add_scalar(1e-8).sqrt();
    let direction = bone / length;
    let orientation_term = (direction - targets.direction.clone()).powi_scalar(2).sum_dim(2).mean();
    (acceleration_term, orientation_term)
}

/// How far a motion is from what the sensors measured, in units a reader can judge.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Residuals {
    /// Mean angle between each worn bone's direction and the measured one, degrees.
    pub orientation_deg: f64,
    /// Mean norm of the difference between the motion's and the measured acceleration, m/s^2.
    pub acceleration_ms2: f64,
}

/// The residuals of `joints` against `window`, computed with the virtual IMUs themselves.
pub fn residuals(joints: &JointSequence, window: &ImuWindow, calibration: &Calibration) -> Result<Residuals> {
    window.validate()?;
    if joints.frames() != window.frames {
        return Err(Error::Shape(format!("{} joint frames for a window of {}", joints.frames(), window.frames)));
    }
    let (mut angle, mut acceleration, mut count) = (0.0, 0.0, 0usize);
    for slot in window.slots() {
        let measured = window.signals[slot].as_ref().expect("listed slots are present");
        let motion = synthesise(joints, slot, VirtualImuOptions::default())?;
        let rest = rest_direction(slot.bone().1);
        for t in 0..window.frames {
            let expected: Vec3 = calibration.bone_orientation(slot, measured.orientation[t]) * rest;
            let actual = motion.orientation[t] * rest;
            angle += actual.angle_between(expected).to_degrees() as f64;
            acceleration += (motion.acceleration[t] - measured.acceleration[t]).length() as f64;
            count += 1;
        }
    }
    Ok(Residuals { orientation_deg: angle / count as f64, acceleration_ms2: acceleration / count as f64 })
}
