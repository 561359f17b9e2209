//! The walking thigh's mean pitch in the motion the models learnt from (Bandai's training split),
//! to which the streaming session levels a seated calibration's thighs
//! ([`ego4o::capture::session::GAIT_THIGH_PITCH_DEG`]): each thigh's pitch along the body's facing
//! (the hips' and shoulders') over windows cut as the session cuts them, the windows [`is_stride`] takes for walking.

use std::path::Path;

use glam::Vec3;
use serde::Serialize;

use super::{forearm_heading_deg, from_hanging_deg, mean};
use crate::Result;
use crate::data::dataset::load_motion;
use crate::data::manifest::{Manifest, parse_parts};
use ego4o::capture::session::{SessionOptions, is_stride, pitch_forward_deg};
use ego4o::motion::representation::facing;
use ego4o::motion::window::WINDOW_FRAMES;
use ego4o::sensors::Slot;
use ego4o::sensors::virtual_imu::{VirtualImuOptions, synthesise};

/// The part of the manifest measured.
const PART: &str = "bandai:train";

#[derive(Clone, Debug, Serialize)]
pub struct Strides {
    pub part: String,
    /// Thigh windows (two per window of motion) read, and those taken for strides.
    pub thigh_windows: usize,
    pub stride_windows: usize,
    /// The stride windows' mean pitch forward of hanging, averaged, degrees.
    pub thigh_pitch_deg: f64,
    /// The left forearm's mean angle from hanging over the same windows, averaged, degrees (the
    /// watch's bone: sp-sw-har's `spsw_thigh.WALKING.forearm_input_deg` beside it).
    pub left_forearm_from_hanging_deg: f64,
    /// The left forearm's heading from the body's facing over each stride window
    /// ([`forearm_heading_deg`], positive outwards), averaged over the windows that have one,
    /// signed and absolute, degrees (`spsw_thigh.WALKING.forearm_heading_input_deg` is the real
    /// watch's).
    pub left_forearm_heading_deg: f64,
    pub left_forearm_heading_abs_deg: f64,
    /// The virtual IMUs' linear acceleration magnitude over the same windows, averaged, m/s^2:
    /// a right pocket's and a left wrist's (`spsw_thigh.WALKING.{phone,watch}_acceleration_m_s2`
    /// are the real devices').
    pub right_pocket_acceleration_m_s2: f64,
    pub left_wrist_acceleration_m_s2: f64,
}

pub fn measure(manifest: &Path) -> Result<Strides> {
    let manifest = Manifest::load(manifest)?;
    let hop = SessionOptions::default().hop_frames;
    let (mut thigh_windows, mut strides, mut forearms, mut headings, mut pockets, mut wrists) = (0, Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for file in manifest.files_of(&parse_parts(PART)?)? {
        let joints = load_motion(&file)?;
        let bone = |(parent, child): (usize, usize), f: usize| joints.frame(f)[child] - joints.frame(f)[parent];
        let forearm: Vec<f64> = (0..joints.frames()).map(|f| from_hanging_deg(bone(Slot::LeftWrist.bone(), f))).collect();
        // Each frame's forearm in the body's frame: +Z its facing, +X its left.
        let facing_forearm: Vec<Vec3> = (0..joints.frames())
            .map(|f| {
                let (forward, direction) = (facing(joints.frame(f)), bone(Slot::LeftWrist.bone(), f).normalize_or_zero());
                Vec3::new(direction.dot(Vec3::Y.cross(forward)), direction.y, direction.dot(forward))
            })
            .collect();
        let magnitude = |slot| synthesise(&joints, slot, VirtualImuOptions::default()).map(|signal| signal.acceleration.iter().map(|a| a.length() as f64).collect::<Vec<f64>>());
        let windows = |values: &[f64]| values.windows(WINDOW_FRAMES).map(average).collect::<Vec<f64>>();
        let (arm, pocket, wrist) = (windows(&forearm), windows(&magnitude(Slot::RightHip)?), windows(&magnitude(Slot::LeftWrist)?));
        for thigh in [Slot::LeftHip, Slot::RightHip] {
            let pitch: Vec<f32> = (0..joints.frames()).map(|f| pitch_forward_deg(bone(thigh.bone(), f), facing(joints.frame(f)))).collect();
            for (k, window) in pitch.windows(WINDOW_FRAMES).enumerate().step_by(hop) {
                thigh_windows += 1;
                if is_stride(window) {
                    strides.push(mean(window.iter().map(|&p| p as f64)).unwrap_or(0.0));
                    forearms.push(arm[k]);
                    headings.extend(forearm_heading_deg(facing_forearm[k..k + WINDOW_FRAMES].iter().copied()));
                    pockets.push(pocket[k]);
                    wrists.push(wrist[k]);
                }
            }
        }
    }
    Ok(Strides {
        part: PART.to_string(),
        thigh_windows,
        stride_windows: strides.len(),
        thigh_pitch_deg: average(&strides),
        left_forearm_from_hanging_deg: average(&forearms),
        left_forearm_heading_deg: average(&headings),
        left_forearm_heading_abs_deg: average(&headings.iter().map(|h| h.abs()).collect::<Vec<f64>>()),
        right_pocket_acceleration_m_s2: average(&pockets),
        left_wrist_acceleration_m_s2: average(&wrists),
    })
}

/// The mean of `values`, 0 for none.
fn average(values: &[f64]) -> f64 {
    mean(values.iter().copied()).unwrap_or(0.0)
}
