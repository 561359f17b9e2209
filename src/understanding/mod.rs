//! Motion understanding, the paper's second half: words for what a window of motion shows. So
//! far the training signal: [`facts`] measures kinematic facts from joints, [`labels`] reads
//! Bandai's content and style labels, and [`describe`] turns both into descriptions with several
//! phrasings, the last of each held out for test references. The language model that learns to
//! say them from motion codes is to follow on the server.

pub mod describe;
pub mod facts;
pub mod labels;

pub use describe::{Phrasing, describe};
pub use facts::MotionFacts;
pub use labels::ClipLabels;
