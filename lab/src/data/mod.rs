//! Motion from disk: files (BVH, `.npy`, weights) and the data sets cut into windows.

pub mod dataset;
pub mod files;

pub use files::read_file;
