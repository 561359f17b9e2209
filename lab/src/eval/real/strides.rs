//! The walking thigh's mean pitch in the motion the models learnt from (Bandai's training split),
//! to which the streaming session levels a seated calibration's thighs
//! ([`ego4o::capture::session::GAIT_THIGH_PITCH_DEG`]): each thigh's pitch along the body's facing
//! (the hips' and shoulders') over windows cut as the session cuts them, the windows [`is_stride`] takes for walking.

use std::path::Path;

use serde::Serialize;

use crate::Result;
use crate::data::dataset::load_motion;
use crate::data::manifest::{Manifest, parse_parts};
use ego4o::capture::session::{SessionOptions, is_stride, pitch_forward_deg};
use ego4o::motion::representation::facing;
use ego4o::motion::window::WINDOW_FRAMES;

/// The part of the manifest measured.
const PART: &str = "bandai:train";

#[derive(Clone, Debug, Serialize)]
pub struct StridePitch {
    pub part: String,
    /// Thigh windows (two per window of motion) read, and those taken for strides.
    pub thigh_windows: usize,
    pub stride_windows: usize,
    /// The stride windows' mean pitch forward of hanging, averaged, degrees.
    pub mean_pitch_deg: f64,
}

pub fn measure(manifest: &Path) -> Result<StridePitch> {
    let manifest = Manifest::load(manifest)?;
    let hop = SessionOptions::default().hop_frames;
    let (mut thigh_windows, mut strides) = (0, Vec::new());
    for file in manifest.files_of(&parse_parts(PART)?)? {
        let joints = load_motion(&file)?;
        // Left and right: (hip, knee), SMPL-22.
        for (hip, knee) in [(1, 4), (2, 5)] {
            let pitch: Vec<f32> = (0..joints.frames())
                .map(|f| {
                    let pose = joints.frame(f);
                    pitch_forward_deg(pose[knee] - pose[hip], facing(pose))
                })
                .collect();
            for window in pitch.windows(WINDOW_FRAMES).step_by(hop) {
                thigh_windows += 1;
                if is_stride(window) {
                    strides.push(window.iter().sum::<f32>() as f64 / window.len() as f64);
                }
            }
        }
    }
    let mean_pitch_deg = strides.iter().sum::<f64>() / strides.len().max(1) as f64;
    Ok(StridePitch { part: PART.to_string(), thigh_windows, stride_windows: strides.len(), mean_pitch_deg })
}
