//! Motion capture: sensor encoder -> part codes -> the VQ-VAE decoder -> joints.
//!
//! The decoder is the prior's, frozen, as in the paper, unless the encoder's weight file carries
//! one fine-tuned with it (`train encoder --tune-decoder`): then that one decodes, and the prior
//! still gives the codebooks, so the codes mean what they meant.

use burn::module::Module;
use burn::prelude::*;
use burn::tensor::activation::softmax;
use serde::{Deserialize, Serialize};

use crate::encoder::gumbel::mix_codes;
use crate::encoder::input::token_inputs;
pub use crate::encoder::config::CodeSelection;
use crate::encoder::{EncoderConfig, Modality, ModalityFeatures, PART_ROWS, SensorEncoder};
use crate::prior::{MotionDecoder, VqVaeBundle};
use crate::weights::{self, CheckedConfig, Precision};
use crate::motion::JointSequence;
use crate::sensors::ImuWindow;
use crate::{Error, Result};

const MAGIC: &[u8; 8] = b"EGO4OEN1";

#[derive(Clone, Debug, Serialize, Deserialize)]
struct Header {
    config: EncoderConfig,
    /// The record is an [`EncoderWithDecoder`] rather than the encoder alone.
    #[serde(default)]
    tuned_decoder: bool,
}

/// The record of an encoder file that carries its fine-tuned decoder.
#[derive(Module, Debug)]
pub struct EncoderWithDecoder {
    pub encoder: SensorEncoder,
    pub decoder: MotionDecoder,
}

/// What capture returns for one window.
#[derive(Clone, Debug)]
pub struct Capture {
    /// `codes[part * tokens + token]`, parts in [`crate::motion::representation::BodyPart::ALL`] order.
    pub codes: Vec<u32>,
    /// The decoder's input that gave `joints`, `[latent_dim, tokens]` row-major: where test-time
    /// optimisation starts.
    pub latent: Vec<f32>,
    pub joints: JointSequence,
}

impl Capture {
    /// The capture that decodes exactly `codes` (each part's codebook entries as the latent).
    pub fn from_codes(prior: &VqVaeBundle, codes: Vec<u32>, tokens: usize) -> Result<Self> {
        let indices = prior.model.code_indices(&codes, tokens, &prior.device)?;
        let latent = prior.model.latent_from_codes(&indices, 1);
        let joints = prior.decode_latent_joints(latent.clone())?.remove(0);
        Ok(Self { codes, latent: float_values(latent)?, joints })
    }
}

fn float_values<const D: usize>(tensor: Tensor<D>) -> Result<Vec<f32>> {
    tensor.into_data().convert::<f32>().try_into_vec().map_err(|e| Error::Model(format!("{e:?}")))
}

/// The sensor encoder with the VQ-VAE it was trained against.
#[derive(Debug)]
pub struct CaptureModel {
    pub config: EncoderConfig,
    pub encoder: SensorEncoder,
    /// The prior, its decoder replaced when the encoder file carries a tuned one.
    pub prior: VqVaeBundle,
    tuned_decoder: bool,
    device: Device,
}

impl CaptureModel {
    /// With the prior's own decoder, or `tuned_decoder` in its place.
    pub fn new(config: EncoderConfig, encoder: SensorEncoder, mut prior: VqVaeBundle, tuned_decoder: Option<MotionDecoder>) -> Self {
        let device = Device::flex();
        let tuned = tuned_decoder.is_some();
        if let Some(decoder) = tuned_decoder {
            prior.model.decoder = decoder.valid().to_device(&device);
        }
        Self { config, encoder: encoder.valid().to_device(&device), prior, tuned_decoder: tuned, device }
    }

    /// This model, its encoder trained without `modality`, made to read its `width`-number
    /// features (see [`SensorEncoder::reading`]): it captures as before until trained on.
    pub fn reading(mut self, modality: Modality, width: usize) -> Result<Self> {
        let read = match modality {
            Modality::Text => &mut self.config.text_width,
            Modality::Image => &mut self.config.image_width,
        };
        if read.is_some() {
            return Err(Error::Model(format!("this encoder already reads {}", modality.read())));
        }
        *read = Some(width);
        self.config.check()?;
        self.encoder = self.encoder.reading(modality, width, &self.device);
        Ok(self)
    }

    /// This model, its encoder reading images, standardising their features by `mean` and `std`
    /// (the training views' statistics, `image_width` numbers each).
    pub fn standardising_images(mut self, mean: &[f32], std: &[f32]) -> Result<Self> {
        let Some(width) = self.config.image_width else {
            return Err(Error::Model("this encoder reads no images, so it has no image statistics to keep".into()));
        };
        if mean.iter().chain(std).any(|v| !v.is_finite()) {
            return Err(Error::Model("the image statistics have a non-finite number".into()));
        }
        self.encoder = self.encoder.standardising_images(mean, std, &self.device).ok_or_else(|| {
            Error::Model(format!("image statistics of {} and {} numbers for an encoder that reads {width}", mean.len(), std.len()))
        })?;
        Ok(self)
    }

    /// Whether decoding uses a decoder fine-tuned with the encoder rather than the prior's.
    pub fn has_tuned_decoder(&self) -> bool {
        self.tuned_decoder
    }

    /// The encoder's weight file (with the tuned decoder when there is one).
    pub fn encoder_bytes(&self, precision: Precision) -> Result<Vec<u8>> {
        let header = Header { config: self.config.clone(), tuned_decoder: self.tuned_decoder };
        match self.tuned_decoder {
            false => weights::pack(MAGIC, &header, self.encoder.clone(), precision),
            true => {
                let record = EncoderWithDecoder { encoder: self.encoder.clone(), decoder: self.prior.model.decoder.clone() };
                weights::pack(MAGIC, &header, record, precision)
            }
        }
    }

    /// From the encoder's and the VQ-VAE's weight files.
    pub fn from_bytes(encoder: &[u8], prior: &[u8]) -> Result<Self> {
        let prior = VqVaeBundle::from_bytes(prior)?;
        let (header, record): (Header, _) = weights::unpack(MAGIC, encoder)?;
        header.config.check()?;
        if prior.model.codebooks.len() != PART_ROWS || prior.config.codebook_size != header.config.codebook_size {
            return Err(Error::Model("the encoder was trained for another VQ-VAE (codebook count or size differ)".into()));
        }
        let device = Device::flex();
        let encoder = SensorEncoder::new(&header.config, &device);
        let (encoder, tuned_decoder) = match header.tuned_decoder {
            false => (weights::load(encoder, record)?, None),
            true => {
                let empty = EncoderWithDecoder { encoder, decoder: prior.model.decoder.clone() };
                let loaded = weights::load(empty, record)?;
                (loaded.encoder, Some(loaded.decoder))
            }
        };
        Ok(Self::new(header.config, encoder, prior, tuned_decoder))
    }

    /// Codes and joints for each window (1 to 3 worn slots each), decoded the way the encoder
    /// was trained to be.
    pub fn capture(&self, windows: &[ImuWindow]) -> Result<Vec<Capture>> {
        self.capture_with(windows, self.config.selection)
    }

    /// [`Self::capture`] with a choice of how the decoder's input is made; the codes are the
    /// most likely ones either way.
    pub fn capture_with(&self, windows: &[ImuWindow], selection: CodeSelection) -> Result<Vec<Capture>> {
        self.capture_inputs(windows, None, None, selection)
    }

    /// [`Self::capture`] with a description of each window where one is known: its sentence
    /// feature (`text_width` numbers, all-MiniLM-L6-v2's for the shipped text encoder), or `None`.
    /// An encoder that reads no text refuses them.
    pub fn capture_described(&self, windows: &[ImuWindow], texts: &[Option<&[f32]>]) -> Result<Vec<Capture>> {
        self.capture_in_context(windows, &WindowContext::described(texts, windows.len())?)
    }

    /// [`Self::capture`] with what each window carries beside its IMUs (one context per window):
    /// a description's feature, a camera frame's feature, both or neither. An encoder refuses a
    /// modality it does not read.
    pub fn capture_in_context(&self, windows: &[ImuWindow], contexts: &[WindowContext]) -> Result<Vec<Capture>> {
        if contexts.len() != windows.len() {
            return Err(Error::Shape(format!("{} contexts (descriptions, frames) for {} windows; give one per window", contexts.len(), windows.len())));
        }
        for (i, context) in contexts.iter().enumerate() {
            if let Some(feature) = context.text {
                self.check_description(feature).map_err(|e| Error::Shape(format!("description {i}: {e}")))?;
            }
            if let Some(feature) = context.image {
                self.check_image(feature).map_err(|e| Error::Shape(format!("image {i}: {e}")))?;
            }
        }
        let texts: Vec<Option<&[f32]>> = contexts.iter().map(|c| c.text).collect();
        let images: Vec<Option<&[f32]>> = contexts.iter().map(|c| c.image).collect();
        let given = |features: &[Option<&[f32]>], width: Option<usize>| {
            width.filter(|_| features.iter().any(Option::is_some)).map(|width| ModalityFeatures::new(features, width, &self.device))
        };
        self.capture_inputs(windows, given(&texts, self.config.text_width), given(&images, self.config.image_width), self.config.selection)
    }

    /// Whether this encoder can read `feature` as a description: it reads text, and the feature
    /// has its width and finite values.
    pub fn check_description(&self, feature: &[f32]) -> Result<()> {
        let width = self.config.text_width.ok_or_else(|| Error::Model("this encoder reads no text (its config has no text_width); capture without descriptions".into()))?;
        check_feature("a description", feature, width)
    }

    /// Whether this encoder can read `feature` as a camera frame's: it reads images, and the
    /// feature has their width and finite values.
    pub fn check_image(&self, feature: &[f32]) -> Result<()> {
        let width = self.config.image_width.ok_or_else(|| Error::Model("this encoder reads no images (its config has no image_width); capture without frames".into()))?;
        check_feature("an image", feature, width)
    }

    fn capture_inputs(&self, windows: &[ImuWindow], text: Option<ModalityFeatures>, image: Option<ModalityFeatures>, selection: CodeSelection) -> Result<Vec<Capture>> {
        if windows.is_empty() {
            return Ok(Vec::new());
        }
        let (tokens, per_token) = (self.config.tokens, self.config.token_inputs());
        let mut values = Vec::new();
        let mut present = Vec::new();
        for window in windows {
            window.validate()?;
            let slots = window.slots().len();
            if !(1..=3).contains(&slots) {
                return Err(Error::Shape(format!("{slots} sensor slots worn; capture takes 1 to 3")));
            }
            let inputs = token_inputs(window, tokens, self.config.frames_per_token)?;
            values.extend(inputs.values);
            present.extend(inputs.present);
        }
        let batch = windows.len();
        let imu = Tensor::<4>::from_data(TensorData::new(values, [batch, PART_ROWS, tokens, per_token]), &self.device);
        let present = Tensor::<2>::from_data(TensorData::new(present, [batch, PART_ROWS]), &self.device);
        let logits = self.encoder.forward(imu, present, text, image);
        let per_part: Vec<Vec<i64>> = logits
            .iter()
            .map(|logits| {
                logits.clone().argmax(2).into_data().convert::<i64>().try_into_vec().map_err(|e| Error::Model(format!("{e:?}")))
            })
            .collect::<Result<_>>()?;
        let codes: Vec<Vec<u32>> = (0..batch)
            .map(|w| {
                per_part
                    .iter()
                    .flat_map(|part| part[w * tokens..(w + 1) * tokens].iter().map(|&c| c as u32))
                    .collect()
            })
            .collect();
        let latent = match selection {
            CodeSelection::Argmax => {
                let indices: Vec<Tensor<1, Int>> = per_part
                    .into_iter()
                    .map(|codes| Tensor::from_data(TensorData::new(codes, [batch * tokens]), &self.device))
                    .collect();
                self.prior.model.latent_from_codes(&indices, batch)
            }
            CodeSelection::Expected => {
                let parts = logits
                    .into_iter()
                    .zip(&self.prior.model.codebooks)
                    .map(|(logits, book)| mix_codes(softmax(logits, 2), book.codes.val()))
                    .collect();
                Tensor::cat(parts, 1)
            }
        };
        let joints = self.prior.decode_latent_joints(latent.clone())?;
        let per_window = float_values(latent)?;
        let size = per_window.len() / batch;
        Ok(codes
            .into_iter()
            .zip(joints)
            .zip(per_window.chunks_exact(size))
            .map(|((codes, joints), latent)| Capture { codes, latent: latent.to_vec(), joints })
            .collect())
    }
}

/// What a window carries beside its IMUs, for [`CaptureModel::capture_in_context`].
#[derive(Clone, Copy, Debug, Default)]
pub struct WindowContext<'a> {
    /// A description's sentence feature.
    pub text: Option<&'a [f32]>,
    /// A camera frame's image feature (the image encoder's pooled output).
    pub image: Option<&'a [f32]>,
}

impl<'a> WindowContext<'a> {
    /// The contexts of `windows` windows given descriptions alone, one (or none) per window.
    pub fn described(texts: &[Option<&'a [f32]>], windows: usize) -> Result<Vec<Self>> {
        if texts.len() != windows {
            return Err(Error::Shape(format!("{} descriptions for {windows} windows; give one (or none) per window", texts.len())));
        }
        Ok(texts.iter().map(|&text| Self { text, image: None }).collect())
    }
}

fn check_feature(what: &str, feature: &[f32], width: usize) -> Result<()> {
    if feature.len() != width {
        return Err(Error::Shape(format!("{what} feature of {} numbers; the encoder reads {width}", feature.len())));
    }
    if !feature.iter().all(|x| x.is_finite()) {
        return Err(Error::Shape(format!("{what} feature with a value that is not finite")));
    }
    Ok(())
}
