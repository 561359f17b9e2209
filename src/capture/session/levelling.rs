//! Levelling a seated calibration's thighs by walking. A seated calibration takes each thigh
//! device's pose to be its thigh's at a typical seated slope ([`SEATED_THIGH_FROM_HANGING_DEG`]),
//! but a phone in a trouser pocket lies differently in the fold of a seated hip than on an upright
//! leg, and chairs differ: calibrated seated, a walking thigh read as a crouch, and the models
//! barely walked (`eval real`'s `spsw_phone_seated_to_walking_deg` is how far real phones turn
//! from sitting to walking). A walking thigh swings about a mean pitch the models learnt
//! ([`GAIT_THIGH_PITCH_DEG`]), so once the session has seen strides, each upright frame's thigh is
//! turned about its left-right axis by what the strides' mean pitch lies off it; seated frames keep
//! the calibration, and frames between are blended by the thigh's posture.

use std::collections::VecDeque;

use glam::{Mat3, Vec3};

use super::calibrate::SEATED_THIGH_FROM_HANGING_DEG;
use crate::motion::skeleton::rest_direction;
use crate::sensors::{PerSlot, Slot};

/// A walking thigh's mean pitch forward of hanging over a stride, degrees, in the motion the
/// models learnt from: the windows of Bandai's training split that [`is_stride`] takes for
/// walking (`eval real`'s `bandai_strides.thigh_pitch_deg`, 14.4).
pub const GAIT_THIGH_PITCH_DEG: f32 = 14.0;
/// A window whose thigh swings less than this (standard deviation of its pitch, degrees) is not
/// walking.
const MIN_STRIDE_SWING_DEG: f32 = 4.0;
/// ...nor one that does not cross its mean pitch, by more than [`CROSSING_MARGIN_DEG`], at least
/// this often (two strides).
const MIN_STRIDE_CROSSINGS: usize = 4;
const CROSSING_MARGIN_DEG: f32 = 2.0;
/// ...nor one whose thigh lies within this of the seated slope on average (a seated leg jigging).
const SEATED_MARGIN_DEG: f32 = 15.0;
/// The strides' mean pitch is the median of the newest this many walking windows' means.
const STRIDE_MEMORY: usize = 32;
/// The largest correction believed, degrees: past it the device is not on the thigh as assumed.
const MAX_LEVELLING_DEG: f32 = 45.0;
/// Frames on each side over which a frame's posture is judged (about a stride), so a stride's
/// swing is shifted whole rather than bent.
const POSTURE_FRAMES: usize = 10;

/// What a session has learnt of its seated-calibrated thighs from the strides it has seen.
#[derive(Clone, Debug, Default)]
pub(super) struct ThighLevelling {
    /// Each worn thigh's newest walking windows' mean pitch, degrees.
    stride_pitch: PerSlot<VecDeque<f32>>,
}

impl ThighLevelling {
    /// Reads one window's calibrated bones (`bones[slot][frame]`, with their horizontal left-right
    /// axes `axes[slot][frame]`) for strides, then levels its thighs by what every stride so far
    /// has shown. The turn is about each bone's own left-right axis, so `axes` hold after it.
    pub fn level(&mut self, slots: &[Slot], axes: &[Vec<Vec3>], bones: &mut [Vec<Mat3>]) {
        for ((&slot, slot_axes), slot_bones) in slots.iter().zip(axes).zip(bones.iter_mut()) {
            if !matches!(slot, Slot::LeftHip | Slot::RightHip) {
                continue;
            }
            let child = slot.bone().1;
            let pitch: Vec<f32> = slot_bones.iter().zip(slot_axes).map(|(&bone, &axis)| pitch_forward_deg(bone * rest_direction(child), axis.cross(Vec3::Y))).collect();
            let memory = &mut self.stride_pitch[slot];
            if is_stride(&pitch) {
                if memory.len() == STRIDE_MEMORY {
                    memory.pop_front();
                }
                memory.push_back(mean(&pitch));
            }
            let Some(stride) = median(memory) else { continue };
            let offset = (stride - GAIT_THIGH_PITCH_DEG).clamp(-MAX_LEVELLING_DEG, MAX_LEVELLING_DEG);
            for (f, bone) in slot_bones.iter_mut().enumerate() {
                let posture = mean(&pitch[f.saturating_sub(POSTURE_FRAMES)..(f + POSTURE_FRAMES + 1).min(pitch.len())]);
                let upright = ((SEATED_THIGH_FROM_HANGING_DEG - posture) / (SEATED_THIGH_FROM_HANGING_DEG - stride)).clamp(0.0, 1.0);
                // About the bone's own left-right axis: its pitch falls by the offset.
                *bone *= Mat3::from_rotation_x((offset * upright).to_radians());
            }
        }
    }
}

/// A bone direction's pitch forward of hanging along the horizontal `forward`, degrees (negative
/// behind).
pub fn pitch_forward_deg(direction: Vec3, forward: Vec3) -> f32 {
    direction.dot(forward).atan2(-direction.y).to_degrees()
}

/// Whether a window's thigh pitches (degrees per frame) swing as strides do: enough, often enough
/// about their mean, and not about a seated slope.
pub fn is_stride(pitch: &[f32]) -> bool {
    let centre = mean(pitch);
    let swing = (pitch.iter().map(|p| (p - centre).powi(2)).sum::<f32>() / pitch.len().max(1) as f32).sqrt();
    let mut side = 0.0;
    let mut crossings = 0;
    for &p in pitch {
        let deviation = p - centre;
        if deviation.abs() > CROSSING_MARGIN_DEG && deviation.signum() != side {
            crossings += usize::from(side != 0.0);
            side = deviation.signum();
        }
    }
    swing >= MIN_STRIDE_SWING_DEG && crossings >= MIN_STRIDE_CROSSINGS && centre < SEATED_THIGH_FROM_HANGING_DEG - SEATED_MARGIN_DEG
}

fn mean(values: &[f32]) -> f32 {
    values.iter().sum::<f32>() / values.len().max(1) as f32
}

fn median(values: &VecDeque<f32>) -> Option<f32> {
    let mut sorted: Vec<f32> = values.iter().copied().collect();
    sorted.sort_by(f32::total_cmp);
    sorted.get(sorted.len() / 2).copied()
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    /// 64 frames (3.2 s) of a pitch `at` each frame's time, seconds.
    fn pitches(at: impl Fn(f32) -> f32) -> Vec<f32> {
        (0..64).map(|f| at(f as f32 * 0.05)).collect()
    }

    #[wasm_bindgen_test(unsupported = test)]
    fn strides_are_told_from_standing_up_sitting_and_standing_still() {
        let swing = |t: f32| 15.0 * (2.0 * std::f32::consts::PI * 0.9 * t).sin();
        assert!(is_stride(&pitches(|t| 20.0 + swing(t))), "a walking thigh");
        assert!(!is_stride(&pitches(|t| 76.0 + swing(t) / 3.0)), "a seated leg jigging");
        assert!(!is_stride(&pitches(|t| 76.0 * (1.0 - (t / 3.2)))), "standing up");
        assert!(!is_stride(&pitches(|t| 2.0 + 0.5 * swing(t) / 15.0)), "standing still");
    }
}
