//! Sizes of the multi-modal sensor encoder, apart from the module.

use serde::{Deserialize, Serialize};

use super::{MODALITY_TOKENS, PART_ROWS};
use crate::motion::window::WINDOW_FRAMES;
use crate::prior::config::{MatrixProduct, Operand, VqVaeConfig};
use crate::weights::{CheckedConfig, check_within};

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
    /// Width of the sentence feature the text token reads (all-MiniLM-L6-v2's 384); `None`: the
    /// encoder reads no text and its text token is always the "missing" one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text_width: Option<usize>,
    /// Width of the camera frame's feature the image token reads (EfficientNet-Lite0's map over a 2 x 2 grid, 5120);
    /// `None`: the encoder reads no images.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image_width: Option<usize>,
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

impl CheckedConfig for EncoderConfig {
    fn check(&self) -> crate::Result<()> {
        check_within("d_model", self.d_model, 1..=1024)?;
        check_within("heads", self.heads, 1..=16)?;
        if !self.d_model.is_multiple_of(self.heads) {
            return Err(crate::Error::Model(format!("the header's d_model {} is not a multiple of its {} heads", self.d_model, self.heads)));
        }
        check_within("trunk_layers", self.trunk_layers, 1..=12)?;
        check_within("trunk_ff", self.trunk_ff, 1..=8192)?;
        check_within("head_layers", self.head_layers, 1..=12)?;
        check_within("head_ff", self.head_ff, 1..=8192)?;
        // Not written `0.0..1.0` so that NaN fails too.
        check_within("dropout", self.dropout, 0.0..=0.99)?;
        check_within("codebook_size", self.codebook_size, 1..=8192)?;
        check_within("frames_per_token", self.frames_per_token, 1..=WINDOW_FRAMES)?;
        if let Some(width) = self.text_width {
            check_within("text_width", width, 1..=4096)?;
        }
        if let Some(width) = self.image_width {
            check_within("image_width", width, 1..=16384)?;
        }
        if self.tokens * self.frames_per_token != WINDOW_FRAMES {
            return Err(crate::Error::Model(format!(
                "the header's {} tokens of {} frames are not one {WINDOW_FRAMES}-frame window",
                self.tokens, self.frames_per_token
            )));
        }
        Ok(())
    }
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
            text_width: None,
            image_width: None,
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
            text_width: None,
            image_width: None,
        }
    }

    /// Inputs per IMU token: acceleration (3) and 6D rotation (6) for each of its frames.
    pub fn token_inputs(&self) -> usize {
        9 * self.frames_per_token
    }
}

impl EncoderConfig {
    /// Tokens the transformer sees: the six part rows' IMU tokens, then image and text.
    pub fn sequence(&self) -> usize {
        PART_ROWS * self.tokens + MODALITY_TOKENS
    }

    /// The encoder's matrix products for one window: the IMU projection of the part rows, per
    /// layer the attention's projections and per-head scores and context and the feed-forward
    /// pair, and each part's code logits.
    pub fn products(&self) -> Vec<MatrixProduct> {
        let (d, tokens, sequence) = (self.d_model, self.tokens, self.sequence());
        let layers = self.trunk_layers + self.head_layers;
        let head_dim = d / self.heads;
        let mut products = vec![
            MatrixProduct::new("IMU projection", [PART_ROWS * tokens, self.token_inputs(), d], 1, Operand::Weights),
            MatrixProduct::new("attention q, k, v, output", [sequence, d, d], 4 * layers, Operand::Weights),
            MatrixProduct::new("attention scores (per head)", [sequence, head_dim, sequence], self.heads * layers, Operand::Activations),
            MatrixProduct::new("attention context (per head)", [sequence, sequence, head_dim], self.heads * layers, Operand::Activations),
        ];
        for (name, ff, count) in [("trunk", self.trunk_ff, self.trunk_layers), ("head", self.head_ff, self.head_layers)] {
            products.push(MatrixProduct::new(format!("{name} feed-forward in"), [sequence, d, ff], count, Operand::Weights));
            products.push(MatrixProduct::new(format!("{name} feed-forward out"), [sequence, ff, d], count, Operand::Weights));
        }
        products.push(MatrixProduct::new("code logits (per part)", [tokens, d, self.codebook_size], PART_ROWS, Operand::Weights));
        if let Some(width) = self.text_width {
            products.push(MatrixProduct::new("text projection", [1, width, d], 1, Operand::Weights));
        }
        if let Some(width) = self.image_width {
            products.push(MatrixProduct::new("image projection", [1, width, d], 1, Operand::Weights));
        }
        products
    }

    /// The matrix products of capturing one window (no optimisation): [`Self::products`], the
    /// expected code of each part when the selection mixes codes, then the `prior`'s decoder.
    pub fn window_products(&self, prior: &VqVaeConfig) -> Vec<MatrixProduct> {
        let mut products = self.products();
        if self.selection == CodeSelection::Expected {
            let shape = [self.tokens, self.codebook_size, prior.code_dim];
            products.push(MatrixProduct::new("expected codes (per part)", shape, PART_ROWS, Operand::Codebook));
        }
        products.extend(prior.decoder_products(self.tokens));
        products
    }
}

#[cfg(test)]
mod tests {
    use burn::module::Module;
    use burn::prelude::*;

    use super::*;
    use crate::encoder::SensorEncoder;
    use crate::prior::VqVae;
    use crate::prior::config::Variant;

    fn product_parameters(products: &[MatrixProduct]) -> usize {
        products.iter().map(MatrixProduct::parameters).sum()
    }

    #[test]
    fn encoder_products_match_the_built_encoder() {
        let device = Device::flex();
        let reading_text = EncoderConfig { text_width: Some(384), ..EncoderConfig::cpu(512) };
        let reading_both = EncoderConfig { image_width: Some(5120), ..reading_text.clone() };
        for config in [EncoderConfig::cpu(512), EncoderConfig::paper(4096), reading_text, reading_both] {
            let encoder = SensorEncoder::new(&config, &device);
            // What no product multiplies by: the missing-device, row, time and missing-modality
            // embeddings, two layer norms (scale and shift) per transformer layer, and the image
            // standardiser's statistics (a mean and a scale per number).
            let embeddings = (2 * PART_ROWS + config.tokens + MODALITY_TOKENS) * config.d_model;
            let norms = (config.trunk_layers + config.head_layers) * 2 * 2 * config.d_model;
            let statistics = config.image_width.map_or(0, |width| 2 * width);
            assert_eq!(product_parameters(&config.products()) + embeddings + norms + statistics, encoder.num_params(), "{config:?}");
            // The code logits' product gives each part's `[tokens x codebook size]` logits.
            let imu = Tensor::zeros([1, PART_ROWS, config.tokens, config.token_inputs()], &device);
            let logits = encoder.forward(imu, Tensor::ones([1, PART_ROWS], &device), None, None);
            let product = config.products().into_iter().find(|p| p.what.starts_with("code logits")).expect("logits product");
            assert_eq!(logits.len(), product.count);
            assert!(logits.iter().all(|l| l.dims() == [1, product.m, product.n]));
        }
    }

    #[test]
    fn expected_codes_multiply_the_priors_codebooks() {
        let device = Device::flex();
        let prior = VqVaeConfig::cpu(Variant::PartAware);
        let config = EncoderConfig { selection: CodeSelection::Expected, ..EncoderConfig::cpu(prior.codebook_size) };
        let model = VqVae::new(&prior, &device);
        let products = config.window_products(&prior);
        let codebooks: Vec<_> = products.iter().filter(|p| p.operand == Operand::Codebook).cloned().collect();
        let codebook_parameters: usize = model.codebooks.iter().map(|b| b.num_params()).sum();
        assert_eq!(product_parameters(&codebooks), codebook_parameters);
        assert_eq!(products.len(), config.products().len() + 1 + prior.decoder_products(config.tokens).len());
        let argmax = EncoderConfig { selection: CodeSelection::Argmax, ..config.clone() };
        assert!(argmax.window_products(&prior).iter().all(|p| p.operand != Operand::Codebook));
    }
}
