//! The multi-modal encoder (the paper's "masked trajectory transformer"): IMU tokens per slot and
//! per 4 frames, with places reserved for an image and a text token, through a transformer
//! trunk and head to code logits for each body part at each token time.
//!
//! Token layout, fixed so adding modalities changes nothing: six slot rows of `tokens` each, in
//! body-part order (root, head, left arm, right arm, left leg, right leg: the root row never has a
//! device), then one image token and one text token. The token of (part p, time t) predicts
//! part p's code at time t. Absent devices and modalities are learned "missing" embeddings; an
//! encoder whose config has a `text_width` projects a description's sentence feature into the
//! text token where one is given.

pub mod config;
pub mod gumbel;
pub mod input;

use burn::nn::transformer::{TransformerEncoder, TransformerEncoderConfig, TransformerEncoderInput};
use burn::module::Param;
use burn::nn::{Embedding, EmbeddingConfig, Linear, LinearConfig};
use burn::prelude::*;

pub use config::EncoderConfig;

use crate::motion::representation::BodyPart;
use crate::sensors::Slot;

/// The body part a slot's device informs.
pub fn part_of(slot: Slot) -> BodyPart {
    match slot {
        Slot::LeftWrist => BodyPart::LeftArm,
        Slot::RightWrist => BodyPart::RightArm,
        Slot::LeftHip => BodyPart::LeftLeg,
        Slot::RightHip => BodyPart::RightLeg,
        Slot::Head => BodyPart::HeadSpine,
    }
}

/// The descriptions of a batch of windows: sentence features `[batch, text_width]` and which
/// windows have one, `[batch]` (1 = described; the others keep the "missing" text token).
pub struct TextTokens {
    pub features: Tensor<2>,
    pub given: Tensor<1>,
}

impl TextTokens {
    /// From each window's feature of `width` numbers, or `None` where it has no description.
    pub fn new(texts: &[Option<&[f32]>], width: usize, device: &Device) -> Self {
        let mut features = Vec::with_capacity(texts.len() * width);
        for text in texts {
            match text {
                Some(feature) => features.extend_from_slice(feature),
                None => features.extend(std::iter::repeat_n(0.0, width)),
            }
        }
        let given = texts.iter().map(|text| if text.is_some() { 1.0f32 } else { 0.0 }).collect();
        Self {
            features: Tensor::from_data(TensorData::new(features, [texts.len(), width]), device),
            given: Tensor::from_data(TensorData::new(given, [texts.len()]), device),
        }
    }
}

/// Rows of the token grid: one per body part.
pub const PART_ROWS: usize = 6;
/// Extra tokens after the grid: image, text.
pub const MODALITY_TOKENS: usize = 2;

#[derive(Module, Debug)]
pub struct SensorEncoder {
    imu_projection: Linear,
    /// Per row: the embedding of "no device here".
    missing_device: Embedding,
    row_embedding: Embedding,
    time_embedding: Embedding,
    /// Image and text tokens where those modalities are absent.
    missing_modality: Embedding,
    /// A description's sentence feature to the text token (encoders that read text).
    text_projection: Option<Linear>,
    trunk: TransformerEncoder,
    head: TransformerEncoder,
    logits: Vec<Linear>,
}

impl SensorEncoder {
    pub fn new(config: &EncoderConfig, device: &Device) -> Self {
        let transformer = |layers, ff| {
            TransformerEncoderConfig::new(config.d_model, ff, config.heads, layers)
                .with_dropout(config.dropout)
                .with_norm_first(true)
                .init(device)
        };
        Self {
            imu_projection: LinearConfig::new(config.token_inputs(), config.d_model).init(device),
            missing_device: EmbeddingConfig::new(PART_ROWS, config.d_model).init(device),
            row_embedding: EmbeddingConfig::new(PART_ROWS, config.d_model).init(device),
            time_embedding: EmbeddingConfig::new(config.tokens, config.d_model).init(device),
            missing_modality: EmbeddingConfig::new(MODALITY_TOKENS, config.d_model).init(device),
            text_projection: config.text_width.map(|width| LinearConfig::new(width, config.d_model).init(device)),
            trunk: transformer(config.trunk_layers, config.trunk_ff),
            head: transformer(config.head_layers, config.head_ff),
            logits: (0..PART_ROWS)
                .map(|_| LinearConfig::new(config.d_model, config.codebook_size).init(device))
                .collect(),
        }
    }

    /// This encoder, trained without text, made to read `width`-number sentence features: the new
    /// projection starts at the "missing" text token whatever it reads, so the extended encoder
    /// begins exactly where this one is and learns what descriptions add.
    pub fn reading_text(mut self, width: usize, device: &Device) -> Self {
        let d = self.time_embedding.weight.dims()[1];
        let missing_text = self.missing_modality.weight.val().slice([1..2, 0..d]).reshape([d]).to_device(device);
        self.text_projection = Some(Linear {
            weight: Param::from_tensor(Tensor::zeros([width, d], device)),
            bias: Some(Param::from_tensor(missing_text)),
        });
        self
    }

    /// Code logits `[part][batch, tokens, codebook_size]` from IMU tokens
    /// `[batch, 6 rows, tokens, token_inputs]`, a presence mask `[batch, 6 rows]` (1 = worn), and
    /// the windows' descriptions if any (ignored by an encoder that reads no text).
    pub fn forward(&self, imu: Tensor<4>, present: Tensor<2>, text: Option<TextTokens>) -> Vec<Tensor<3>> {
        let [batch, rows, tokens, inputs] = imu.dims();
        let d = self.time_embedding.weight.dims()[1];
        let projected = self
            .imu_projection
            .forward(imu.reshape([batch, rows * tokens, inputs]))
            .reshape([batch, rows, tokens, d]);
        let missing = self.missing_device.weight.val().reshape([1, rows, 1, d]);
        let mask = present.reshape([batch, rows, 1, 1]);
        let devices = projected * mask.clone() + missing * mask.neg().add_scalar(1.0);
        let row = self.row_embedding.weight.val().reshape([1, rows, 1, d]);
        let time = self.time_embedding.weight.val().reshape([1, 1, tokens, d]);
        let grid = (devices + row + time).reshape([batch, rows * tokens, d]);
        let missing = self.missing_modality.weight.val().reshape([1, MODALITY_TOKENS, d]).repeat_dim(0, batch);
        let modalities = match (text, &self.text_projection) {
            (Some(text), Some(projection)) => {
                let image = missing.clone().slice([0..batch, 0..1, 0..d]);
                let missing_text = missing.slice([0..batch, 1..2, 0..d]);
                let given = text.given.reshape([batch, 1, 1]);
                // Sentence features are unit length: scaled so their entries are about unit
                // size, as the IMU inputs are, so the projection learns at the same pace.
                let width = text.features.dims()[1];
                let described = projection.forward(text.features.mul_scalar((width as f64).sqrt())).reshape([batch, 1, d]);
                Tensor::cat(vec![image, described * given.clone() + missing_text * given.neg().add_scalar(1.0)], 1)
            }
            _ => missing,
        };
        let sequence = Tensor::cat(vec![grid, modalities], 1);
        let hidden = self.trunk.forward(TransformerEncoderInput::new(sequence));
        let hidden = self.head.forward(TransformerEncoderInput::new(hidden));
        (0..rows)
            .map(|r| {
                let part_tokens = hidden.clone().slice([0..batch, r * tokens..(r + 1) * tokens, 0..d]);
                self.logits[r].forward(part_tokens)
            })
            .collect()
    }
}
