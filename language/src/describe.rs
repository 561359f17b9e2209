//! The motion-description prompt (the paper's instruction `[A, R, X_q]`: motion features, then a
//! question) and the teacher-forced loss that trains the motion embedding on it.

use std::ops::ControlFlow;
use std::path::Path;

use candle_core::{D, Tensor};

use crate::chat::{Segment, user_turn};
use crate::generate::{Generation, GenerationOptions, embed_prompt, generate_from};
use crate::model::{Cache, LanguageModel, Precision};
use crate::motion_embedding::{MotionEmbedding, MotionEmbeddingConfig, read_weights};
use crate::tokenizer::ChatTokenizer;
use crate::{Error, Result};

/// The token limit of a description in the lab's evaluations, benchmark and checkpoint choice
/// (descriptions close their turn after about 13).
pub const DESCRIPTION_TOKENS: usize = 40;

/// Questions asking for a description; training draws among them, inference asks the first.
pub const QUESTIONS: &[&str] = &["Describe the motion.", "What is the person doing?", "Describe what this person does.", "How is the person moving?"];

/// A user turn holding the motion features (`token_times x width`) and a question, then the
/// opening of the assistant's turn. No system turn: the model is tuned to this prompt, and the
/// words saved are positions saved in every training step.
pub fn describe_prompt(motion: Tensor, question: &str) -> Vec<Segment> {
    user_turn(vec![Segment::Embeddings(motion), Segment::Text(format!("\n{question}"))])
}

/// Most consecutive windows one description reads (12.8 s of motion).
pub const MOST_WINDOWS: usize = 4;

/// What a description is asked from: the motion features of consecutive windows of codes
/// (`codes[part * token_times + token]` each), in order, and the first question. The motion
/// embedding learnt from single windows; several windows' features simply follow each other.
pub fn motion_prompt(embedding: &MotionEmbedding, windows: &[Vec<u32>]) -> Result<Vec<Segment>> {
    let features = windows.iter().map(|codes| embedding.forward(codes)).collect::<Result<Vec<_>>>()?;
    if features.is_empty() {
        return Err(Error::Codes("no windows".into()));
    }
    Ok(describe_prompt(Tensor::cat(&features, 0)?, QUESTIONS[0]))
}

/// What descriptions are made with: SmolLM2 (quantised), its tokenizer and the motion embedding
/// E_M trained for a prior's codebooks. The server's endpoint and the lab's evaluations and
/// training describe through this one.
pub struct DescriptionModel {
    language: LanguageModel,
    tokenizer: ChatTokenizer,
    embedding: MotionEmbedding,
}

impl DescriptionModel {
    /// The language model's GGUF and the motion embedding trained for a prior of `parts`
    /// codebooks of `codebook_size` codes (with the language model's adapters, if the file
    /// holds them: stage 2).
    pub fn load(language_model: &Path, motion_embedding: &Path, parts: usize, codebook_size: usize) -> Result<Self> {
        let mut language = LanguageModel::load(language_model, Precision::Quantized)?;
        let tokenizer = ChatTokenizer::load(language_model)?;
        let tensors = read_weights(motion_embedding)?;
        let embedding = MotionEmbedding::from_tensors(&tensors, MotionEmbeddingConfig { parts, codebook_size, width: language.config().width }, motion_embedding)?;
        language.load_adapters(&tensors)?;
        Ok(Self { language, tokenizer, embedding })
    }

    /// A description of consecutive windows of codes ([`motion_prompt`]), streamed to `on_text`
    /// until it breaks ([`generate_from`]).
    pub fn describe(&self, windows: &[Vec<u32>], options: GenerationOptions, on_text: impl FnMut(&str) -> ControlFlow<()>) -> Result<Generation> {
        generate_from(&self.language, &self.tokenizer, &motion_prompt(&self.embedding, windows)?, options, Cache::default(), on_text)
    }

    /// SmolLM2's answer to any prompt (a conversation, a question without motion), as the file
    /// has it: the adapters tuned to motion are left out.
    pub fn answer(&self, segments: &[Segment], options: GenerationOptions, on_text: impl FnMut(&str) -> ControlFlow<()>) -> Result<Generation> {
        generate_from(&self.language, &self.tokenizer, segments, options, Cache::without_adapters(), on_text)
    }
}

/// Seconds of motion in one window of codes (64 frames at 20 fps).
const WINDOW_SECONDS: &str = "3.2";

/// The facts-as-prompt question, the route any language model can take (no motion tokens): the
/// facts measured from each window, in order, as `MotionFacts::as_prompt` writes them.
pub fn facts_question(window_facts: &[String]) -> String {
    let facts = match window_facts {
        [one] => format!("Facts measured from a person's motion over {WINDOW_SECONDS} seconds: {one}."),
        many => {
            let listed: Vec<String> = many.iter().enumerate().map(|(i, facts)| format!("({}) {facts}", i + 1)).collect();
            format!("Facts measured from a person's motion, {WINDOW_SECONDS} seconds at a time: {}.", listed.join("; "))
        }
    };
    format!("{facts} Describe the motion in one sentence, starting with \"A person\".")
}

/// One training example: a prompt and the answer it should get.
pub struct Example {
    pub prompt: Vec<Segment>,
    pub answer: String,
}

/// Mean cross-entropy (nats per token) of the answers, and their end of turn, given their
/// prompts, read as one right-padded batch. Gradients reach whatever the prompts' embeddings
/// came from.
pub fn answer_loss(model: &LanguageModel, tokenizer: &ChatTokenizer, examples: &[Example]) -> Result<Tensor> {
    let mut inputs = Vec::with_capacity(examples.len());
    // Per example: (row of its first prediction, the tokens predicted).
    let mut predicted = Vec::with_capacity(examples.len());
    for example in examples {
        let prompt = embed_prompt(model, tokenizer, &example.prompt)?.squeeze(0)?;
        let mut answer = tokenizer.encode(&example.answer)?;
        answer.push(tokenizer.turn_end());
        // The answer's tokens are read in but the last, which only is predicted.
        let read = model.embed(&answer[..answer.len() - 1])?;
        let first = prompt.dim(0)? - 1;
        inputs.push(Tensor::cat(&[&prompt, &read], 0)?);
        predicted.push((first, answer));
    }
    let longest = inputs.iter().map(|t| t.dim(0)).collect::<candle_core::Result<Vec<_>>>()?.into_iter().max().ok_or_else(|| Error::Codes("no examples".into()))?;
    let pad = model.embed(&[tokenizer.turn_end()])?;
    let padded = inputs
        .iter()
        .map(|input| {
            let missing = longest - input.dim(0)?;
            Ok(if missing == 0 { input.clone() } else { Tensor::cat(&[input, &pad.repeat((missing, 1))?], 0)? })
        })
        .collect::<Result<Vec<_>>>()?;
    let batch = Tensor::stack(&padded, 0)?;
    let hidden = model.hidden(&batch, &mut Cache::default())?;
    let width = model.config().width;
    let flat = hidden.reshape((examples.len() * longest, width))?;
    let rows: Vec<u32> = predicted.iter().enumerate().flat_map(|(b, (first, answer))| (0..answer.len()).map(move |k| (b * longest + first + k) as u32)).collect();
    let targets: Vec<u32> = predicted.iter().flat_map(|(_, answer)| answer.iter().copied()).collect();
    let device = model.device();
    let logits = model.logits(&flat.index_select(&Tensor::new(rows, device)?, 0)?)?;
    let log_probabilities = log_softmax(&logits)?;
    let picked = log_probabilities.gather(&Tensor::new(targets, device)?.unsqueeze(1)?, 1)?;
    Ok(picked.mean_all()?.neg()?)
}

/// Log-softmax over the last axis from plain operations (gradients pass through).
fn log_softmax(x: &Tensor) -> Result<Tensor> {
    let shifted = x.broadcast_sub(&x.max_keepdim(D::Minus1)?)?;
    Ok(shifted.broadcast_sub(&shifted.exp()?.sum_keepdim(D::Minus1)?.log()?)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_facts_question_lists_each_windows_facts_in_order() {
        assert_eq!(
            facts_question(&["travels: stays in place".into()]),
            "Facts measured from a person's motion over 3.2 seconds: travels: stays in place. Describe the motion in one sentence, starting with \"A person\"."
        );
        let two = facts_question(&["travels: walking".into(), "turns: 90 degrees left".into()]);
        assert!(two.starts_with("Facts measured from a person's motion, 3.2 seconds at a time: (1) travels: walking; (2) turns: 90 degrees left."), "{two}");
    }
}
