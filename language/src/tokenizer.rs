//! SmolLM2's tokenizer, built from the GGUF file's `tokenizer.ggml.*` metadata: GPT-2-style
//! byte-level BPE, with the `smollm` pre-tokenizer (each digit its own piece, no space added
//! before the text) and the control tokens (`<|im_start|>`, `<|im_end|>`, ...) kept whole.

use std::path::Path;

use candle_core::quantized::gguf_file::{Content, Value};
use tokenizers::models::bpe::{BPE, Vocab};
use tokenizers::pre_tokenizers::byte_level::ByteLevel;
use tokenizers::pre_tokenizers::digits::Digits;
use tokenizers::pre_tokenizers::sequence::Sequence;
use tokenizers::{AddedToken, PreTokenizerWrapper, Tokenizer};

use crate::{Error, Result, gguf};

/// GGUF's token type of a control token (llama.cpp's `LLAMA_TOKEN_TYPE_CONTROL`).
const CONTROL_TOKEN: u32 = 3;

#[derive(Debug)]
pub struct ChatTokenizer {
    inner: Tokenizer,
    /// `<|im_start|>`: opens a turn.
    turn_start: u32,
    /// `<|im_end|>`: closes a turn; the model's end of text.
    turn_end: u32,
}

impl ChatTokenizer {
    pub fn load(path: &Path) -> Result<Self> {
        let (content, _) = gguf::open(path)?;
        Self::from_header(&content, path)
    }

    pub(crate) fn from_header(content: &Content, path: &Path) -> Result<Self> {
        let format = |message: String| Error::Format { path: path.to_path_buf(), message };
        let strings = |key: &str| -> Result<Vec<String>> {
            let Value::Array(values) = gguf::metadata(content, key, path)? else { return Err(format(format!("{key} is not an array"))) };
            values.iter().map(|v| v.to_string().cloned().map_err(|_| format(format!("{key} holds a value that is not a string")))).collect()
        };
        let kind = gguf::metadata(content, "tokenizer.ggml.model", path)?.to_string().map_err(|_| format("tokenizer.ggml.model is not a string".into()))?;
        let pre = gguf::metadata(content, "tokenizer.ggml.pre", path)?.to_string().map_err(|_| format("tokenizer.ggml.pre is not a string".into()))?;
        if kind != "gpt2" || pre != "smollm" {
            return Err(format(format!("tokenizer {kind:?} with pre-tokenizer {pre:?}; this reader knows SmolLM2's (\"gpt2\", \"smollm\")")));
        }
        let tokens = strings("tokenizer.ggml.tokens")?;
        let merges = strings("tokenizer.ggml.merges")?
            .into_iter()
            .map(|merge| merge.split_once(' ').map(|(a, b)| (a.to_string(), b.to_string())).ok_or_else(|| format(format!("merge {merge:?} is not two pieces"))))
            .collect::<Result<Vec<_>>>()?;
        let vocabulary: Vocab = tokens.iter().enumerate().map(|(id, token)| (token.clone(), id as u32)).collect();
        let model = BPE::builder().vocab_and_merges(vocabulary, merges).build().map_err(|e| Error::Tokenizer(e.to_string()))?;
        let mut inner = Tokenizer::new(model);
        let pieces: Vec<PreTokenizerWrapper> = vec![Digits::new(true).into(), ByteLevel::new(false, true, true).into()];
        inner.with_pre_tokenizer(Some(Sequence::new(pieces)));
        inner.with_decoder(Some(ByteLevel::default()));
        let Value::Array(types) = gguf::metadata(content, "tokenizer.ggml.token_type", path)? else { return Err(format("tokenizer.ggml.token_type is not an array".into())) };
        let control: Vec<AddedToken> = types
            .iter()
            .zip(&tokens)
            .filter(|(kind, _)| kind.to_i32().is_ok_and(|k| k as u32 == CONTROL_TOKEN) || kind.to_u32().is_ok_and(|k| k == CONTROL_TOKEN))
            .map(|(_, token)| AddedToken::from(token.clone(), true))
            .collect();
        inner.add_special_tokens(control).map_err(|e| Error::Tokenizer(e.to_string()))?;
        let id = |token: &str| inner.token_to_id(token).ok_or_else(|| format(format!("no {token} token")));
        let (turn_start, turn_end) = (id("<|im_start|>")?, id("<|im_end|>")?);
        Ok(Self { inner, turn_start, turn_end })
    }

    /// Tokens of `text`; control tokens written in it (`<|im_end|>`) become those tokens.
    pub fn encode(&self, text: &str) -> Result<Vec<u32>> {
        Ok(self.inner.encode(text, false).map_err(|e| Error::Tokenizer(e.to_string()))?.get_ids().to_vec())
    }

    /// The text of `tokens`, control tokens left out.
    pub fn decode(&self, tokens: &[u32]) -> Result<String> {
        self.inner.decode(tokens, true).map_err(|e| Error::Tokenizer(e.to_string()))
    }

    pub fn turn_start(&self) -> u32 {
        self.turn_start
    }

    pub fn turn_end(&self) -> u32 {
        self.turn_end
    }

    pub fn vocabulary_size(&self) -> usize {
        self.inner.get_vocab_size(true)
    }
}
