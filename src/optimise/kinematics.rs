//! The differentiable twin of [`crate::motion::representation::recover_joints`]: HumanML3D's
//! recovery of joint positions from feature frames, in tensor operations so that gradients reach
//! the decoder's latent. A test holds it to the glam implementation.

use burn::prelude::*;

use crate::motion::representation::{RIC_START, ROT_START};
use crate::motion::skeleton::JOINT_COUNT;

/// Exclusive running sum along the time axis: element t sums elements `0..t`.
fn exclusive_cumsum(values: Tensor<2>) -> Tensor<2> {
    values.clone().cumsum(1) - values
}

/// Each frame's value moved one frame later, with zeros at frame 0.
fn delayed(values: Tensor<3>) -> Tensor<3> {
    let [batch, frames, width] = values.dims();
    let zeros = Tensor::zeros([batch, 1, width], &values.device());
    Tensor::cat(vec![zeros, values.slice([0..batch, 0..frames - 1, 0..width])], 1)
}

/// Joint positions `[batch, frames, 22, 3]` from denormalised feature frames `[batch, frames, 263]`.
pub fn joints_from_features(features: Tensor<3>) -> Tensor<4> {
    let [batch, frames, _] = features.dims();
    let column = |at: usize| features.clone().slice([0..batch, 0..frames, at..at + 1]).squeeze_dim::<2>(2);
    // The root yaw of frame t sums the rotation velocities before it; the quaternion
    // (0, sin y, 0, cos y) of the representation turns by 2y.
    let angle = exclusive_cumsum(column(0)).mul_scalar(2.0);
    let (cos, sin) = (angle.clone().cos(), angle.sin());
    let velocity = delayed(features.clone().slice([0..batch, 0..frames, 1..3]));
    let (vx, vz) = (
        velocity.clone().slice([0..batch, 0..frames, 0..1]).squeeze_dim::<2>(2),
        velocity.slice([0..batch, 0..frames, 1..2]).squeeze_dim::<2>(2),
    );
    let root_x = (cos.clone() * vx.clone() - sin.clone() * vz.clone()).cumsum(1);
    let root_z = (sin.clone() * vx + cos.clone() * vz).cumsum(1);
    let root_y = column(3);
    let root = Tensor::stack::<3>(vec![root_x.clone(), root_y, root_z.clone()], 2).unsqueeze_dim::<4>(2);

    let ric = features.slice([0..batch, 0..frames, RIC_START..ROT_START]).reshape([batch, frames, JOINT_COUNT - 1, 3]);
    let axis = |a: usize| ric.clone().slice([0..batch, 0..frames, 0..JOINT_COUNT - 1, a..a + 1]).squeeze_dim::<3>(3);
    let (x, y, z) = (axis(0), axis(1), axis(2));
    let (cos, sin) = (cos.unsqueeze_dim::<3>(2), sin.unsqueeze_dim::<3>(2));
    let world_x = cos.clone() * x.clone() - sin.clone() * z.clone() + root_x.unsqueeze_dim::<3>(2);
    let world_z = sin * x + cos * z + root_z.unsqueeze_dim::<3>(2);
    let others = Tensor::stack::<4>(vec![world_x, y, world_z], 3);
    Tensor::cat(vec![root, others], 2)
}
