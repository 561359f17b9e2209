//! Motion formats: BVH text (any hierarchy, channel and rotation order) and `.npy` arrays, parsed
//! from text and bytes; reading files is the caller's (the lab's `data::files`).

pub mod bvh;
pub mod npy;
