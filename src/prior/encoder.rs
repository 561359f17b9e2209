//! A motion encoder: conv, then stride-2 blocks of residual convs, then a conv to the code dim.

use burn::nn::PaddingConfig1d;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;

use super::resblock::{ResBlock, conv3, res_stack};

#[derive(Module, Debug)]
pub struct DownBlock {
    downsample: Conv1d,
    residual: Vec<ResBlock>,
}

#[derive(Module, Debug)]
pub struct MotionEncoder {
    input: Conv1d,
    down: Vec<DownBlock>,
    output: Conv1d,
}

pub struct EncoderShape {
    pub channels_in: usize,
    pub width: usize,
    pub channels_out: usize,
    pub down_blocks: usize,
    pub res_blocks: usize,
    pub dilation_growth: usize,
}

impl MotionEncoder {
    pub fn new(shape: &EncoderShape, device: &Device) -> Self {
        let down = (0..shape.down_blocks)
            .map(|_| DownBlock {
                downsample: Conv1dConfig::new(shape.width, shape.width, 4)
                    .with_stride(2)
                    .with_padding(PaddingConfig1d::Explicit(1, 1))
                    .init(device),
                residual: res_stack(shape.width, shape.res_blocks, shape.dilation_growth, device),
            })
            .collect();
        Self {
            input: conv3(shape.channels_in, shape.width, device),
            down,
            output: conv3(shape.width, shape.channels_out, device),
        }
    }

    /// `[batch, channels_in, frames]` to `[batch, channels_out, frames / 2^down_blocks]`.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let mut x = relu(self.input.forward(x));
        for block in &self.down {
            x = block.downsample.forward(x);
            for res in &block.residual {
                x = res.forward(x);
            }
        }
        self.output.forward(x)
    }
}
