//! The model's shape, read from the GGUF file's `llama.*` metadata (SmolLM2-135M: 30 blocks, 576
//! wide, 9 query heads over 3 key-value heads of 64, feed-forward 1,536, RoPE base 100,000).

use std::path::Path;

use candle_core::quantized::gguf_file::Content;

use crate::{Error, Result, gguf};

#[derive(Clone, Debug, PartialEq)]
pub struct LlamaConfig {
    pub blocks: usize,
    pub width: usize,
    pub feed_forward: usize,
    pub heads: usize,
    pub kv_heads: usize,
    pub rope_base: f32,
    pub norm_epsilon: f64,
    pub context: usize,
}

impl LlamaConfig {
    pub fn head_width(&self) -> usize {
        self.width / self.heads
    }

    pub(crate) fn from_header(content: &Content, path: &Path) -> Result<Self> {
        let format = |message: String| Error::Format { path: path.to_path_buf(), message };
        let architecture = gguf::metadata(content, "general.architecture", path)?.to_string().map_err(|_| format("general.architecture is not a string".into()))?;
        if architecture != "llama" {
            return Err(format(format!("architecture {architecture:?}; this forward is llama's")));
        }
        let number = |key: &str| -> Result<usize> {
            let value = gguf::metadata(content, key, path)?;
            value.to_u32().map(|v| v as usize).or_else(|_| value.to_u64().map(|v| v as usize)).map_err(|_| format(format!("{key} is not an integer")))
        };
        let real = |key: &str| -> Result<f32> { gguf::metadata(content, key, path)?.to_f32().map_err(|_| format(format!("{key} is not a number"))) };
        let config = Self {
            blocks: number("llama.block_count")?,
            width: number("llama.embedding_length")?,
            feed_forward: number("llama.feed_forward_length")?,
            heads: number("llama.attention.head_count")?,
            kv_heads: number("llama.attention.head_count_kv")?,
            rope_base: real("llama.rope.freq_base").unwrap_or(10_000.0),
            norm_epsilon: real("llama.attention.layer_norm_rms_epsilon")? as f64,
            context: number("llama.context_length")?,
        };
        if config.heads == 0 || config.kv_heads == 0 || !config.width.is_multiple_of(config.heads) || !config.heads.is_multiple_of(config.kv_heads) || !config.head_width().is_multiple_of(2) {
            return Err(format(format!("{} heads over {} key-value heads do not divide width {}", config.heads, config.kv_heads, config.width)));
        }
        Ok(config)
    }
}
