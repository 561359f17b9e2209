//! Evaluation: the metrics of the project's protocol, and the reports made with them.
//!
//! [`inputs`] reads test windows and weights; [`capture`] scores capture methods on the 24
//! configurations ([`ego4o_imu`] holds the optimised and ablated Ego4o-IMU methods); each report
//! is a struct that serialises to its `reports/<name>.json` and renders its `.md`:
//! [`vqvae`], [`capture_report`], [`optim_budget`], [`half_precision`], [`real`] (real IMU
//! streams against real ground truth); [`feedback`] generates the descriptions of the feedback loop; [`static_text`] measures the offline text table; [`image_probe`] what the image features know of the body; [`fixtures`] writes the wasm parity tests' references.

pub mod augmentations;
pub mod capture;
pub mod capture_report;
pub mod describe;
pub mod ego4o_imu;
pub mod feedback;
pub mod fixtures;
pub mod half_precision;
pub mod image_probe;
pub mod inputs;
pub mod metrics;
pub mod optim_budget;
pub mod real;
pub mod static_text;
pub mod vqvae;
