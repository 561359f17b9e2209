//! Multi-head self-attention over the unpadded positions, then its residual projection.

use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::softmax;

use crate::config::MiniLmConfig;
use crate::residual::ResidualNorm;

#[derive(Module, Debug)]
pub struct SelfAttention {
    query: Linear,
    key: Linear,
    value: Linear,
    heads: usize,
}

impl SelfAttention {
    fn new(config: &MiniLmConfig, device: &Device) -> Self {
        let linear = || LinearConfig::new(config.hidden_size, config.hidden_size).init(device);
        Self { query: linear(), key: linear(), value: linear(), heads: config.num_attention_heads }
    }

    /// `padding_bias`: [batch, 1, 1, positions], 0 where a token is and a large negative number
    /// where padding is, so no position attends to padding.
    fn forward(&self, hidden: Tensor<3>, padding_bias: Tensor<4>) -> Tensor<3> {
        let [batch, positions, width] = hidden.dims();
        let head_width = width / self.heads;
        let split = |x: Tensor<3>| x.reshape([batch, positions, self.heads, head_width]).swap_dims(1, 2);
        let query = split(self.query.forward(hidden.clone()));
        let key = split(self.key.forward(hidden.clone()));
        let value = split(self.value.forward(hidden));
        let scores = query.matmul(key.transpose()) / (head_width as f64).sqrt() + padding_bias;
        softmax(scores, 3).matmul(value).swap_dims(1, 2).reshape([batch, positions, width])
    }
}

#[derive(Module, Debug)]
pub struct Attention {
    self_attention: SelfAttention,
    output: ResidualNorm,
}

impl Attention {
    pub fn new(config: &MiniLmConfig, device: &Device) -> Self {
        Self {
            self_attention: SelfAttention::new(config, device),
            output: ResidualNorm::new(config.hidden_size, config.hidden_size, config.layer_norm_eps, device),
        }
    }

    pub fn forward(&self, hidden: Tensor<3>, padding_bias: Tensor<4>) -> Tensor<3> {
        let attended = self.self_attention.forward(hidden.clone(), padding_bias);
        self.output.forward(attended, hidden)
    }
}
