//! Models: the part-aware VQ-VAE motion prior, the multi-modal sensor encoder and the capture
//! pipeline built on them, and the baselines they are compared with (IMUPoser-style, mean pose).

pub mod capture;
pub mod encoder;
pub mod imuposer;
pub mod mean_pose;
pub mod vqvae;
pub mod weights;
