//! The gated (SwiGLU) feed-forward of a llama block.

use candle_core::quantized::QMatMul;
use candle_core::{Module, Tensor};

use crate::Result;

#[derive(Debug)]
pub(crate) struct FeedForward {
    pub(crate) gate: QMatMul,
    pub(crate) up: QMatMul,
    pub(crate) down: QMatMul,
}

impl FeedForward {
    pub(crate) fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let gated = (self.gate.forward(x)?.silu()? * self.up.forward(x)?)?;
        Ok(self.down.forward(&gated)?)
    }
}
