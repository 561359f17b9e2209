//! Evaluation: the metrics of the project's protocol.

pub mod metrics;
