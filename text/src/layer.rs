//! One transformer layer of BERT: attention, then a GELU feed-forward, each with its residual.

use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::gelu;

use crate::attention::Attention;
use crate::config::MiniLmConfig;
use crate::residual::ResidualNorm;

#[derive(Module, Debug)]
pub struct Layer {
    attention: Attention,
    intermediate: Linear,
    output: ResidualNorm,
}

impl Layer {
    pub fn new(config: &MiniLmConfig, device: &Device) -> Self {
        Self {
            attention: Attention::new(config, device),
            intermediate: LinearConfig::new(config.hidden_size, config.intermediate_size).init(device),
            output: ResidualNorm::new(config.intermediate_size, config.hidden_size, config.layer_norm_eps, device),
        }
    }

    pub fn forward(&self, hidden: Tensor<3>, padding_bias: Tensor<4>) -> Tensor<3> {
        let attended = self.attention.forward(hidden, padding_bias);
        self.output.forward(gelu(self.intermediate.forward(attended.clone())), attended)
    }
}
