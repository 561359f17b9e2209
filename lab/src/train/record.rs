//! What lands next to trained weights: the config, the exact command, the data and its licence,
//! a hash of the training files, and how training went.

use serde::{Deserialize, Serialize};

use crate::data::dataset::WindowSet;

pub const BANDAI_LICENCE: &str = "CC BY-NC 4.0 (non-commercial); weights trained on it inherit that limit";

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainRecord<C> {
    pub config: C,
    pub command: String,
    /// The frozen model this one was trained against, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prior: Option<String>,
    pub data: String,
    pub data_licence: String,
    pub data_hash: String,
    pub train_windows: usize,
    pub steps_done: usize,
    pub seconds: f64,
    /// (step, validation MPJPE in mm).
    pub validation: Vec<(usize, f64)>,
}

impl<C> TrainRecord<C> {
    pub fn new(config: C, command: &str, data: &str, train_set: &WindowSet) -> Self {
        Self {
            config,
            command: command.to_string(),
            prior: None,
            data: data.to_string(),
            data_licence: BANDAI_LICENCE.to_string(),
            data_hash: train_set.data_hash.clone(),
            train_windows: train_set.windows.len(),
            steps_done: 0,
            seconds: 0.0,
            validation: Vec::new(),
        }
    }
}
