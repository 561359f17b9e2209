//! One transformer block: pre-norm attention and pre-norm feed-forward, each added back.

use candle_core::Tensor;

use crate::Result;
use crate::attention::{Attention, KeyValues};
use crate::feed_forward::FeedForward;
use crate::norm::RmsNorm;
use crate::rope::Rope;

#[derive(Debug)]
pub(crate) struct Block {
    pub(crate) attention_norm: RmsNorm,
    pub(crate) attention: Attention,
    pub(crate) feed_forward_norm: RmsNorm,
    pub(crate) feed_forward: FeedForward,
}

impl Block {
    pub(crate) fn forward(&self, x: &Tensor, rope: &Rope, cache: &mut KeyValues, adapted: bool) -> Result<Tensor> {
        let x = (x + self.attention.forward(&self.attention_norm.forward(x)?, rope, cache, adapted)?)?;
        Ok((&x + self.feed_forward.forward(&self.feed_forward_norm.forward(&x)?)?)?)
    }
}
