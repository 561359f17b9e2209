//! Sizes of the VQ-VAE, apart from the module: one config per size, the same code for all.

use serde::{Deserialize, Serialize};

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
