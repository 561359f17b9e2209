//! Motion from disk: files (BVH, ASF/AMC, `.npy`, weights), the data set manifest with its
//! splits and licences, data sets cut into windows, and the training augmentations; and the real
//! IMU recordings (UTD-MHAD with its Kinect skeleton, sp-sw-har with its activity labels).

pub mod augment;
pub mod dataset;
pub mod described;
pub mod files;
pub mod manifest;
pub mod sp_sw_har;
pub mod utd_mhad;

pub use files::read_file;
