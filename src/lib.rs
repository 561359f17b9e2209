//! Ego4o: full-body motion from 1-3 wearable IMUs, after "Ego4o: Egocentric Human Motion Capture
//! and Understanding from Multi-Modal Input" (CVPR 2025).
//!
//! The modules follow the paper's figure 2: [`motion`] (skeleton, the HumanML3D representation,
//! file formats), [`sensors`] (slots, virtual IMUs, noise, calibration), [`models`] (the
//! part-aware VQ-VAE motion prior, the sensor encoder, baselines), [`optimisation`] (test-time
//! refinement against the sensors), [`session`] (streaming capture from live devices),
//! [`evaluation`] (metrics and reports). Training lives behind
//! the `native` feature; [`web`] is the only `wasm_bindgen` surface.

pub mod clock;
pub mod error;
pub mod evaluation;
pub mod models;
pub mod motion;
pub mod optimisation;
pub mod sensors;
#[cfg(feature = "serve")]
pub mod server;
pub mod session;
#[cfg(feature = "native")]
pub mod train;
#[cfg(target_arch = "wasm32")]
pub mod web;

pub use error::{Error, Result, read_file};
