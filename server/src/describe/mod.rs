//! Descriptions of motion from its codes (the paper's understanding half), served:
//!
//! - `POST /api/describe` `{"windows": [[codes], ...], "stream": false, "maxTokens": 40,
//!   "minTokens": 0}` (`minTokens`: the turn may not close sooner, for timing a fixed length): the
//!   codes of 1 to [`MOST_WINDOWS`] consecutive windows as the capture gives them
//!   (`codes[part * tokens + token]`, 96 a window), so no sensor data leaves the device. Answers
//!   `{text, facts, model, ms, tokens, stop, feature}` (`feature`: [`crate::text`]); with `"stream": true`, server-sent events: a
//!   `token` event `{"text": piece}` per piece of text, then `done` with the whole answer (or
//!   `error`).
//! - `POST /v1/chat/completions`: SmolLM2 itself, OpenAI-compatible, streaming or not (the local
//!   backend only), so that another server can use this one as its `--base-url`.
//!
//! Bounded: `--describe-workers` generations at a time, `--describe-queue` waiting, 429 with
//! Retry-After past that; each within `--describe-max-tokens` tokens and `--describe-timeout-s`
//! seconds. A stream whose reader leaves stops at its next piece of text.

mod openai;
mod routes;

use std::ops::ControlFlow;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use ego4o::motion::window::WINDOW_FRAMES;
use ego4o::prior::bundle::VqVaeBundle;
use ego4o::understanding::MotionFacts;
use ego4o_language::chat::{ChatRole, conversation};
use ego4o_language::describe::{DescriptionModel, facts_question};
use ego4o_language::generate::{Generation, GenerationOptions, Stop};
use serde::Serialize;
use tokio::sync::mpsc::UnboundedSender;

use crate::config::{DescribeBackend, ServerConfig};
use crate::gate::{Gate, NoWorker, Ticket, Turn};
use openai::OpenAiClient;

pub use routes::{chat_completions, describe};

pub use ego4o_language::describe::MOST_WINDOWS;

/// How long a refused client is told to wait.
const RETRY_AFTER: Duration = Duration::from_secs(2);

/// Whether this server describes, and with what.
pub enum Descriptions {
    Ready(Arc<Describer>),
    /// Why not, as `/api/describe` answers it (503).
    Unavailable(String),
}

impl Descriptions {
    /// The backend `config` names, loaded (a few seconds for the local one), or why it cannot be.
    pub fn load(config: &ServerConfig) -> Self {
        if config.describe_backend == DescribeBackend::Off {
            return Self::Unavailable("descriptions are off on this server (--describe-backend off)".into());
        }
        match Describer::load(config) {
            Ok(describer) => Self::Ready(Arc::new(describer)),
            Err(why) => Self::Unavailable(format!("descriptions are unavailable on this server: {why}")),
        }
    }

    /// The model that describes, if any.
    pub fn model_name(&self) -> Option<&str> {
        match self {
            Self::Ready(describer) => Some(&describer.model),
            Self::Unavailable(_) => None,
        }
    }
}

enum Backend {
    Local(DescriptionModel),
    OpenAi(OpenAiClient),
}

pub struct Describer {
    /// Decodes codes to joints for the facts; a lock, since one burn module is not run from two
    /// threads at once (a decode takes milliseconds).
    prior: Mutex<VqVaeBundle>,
    parts: usize,
    tokens: usize,
    backend: Backend,
    gate: Gate,
    max_tokens: usize,
    timeout: Duration,
    model: String,
}

/// One description, as `/api/describe` answers it.
#[derive(Clone, Debug, Serialize)]
pub struct Description {
    pub text: String,
    /// Measured from each window's decoded motion.
    pub facts: Vec<MotionFacts>,
    pub model: String,
    /// From admission to the answer, waiting included.
    pub ms: u64,
    pub tokens: usize,
    pub stop: &'static str,
    /// The text's feature for the capture's text token (`/api/embed-text`'s), null where this
    /// server has no text encoder.
    pub feature: Option<Vec<f32>>,
}

/// Why a request gets no description.
#[derive(Debug)]
pub enum DescribeError {
    /// The request itself is wrong (400).
    BadRequest(String),
    /// Every worker is busy and the queue is full (429).
    Busy,
    /// No worker came free before the request's time ran out (503).
    Waited(NoWorker, Duration),
    /// This backend cannot do it (503).
    Unsupported(String),
    /// The model or the other server failed (502 for the other server, 500 here).
    Upstream(String),
    Internal(String),
}

impl From<ego4o_language::Error> for DescribeError {
    fn from(error: ego4o_language::Error) -> Self {
        match error {
            ego4o_language::Error::Codes(_) | ego4o_language::Error::PromptTooLong { .. } => Self::BadRequest(error.to_string()),
            _ => Self::Internal(error.to_string()),
        }
    }
}

/// Sends each piece of generated text on, when the request streams; a stream whose reader left
/// stops the generation, which frees the worker for the next request.
fn forward(pieces: &Option<UnboundedSender<String>>) -> impl FnMut(&str) -> ControlFlow<()> + '_ {
    move |piece| match pieces {
        Some(pieces) if pieces.send(piece.to_string()).is_err() => ControlFlow::Break(()),
        _ => ControlFlow::Continue(()),
    }
}

impl Describer {
    pub fn model(&self) -> &str {
        &self.model
    }

    fn load(config: &ServerConfig) -> Result<Self, String> {
        let bytes = std::fs::read(&config.prior).map_err(|e| format!("{}: {e}", config.prior.display()))?;
        let prior = VqVaeBundle::from_bytes(&bytes).map_err(|e| format!("{}: {e}", config.prior.display()))?;
        let (parts, codebook_size, _) = prior.config.codebooks();
        let tokens = WINDOW_FRAMES / prior.config.downsampling();
        let (backend, model) = match config.describe_backend {
            DescribeBackend::OpenAi => {
                let base_url = config.base_url.as_deref().ok_or("--describe-backend openai needs --base-url")?;
                let client = OpenAiClient::new(base_url, config.model.clone())?;
                let model = format!("{} at {base_url} (facts as the prompt)", client.model());
                (Backend::OpenAi(client), model)
            }
            DescribeBackend::Local | DescribeBackend::Off => {
                let local = DescriptionModel::load(&config.language_model, &config.motion_embedding, parts, codebook_size).map_err(|e| format!("{e} (scripts/setup fetches the language model; train describe makes the motion embedding)"))?;
                let name = config.motion_embedding.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
                (Backend::Local(local), format!("SmolLM2-135M-Instruct with motion tokens ({name})"))
            }
        };
        Ok(Self {
            prior: Mutex::new(prior),
            parts,
            tokens,
            backend,
            gate: Gate::new(config.describe_workers, config.describe_queue),
            max_tokens: config.describe_max_tokens,
            timeout: config.describe_timeout(),
            model,
        })
    }

    /// Refuses windows that are not whole windows of codes before anything waits for a worker
    /// (the codebook range is checked where they are decoded).
    fn check(&self, windows: &[Vec<u32>]) -> Result<(), DescribeError> {
        if windows.is_empty() || windows.len() > MOST_WINDOWS {
            return Err(DescribeError::BadRequest(format!("{} windows given; a description reads 1 to {MOST_WINDOWS}", windows.len())));
        }
        let per_window = self.parts * self.tokens;
        if let Some((i, window)) = windows.iter().enumerate().find(|(_, w)| w.len() != per_window) {
            return Err(DescribeError::BadRequest(format!(
                "window {i} has {} codes; a window has {per_window} ({} parts x {} tokens, codes[part * {} + token])",
                window.len(),
                self.parts,
                self.tokens,
                self.tokens
            )));
        }
        Ok(())
    }

    fn tokens_allowed(&self, asked: Option<usize>) -> Result<usize, DescribeError> {
        match asked {
            Some(0) => Err(DescribeError::BadRequest("maxTokens must be at least 1".into())),
            Some(asked) => Ok(asked.min(self.max_tokens)),
            None => Ok(self.max_tokens),
        }
    }

    /// A description's token limits: at most `max` (within the server's), at least `min`.
    fn lengths_allowed(&self, max: Option<usize>, min: Option<usize>) -> Result<GenerationOptions, DescribeError> {
        let max_tokens = self.tokens_allowed(max)?;
        let min_tokens = min.unwrap_or(0);
        if min_tokens > max_tokens {
            return Err(DescribeError::BadRequest(format!("minTokens {min_tokens} is more than the {max_tokens} tokens allowed")));
        }
        Ok(GenerationOptions { min_tokens, ..GenerationOptions::within(max_tokens) })
    }

    fn admit(&self) -> Result<Ticket, DescribeError> {
        self.gate.admit().map_err(|_| DescribeError::Busy)
    }

    /// The facts of each window, decoding its codes (a code outside its codebook is refused).
    fn facts(&self, windows: &[Vec<u32>]) -> Result<Vec<MotionFacts>, DescribeError> {
        let prior = self.prior.lock().unwrap_or_else(PoisonError::into_inner);
        windows
            .iter()
            .enumerate()
            .map(|(i, codes)| {
                let joints = prior.decode_joints(codes, self.tokens).map_err(|e| DescribeError::BadRequest(format!("window {i}: {e}")))?;
                MotionFacts::measure(&joints).map_err(|e| DescribeError::Internal(format!("window {i}: {e}")))
            })
            .collect()
    }

    /// Describes `windows` (already checked) within `length`'s token limits (the other server of
    /// the OpenAI backend takes the upper one only; the deadline is this server's own) once a
    /// worker is free, sending pieces of text to `pieces` as they come.
    async fn describe(self: Arc<Self>, ticket: Ticket, windows: Vec<Vec<u32>>, length: GenerationOptions, pieces: Option<UnboundedSender<String>>) -> Result<Description, DescribeError> {
        let admitted = Instant::now();
        let deadline = admitted + self.timeout;
        let turn = self.wait_turn(ticket, deadline).await?;
        let describer = self.clone();
        let (facts, windows) = tokio::task::spawn_blocking(move || describer.facts(&windows).map(|facts| (facts, windows)))
            .await
            .map_err(|e| DescribeError::Internal(e.to_string()))??;
        let options = GenerationOptions { deadline: Some(deadline), ..length };
        let (text, tokens, stop) = match &self.backend {
            Backend::OpenAi(client) => {
                let question = facts_question(&facts.iter().map(MotionFacts::as_prompt).collect::<Vec<_>>());
                let completion = client.complete(question, length.max_tokens, deadline).await.map_err(DescribeError::Upstream)?;
                drop(turn);
                let _ = forward(&pieces)(&completion.text);
                (completion.text, completion.tokens, completion.stop)
            }
            Backend::Local(_) => {
                let describer = self.clone();
                tokio::task::spawn_blocking(move || {
                    let _turn = turn;
                    let generation = describer.local()?.describe(&windows, options, forward(&pieces))?;
                    Ok::<_, DescribeError>((generation.text, generation.tokens.len(), generation.stop))
                })
                .await
                .map_err(|e| DescribeError::Internal(e.to_string()))??
            }
        };
        let ms = admitted.elapsed().as_millis() as u64;
        Ok(Description { text: text.trim().to_string(), facts, model: self.model.clone(), ms, tokens, stop: stop.key(), feature: None })
    }

    /// A worker's turn, if one comes free by `deadline`.
    async fn wait_turn(&self, ticket: Ticket, deadline: Instant) -> Result<Turn, DescribeError> {
        self.gate.turn_by(ticket, deadline).await.map_err(|no_worker| DescribeError::Waited(no_worker, self.timeout))
    }

    fn local(&self) -> Result<&DescriptionModel, DescribeError> {
        match &self.backend {
            Backend::Local(local) => Ok(local),
            Backend::OpenAi(_) => Err(DescribeError::Unsupported("this server describes through another one (--describe-backend openai); ask that one".into())),
        }
    }

    /// SmolLM2's answer to a conversation (the local backend only).
    async fn chat(self: Arc<Self>, ticket: Ticket, turns: Vec<(ChatRole, String)>, max_tokens: usize, pieces: Option<UnboundedSender<String>>) -> Result<Generation, DescribeError> {
        self.local()?;
        let deadline = Instant::now() + self.timeout;
        let turn = self.wait_turn(ticket, deadline).await?;
        let options = GenerationOptions { deadline: Some(deadline), ..GenerationOptions::within(max_tokens) };
        tokio::task::spawn_blocking(move || {
            let _turn = turn;
            Ok(self.local()?.answer(&conversation(&turns), options, forward(&pieces))?)
        })
        .await
        .map_err(|e| DescribeError::Internal(e.to_string()))?
    }
}

/// The OpenAI `finish_reason` of a stop.
fn finish_reason(stop: Stop) -> &'static str {
    match stop {
        Stop::EndOfTurn => "stop",
        Stop::TokenLimit | Stop::Deadline | Stop::Cancelled => "length",
    }
}
