//! BERT's uncased tokenisation as all-MiniLM-L6-v2's `tokenizer.json` declares it (a
//! `BertNormalizer` that cleans, lower-cases and strips accents, a `BertPreTokenizer` that splits
//! on whitespace and punctuation, then greedy longest-match WordPiece with `##` continuations and
//! `[UNK]` for a word it cannot spell), written out so the wasm build needs no tokenizer crate.
//! `eval static-text` checks it against the `tokenizers` crate on every description it fits on.

use std::collections::HashMap;

/// Longest word WordPiece spells; a longer one is `[UNK]` (the file's `max_input_chars_per_word`).
const MOST_WORD_CHARS: usize = 100;

/// A piece of text: its id in the vocabulary, or unknown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Piece {
    Known(u32),
    Unknown,
}

/// The vocabulary, piece to id (`##` marks a piece that continues a word).
#[derive(Clone, Debug)]
pub struct WordPieceVocab {
    ids: HashMap<String, u32>,
}

impl WordPieceVocab {
    /// From the pieces in id order.
    pub fn new(pieces: &[String]) -> Self {
        Self { ids: pieces.iter().enumerate().map(|(id, piece)| (piece.clone(), id as u32)).collect() }
    }

    pub fn len(&self) -> usize {
        self.ids.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The word pieces of `text`, without `[CLS]` and `[SEP]`.
    pub fn pieces(&self, text: &str) -> Vec<Piece> {
        words(text).iter().flat_map(|word| self.spell(word)).collect()
    }

    /// Greedy longest-match-first over the characters of one word.
    fn spell(&self, word: &str) -> Vec<Piece> {
        let chars: Vec<char> = word.chars().collect();
        if chars.len() > MOST_WORD_CHARS {
            return vec![Piece::Unknown];
        }
        let mut pieces = Vec::new();
        let mut start = 0;
        while start < chars.len() {
            let found = (start + 1..=chars.len()).rev().find_map(|end| {
                let body: String = chars[start..end].iter().collect();
                let piece = if start == 0 { body } else { format!("##{body}") };
                self.ids.get(&piece).map(|&id| (id, end))
            });
            match found {
                Some((id, end)) => {
                    pieces.push(Piece::Known(id));
                    start = end;
                }
                // BERT gives up on the whole word.
                None => return vec![Piece::Unknown],
            }
        }
        pieces
    }
}

/// The normalised words and punctuation marks of `text`.
fn words(text: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut word = String::new();
    for c in text.chars() {
        if c == '\0' || c == '\u{fffd}' || (c.is_control() && !c.is_whitespace()) {
            continue;
        }
        if c.is_whitespace() {
            words.extend((!word.is_empty()).then(|| std::mem::take(&mut word)));
        } else if is_punctuation(c) || is_cjk(c) {
            words.extend((!word.is_empty()).then(|| std::mem::take(&mut word)));
            words.push(c.to_string());
        } else {
            for lower in c.to_lowercase() {
                word.extend(without_accent(lower));
            }
        }
    }
    words.extend((!word.is_empty()).then_some(word));
    words
}

/// BERT's punctuation: ASCII non-alphanumeric symbols, and Unicode's punctuation blocks.
fn is_punctuation(c: char) -> bool {
    c.is_ascii_punctuation() || matches!(c as u32, 0x2000..=0x206F | 0x3000..=0x303F | 0xFF01..=0xFF0F | 0xFF1A..=0xFF20 | 0x00A1 | 0x00A7 | 0x00AB | 0x00B6 | 0x00B7 | 0x00BB | 0x00BF)
}

/// The CJK ideographs BERT spaces out as words of their own.
fn is_cjk(c: char) -> bool {
    matches!(c as u32, 0x4E00..=0x9FFF | 0x3400..=0x4DBF | 0x20000..=0x2A6DF | 0xF900..=0xFAFF)
}

/// A lower-case Latin letter without its accent (what NFD then dropping marks gives); any other
/// character as it is.
fn without_accent(c: char) -> Option<char> {
    let plain = match c {
        'à' | 'á' | 'â' | 'ã' | 'ä' | 'å' | 'ā' | 'ă' | 'ą' => 'a',
        'ç' | 'ć' | 'č' => 'c',
        'è' | 'é' | 'ê' | 'ë' | 'ē' | 'ė' | 'ę' | 'ě' => 'e',
        'ì' | 'í' | 'î' | 'ï' | 'ī' | 'į' => 'i',
        'ñ' | 'ń' | 'ň' => 'n',
        'ò' | 'ó' | 'ô' | 'õ' | 'ö' | 'ō' | 'ő' => 'o',
        'ù' | 'ú' | 'û' | 'ü' | 'ū' | 'ů' | 'ű' => 'u',
        'ý' | 'ÿ' => 'y',
        'ś' | 'š' => 's',
        'ź' | 'ż' | 'ž' => 'z',
        // Combining marks alone vanish.
        '\u{0300}'..='\u{036F}' => return None,
        other => other,
    };
    Some(plain)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vocab(pieces: &[&str]) -> WordPieceVocab {
        WordPieceVocab::new(&pieces.iter().map(|p| p.to_string()).collect::<Vec<_>>())
    }

    #[test]
    fn words_are_lower_cased_split_at_punctuation_and_stripped_of_accents() {
        assert_eq!(words("A person WAVES, café-style!"), ["a", "person", "waves", ",", "cafe", "-", "style", "!"]);
    }

    #[test]
    fn a_word_is_spelled_longest_piece_first_or_not_at_all() {
        let v = vocab(&["[UNK]", "wav", "wave", "##s", "##ing", "walk"]);
        assert_eq!(v.pieces("waves walking"), [Piece::Known(2), Piece::Known(3), Piece::Known(5), Piece::Known(4)]);
        assert_eq!(v.pieces("wavex"), [Piece::Unknown]);
    }
}
