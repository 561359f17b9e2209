//! A static sentence encoder distilled from MiniLM: one vector per word piece, pooled as MiniLM
//! pools its last layer (the mean over every position, `[CLS]` and `[SEP]` included, then unit
//! length), with `[CLS]` and `[SEP]` sharing one learned vector. `train text-table` fits the
//! vectors so the pooled feature matches MiniLM's on the training descriptions; a piece the fit
//! never saw has no vector and adds nothing but its place in the mean.
//!
//! File: the 8-byte magic, a little-endian u32 header length, the JSON header (`width`, `vocab`:
//! every piece in id order, `rows`: the ids that have a vector, `facts` about the fit,
//! `values_fnv1a64`), then little-endian f16 values: one row per id of `rows`, then the
//! `[CLS]`/`[SEP]` vector.

use std::collections::HashMap;

use half::f16;
use serde::{Deserialize, Serialize};

use super::wordpiece::{Piece, WordPieceVocab};
use crate::weights::{fnv1a64, frame, unframe};
use crate::{Error, Result};

const MAGIC: &[u8; 8] = b"E4OTXT01";

/// Longest text read, in bytes: a description is a sentence or two.
pub const MOST_TEXT_BYTES: usize = 4096;

/// Most word pieces pooled: MiniLM reads 256 positions, two of them `[CLS]` and `[SEP]`.
const MOST_PIECES: usize = 254;

/// A text's pooled feature, and how much of it the table knew.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticFeature {
    /// Unit length.
    pub feature: Vec<f32>,
    /// Word pieces read (at most 254).
    pub pieces: usize,
    /// Of those, the ones with a vector.
    pub known: usize,
}

#[derive(Serialize, Deserialize)]
struct Header {
    width: usize,
    vocab: Vec<String>,
    rows: Vec<u32>,
    facts: serde_json::Value,
    values_fnv1a64: String,
}

#[derive(Clone, Debug)]
pub struct StaticTextEncoder {
    width: usize,
    pieces: Vec<String>,
    vocab: WordPieceVocab,
    /// Row of each id that has a vector.
    rows: HashMap<u32, usize>,
    /// `rows.len() x width`, row-major.
    table: Vec<f32>,
    /// The vector `[CLS]` and `[SEP]` each stand for.
    ends: Vec<f32>,
    facts: serde_json::Value,
}

impl StaticTextEncoder {
    /// A table of `width`-wide vectors for the ids `row_ids` of the vocabulary `pieces`.
    pub fn new(pieces: Vec<String>, row_ids: &[u32], table: Vec<f32>, ends: Vec<f32>, facts: serde_json::Value) -> Result<Self> {
        let width = ends.len();
        if width == 0 || table.len() != row_ids.len() * width {
            return Err(Error::Shape(format!("{} values for {} rows of width {width}", table.len(), row_ids.len())));
        }
        if let Some(id) = row_ids.iter().find(|&&id| id as usize >= pieces.len()) {
            return Err(Error::Model(format!("text table: row id {id} outside a vocabulary of {}", pieces.len())));
        }
        if table.iter().chain(&ends).any(|v| !v.is_finite()) {
            return Err(Error::Model("text table: a non-finite value".into()));
        }
        let rows = row_ids.iter().enumerate().map(|(row, &id)| (id, row)).collect::<HashMap<_, _>>();
        if rows.len() != row_ids.len() {
            return Err(Error::Model("text table: an id with two rows".into()));
        }
        Ok(Self { width, vocab: WordPieceVocab::new(&pieces), pieces, rows, table, ends, facts })
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn vocab(&self) -> &WordPieceVocab {
        &self.vocab
    }

    /// What the file says about its fit.
    pub fn facts(&self) -> &serde_json::Value {
        &self.facts
    }

    /// The sentence feature of `text`: refused when empty, over [`MOST_TEXT_BYTES`], or made of
    /// no piece the table knows.
    pub fn feature(&self, text: &str) -> Result<StaticFeature> {
        if text.len() > MOST_TEXT_BYTES {
            return Err(Error::Description(format!("{} bytes; at most {MOST_TEXT_BYTES} are read", text.len())));
        }
        let mut pieces = self.vocab.pieces(text);
        pieces.truncate(MOST_PIECES);
        if pieces.is_empty() {
            return Err(Error::Description("empty".into()));
        }
        let mut sum: Vec<f32> = self.ends.iter().map(|v| 2.0 * v).collect();
        let mut known = 0;
        for piece in &pieces {
            let row = match piece {
                Piece::Known(id) => self.rows.get(id),
                Piece::Unknown => None,
            };
            if let Some(&row) = row {
                known += 1;
                sum.iter_mut().zip(&self.table[row * self.width..(row + 1) * self.width]).for_each(|(s, v)| *s += v);
            }
        }
        if known == 0 {
            return Err(Error::Description(format!("no word of {text:?} is in the offline text table: describe the motion in other words, or ask the server")));
        }
        // The mean's count cancels in the unit length.
        let norm = sum.iter().map(|v| v * v).sum::<f32>().sqrt().max(1e-12);
        Ok(StaticFeature { feature: sum.iter().map(|v| v / norm).collect(), pieces: pieces.len(), known })
    }

    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut row_ids = vec![0u32; self.rows.len()];
        for (&id, &row) in &self.rows {
            row_ids[row] = id;
        }
        let values: Vec<u8> = self.table.iter().chain(&self.ends).flat_map(|&v| f16::from_f32(v).to_le_bytes()).collect();
        let header = Header { width: self.width, vocab: self.pieces.clone(), rows: row_ids, facts: self.facts.clone(), values_fnv1a64: format!("{:016x}", fnv1a64(&values)) };
        let header = serde_json::to_vec(&header).map_err(|e| Error::Model(e.to_string()))?;
        Ok(frame(MAGIC, &header, &values))
    }

    /// Refuses another file, a truncated or damaged one, or a header out of bounds.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let bad = |problem: &str| Error::Model(format!("not an ego4o text table: {problem}"));
        let (header_bytes, values) = unframe(MAGIC, bytes, "an ego4o text table")?;
        let header: Header = serde_json::from_slice(header_bytes).map_err(|e| bad(&format!("header: {e}")))?;
        if !(1..=4096).contains(&header.width) || header.vocab.len() > 1_000_000 {
            return Err(bad(&format!("width {} and {} pieces are out of bounds", header.width, header.vocab.len())));
        }
        let expected = (header.rows.len() + 1).checked_mul(header.width * 2).ok_or_else(|| bad("too many rows"))?;
        if values.len() != expected {
            return Err(bad(&format!("{} bytes of values, {expected} expected (truncated?)", values.len())));
        }
        if format!("{:016x}", fnv1a64(values)) != header.values_fnv1a64 {
            return Err(bad("the values do not match their checksum: the file is damaged"));
        }
        let floats: Vec<f32> = values.chunks_exact(2).map(|b| f16::from_le_bytes([b[0], b[1]]).to_f32()).collect();
        let split = header.rows.len() * header.width;
        Self::new(header.vocab, &header.rows, floats[..split].to_vec(), floats[split..].to_vec(), header.facts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> StaticTextEncoder {
        let pieces: Vec<String> = ["[UNK]", "wave", "##s", "walk"].iter().map(|p| p.to_string()).collect();
        StaticTextEncoder::new(pieces, &[1, 3], vec![1.0, 0.0, 0.0, 1.0], vec![0.0, 0.0], serde_json::json!({})).unwrap()
    }

    #[test]
    fn the_feature_is_the_unit_mean_of_the_known_pieces() {
        let f = table().feature("wave walk").unwrap();
        assert_eq!((f.pieces, f.known), (2, 2));
        assert!((f.feature[0] - f.feature[1]).abs() < 1e-6 && (f.feature[0] - 0.5f32.sqrt()).abs() < 1e-6);
        assert_eq!(table().feature("waves").unwrap().known, 1);
    }

    #[test]
    fn empty_unknown_and_huge_texts_are_refused() {
        let t = table();
        for text in ["", "   ", "jump", &"wave ".repeat(1000)] {
            assert!(t.feature(text).is_err(), "{text:?}");
        }
    }

    #[test]
    fn a_file_round_trips_and_a_cut_or_flipped_one_is_refused() {
        let bytes = table().to_bytes().unwrap();
        let back = StaticTextEncoder::from_bytes(&bytes).unwrap();
        assert_eq!(back.feature("wave walk").unwrap(), table().feature("wave walk").unwrap());
        assert!(StaticTextEncoder::from_bytes(&bytes[..bytes.len() - 1]).is_err());
        let mut flipped = bytes.clone();
        *flipped.last_mut().unwrap() ^= 1;
        assert!(StaticTextEncoder::from_bytes(&flipped).is_err());
    }
}
