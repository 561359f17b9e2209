//! Neural networks: the part-aware VQ-VAE motion prior.

pub mod vqvae;
