//! The language model of the understanding half (the paper's multi-modal LLM): SmolLM2-135M-Instruct
//! read from its GGUF file, run by candle. The forward takes input embeddings rather than token
//! ids, so the motion embedding's outputs can stand before the words of a prompt; everything else
//! (tokenizer, chat format, generation) is the model's own.

pub mod adapter;
mod attention;
mod block;
pub mod chat;
pub mod config;
pub mod describe;
mod error;
mod feed_forward;
pub mod generate;
mod gguf;
pub mod model;
pub mod motion_embedding;
mod norm;
mod projection;
mod rope;
pub mod tokenizer;

pub use error::{Error, Result};

/// Where scripts/fetch-language-model unpacks SmolLM2, from the repository root.
pub const DEFAULT_MODEL: &str = "models/SmolLM2-135M-Instruct.Q4_1.gguf";
