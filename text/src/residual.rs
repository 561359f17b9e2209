//! A projection added back to its block's input, then normalised: BERT's `SelfOutput` and
//! `Output` are this same block.

use burn::nn::{LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::prelude::*;

#[derive(Module, Debug)]
pub struct ResidualNorm {
    dense: Linear,
    layer_norm: LayerNorm,
}

impl ResidualNorm {
    pub fn new(width_in: usize, width_out: usize, epsilon: f64, device: &Device) -> Self {
        Self {
            dense: LinearConfig::new(width_in, width_out).init(device),
            layer_norm: LayerNormConfig::new(width_out).with_epsilon(epsilon).init(device),
        }
    }

    pub fn forward(&self, hidden: Tensor<3>, residual: Tensor<3>) -> Tensor<3> {
        self.layer_norm.forward(self.dense.forward(hidden) + residual)
    }
}
