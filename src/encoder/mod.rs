//! The multi-modal encoder (the paper's "masked trajectory transformer"): IMU tokens per slot and
//! per 4 frames, with places reserved for an image and a text token, through a transformer
//! trunk and head to code logits for each body part at each token time.
//!
//! Token layout, fixed so adding modalities changes nothing: six slot rows of `tokens` each, in
//! body-part order (root, head, left arm, right arm, left leg, right leg: the root row never has a
//! device), then one image token and one text token. The token of (part p, time t) predicts
//! part p's code at time t. Absent devices and modalities are learned "missing" embeddings; an
//! encoder whose config has a `text_width` projects a description's sentence feature into the
//! text token where one is given, one with an `image_width` a camera frame's feature into the
//! image token, standardised by the training views' statistics it keeps ([`FeatureStandardiser`]).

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

/// A modality's features for a batch of windows (descriptions' sentence features, or camera
/// frames' image features): `[batch, width]`, and which windows have one, `[batch]` (1 = given;
/// the others keep the modality's "missing" token).
pub struct ModalityFeatures {
    pub features: Tensor<2>,
    pub given: Tensor<1>,
}

impl ModalityFeatures {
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
/// Where the image and the text token sit among the extra tokens.
const IMAGE_TOKEN: usize = 0;
const TEXT_TOKEN: usize = 1;

/// What the encoder can read beside the IMUs, each through its own token.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Modality {
    /// A description's sentence feature.
    Text,
    /// A camera frame's image feature.
    Image,
}

impl Modality {
    fn token(self) -> usize {
        match self {
            Modality::Text => TEXT_TOKEN,
            Modality::Image => IMAGE_TOKEN,
        }
    }

    /// What an encoder reads of it, for messages: "text", "images".
    pub fn read(self) -> &'static str {
        match self {
            Modality::Text => "text",
            Modality::Image => "images",
        }
    }
}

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
    /// A camera frame's image feature to the image token (encoders that read images).
    image_projection: Option<Linear>,
    /// What the image feature is standardised by before its projection (with the projection).
    image_standardiser: Option<FeatureStandardiser>,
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
            image_projection: config.image_width.map(|width| LinearConfig::new(width, config.d_model).init(device)),
            image_standardiser: config.image_width.map(|width| FeatureStandardiser::identity(width, device)),
            trunk: transformer(config.trunk_layers, config.trunk_ff),
            head: transformer(config.head_layers, config.head_ff),
            logits: (0..PART_ROWS)
                .map(|_| LinearConfig::new(config.d_model, config.codebook_size).init(device))
                .collect(),
        }
    }

    /// This encoder, trained without `modality`, made to read its `width`-number features: the
    /// new projection starts at the "missing" token whatever it reads, so the extended encoder
    /// begins exactly where this one is and learns what the modality adds.
    pub fn reading(mut self, modality: Modality, width: usize, device: &Device) -> Self {
        let projection = Some(self.projection_from_missing(modality.token(), width, device));
        match modality {
            Modality::Text => self.text_projection = projection,
            Modality::Image => {
                self.image_projection = projection;
                self.image_standardiser = Some(FeatureStandardiser::identity(width, device));
            }
        }
        self
    }

    /// This encoder (one that reads images) standardising image features by `mean` and `std`
    /// (each `image_width` numbers: the training views' statistics); `None` for an encoder that
    /// reads none or statistics of another width.
    pub fn standardising_images(mut self, mean: &[f32], std: &[f32], device: &Device) -> Option<Self> {
        let width = self.image_projection.as_ref()?.weight.dims()[0];
        if mean.len() != width || std.len() != width {
            return None;
        }
        self.image_standardiser = Some(FeatureStandardiser::new(mean, std, device));
        Some(self)
    }

    /// The image token's projection, in an encoder that reads images.
    pub fn image_projection(&self) -> Option<&Linear> {
        self.image_projection.as_ref()
    }

    /// A projection of `width` numbers that gives the "missing" token at `token` whatever it reads:
    /// zero weights, that token as its bias.
    fn projection_from_missing(&self, token: usize, width: usize, device: &Device) -> Linear {
        let d = self.time_embedding.weight.dims()[1];
        let missing = self.missing_modality.weight.val().slice([token..token + 1, 0..d]).reshape([d]).to_device(device);
        Linear { weight: Param::from_tensor(Tensor::zeros([width, d], device)), bias: Some(Param::from_tensor(missing)) }
    }

    /// Code logits `[part][batch, tokens, codebook_size]` from IMU tokens
    /// `[batch, 6 rows, tokens, token_inputs]`, a presence mask `[batch, 6 rows]` (1 = worn), and
    /// the windows' descriptions and camera frames if any (each ignored by an encoder that does not
    /// read it).
    pub fn forward(&self, imu: Tensor<4>, present: Tensor<2>, text: Option<ModalityFeatures>, image: Option<ModalityFeatures>) -> Vec<Tensor<3>> {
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
        let missing_at = |token: usize| missing.clone().slice([0..batch, token..token + 1, 0..d]);
        let image = image.map(|given| ModalityFeatures { features: standardised(given.features, self.image_standardiser.as_ref()), given: given.given });
        let image = modality_token(missing_at(IMAGE_TOKEN), image, self.image_projection.as_ref());
        let text = text.map(|given| ModalityFeatures { features: unit_scaled(given.features), given: given.given });
        let text = modality_token(missing_at(TEXT_TOKEN), text, self.text_projection.as_ref());
        let modalities = Tensor::cat(vec![image, text], 1);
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

/// A modality's token `[batch, 1, d]`: its projected feature where one is given, `missing` (that
/// modality's "missing" token) elsewhere, and wherever the encoder has no projection for it.
fn modality_token(missing: Tensor<3>, given: Option<ModalityFeatures>, projection: Option<&Linear>) -> Tensor<3> {
    let (Some(given), Some(projection)) = (given, projection) else { return missing };
    let [batch, _, d] = missing.dims();
    let mask = given.given.reshape([batch, 1, 1]);
    let projected = projection.forward(given.features).reshape([batch, 1, d]);
    projected * mask.clone() + missing * mask.neg().add_scalar(1.0)
}

/// Sentence features made unit length (they already are) and scaled so their entries are about
/// unit size, as the IMU inputs are, so the projection learns at the same pace.
fn unit_scaled(features: Tensor<2>) -> Tensor<2> {
    let width = features.dims()[1];
    let length = features.clone().powi_scalar(2).sum_dim(1).sqrt().clamp_min(1e-12);
    features.div(length).mul_scalar((width as f64).sqrt())
}

fn standardised(features: Tensor<2>, standardiser: Option<&FeatureStandardiser>) -> Tensor<2> {
    match standardiser {
        Some(standardiser) => standardiser.forward(features),
        None => features,
    }
}

/// Per-number standardisation of a modality's features: `(x - mean) / std`, fixed when the
/// encoder learns to read them and kept in its weights, so a page standardises as training did.
/// Image features are ReLU6 averages whose spread is a small part of their size and is mostly
/// the look (ground, colours, light); centring them lets the projection see what varies.
#[derive(Module, Debug)]
pub struct FeatureStandardiser {
    mean: Param<Tensor<1>>,
    /// `1 / std`; 0 for a number that never varied.
    scale: Param<Tensor<1>>,
}

impl FeatureStandardiser {
    fn identity(width: usize, device: &Device) -> Self {
        Self::new(&vec![0.0; width], &vec![1.0; width], device)
    }

    fn new(mean: &[f32], std: &[f32], device: &Device) -> Self {
        let scale: Vec<f32> = std.iter().map(|s| if *s > 1e-6 { 1.0 / s } else { 0.0 }).collect();
        let tensor = |values: Vec<f32>| Param::from_tensor(Tensor::from_data(TensorData::new(values.clone(), [values.len()]), device));
        Self { mean: tensor(mean.to_vec()), scale: tensor(scale) }
    }

    /// Detached: the statistics are fixed, never trained.
    fn forward(&self, features: Tensor<2>) -> Tensor<2> {
        let width = features.dims()[1];
        let mean = self.mean.val().detach().reshape([1, width]);
        let scale = self.scale.val().detach().reshape([1, width]);
        (features - mean) * scale
    }
}
