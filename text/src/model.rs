//! MiniLM (BERT-shaped, six layers of width 384), loaded from the Hugging Face safetensors through
//! burn's store.

use std::path::Path;

use burn::prelude::*;
use burn_store::{ModuleSnapshot, PyTorchToBurnAdapter, SafetensorsStore};

use crate::config::MiniLmConfig;
use crate::embeddings::Embeddings;
use crate::layer::Layer;
use crate::{Error, Result};

/// Added to the attention scores of padding: softmax gives them exactly zero weight in f32.
const PADDING_BIAS: f32 = -1e9;

#[derive(Module, Debug)]
pub struct MiniLm {
    embeddings: Embeddings,
    layers: Vec<Layer>,
}

impl MiniLm {
    pub fn new(config: &MiniLmConfig, device: &Device) -> Self {
        Self {
            embeddings: Embeddings::new(config, device),
            layers: (0..config.num_hidden_layers).map(|_| Layer::new(config, device)).collect(),
        }
    }

    /// The weights of `path` into a model of `config`: every parameter must be found (the file's
    /// pooler and position ids are not used).
    pub fn load(config: &MiniLmConfig, path: &Path, device: &Device) -> Result<Self> {
        let mut model = Self::new(config, device);
        // Hugging Face's names onto this module's: `self` is a Rust keyword, the rest is style.
        let mut store = SafetensorsStore::from_file(path)
            .with_from_adapter(PyTorchToBurnAdapter)
            .with_key_remapping(r"^encoder\.layer\.", "layers.")
            .with_key_remapping(r"\.attention\.self\.", ".attention.self_attention.")
            .with_key_remapping(r"\.intermediate\.dense\.", ".intermediate.")
            .with_key_remapping(r"LayerNorm", "layer_norm");
        let format = |message: String| Error::Format { path: path.to_path_buf(), message };
        let applied = model.load_from(&mut store).map_err(|e| format(e.to_string()))?;
        if !applied.missing.is_empty() || !applied.errors.is_empty() {
            return Err(format(format!("weights do not fit the model: {applied}")));
        }
        Ok(model)
    }

    /// `ids`: [batch, positions]; `present`: [batch, positions], 1 for a token, 0 for padding.
    /// Gives the last layer's hidden states, [batch, positions, width].
    pub fn forward(&self, ids: Tensor<2, Int>, present: Tensor<2>) -> Tensor<3> {
        let padding_bias = ((present.neg() + 1.0) * PADDING_BIAS).unsqueeze_dims::<4>(&[1, 2]);
        self.layers.iter().fold(self.embeddings.forward(ids), |hidden, layer| layer.forward(hidden, padding_bias.clone()))
    }
}
