//! Egocentric images: a camera frame's feature for the capture's image token, from
//! EfficientNet-Lite0 (Apache-2.0, Google's ImageNet weights), frozen. One 224x224 RGB or RGBA
//! frame ([`frame`]) gives its feature: the head's ReLU6 output (1280 channels at 7x7 positions,
//! before the global pool and ImageNet's classifier) averaged over each quarter of the view
//! ([`FEATURE_GRID`]), 5120 numbers.
//!
//! The weights ship as an add-on file apart from the default package, in the framing of
//! [`weights`](crate::weights): the magic [`MAGIC`], a header holding the config ([`config`]) and
//! where the weights came from, then the record and its checksum. `train image-addon` writes it
//! from the PyTorch `.pth`, so nothing here reads PyTorch files.

pub mod config;
mod conv_norm;
pub mod frame;
mod mbconv;
pub mod network;

use burn::prelude::*;
use serde::{Deserialize, Serialize};

use crate::weights::{CheckedConfig, Precision, load, pack, unpack};
use crate::{Error, Result};

pub use config::EfficientNetLiteConfig;
pub use frame::{Frame, PixelLayout};
pub use network::EfficientNetLite;

/// Regions a side a frame's feature averages the map over. The global pool (one region) loses
/// where in the view things are, most of what a head camera says of the body: a linear probe
/// from the pooled feature to the limbs explains 15% of their variance on Bandai's validation
/// views, from this 2 x 2 grid 44% (`eval image-probe`).
pub const FEATURE_GRID: usize = 2;

/// The image add-on's magic.
pub const MAGIC: &[u8; 8] = b"E4OIMG01";

#[derive(Serialize, Deserialize)]
struct Header {
    config: EfficientNetLiteConfig,
    /// Where the weights came from: package, version, file, its SHA-256.
    source: String,
}

/// The frozen encoder on the Flex CPU backend.
#[derive(Debug)]
pub struct ImageEncoder {
    config: EfficientNetLiteConfig,
    source: String,
    model: EfficientNetLite,
    device: Device,
}

impl ImageEncoder {
    /// An encoder of `model`, whose weights came from `source`.
    pub fn new(config: EfficientNetLiteConfig, source: impl Into<String>, model: EfficientNetLite) -> Result<Self> {
        config.check()?;
        let device = Device::flex();
        Ok(Self { config, source: source.into(), model: model.to_device(&device), device })
    }

    /// The encoder in an add-on file's bytes: refuses another file, one cut short or damaged (its
    /// checksum), or a header out of bounds, before building anything.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let (header, record): (Header, _) = unpack(MAGIC, bytes).map_err(add_on_error)?;
        header.config.check().map_err(add_on_error)?;
        let device = Device::flex();
        let model = load(EfficientNetLite::new(&header.config, &device), record).map_err(add_on_error)?;
        Ok(Self { config: header.config, source: header.source, model, device })
    }

    /// The add-on file, its floats in `precision` (f16 halves it).
    pub fn to_bytes(&self, precision: Precision) -> Result<Vec<u8>> {
        let header = Header { config: self.config.clone(), source: self.source.clone() };
        pack(MAGIC, &header, self.model.clone(), precision)
    }

    pub fn config(&self) -> &EfficientNetLiteConfig {
        &self.config
    }

    pub fn source(&self) -> &str {
        &self.source
    }

    /// The width of [`features`](Self::features): 5120 for Lite0 (1280 channels, 4 regions).
    pub fn feature_width(&self) -> usize {
        self.config.head_channels * FEATURE_GRID * FEATURE_GRID
    }

    /// The feature of one frame: its map averaged over a [`FEATURE_GRID`] grid.
    pub fn features(&self, frame: Frame) -> Result<Vec<f32>> {
        Ok(self.feature_map(frame)?.grid(FEATURE_GRID))
    }

    /// The head's map of one frame before the pool: what [`features`](Self::features) averages.
    pub fn feature_map(&self, frame: Frame) -> Result<FeatureMap> {
        let map = self.model.feature_map(self.input(frame)?);
        let [_, channels, side, _] = map.dims();
        let values = to_vec(map.reshape([1, channels * side * side]))?;
        Ok(FeatureMap { channels, side, values })
    }

    /// ImageNet's 1000 class scores (logits) of one frame; only an encoder that kept the
    /// classifier has them (the shipped add-on does not).
    pub fn class_scores(&self, frame: Frame) -> Result<Vec<f32>> {
        let features = self.model.features(self.input(frame)?);
        let scores = self.model.classify(features).ok_or_else(|| Error::Image("this image encoder has no classifier: its add-on holds the features alone".into()))?;
        to_vec(scores)
    }

    fn input(&self, frame: Frame) -> Result<Tensor<4>> {
        let size = self.config.image_size;
        let planes = frame.normalised(&self.config)?;
        Ok(Tensor::from_data(TensorData::new(planes, [1, 3, size, size]), &self.device))
    }
}

/// One frame's map of features: `channels` planes of `side` x `side` positions, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureMap {
    pub channels: usize,
    pub side: usize,
    pub values: Vec<f32>,
}

impl FeatureMap {
    /// The map averaged over each of `cells` x `cells` regions (as an adaptive average pool: the
    /// regions of an odd side share their middle row or column), cell by cell, each cell's
    /// `channels` values together; one cell is the pooled feature.
    pub fn grid(&self, cells: usize) -> Vec<f32> {
        let bounds = |cell: usize| (cell * self.side / cells, ((cell + 1) * self.side).div_ceil(cells));
        let positions = self.side * self.side;
        let mut out = Vec::with_capacity(cells * cells * self.channels);
        for row in 0..cells {
            let (top, bottom) = bounds(row);
            for column in 0..cells {
                let (left, right) = bounds(column);
                let count = ((bottom - top) * (right - left)) as f32;
                for plane in self.values.chunks_exact(positions) {
                    let sum: f32 = (top..bottom).flat_map(|y| &plane[y * self.side + left..y * self.side + right]).sum();
                    out.push(sum / count);
                }
            }
        }
        out
    }
}

/// Errors of reading the add-on as image errors: the file is the image encoder's.
fn add_on_error(error: Error) -> Error {
    let problem = match error {
        Error::Model(problem) => problem,
        other => other.to_string(),
    };
    Error::Image(format!("the image add-on file: {problem}"))
}

fn to_vec(tensor: Tensor<2>) -> Result<Vec<f32>> {
    tensor.into_data().convert::<f32>().try_into_vec().map_err(|e| Error::Model(format!("{e:?}")))
}
