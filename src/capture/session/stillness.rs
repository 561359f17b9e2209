//! A body whose every worn device is still does not travel: where all devices hold still, the
//! captured window's pelvis keeps its horizontal place, so the windows after it are placed where
//! the body stopped. The decoder alone lets the root drift (a still wrist once slid the pelvis
//! 3 m in 10 s), since a window of motionless sensors fits standing as well as a slow shuffle.
//! What is given out holds the whole pose still as well ([`super::blend`]).

use glam::Vec3;

use super::frames::{Frame, Frames};
use crate::motion::skeleton::JOINT_COUNT;
use crate::motion::window::WINDOW_FRAMES;

/// A device turning less than this between two frames (0.3 rad/s at 20 fps) is still, radians.
const STILL_TURN: f32 = 0.015;
/// ...and its linear acceleration changing less than this between two frames, m/s^2 (a change,
/// not a level: orientation error leaks part of gravity into the level).
const STILL_ACCELERATION_CHANGE: f32 = 0.3;
/// Frames on each side that must be still too: a foot's pause mid-stride is not standing.
const STILL_MARGIN: usize = 4;
/// Frames before a window's start that its stillness reads, which the session keeps.
pub(super) const LOOK_BACK_FRAMES: usize = STILL_MARGIN + 1;

/// Which frames of the window at absolute `start` have every worn device still (past the last
/// frame made, [`Frames::held`], as the window reads them).
pub(super) fn still_frames(frames: &Frames, start: usize) -> Vec<bool> {
    let at = |f: usize| frames.held(f);
    let steady = |a: &Frame, b: &Frame| {
        a.iter().zip(b).all(|((acc_a, q_a), (acc_b, q_b))| q_a.angle_between(*q_b) < STILL_TURN && (*acc_a - *acc_b).length() < STILL_ACCELERATION_CHANGE)
    };
    let first = start.saturating_sub(LOOK_BACK_FRAMES).max(frames.end() - frames.len());
    // A frame is steady with the one before it; the first frame kept, with the one after it.
    let raw: Vec<bool> = (first..start + WINDOW_FRAMES + STILL_MARGIN).map(|f| if f > first { steady(at(f - 1), at(f)) } else { steady(at(f), at(f + 1)) }).collect();
    (start..start + WINDOW_FRAMES)
        .map(|f| {
            let (from, to) = ((f - first).saturating_sub(STILL_MARGIN), f - first + STILL_MARGIN);
            raw[from..=to.min(raw.len() - 1)].iter().all(|&s| s)
        })
        .collect()
}

/// Cancels the pelvis's horizontal travel between consecutive still frames of `positions`
/// (`frames x 22` joints), moving each later frame's whole body by what was cancelled.
pub(super) fn hold_root_when_still(positions: &mut [Vec3], still: &[bool]) {
    let frames = (positions.len() / JOINT_COUNT).min(still.len());
    let mut correction = Vec3::ZERO;
    for k in 1..frames {
        if still[k] && still[k - 1] {
            let step = positions[k * JOINT_COUNT] - (positions[(k - 1) * JOINT_COUNT] - correction);
            correction -= Vec3::new(step.x, 0.0, step.z);
        }
        for joint in &mut positions[k * JOINT_COUNT..(k + 1) * JOINT_COUNT] {
            *joint += correction;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wasm_bindgen_test::wasm_bindgen_test;

    #[wasm_bindgen_test(unsupported = test)]
    fn still_frames_keep_the_pelvis_in_place_and_moving_ones_keep_their_steps() {
        // A body sliding 5 cm a frame along X and bobbing in Y, still for frames 3 to 6.
        let frames = 10;
        let mut positions: Vec<Vec3> = (0..frames).flat_map(|k| (0..JOINT_COUNT).map(move |j| Vec3::new(0.05 * k as f32, 0.01 * (k % 2) as f32 + j as f32, 0.0))).collect();
        let still: Vec<bool> = (0..frames).map(|k| (3..=6).contains(&k)).collect();
        hold_root_when_still(&mut positions, &still);
        let root = |k: usize| positions[k * JOINT_COUNT];
        for k in 4..=6 {
            assert!((root(k).x - root(3).x).abs() < 1e-6, "frame {k} slid to {}", root(k).x);
        }
        // Heights are untouched, later moving frames keep their 5 cm steps, joints move with the pelvis.
        assert!((root(5).y - 0.01).abs() < 1e-6);
        assert!((root(8).x - root(7).x - 0.05).abs() < 1e-6 && (root(7).x - root(6).x - 0.05).abs() < 1e-6);
        assert!((positions[8 * JOINT_COUNT + 3].x - root(8).x).abs() < 1e-6);
    }
}
