//! Motion formats: BVH text (any hierarchy, channel and rotation order), ASF/AMC skeletons and
//! motion (the Acclaim format of CMU and HDM05) and `.npy` arrays, parsed
//! from text and bytes; reading files is the caller's (the lab's `data::files`).

pub mod amc;
pub mod asf;
pub mod bvh;
pub mod joint_map;
pub mod npy;
