//! The decoder mirrors the encoder, with nearest-neighbour upsampling in place of strided convs.

use burn::nn::conv::Conv1d;
use burn::prelude::*;
use burn::tensor::activation::relu;

use super::resblock::{ResBlock, conv3, res_stack};

#[derive(Module, Debug)]
pub struct UpBlock {
    residual: Vec<ResBlock>,
    conv: Conv1d,
}

#[derive(Module, Debug)]
pub struct MotionDecoder {
    input: Conv1d,
    up: Vec<UpBlock>,
    refine: Conv1d,
    output: Conv1d,
}

/// Repeats every frame twice: `[b, c, t]` to `[b, c, 2t]`.
fn upsample_nearest(x: Tensor<3>) -> Tensor<3> {
    let [batch, channels, frames] = x.dims();
    x.unsqueeze_dim::<4>(3)
        .repeat_dim(3, 2)
        .reshape([batch, channels, frames * 2])
}

impl MotionDecoder {
    pub fn new(
        latent_dim: usize,
        width: usize,
        feature_dim: usize,
        up_blocks: usize,
        res_blocks: usize,
        dilation_growth: usize,
        device: &Device,
    ) -> Self {
        Self {
            input: conv3(latent_dim, width, device),
            up: (0..up_blocks)
                .map(|_| UpBlock {
                    residual: res_stack(width, res_blocks, dilation_growth, device),
                    conv: conv3(width, width, device),
                })
                .collect(),
            refine: conv3(width, width, device),
            output: conv3(width, feature_dim, device),
        }
    }

    /// `[batch, latent_dim, tokens]` to `[batch, feature_dim, tokens * 2^up_blocks]`.
    pub fn forward(&self, latent: Tensor<3>) -> Tensor<3> {
        let mut x = relu(self.input.forward(latent));
        for block in &self.up {
            for res in &block.residual {
                x = res.forward(x);
            }
            x = block.conv.forward(upsample_nearest(x));
        }
        self.output.forward(relu(self.refine.forward(x)))
    }

    /// [`Self::forward`] as frames: `[batch, tokens * 2^up_blocks, feature_dim]`.
    pub fn decode_frames(&self, latent: Tensor<3>) -> Tensor<3> {
        self.forward(latent).swap_dims(1, 2)
    }
}
