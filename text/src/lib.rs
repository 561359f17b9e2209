//! The text encoder: all-MiniLM-L6-v2 (Apache-2.0) in burn, the stand-in for the paper's CLIP
//! text encoder (no CLIP is obtainable here). Its sentence feature (mean of the last layer over
//! the tokens, then unit length, as sentence-transformers gives it) is what a description becomes
//! for the capture's text token; its per-token features score descriptions (a BERTScore-style F1).

mod attention;
pub mod config;
mod embeddings;
mod error;
mod layer;
pub mod model;
mod residual;
pub mod tokenize;

use std::path::Path;

use burn::prelude::*;

pub use error::{Error, Result};

use config::MiniLmConfig;
use model::MiniLm;
use tokenize::WordPieces;

/// Where scripts/fetch-text-model unpacks MiniLM, from the repository root.
pub const DEFAULT_MODEL_DIR: &str = "models/all-MiniLM-L6-v2";

/// The width of a sentence feature.
pub const FEATURE_WIDTH: usize = 384;

#[derive(Debug)]
pub struct TextEncoder {
    model: MiniLm,
    tokenizer: WordPieces,
    device: Device,
}

impl TextEncoder {
    /// The model in `folder`: `config.json`, `tokenizer.json`, `model.safetensors`.
    pub fn load(folder: &Path) -> Result<Self> {
        let device = Device::flex();
        let config = MiniLmConfig::from_file(&folder.join("config.json"))?;
        if config.hidden_size != FEATURE_WIDTH {
            return Err(Error::Format { path: folder.join("config.json"), message: format!("width {}; the capture's text token reads {FEATURE_WIDTH}", config.hidden_size) });
        }
        let model = MiniLm::load(&config, &folder.join("model.safetensors"), &device)?;
        let tokenizer = WordPieces::load(&folder.join("tokenizer.json"))?;
        Ok(Self { model, tokenizer, device })
    }

    /// One unit-length feature per text, in order.
    pub fn sentence_features(&self, texts: &[&str]) -> Result<Vec<Vec<f32>>> {
        if texts.is_empty() {
            return Ok(Vec::new());
        }
        let (hidden, present) = self.hidden_states(texts)?;
        let present = present.unsqueeze_dim::<3>(2);
        let mean = (hidden * present.clone()).sum_dim(1) / present.sum_dim(1);
        let [batch, _, width] = mean.dims();
        let unit = mean.clone() / mean.powi_scalar(2).sum_dim(2).sqrt().clamp_min(1e-12);
        rows(unit.reshape([batch, width]))
    }

    /// The word-piece ids of `text`, without `[CLS]` and `[SEP]`.
    pub fn word_pieces(&self, text: &str) -> Result<Vec<u32>> {
        let ids = self.tokenizer.encode(text)?;
        Ok(ids[1..ids.len().saturating_sub(1).max(1)].to_vec())
    }

    /// The tokenizer's pieces, in id order.
    pub fn vocabulary(&self) -> Vec<String> {
        self.tokenizer.vocabulary()
    }

    /// The unit-length feature of each word piece of `text`, without `[CLS]` and `[SEP]`.
    pub fn token_features(&self, text: &str) -> Result<Vec<Vec<f32>>> {
        let (hidden, _) = self.hidden_states(&[text])?;
        let [_, positions, width] = hidden.dims();
        if positions <= 2 {
            return Err(Error::EmptyText);
        }
        let pieces = hidden.reshape([positions, width]).slice(1..positions - 1);
        let unit = pieces.clone() / pieces.powi_scalar(2).sum_dim(1).sqrt().clamp_min(1e-12);
        rows(unit)
    }

    /// The last layer over a padded batch of `texts`, and which positions hold tokens.
    fn hidden_states(&self, texts: &[&str]) -> Result<(Tensor<3>, Tensor<2>)> {
        let encoded = texts.iter().map(|text| self.tokenizer.encode(text)).collect::<Result<Vec<_>>>()?;
        let positions = encoded.iter().map(Vec::len).max().unwrap_or(0);
        let mut ids = Vec::with_capacity(encoded.len() * positions);
        let mut present = Vec::with_capacity(encoded.len() * positions);
        for text in &encoded {
            ids.extend(text.iter().map(|&id| id as i64).chain(std::iter::repeat_n(0, positions - text.len())));
            present.extend(std::iter::repeat_n(1.0f32, text.len()).chain(std::iter::repeat_n(0.0, positions - text.len())));
        }
        let shape = [encoded.len(), positions];
        let ids = Tensor::<2, Int>::from_data(TensorData::new(ids, shape), &self.device);
        let present = Tensor::<2>::from_data(TensorData::new(present, shape), &self.device);
        Ok((self.model.forward(ids, present.clone()), present))
    }
}

fn rows(matrix: Tensor<2>) -> Result<Vec<Vec<f32>>> {
    let [_, width] = matrix.dims();
    let values = matrix.into_data().try_to_vec::<f32>().map_err(|e| Error::Tensor(format!("{e:?}")))?;
    Ok(values.chunks(width).map(<[f32]>::to_vec).collect())
}
