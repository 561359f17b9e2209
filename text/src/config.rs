//! The BERT configuration a MiniLM folder carries in its `config.json` (Hugging Face's field names).

use std::path::Path;

use serde::Deserialize;

use crate::{Error, Result};

#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct MiniLmConfig {
    pub vocab_size: usize,
    pub hidden_size: usize,
    pub num_hidden_layers: usize,
    pub num_attention_heads: usize,
    pub intermediate_size: usize,
    pub max_position_embeddings: usize,
    pub type_vocab_size: usize,
    pub layer_norm_eps: f64,
    pub hidden_act: String,
}

impl MiniLmConfig {
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
        let config: Self = serde_json::from_str(&text).map_err(|e| Error::Format { path: path.to_path_buf(), message: e.to_string() })?;
        // The forward knows the exact (erf) GELU of BERT and heads that split the width evenly.
        if config.hidden_act != "gelu" {
            return Err(Error::Format { path: path.to_path_buf(), message: format!("activation {:?}; this model knows \"gelu\"", config.hidden_act) });
        }
        if config.num_attention_heads == 0 || !config.hidden_size.is_multiple_of(config.num_attention_heads) {
            return Err(Error::Format { path: path.to_path_buf(), message: format!("{} heads do not split a width of {}", config.num_attention_heads, config.hidden_size) });
        }
        Ok(config)
    }

    pub fn head_width(&self) -> usize {
        self.hidden_size / self.num_attention_heads
    }
}
