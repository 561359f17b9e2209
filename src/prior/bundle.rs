//! Shipped VQ-VAE weights: one byte blob holding the config, the feature normaliser and the
//! record (layout in [`crate::weights`]), so a page can hand over a single file.

use burn::prelude::*;

use super::{VqVae, VqVaeConfig};
use crate::weights::{Bundle, BundledModel};
use crate::motion::representation::{FEATURE_DIM, Features};
use crate::{Error, Result};

/// A trained VQ-VAE ready for inference on the CPU.
pub type VqVaeBundle = Bundle<VqVae>;

impl BundledModel for VqVae {
    type Config = VqVaeConfig;
    const MAGIC: &'static [u8; 8] = b"EGO4OVQ1";

    fn build(config: &VqVaeConfig, device: &Device) -> Self {
        VqVae::new(config, device)
    }
}

impl VqVaeBundle {
    fn to_tensor(&self, windows: &[Features]) -> Result<Tensor<3>> {
        let frames = windows.first().map_or(0, |w| w.frames);
        if frames == 0 || !frames.is_multiple_of(self.config.downsampling()) {
            return Err(Error::Shape(format!(
                "windows of {frames} frames; the VQ-VAE needs a positive multiple of {}",
                self.config.downsampling()
            )));
        }
        let mut values = Vec::with_capacity(windows.len() * frames * FEATURE_DIM);
        for window in windows {
            if window.frames != frames {
                return Err(Error::Shape("windows of different lengths".into()));
            }
            values.extend_from_slice(&window.values);
        }
        self.normaliser.normalise(&mut values);
        Ok(Tensor::from_data(TensorData::new(values, [windows.len(), frames, FEATURE_DIM]), &self.device))
    }

    fn to_features(&self, decoded: Tensor<3>) -> Result<Vec<Features>> {
        let [batch, frames, _] = decoded.dims();
        let mut values: Vec<f32> = decoded
            .into_data()
            .try_into_vec()
            .map_err(|e| Error::Model(format!("{e:?}")))?;
        self.normaliser.denormalise(&mut values);
        values
            .chunks_exact(frames * FEATURE_DIM)
            .take(batch)
            .map(|chunk| Features::new(frames, chunk.to_vec()))
            .collect()
    }

    /// decode(quantise(encode(x))) for each window.
    pub fn reconstruct(&self, windows: &[Features]) -> Result<Vec<Features>> {
        let input = self.to_tensor(windows)?;
        self.to_features(self.model.forward(input).reconstruction)
    }

    /// The code of each token, `[window][codebook][token]`.
    pub fn encode_codes(&self, windows: &[Features]) -> Result<Vec<Vec<Vec<u32>>>> {
        let input = self.to_tensor(windows)?;
        let tokens = windows[0].frames / self.config.downsampling();
        let per_book: Vec<Vec<i64>> = self
            .model
            .codes_of(input)
            .into_iter()
            .map(|t| t.into_data().convert::<i64>().try_into_vec().map_err(|e| Error::Model(format!("{e:?}"))))
            .collect::<Result<_>>()?;
        Ok((0..windows.len())
            .map(|w| {
                per_book
                    .iter()
                    .map(|codes| codes[w * tokens..(w + 1) * tokens].iter().map(|&c| c as u32).collect())
                    .collect()
            })
            .collect())
    }

    /// Feature frames of one window from its codes, `codes[codebook * tokens + token]`.
    pub fn decode_codes(&self, codes: &[u32], tokens: usize) -> Result<Features> {
        let indices = self.model.code_indices(codes, tokens, &self.device)?;
        let latent = self.model.latent_from_codes(&indices, 1);
        Ok(self.to_features(self.model.decode(latent))?.remove(0))
    }
}

impl VqVaeBundle {
    /// Joints of each window of a decoder input `[batch, latent_dim, tokens]`.
    pub fn decode_latent_joints(&self, latent: Tensor<3>) -> Result<Vec<crate::motion::JointSequence>> {
        self.to_features(self.model.decode(latent))?
            .iter()
            .map(|f| crate::motion::representation::recover_joints(f, crate::motion::window::MOTION_FPS))
            .collect()
    }

    /// Joints of one window from its codes: decode, then HumanML3D's recovery.
    pub fn decode_joints(&self, codes: &[u32], tokens: usize) -> Result<crate::motion::JointSequence> {
        let features = self.decode_codes(codes, tokens)?;
        crate::motion::representation::recover_joints(&features, crate::motion::window::MOTION_FPS)
    }
}
