//! Motion: the SMPL-22 skeleton, file readers (BVH, `.npy`), resampling, the HumanML3D 263-dim
//! representation with its inverse, normalisation and windowing.

pub mod io;
pub mod joints;
pub mod normalise;
pub mod representation;
pub mod skeleton;
pub mod window;

pub use joints::JointSequence;
