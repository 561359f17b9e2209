use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    /// The folder is not the model it should be: a file, tensor or key missing, a shape off.
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
    #[error("tokenizer: {0}")]
    Tokenizer(String),
    #[error("tensor: {0}")]
    Tensor(String),
    /// Text with nothing to embed.
    #[error("the text is empty")]
    EmptyText,
}

pub type Result<T> = std::result::Result<T, Error>;
