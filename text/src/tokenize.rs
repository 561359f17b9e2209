//! MiniLM's WordPiece tokenizer, from the model's own `tokenizer.json` (lower-cased, `[CLS]` ..
//! `[SEP]` around each text).

use std::path::Path;

use tokenizers::{Tokenizer, TruncationParams};

use crate::{Error, Result};

/// sentence-transformers reads at most this many tokens of a text (`sentence_bert_config.json`).
pub const MOST_TOKENS: usize = 256;

#[derive(Debug)]
pub struct WordPieces {
    inner: Tokenizer,
}

impl WordPieces {
    pub fn load(path: &Path) -> Result<Self> {
        let mut inner = Tokenizer::from_file(path).map_err(|e| Error::Format { path: path.to_path_buf(), message: e.to_string() })?;
        // The file pads every text to 128; the model masks padding itself, per batch.
        inner.with_padding(None);
        inner
            .with_truncation(Some(TruncationParams { max_length: MOST_TOKENS, ..Default::default() }))
            .map_err(|e| Error::Tokenizer(e.to_string()))?;
        Ok(Self { inner })
    }

    /// The ids of `text` with `[CLS]` first and `[SEP]` last.
    pub fn encode(&self, text: &str) -> Result<Vec<u32>> {
        if text.trim().is_empty() {
            return Err(Error::EmptyText);
        }
        let encoding = self.inner.encode(text, true).map_err(|e| Error::Tokenizer(e.to_string()))?;
        Ok(encoding.get_ids().to_vec())
    }

    /// Every piece, in id order.
    pub fn vocabulary(&self) -> Vec<String> {
        let mut pieces: Vec<(String, u32)> = self.inner.get_vocab(true).into_iter().collect();
        pieces.sort_unstable_by_key(|(_, id)| *id);
        pieces.into_iter().map(|(piece, _)| piece).collect()
    }
}
