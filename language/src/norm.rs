//! RMS norm: candle's fused kernel for generation, plain tensor operations (through which
//! gradients pass) for training.

use candle_core::{D, Tensor};

use crate::Result;

#[derive(Debug)]
pub(crate) struct RmsNorm {
    weight: Tensor,
    epsilon: f64,
    fused: bool,
}

impl RmsNorm {
    pub(crate) fn new(weight: Tensor, epsilon: f64, fused: bool) -> Self {
        Self { weight, epsilon, fused }
    }

    pub(crate) fn forward(&self, x: &Tensor) -> Result<Tensor> {
        if self.fused {
            return Ok(candle_nn::ops::rms_norm(&x.contiguous()?, &self.weight, self.epsilon as f32)?);
        }
        let scale = (x.sqr()?.mean_keepdim(D::Minus1)? + self.epsilon)?.sqrt()?.recip()?;
        Ok(x.broadcast_mul(&scale)?.broadcast_mul(&self.weight)?)
    }
}
