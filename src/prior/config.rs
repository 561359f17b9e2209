//! Sizes of the VQ-VAE, apart from the module: one config per size, the same code for all.

use serde::{Deserialize, Serialize};

use crate::weights::{CheckedConfig, check_within};

/// Whether each body part has its own encoder and codebook (the paper's) or one holistic
/// encoder and codebook covers the whole body (the ablation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    PartAware,
    Holistic,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VqVaeConfig {
    pub variant: Variant,
    /// Codes per part codebook (part-aware); the holistic codebook has six times as many, so
    /// both spend the same total number of codes.
    pub codebook_size: usize,
    /// Dims of one part's code; the decoder reads six of them per token time.
    pub code_dim: usize,
    /// Channels of each part encoder (part-aware).
    pub part_width: usize,
    /// Channels of the single encoder (holistic).
    pub holistic_width: usize,
    pub decoder_width: usize,
    /// Stride-2 blocks: tokens are `2^down_blocks` frames apart.
    pub down_blocks: usize,
    pub res_blocks: usize,
    /// Dilation of the residual blocks grows by this factor (T2M-GPT's 3).
    pub dilation_growth: usize,
}

/// The widest layer and largest codebook a header may ask for: twice the paper's sizes.
const MAX_WIDTH: usize = 1024;
const MAX_CODEBOOK: usize = 8192;

impl CheckedConfig for VqVaeConfig {
    fn check(&self) -> crate::Result<()> {
        check_within("codebook_size", self.codebook_size, 1..=MAX_CODEBOOK)?;
        check_within("code_dim", self.code_dim, 1..=MAX_WIDTH)?;
        check_within("part_width", self.part_width, 1..=MAX_WIDTH)?;
        check_within("holistic_width", self.holistic_width, 1..=MAX_WIDTH)?;
        check_within("decoder_width", self.decoder_width, 1..=MAX_WIDTH)?;
        // A window's 64 frames must give at least one token.
        check_within("down_blocks", self.down_blocks, 0..=6)?;
        check_within("res_blocks", self.res_blocks, 0..=6)?;
        check_within("dilation_growth", self.dilation_growth, 1..=4)
    }
}

impl VqVaeConfig {
    /// Sized for training on two CPU cores in about an hour.
    pub fn cpu(variant: Variant) -> Self {
        Self {
            variant,
            codebook_size: 512,
            code_dim: 32,
            part_width: 48,
            holistic_width: 112,
            decoder_width: 128,
            down_blocks: 2,
            res_blocks: 3,
            dilation_growth: 3,
        }
    }

    /// The paper's sizes (4096 x 64 codebooks, width 512), for a GPU.
    pub fn paper(variant: Variant) -> Self {
        Self {
            variant,
            codebook_size: 4096,
            code_dim: 64,
            part_width: 512,
            holistic_width: 512,
            decoder_width: 512,
            down_blocks: 2,
            res_blocks: 3,
            dilation_growth: 3,
        }
    }

    pub fn by_name(name: &str, variant: Variant) -> Option<Self> {
        match name {
            "cpu" => Some(Self::cpu(variant)),
            "paper" => Some(Self::paper(variant)),
            _ => None,
        }
    }

    /// Frames per token.
    pub fn downsampling(&self) -> usize {
        1 << self.down_blocks
    }

    /// Channels of the decoder's input: six part codes side by side.
    pub fn latent_dim(&self) -> usize {
        6 * self.code_dim
    }

    /// (number of codebooks, codes in each, dims of each code).
    pub fn codebooks(&self) -> (usize, usize, usize) {
        match self.variant {
            Variant::PartAware => (6, self.codebook_size, self.code_dim),
            Variant::Holistic => (1, 6 * self.codebook_size, self.latent_dim()),
        }
    }
}

/// One matrix product `[m x k] [k x n]` that capturing one window makes `count` times, as burn
/// runs it: linear layers as `[tokens x in] [in x out]`, attention per head, convolutions as
/// `[positions x in * kernel] [in * kernel x out]` after im2col. Listed beside the modules'
/// configs (and checked against the built modules' parameters) so the roofline benchmark
/// measures the shapes the architecture really has.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MatrixProduct {
    pub what: String,
    pub m: usize,
    pub k: usize,
    pub n: usize,
    pub count: usize,
    /// What the right-hand `[k x n]` operand is.
    pub operand: Operand,
}

/// The right-hand operand of a [`MatrixProduct`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operand {
    /// A layer's weights, distinct for each of the `count` products, each layer with a bias of `n`.
    Weights,
    /// A codebook's codes (`k` codes of `n` dims), one codebook for each of the `count` products.
    Codebook,
    /// Activations (attention's keys and values): no parameters.
    Activations,
}

impl MatrixProduct {
    pub fn new(what: impl Into<String>, [m, k, n]: [usize; 3], count: usize, operand: Operand) -> Self {
        Self { what: what.into(), m, k, n, count, operand }
    }

    /// Floating-point operations of all `count` products.
    pub fn flops(&self) -> f64 {
        (2 * self.m * self.k * self.n * self.count) as f64
    }

    /// Parameters behind the `count` right-hand operands: a `k x n` matrix and a bias of `n` per
    /// layer, the `k x n` codes per codebook, none for activations.
    pub fn parameters(&self) -> usize {
        match self.operand {
            Operand::Weights => (self.k + 1) * self.n * self.count,
            Operand::Codebook => self.k * self.n * self.count,
            Operand::Activations => 0,
        }
    }
}

impl VqVaeConfig {
    /// The decoder's matrix products for a latent of `tokens` token times: a kernel-3 input
    /// conv, per up block its residual blocks (a dilated kernel-3 conv and a pointwise conv each)
    /// at the block's frame count then a kernel-3 conv after doubling the frames, and the
    /// kernel-3 refine and output convs.
    pub fn decoder_products(&self, tokens: usize) -> Vec<MatrixProduct> {
        let width = self.decoder_width;
        let conv = |what: String, frames, k, n, count| MatrixProduct::new(what, [frames, k, n], count, Operand::Weights);
        let mut products = vec![conv("decoder input conv".into(), tokens, 3 * self.latent_dim(), width, 1)];
        let mut frames = tokens;
        for block in 0..self.down_blocks {
            products.push(conv(format!("decoder block {block} dilated convs"), frames, 3 * width, width, self.res_blocks));
            products.push(conv(format!("decoder block {block} pointwise convs"), frames, width, width, self.res_blocks));
            frames *= 2;
            products.push(conv(format!("decoder block {block} upsampled conv"), frames, 3 * width, width, 1));
        }
        products.push(conv("decoder refine conv".into(), frames, 3 * width, width, 1));
        products.push(conv("decoder output conv".into(), frames, 3 * width, crate::motion::representation::FEATURE_DIM, 1));
        products
    }
}

#[cfg(test)]
mod tests {
    use burn::module::Module;
    use burn::prelude::*;

    use super::*;
    use crate::prior::VqVae;

    #[test]
    fn decoder_products_match_the_built_decoder() {
        let device = Device::flex();
        for variant in [Variant::PartAware, Variant::Holistic] {
            for config in [VqVaeConfig::cpu(variant), VqVaeConfig::paper(variant)] {
                let model = VqVae::new(&config, &device);
                let tokens = 64 / config.downsampling();
                let products = config.decoder_products(tokens);
                assert_eq!(products.iter().map(MatrixProduct::parameters).sum::<usize>(), model.decoder.num_params(), "{config:?}");
                // The last product is the output conv: its rows are the decoded frames, its
                // columns the features.
                let output = model.decoder.forward(Tensor::zeros([1, config.latent_dim(), tokens], &device));
                let last = products.last().expect("products");
                assert_eq!(output.dims(), [1, last.n, last.m], "{config:?}");
            }
        }
    }
}
