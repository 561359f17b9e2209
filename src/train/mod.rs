//! Training (native only): the Bandai data set as windows, the codebook's moving averages, and
//! the VQ-VAE training loop.

pub mod checkpoint;
pub mod codebook_ema;
pub mod dataset;
pub mod encoder;
pub mod imuposer;
pub mod loss;
pub mod record;
pub mod vqvae;
