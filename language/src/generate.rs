//! Greedy generation from a prompt of segments, streamed piece by piece, with a token limit and a
//! deadline.

use std::ops::ControlFlow;
use std::time::Instant;

use candle_core::{D, Tensor};

use crate::chat::Segment;
use crate::model::{Cache, LanguageModel};
use crate::tokenizer::ChatTokenizer;
use crate::{Error, Result};

#[derive(Clone, Copy, Debug)]
pub struct GenerationOptions {
    pub max_tokens: usize,
    /// The model may not close its turn before this many tokens (a benchmark's fixed length).
    pub min_tokens: usize,
    /// Stop once this instant has passed (checked before each token).
    pub deadline: Option<Instant>,
}

impl GenerationOptions {
    /// At most `max_tokens`, closed whenever the model closes its turn, no deadline.
    pub const fn within(max_tokens: usize) -> Self {
        Self { max_tokens, min_tokens: 0, deadline: None }
    }
}

/// Why generation stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// The model closed its turn.
    EndOfTurn,
    TokenLimit,
    Deadline,
    /// Whoever read the pieces stopped reading ([`generate_from`]).
    Cancelled,
}

impl Stop {
    /// Its name in reports and answers.
    pub fn key(self) -> &'static str {
        match self {
            Stop::EndOfTurn => "end_of_turn",
            Stop::TokenLimit => "token_limit",
            Stop::Deadline => "deadline",
            Stop::Cancelled => "cancelled",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Generation {
    pub text: String,
    pub tokens: Vec<u32>,
    pub stop: Stop,
    /// Positions the prompt took (words and embeddings).
    pub prompt_positions: usize,
}

/// A reader of pieces that never stops the generation (for [`generate_from`] and the callers
/// of [`crate::describe::DescriptionModel`] that read every piece or none).
pub fn keep_reading(_: &str) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

/// The prompt's segments as one input, `1 x positions x width`.
pub fn embed_prompt(model: &LanguageModel, tokenizer: &ChatTokenizer, segments: &[Segment]) -> Result<Tensor> {
    let width = model.config().width;
    let parts = segments
        .iter()
        .map(|segment| match segment {
            Segment::Text(text) => model.embed(&tokenizer.encode(text)?),
            Segment::Embeddings(embeddings) => match embeddings.dims() {
                [_, w] if *w == width => Ok(embeddings.to_device(model.device())?),
                dims => Err(Error::EmbeddingWidth { got: dims.last().copied().unwrap_or(0), expected: width }),
            },
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Tensor::cat(&parts, 0)?.unsqueeze(0)?)
}

/// Writes the model's answer to `segments` greedily, handing each new piece of text to `on_text`
/// as soon as it is whole (a character split over tokens waits for its last byte).
pub fn generate(model: &LanguageModel, tokenizer: &ChatTokenizer, segments: &[Segment], options: GenerationOptions, mut on_text: impl FnMut(&str)) -> Result<Generation> {
    generate_from(model, tokenizer, segments, options, Cache::default(), |piece| {
        on_text(piece);
        ControlFlow::Continue(())
    })
}

/// [`generate`] into a given empty cache (one that reads without the adapters, say), to a reader
/// that can stop it: a generation whose reader left ends there ([`Stop::Cancelled`]) rather than
/// running to its limits.
pub fn generate_from(model: &LanguageModel, tokenizer: &ChatTokenizer, segments: &[Segment], options: GenerationOptions, mut cache: Cache, mut on_text: impl FnMut(&str) -> ControlFlow<()>) -> Result<Generation> {
    let prompt = embed_prompt(model, tokenizer, segments)?;
    let prompt_positions = prompt.dim(1)?;
    let mut input = prompt;
    let (mut tokens, mut text) = (Vec::new(), String::new());
    let stop = loop {
        if tokens.len() >= options.max_tokens {
            break Stop::TokenLimit;
        }
        if options.deadline.is_some_and(|deadline| Instant::now() >= deadline) {
            break Stop::Deadline;
        }
        let hidden = model.hidden(&input, &mut cache)?;
        let last = hidden.narrow(1, hidden.dim(1)? - 1, 1)?;
        let mut logits = model.logits(&last)?.flatten_all()?;
        if tokens.len() < options.min_tokens {
            logits = logits.slice_assign(&[tokenizer.turn_end() as usize..tokenizer.turn_end() as usize + 1], &Tensor::new(&[f32::NEG_INFINITY], logits.device())?)?;
        }
        let next = logits.argmax(D::Minus1)?.to_scalar::<u32>()?;
        if next == tokenizer.turn_end() {
            break Stop::EndOfTurn;
        }
        tokens.push(next);
        let decoded = tokenizer.decode(&tokens)?;
        if !decoded.ends_with('\u{fffd}') && decoded.len() > text.len() && decoded.starts_with(&text) {
            let wanted = on_text(&decoded[text.len()..]);
            text = decoded;
            if wanted.is_break() {
                break Stop::Cancelled;
            }
        }
        input = model.embed(&[next])?.unsqueeze(0)?;
    };
    // What a split character or a cleaned-up decode left unsent.
    let decoded = tokenizer.decode(&tokens)?;
    if stop != Stop::Cancelled && decoded.len() > text.len() && decoded.starts_with(&text) {
        let _ = on_text(&decoded[text.len()..]);
    }
    Ok(Generation { text: decoded, tokens, stop, prompt_positions })
}
