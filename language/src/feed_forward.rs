//! The gated (SwiGLU) feed-forward of a llama block.

use candle_core::Tensor;

use crate::Result;
use crate::projection::Projection;

#[derive(Debug)]
pub(crate) struct FeedForward {
    pub(crate) gate: Projection,
    pub(crate) up: Projection,
    pub(crate) down: Projection,
}

impl FeedForward {
    pub(crate) fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let gated = (self.gate.forward(x)?.silu()? * self.up.forward(x)?)?;
        self.down.forward(&gated)
    }
}
