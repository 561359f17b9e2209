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

/// Who speaks a turn of a conversation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChatRole {
    System,
    User,
    Assistant,
}

impl ChatRole {
    fn opening(self) -> &'static str {
        match self {
            ChatRole::System => "<|im_start|>system\n",
            ChatRole::User => "<|im_start|>user\n",
            ChatRole::Assistant => "<|im_start|>assistant\n",
        }
    }
}

const TURN_END: &str = "<|im_end|>\n";

fn text_turn(role: ChatRole, text: &str) -> String {
    format!("{}{text}{TURN_END}", role.opening())
}

/// A system turn and a user turn, and the opening of the assistant's turn for the model to write.
pub fn chat_prompt(system: &str, user: Vec<Segment>) -> Vec<Segment> {
    let mut segments = vec![Segment::Text(text_turn(ChatRole::System, system))];
    segments.extend(user_turn(user));
    segments
}

/// A user turn alone, and the opening of the assistant's turn.
pub fn user_turn(user: Vec<Segment>) -> Vec<Segment> {
    let mut segments = vec![Segment::Text(ChatRole::User.opening().into())];
    segments.extend(user);
    segments.push(Segment::Text(format!("{TURN_END}{}", ChatRole::Assistant.opening())));
    segments
}

/// A conversation of text turns, and the opening of the assistant's turn; SmolLM2's default
/// system turn comes first when the conversation has none, as its chat template writes it.
pub fn conversation(turns: &[(ChatRole, String)]) -> Vec<Segment> {
    let mut text = String::new();
    if turns.first().is_none_or(|(role, _)| *role != ChatRole::System) {
        text.push_str(&text_turn(ChatRole::System, DEFAULT_SYSTEM));
    }
    for (role, content) in turns {
        text.push_str(&text_turn(*role, content));
    }
    text.push_str(ChatRole::Assistant.opening());
    vec![Segment::Text(text)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(segments: &[Segment]) -> String {
        segments.iter().map(|s| if let Segment::Text(t) = s { t.as_str() } else { "<embeddings>" }).collect()
    }

    #[test]
    fn a_conversation_is_chatml_with_smollm2s_system_turn_unless_it_brings_one() {
        let asked = conversation(&[(ChatRole::User, "Hi".into())]);
        assert_eq!(text(&asked), format!("<|im_start|>system\n{DEFAULT_SYSTEM}<|im_end|>\n<|im_start|>user\nHi<|im_end|>\n<|im_start|>assistant\n"));
        assert_eq!(text(&asked), text(&chat_prompt(DEFAULT_SYSTEM, vec![Segment::Text("Hi".into())])));
        let own = conversation(&[(ChatRole::System, "Be brief.".into()), (ChatRole::User, "Hi".into()), (ChatRole::Assistant, "Hello.".into()), (ChatRole::User, "Bye".into())]);
        assert_eq!(
            text(&own),
            "<|im_start|>system\nBe brief.<|im_end|>\n<|im_start|>user\nHi<|im_end|>\n<|im_start|>assistant\nHello.<|im_end|>\n<|im_start|>user\nBye<|im_end|>\n<|im_start|>assistant\n"
        );
    }
}
