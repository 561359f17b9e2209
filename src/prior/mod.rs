//! The part-aware VQ-VAE motion prior (TLControl's, as Ego4o uses it) and its holistic ablation.
//!
//! Each part's encoder sees only its dims of the normalised 263-dim frames; its output is
//! divided by its L2 norm over (channels, time) before quantisation; the quantised parts are
//! concatenated on the channel axis and one decoder reconstructs all 263 dims.

pub mod bundle;
pub mod config;
pub mod decoder;
pub mod encoder;
pub mod quantizer;
pub mod resblock;

use burn::prelude::*;

pub use bundle::VqVaeBundle;
pub use config::{Variant, VqVaeConfig};
pub use decoder::MotionDecoder;
use encoder::{EncoderShape, MotionEncoder};
use quantizer::Codebook;

use crate::motion::representation::{BodyPart, FEATURE_DIM};

/// The most tokens one decode takes: 1,024 tokens are 3.4 minutes of motion, a few seconds of
/// work in wasm; more would hold a page (and `books * tokens` must not wrap in 32-bit wasm).
pub const MAX_DECODE_TOKENS: usize = 1024;

#[derive(Module, Debug)]
pub struct VqVae {
    encoders: Vec<MotionEncoder>,
    pub codebooks: Vec<Codebook>,
    /// Public so capture can swap in a decoder fine-tuned with its encoder.
    pub decoder: MotionDecoder,
}

/// What the trainer needs from one forward pass.
pub struct VqVaeOutput {
    /// Reconstructed normalised frames, `[batch, frames, 263]`.
    pub reconstruction: Tensor<3>,
    /// Mean squared distance between latents and their (fixed) codes.
    pub commitment: Tensor<1>,
    /// Per codebook: the normalised latents `[batch * tokens, dim]`, detached.
    pub latents: Vec<Tensor<2>>,
    /// Per codebook: the chosen code of each token, `[batch * tokens]`.
    pub indices: Vec<Tensor<1, Int>>,
}

/// Divides each sample by its L2 norm over (channels, time).
fn normalise_latent(z: Tensor<3>) -> Tensor<3> {
    let norm = z.clone().powf_scalar(2.0).sum_dims(&[1, 2]).sqrt().clamp_min(1e-6);
    z / norm
}

/// `[batch, channels, tokens]` to `[batch * tokens, channels]` and back.
fn tokens_to_rows(z: Tensor<3>) -> Tensor<2> {
    let [batch, channels, tokens] = z.dims();
    z.swap_dims(1, 2).reshape([batch * tokens, channels])
}

fn rows_to_tokens(rows: Tensor<2>, batch: usize) -> Tensor<3> {
    let [n, channels] = rows.dims();
    rows.reshape([batch, n / batch, channels]).swap_dims(1, 2)
}

impl VqVae {
    pub fn new(config: &VqVaeConfig, device: &Device) -> Self {
        let shape = |channels_in, width, channels_out| EncoderShape {
            channels_in,
            width,
            channels_out,
            down_blocks: config.down_blocks,
            res_blocks: config.res_blocks,
            dilation_growth: config.dilation_growth,
        };
        let (books, size, dim) = config.codebooks();
        let tokens = 64 / config.downsampling();
        let code_scale = 1.0 / ((dim * tokens) as f64).sqrt();
        let encoders = match config.variant {
            Variant::PartAware => BodyPart::ALL
                .iter()
                .map(|part| MotionEncoder::new(&shape(part.dims().len(), config.part_width, dim), device))
                .collect(),
            Variant::Holistic => {
                vec![MotionEncoder::new(&shape(FEATURE_DIM, config.holistic_width, dim), device)]
            }
        };
        Self {
            encoders,
            codebooks: (0..books).map(|_| Codebook::new(size, dim, code_scale, device)).collect(),
            decoder: MotionDecoder::new(
                config.latent_dim(),
                config.decoder_width,
                FEATURE_DIM,
                config.down_blocks,
                config.res_blocks,
                config.dilation_growth,
                device,
            ),
        }
    }

    fn is_part_aware(&self) -> bool {
        self.encoders.len() == BodyPart::ALL.len()
    }

    /// Normalised latents of each codebook, `[batch, dim, tokens]`, from `[batch, frames, 263]`.
    pub fn encode(&self, frames: Tensor<3>) -> Vec<Tensor<3>> {
        let device = frames.device();
        let channels_first = frames.swap_dims(1, 2);
        if !self.is_part_aware() {
            return vec![normalise_latent(self.encoders[0].forward(channels_first))];
        }
        BodyPart::ALL
            .iter()
            .zip(&self.encoders)
            .map(|(part, encoder)| {
                let dims: Vec<i64> = part.dims().into_iter().map(|d| d as i64).collect();
                let index = Tensor::<1, Int>::from_data(TensorData::new(dims.clone(), [dims.len()]), &device);
                normalise_latent(encoder.forward(channels_first.clone().select(1, index)))
            })
            .collect()
    }

    /// One index tensor per codebook from `codes[codebook * tokens + token]` of one window,
    /// refusing a wrong count or a code outside its codebook.
    pub fn code_indices(&self, codes: &[u32], tokens: usize, device: &Device) -> crate::Result<Vec<Tensor<1, Int>>> {
        let books = self.codebooks.len();
        if tokens == 0 || tokens > MAX_DECODE_TOKENS {
            return Err(crate::Error::Codes(format!("{tokens} tokens; one decode takes 1 to {MAX_DECODE_TOKENS}")));
        }
        if codes.len() != books * tokens {
            return Err(crate::Error::Codes(format!(
                "{} codes given; {books} codebooks x {tokens} tokens need {}",
                codes.len(),
                books * tokens
            )));
        }
        self.codebooks
            .iter()
            .zip(codes.chunks_exact(tokens))
            .map(|(book, chunk)| {
                if let Some(bad) = chunk.iter().find(|&&c| c as usize >= book.size()) {
                    return Err(crate::Error::Codes(format!("code {bad} is outside a codebook of {}", book.size())));
                }
                let values: Vec<i64> = chunk.iter().map(|&c| c as i64).collect();
                Ok(Tensor::<1, Int>::from_data(TensorData::new(values, [tokens]), device))
            })
            .collect()
    }

    /// The decoder's input from one `[batch * tokens]` code index tensor per codebook.
    pub fn latent_from_codes(&self, indices: &[Tensor<1, Int>], batch: usize) -> Tensor<3> {
        let parts = self
            .codebooks
            .iter()
            .zip(indices)
            .map(|(book, index)| rows_to_tokens(book.lookup(index.clone()), batch))
            .collect();
        Tensor::cat(parts, 1)
    }

    /// `[batch, latent_dim, tokens]` to normalised frames `[batch, frames, 263]`.
    pub fn decode(&self, latent: Tensor<3>) -> Tensor<3> {
        self.decoder.decode_frames(latent)
    }

    /// Encode, quantise with a straight-through gradient, decode.
    pub fn forward(&self, frames: Tensor<3>) -> VqVaeOutput {
        let batch = frames.dims()[0];
        let mut quantised = Vec::new();
        let mut latents = Vec::new();
        let mut indices = Vec::new();
        let mut commitment = Vec::new();
        for (book, z) in self.codebooks.iter().zip(self.encode(frames)) {
            let rows = tokens_to_rows(z.clone());
            let index = book.nearest(rows.clone().detach());
            let codes = rows_to_tokens(book.lookup(index.clone()), batch);
            commitment.push((z.clone() - codes.clone()).powf_scalar(2.0).mean());
            quantised.push(z.clone() + (codes - z).detach());
            latents.push(rows.detach());
            indices.push(index);
        }
        let parts = commitment.len() as f64;
        VqVaeOutput {
            reconstruction: self.decode(Tensor::cat(quantised, 1)),
            commitment: Tensor::cat(commitment, 0).sum().div_scalar(parts),
            latents,
            indices,
        }
    }

    /// Codes of each codebook for each token, `[codebook][batch * tokens]`.
    pub fn codes_of(&self, frames: Tensor<3>) -> Vec<Tensor<1, Int>> {
        self.codebooks
            .iter()
            .zip(self.encode(frames))
            .map(|(book, z)| book.nearest(tokens_to_rows(z)))
            .collect()
    }
}
