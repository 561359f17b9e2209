//! Neural networks: the part-aware VQ-VAE motion prior and the multi-modal sensor encoder.

pub mod capture;
pub mod encoder;
pub mod imuposer;
pub mod vqvae;
pub mod weights;
