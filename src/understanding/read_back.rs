//! What a description says, read back from its words: the content and style labels and the
//! direction of travel it names in any of their phrasings (held-out ones too), for scoring
//! generated descriptions against the truth. The longest phrase found wins ("walks backwards"
//! over "walks"). Two labels said in the same words (Bandai's "masculinity" and "masculine") read
//! back as one: [`same_words`] compares them so.

use super::describe::MOVING;
use super::facts::Direction;
use super::labels::{CONTENTS, ClipLabels, Label, STYLES};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadBack {
    pub content: Option<&'static Label>,
    pub style: Option<&'static Label>,
    pub direction: Option<Direction>,
}

impl ReadBack {
    /// Whether the text names the content of `labels` (none known: no).
    pub fn names_content_of(&self, labels: Option<&ClipLabels>) -> bool {
        labels.is_some_and(|l| self.content.is_some_and(|c| same_words(c, l.content)))
    }

    /// Whether the text names the style of `labels` (none known: no).
    pub fn names_style_of(&self, labels: Option<&ClipLabels>) -> bool {
        labels.is_some_and(|l| self.style.is_some_and(|s| same_words(s, l.style)))
    }
}

/// Whether two labels are said in the same words, so no text can tell them apart.
pub fn same_words(a: &Label, b: &Label) -> bool {
    a.phrasings == b.phrasings
}

/// Where `phrase` stands in `text` as whole words.
fn says(text: &str, phrase: &str) -> bool {
    text.match_indices(phrase).any(|(at, _)| {
        let before = text[..at].chars().next_back().is_none_or(|c| !c.is_alphanumeric());
        let after = text[at + phrase.len()..].chars().next().is_none_or(|c| !c.is_alphanumeric());
        before && after
    })
}

/// The label of `labels` whose phrasing found in `text` is longest; where none is found, the
/// label that may go unsaid (an empty phrasing: the normal style).
fn label_in(text: &str, labels: &'static [Label]) -> Option<&'static Label> {
    let found = labels.iter().flat_map(|label| label.phrasings.iter().filter(|p| !p.is_empty() && says(text, p)).map(move |p| (p.len(), label))).max_by_key(|(length, _)| *length).map(|(_, label)| label);
    found.or_else(|| labels.iter().find(|label| label.phrasings.contains(&"")))
}

pub fn read_back(text: &str) -> ReadBack {
    let text = text.to_lowercase();
    let content = label_in(&text, CONTENTS);
    let stated = MOVING.iter().flat_map(|(direction, phrasings)| phrasings.iter().filter(|p| says(&text, p)).map(move |p| (p.len(), *direction))).max_by_key(|(length, _)| *length).map(|(_, d)| d);
    // Sideways and backward walks say their direction in the content, not again.
    let implied = content.and_then(|c| match c.key {
        "walk-back" => Some(Direction::Backward),
        "walk-left" => Some(Direction::Left),
        "walk-right" => Some(Direction::Right),
        _ => None,
    });
    ReadBack { content, style: label_in(&text, STYLES), direction: stated.or(implied) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::understanding::describe::{Phrasing, describe};
    use crate::understanding::facts::{MotionFacts, Travel};
    use crate::understanding::labels::ClipLabels;
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn every_description_reads_back_as_its_labels_and_direction() {
        let facts = |direction| MotionFacts { speed_m_s: 1.2, travel: Travel::Walking, direction, turn_degrees: 0.0, raised: None, waving: None, kick: false, punch: false, crouch: false, bow: false };
        for content in CONTENTS {
            for style in STYLES {
                let name = format!("dataset-1_{}_{}_001", content.key, style.key);
                let labels = ClipLabels::of_clip(&name).unwrap();
                for direction in [None, Some(Direction::Forward), Some(Direction::Left)] {
                    for phrasing in [Phrasing::Reference, Phrasing::Training(3), Phrasing::Training(8)] {
                        let text = describe(Some(&labels), &facts(direction), phrasing);
                        let read = read_back(&text);
                        assert!(read.content.is_some_and(|l| same_words(l, content)), "{text}: {:?}", read.content);
                        assert!(read.style.is_some_and(|l| same_words(l, style)), "{text}: {:?}", read.style);
                        let expected = match content.key {
                            "walk-back" => Some(Direction::Backward),
                            "walk-left" => Some(Direction::Left),
                            "walk-right" => Some(Direction::Right),
                            _ => direction,
                        };
                        assert_eq!(read.direction, expected, "{text}");
                    }
                }
            }
        }
        let nothing = read_back("Nothing to see.");
        assert_eq!((nothing.content, nothing.direction), (None, None));
        assert_eq!(nothing.style.map(|s| s.key), Some("normal"), "saying no style is the normal one");
        // Whole words only: "walkspace" is no walk.
        assert_eq!(read_back("a walkspace").content, None);
    }
}
