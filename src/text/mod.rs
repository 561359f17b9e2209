//! Text for the encoder's text token without a language model: MiniLM's own WordPiece
//! tokenisation ([`wordpiece`]) and a static table of word-piece vectors distilled from MiniLM
//! ([`static_table`]), small enough to ship in the npm package for offline use. The server's
//! `/api/embed-text` gives MiniLM's own feature; this table approximates it (its agreement is
//! measured by `eval static-text`).

pub mod static_table;
pub mod wordpiece;

pub use static_table::{StaticFeature, StaticTextEncoder};
pub use wordpiece::WordPieceVocab;
