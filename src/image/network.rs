//! EfficientNet-Lite: a strided 3x3 stem, the inverted-residual blocks, a 1x1 head to the
//! feature width (its map: [`EfficientNetLite::feature_map`]), the global average pool, and (when kept) ImageNet's linear classifier.

use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;

use super::config::EfficientNetLiteConfig;
use super::conv_norm::{ConvNorm, ConvShape};
use super::mbconv::InvertedResidual;

#[derive(Module, Debug)]
pub struct EfficientNetLite {
    stem: ConvNorm,
    blocks: Vec<InvertedResidual>,
    head: ConvNorm,
    classifier: Option<Linear>,
}

impl EfficientNetLite {
    pub fn new(config: &EfficientNetLiteConfig, device: &Device) -> Self {
        let epsilon = config.batch_norm_epsilon;
        let stem = ConvShape { channels_in: 3, channels_out: config.stem_channels, kernel: 3, stride: 2, groups: 1 };
        Self {
            stem: ConvNorm::new(stem, epsilon, device),
            blocks: config.blocks().iter().map(|block| InvertedResidual::new(block, epsilon, device)).collect(),
            head: ConvNorm::new(ConvShape::pointwise(config.last_stage_channels(), config.head_channels), epsilon, device),
            classifier: config.classes.map(|classes| LinearConfig::new(config.head_channels, classes).init(device)),
        }
    }

    /// `images`: [batch, 3, size, size], normalised. Gives the head's output before the pool,
    /// [batch, width, size / 32, size / 32].
    pub fn feature_map(&self, images: Tensor<4>) -> Tensor<4> {
        let x = self.blocks.iter().fold(self.stem.forward_relu6(images), |x, block| block.forward(x));
        self.head.forward_relu6(x)
    }

    /// `images`: [batch, 3, size, size], normalised. Gives the pooled features, [batch, width].
    pub fn features(&self, images: Tensor<4>) -> Tensor<2> {
        let x = self.feature_map(images);
        let [batch, width, height, across] = x.dims();
        x.reshape([batch, width, height * across]).mean_dim(2).reshape([batch, width])
    }

    /// ImageNet's class scores (logits) of pooled features, when the classifier is kept.
    pub fn classify(&self, features: Tensor<2>) -> Option<Tensor<2>> {
        self.classifier.as_ref().map(|classifier| classifier.forward(features))
    }
}
