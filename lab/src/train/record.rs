//! What lands next to trained weights: the config, the exact command, the data and its licence,
//! a hash of the training files, and how training went.

use serde::{Deserialize, Serialize};

use super::validation::ValidationPoint;
use crate::data::dataset::WindowSet;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainRecord<C> {
    pub config: C,
    pub command: String,
    /// The frozen model this one was trained against, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prior: Option<String>,
    /// The weights this run started from (a fine-tune), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub init: Option<String>,
    pub data: String,
    pub data_licence: String,
    pub data_hash: String,
    pub train_windows: usize,
    pub steps_done: usize,
    pub seconds: f64,
    /// (step, validation figure: MPJPE in mm, the mean over the validation sets; for the motion
    /// embedding, the answers' cross-entropy in nats per token).
    pub validation: Vec<(usize, f64)>,
    /// Each validation set's figure at each validation step.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub validation_by_set: Vec<ValidationPoint>,
    /// The same with each validation window's reference description (encoders that read text).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub validation_described: Vec<ValidationPoint>,
    /// The same with each validation window's rendered view (encoders that read images).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub validation_viewed: Vec<ValidationPoint>,
    /// The same with the view and the reference description.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub validation_full: Vec<ValidationPoint>,
    /// (step, the share of validation windows whose generated description names their content),
    /// for a motion embedding chosen by it.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub validation_content: Vec<(usize, f64)>,
}

/// What a run trained on: the data sets' titles and parts, and their licences.
#[derive(Clone, Debug)]
pub struct DataFacts {
    pub data: String,
    pub licence: String,
}

impl<C> TrainRecord<C> {
    pub fn new(config: C, command: &str, data: &DataFacts, train_set: &WindowSet) -> Self {
        Self {
            config,
            command: command.to_string(),
            prior: None,
            init: None,
            data: data.data.clone(),
            data_licence: data.licence.clone(),
            data_hash: train_set.data_hash.clone(),
            train_windows: train_set.windows.len(),
            steps_done: 0,
            seconds: 0.0,
            validation: Vec::new(),
            validation_by_set: Vec::new(),
            validation_described: Vec::new(),
            validation_viewed: Vec::new(),
            validation_full: Vec::new(),
            validation_content: Vec::new(),
        }
    }
}
