//! The loss terms every training loop shares.

use burn::prelude::*;

use ego4o::motion::representation::{RIC_START, ROT_START};
use ego4o::{Error, Result};

/// L1 over all normalised feature dims plus `position_weight` x L1 over the joint-position dims:
/// the reconstruction loss of the VQ-VAE, the sensor encoder and the baseline alike.
pub fn feature_loss(predicted: Tensor<3>, target: Tensor<3>, position_weight: f64) -> Tensor<1> {
    let error = (predicted - target).abs();
    let [batch, frames, _] = error.dims();
    let positions = error.clone().slice([0..batch, 0..frames, RIC_START..ROT_START]).mean();
    error.mean() + positions.mul_scalar(position_weight)
}

/// The loss's value, refusing a NaN or infinite one (training would only go on corrupting the
/// weights).
pub fn finite_value(loss: &Tensor<1>, step: usize) -> Result<f32> {
    let value = loss.clone().into_scalar::<f32>();
    match value.is_finite() {
        true => Ok(value),
        false => Err(Error::Model(format!("loss became {value} at step {step}"))),
    }
}
