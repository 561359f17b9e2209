//! ChatML prompts (SmolLM2-Instruct's chat template) whose turns may hold embeddings as well as
//! words: the motion tokens stand in the user's turn, before the instruction.

use candle_core::Tensor;

/// A run of a prompt: words to tokenize and embed, or embeddings given as they are
/// (`positions x width`).
#[derive(Clone, Debug)]
pub enum Segment {
    Text(String),
    Embeddings(Tensor),
}

/// The system turn SmolLM2's chat template writes when none is given.
pub const DEFAULT_SYSTEM: &str = "You are a helpful AI assistant named SmolLM, trained by Hugging Face";

/// A system turn and a user turn, and the opening of the assistant's turn for the model to write.
pub fn chat_prompt(system: &str, user: Vec<Segment>) -> Vec<Segment> {
    let mut segments = vec![Segment::Text(format!("<|im_start|>system\n{system}<|im_end|>\n"))];
    segments.extend(user_turn(user));
    segments
}

/// A user turn alone, and the opening of the assistant's turn.
pub fn user_turn(user: Vec<Segment>) -> Vec<Segment> {
    let mut segments = vec![Segment::Text("<|im_start|>user\n".into())];
    segments.extend(user);
    segments.push(Segment::Text("<|im_end|>\n<|im_start|>assistant\n".into()));
    segments
}
