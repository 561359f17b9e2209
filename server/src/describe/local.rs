//! Descriptions made in this process: the motion embedding's features of the codes before the
//! question, through SmolLM2 (the `motion_tokens` route of `eval describe`), and SmolLM2 as a
//! plain chat model for `/v1/chat/completions`.

use std::path::Path;

use ego4o_language::chat::{ChatRole, conversation};
use ego4o_language::describe::motion_prompt;
use ego4o_language::generate::{Generation, GenerationOptions, generate};
use ego4o_language::model::{LanguageModel, Precision};
use ego4o_language::motion_embedding::{MotionEmbedding, MotionEmbeddingConfig};
use ego4o_language::tokenizer::ChatTokenizer;

pub struct LocalModel {
    language: LanguageModel,
    tokenizer: ChatTokenizer,
    embedding: MotionEmbedding,
}

impl LocalModel {
    /// The language model's GGUF and the motion embedding trained for a prior of `parts`
    /// codebooks of `codebook_size` codes.
    pub fn load(language_model: &Path, motion_embedding: &Path, parts: usize, codebook_size: usize) -> ego4o_language::Result<Self> {
        let language = LanguageModel::load(language_model, Precision::Quantized)?;
        let tokenizer = ChatTokenizer::load(language_model)?;
        let config = MotionEmbeddingConfig { parts, codebook_size, width: language.config().width };
        let embedding = MotionEmbedding::load(motion_embedding, config)?;
        Ok(Self { language, tokenizer, embedding })
    }

    pub fn describe(&self, windows: &[Vec<u32>], options: GenerationOptions, on_text: impl FnMut(&str)) -> ego4o_language::Result<Generation> {
        generate(&self.language, &self.tokenizer, &motion_prompt(&self.embedding, windows)?, options, on_text)
    }

    pub fn chat(&self, turns: &[(ChatRole, String)], options: GenerationOptions, on_text: impl FnMut(&str)) -> ego4o_language::Result<Generation> {
        generate(&self.language, &self.tokenizer, &conversation(turns), options, on_text)
    }
}
