use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    /// The file is not the language model it should be: a key or tensor missing, a shape off.
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
    #[error("tokenizer: {0}")]
    Tokenizer(String),
    /// A prompt (with its prefix) longer than the context the model was trained for.
    #[error("the prompt is {tokens} positions long; the model reads at most {limit}")]
    PromptTooLong { tokens: usize, limit: usize },
    /// An input embedding whose width is not the model's.
    #[error("input embeddings are {got} wide; the model's are {expected}")]
    EmbeddingWidth { got: usize, expected: usize },
    /// Motion codes that are not whole token times, or outside their codebook.
    #[error("motion codes: {0}")]
    Codes(String),
    /// Adapter weights that do not fit the model.
    #[error("adapters: {0}")]
    Adapter(String),
    #[error(transparent)]
    Tensor(#[from] candle_core::Error),
}

pub type Result<T> = std::result::Result<T, Error>;
