//! Sizes of the multi-modal sensor encoder, apart from the module.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EncoderConfig {
    /// Width of every token.
    pub d_model: usize,
    pub heads: usize,
    /// The trunk: the paper's 4 layers with feed-forward 2048.
    pub trunk_layers: usize,
    pub trunk_ff: usize,
    /// The logit head: the paper's 3 layers with feed-forward 1024.
    pub head_layers: usize,
    pub head_ff: usize,
    pub dropout: f64,
    /// Motion frames per IMU token (the VQ-VAE's downsampling, 4).
    pub frames_per_token: usize,
    /// Tokens per window (64 frames / 4).
    pub tokens: usize,
    /// Codes in each part codebook of the VQ-VAE this encoder targets.
    pub codebook_size: usize,
    /// How the decoder's input is made from the code logits, in training and at inference.
    #[serde(default)]
    pub selection: CodeSelection,
}

/// How the decoder's input is made from the encoder's code logits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CodeSelection {
    /// The most likely code of each part and token (the paper's selection at test time); trained
    /// through straight-through hard Gumbel-softmax.
    #[default]
    Argmax,
    /// The probability-weighted mean of each codebook's codes: the latent that hedges between
    /// codes the sensors cannot tell apart; trained through soft Gumbel-softmax.
    Expected,
}

impl EncoderConfig {
    /// Sized for training on two CPU cores in about an hour.
    pub fn cpu(codebook_size: usize) -> Self {
        Self {
            d_model: 128,
            heads: 4,
            trunk_layers: 3,
            trunk_ff: 256,
            head_layers: 1,
            head_ff: 256,
            dropout: 0.1,
            frames_per_token: 4,
            tokens: 16,
            codebook_size,
            selection: CodeSelection::Argmax,
        }
    }

    /// The paper's sizes, for a GPU.
    pub fn paper(codebook_size: usize) -> Self {
        Self {
            d_model: 512,
            heads: 4,
            trunk_layers: 4,
            trunk_ff: 2048,
            head_layers: 3,
            head_ff: 1024,
            dropout: 0.1,
            frames_per_token: 4,
            tokens: 16,
            codebook_size,
            selection: CodeSelection::Argmax,
        }
    }

    /// Inputs per IMU token: acceleration (3) and 6D rotation (6) for each of its frames.
    pub fn token_inputs(&self) -> usize {
        9 * self.frames_per_token
    }
}
