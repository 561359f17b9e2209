//! Evaluation: the metrics of the project's protocol, reports and their plots.

pub mod capture;
pub mod metrics;
pub mod plot;
pub mod timing;
#[cfg(feature = "native")]
pub mod report;
#[cfg(feature = "native")]
pub mod vqvae;
#[cfg(feature = "native")]
pub mod wasm_bench;
