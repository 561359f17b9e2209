//! A residual block of dilated 1D convolutions: x + conv1(relu(conv3(relu(x)))).

use burn::nn::PaddingConfig1d;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;

#[derive(Module, Debug)]
pub struct ResBlock {
    dilated: Conv1d,
    pointwise: Conv1d,
}

impl ResBlock {
    pub fn new(width: usize, dilation: usize, device: &Device) -> Self {
        Self {
            dilated: Conv1dConfig::new(width, width, 3)
                .with_dilation(dilation)
                .with_padding(PaddingConfig1d::Explicit(dilation, dilation))
                .init(device),
            pointwise: Conv1dConfig::new(width, width, 1).init(device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let y = self.dilated.forward(relu(x.clone()));
        x + self.pointwise.forward(relu(y))
    }
}

/// Residual blocks with dilations growth^(n-1) .. 1, as T2M-GPT orders them.
pub fn res_stack(width: usize, blocks: usize, growth: usize, device: &Device) -> Vec<ResBlock> {
    (0..blocks)
        .rev()
        .map(|i| ResBlock::new(width, growth.pow(i as u32), device))
        .collect()
}

pub fn conv3(channels_in: usize, channels_out: usize, device: &Device) -> Conv1d {
    Conv1dConfig::new(channels_in, channels_out, 3)
        .with_padding(PaddingConfig1d::Explicit(1, 1))
        .init(device)
}
