//! Motion understanding, the paper's second half: words for what a window of motion shows. So
//! far the training signal: [`facts`] measures kinematic facts from joints, [`labels`] reads
//! Bandai's content and style labels, and [`describe`] turns both into descriptions with several
//! phrasings, the last of each held out for test references; [`read_back`] finds the labels and
//! the direction a description names, to score generated ones. The language model that learns
//! to say them from motion codes is the `ego4o-language` crate (server side).

pub mod describe;
pub mod facts;
pub mod labels;
pub mod read_back;

pub use describe::{Phrasing, describe};
pub use facts::MotionFacts;
pub use labels::ClipLabels;
pub use read_back::{ReadBack, read_back, same_words};
