//! Overlapping windows blended into one motion: each captured window is turned back to the
//! heading it was cut at and placed where the motion so far left the body; frames are weighted
//! sums that favour a window's middle, given out once no newer window will touch them. Where
//! every worn device holds still the whole body given out holds still too: windows cut at
//! different places each fit the same motionless input with a slightly different pose, so their
//! blend would bob and sway (0.15 m/s of pelvis on a real still wrist).

use std::collections::VecDeque;

use glam::{Quat, Vec3};

use crate::motion::skeleton::JOINT_COUNT;
use crate::motion::window::WINDOW_FRAMES;

/// Window weight of frame `k`: low at a window's ends, where it knows least about the motion.
fn blend_weight(k: usize) -> f32 {
    (std::f32::consts::PI * (k as f32 + 0.5) / WINDOW_FRAMES as f32).sin() + 0.05
}

/// Frames over which a body that held still eases back into the blended motion, rather than
/// jumping to it.
const RELEASE_FRAMES: usize = 6;

/// A frame being blended: the weighted sum of its joints, the total weight, and whether every
/// device was still there (as the newest window covering it saw it).
#[derive(Debug)]
struct HeldFrame {
    sum: [Vec3; JOINT_COUNT],
    weight: f32,
    still: bool,
}

/// The pose given out while the devices hold still, and how many frames of easing out of it are
/// left once they move.
#[derive(Debug)]
struct Hold {
    pose: Vec<Vec3>,
    release_left: usize,
}

#[derive(Debug, Default)]
pub(super) struct Blender {
    /// Frames from `next_emit` on.
    held: VecDeque<HeldFrame>,
    next_emit: usize,
    /// World roots of the last frames given out, for placing the next window.
    recent_roots: VecDeque<(usize, Vec3)>,
    hold: Option<Hold>,
}

impl Blender {
    /// The absolute index of the next frame to give out.
    pub(super) fn next_emit(&self) -> usize {
        self.next_emit
    }

    /// Frames go on from `frame` (after a gap); what is held should have been given out.
    pub(super) fn skip_to(&mut self, frame: usize) {
        self.held.clear();
        self.hold = None;
        self.next_emit = frame;
    }

    /// Adds a captured window (canonical joints, up to `WINDOW_FRAMES x 22`: fewer at the end of a
    /// short recording) at absolute frame `start`, turned to `heading` and placed so its root
    /// continues the motion given out and held so far; `still` says which of its frames have
    /// every device still.
    pub(super) fn add_window(&mut self, start: usize, heading: f32, canonical: &[Vec3], still: &[bool]) {
        let frames = (canonical.len() / JOINT_COUNT).min(WINDOW_FRAMES);
        let turn = Quat::from_rotation_y(heading);
        let turned: Vec<Vec3> = canonical.iter().map(|&p| turn * p).collect();
        let root = |k: usize| turned[k * JOINT_COUNT];
        let mut known: Vec<(usize, Vec3)> = self.recent_roots.iter().copied().filter(|(f, _)| *f >= start).collect();
        for (offset, held) in self.held.iter().enumerate() {
            let frame = self.next_emit + offset;
            if frame >= start && held.weight > 0.0 {
                known.push((frame, held.sum[0] / held.weight));
            }
        }
        let shift = if known.is_empty() {
            match self.recent_roots.back() {
                Some(&(_, last)) => last - root(0),
                None => -root(0),
            }
        } else {
            known.iter().map(|&(f, world)| world - root(f - start)).sum::<Vec3>() / known.len() as f32
        };
        let shift = Vec3::new(shift.x, 0.0, shift.z);
        while self.next_emit + self.held.len() < start + frames {
            self.held.push_back(HeldFrame { sum: [Vec3::ZERO; JOINT_COUNT], weight: 0.0, still: false });
        }
        for k in 0..frames {
            let frame = start + k;
            if frame < self.next_emit {
                continue;
            }
            let weight = blend_weight(k);
            let held = &mut self.held[frame - self.next_emit];
            for (joint, slot) in held.sum.iter_mut().enumerate() {
                *slot += weight * (turned[k * JOINT_COUNT + joint] + shift);
            }
            held.weight += weight;
            held.still = still.get(k).copied().unwrap_or(false);
        }
    }

    /// Gives out the held frames before absolute frame `until` onto `joints`; returns the index
    /// of the first frame given out.
    pub(super) fn emit(&mut self, until: usize, joints: &mut Vec<Vec3>) -> usize {
        let first = self.next_emit;
        while self.next_emit < until {
            let Some(held) = self.held.pop_front() else { break };
            let blended: Vec<Vec3> = held.sum.iter().map(|&p| p / held.weight.max(f32::MIN_POSITIVE)).collect();
            let frame = self.held_still(blended, held.still);
            self.recent_roots.push_back((self.next_emit, frame[0]));
            if self.recent_roots.len() > WINDOW_FRAMES {
                self.recent_roots.pop_front();
            }
            joints.extend(frame);
            self.next_emit += 1;
        }
        first
    }

    /// The frame to give out for `blended`: the pose of the first still frame for as long as the
    /// devices stay still, then a short ease from it back to the blend.
    fn held_still(&mut self, blended: Vec<Vec3>, still: bool) -> Vec<Vec3> {
        match (&mut self.hold, still) {
            (Some(hold), true) => {
                hold.release_left = RELEASE_FRAMES;
                hold.pose.clone()
            }
            (None, true) => {
                self.hold = Some(Hold { pose: blended.clone(), release_left: RELEASE_FRAMES });
                blended
            }
            (Some(hold), false) => {
                let toward_blend = 1.0 - hold.release_left as f32 / (RELEASE_FRAMES + 1) as f32;
                let eased = hold.pose.iter().zip(&blended).map(|(&held, &now)| held.lerp(now, toward_blend)).collect();
                hold.release_left -= 1;
                if hold.release_left == 0 {
                    self.hold = None;
                }
                eased
            }
            (None, false) => blended,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A window of a body standing at `root`, every joint one metre above it but the root.
    fn standing_at(root: Vec3) -> Vec<Vec3> {
        (0..WINDOW_FRAMES * JOINT_COUNT).map(|i| if i % JOINT_COUNT == 0 { root } else { root + Vec3::Y }).collect()
    }

    #[test]
    fn the_first_window_starts_at_the_origin_and_turns_by_its_heading() {
        let mut blender = Blender::default();
        let mut window = standing_at(Vec3::new(2.0, 0.9, 0.0));
        // Joint 1 half a metre along +Z: turned a quarter about Y it points along +X.
        for frame in 0..WINDOW_FRAMES {
            window[frame * JOINT_COUNT + 1] = window[frame * JOINT_COUNT] + Vec3::Z * 0.5;
        }
        blender.add_window(0, std::f32::consts::FRAC_PI_2, &window, &[]);
        let mut joints = Vec::new();
        assert_eq!(blender.emit(WINDOW_FRAMES, &mut joints), 0);
        assert_eq!(joints.len(), WINDOW_FRAMES * JOINT_COUNT);
        let root = joints[0];
        assert!(root.x.abs() < 1e-5 && root.z.abs() < 1e-5 && (root.y - 0.9).abs() < 1e-5, "{root}");
        let offset = joints[1] - root;
        assert!((offset - Vec3::X * 0.5).length() < 1e-5, "{offset}");
    }

    #[test]
    fn an_overlapping_window_continues_the_root_and_blends_by_weight() {
        let mut blender = Blender::default();
        blender.add_window(0, 0.0, &standing_at(Vec3::ZERO), &[]);
        let mut joints = Vec::new();
        blender.emit(48, &mut joints);
        // The next window, 16 frames on, was captured somewhere else entirely: it is moved onto
        // the motion so far horizontally, and keeps its own height.
        blender.add_window(16, 0.0, &standing_at(Vec3::new(5.0, 0.2, -3.0)), &[]);
        let first = blender.emit(usize::MAX, &mut joints);
        assert_eq!(first, 48);
        assert_eq!(joints.len(), (16 + WINDOW_FRAMES) * JOINT_COUNT);
        let frame = |f: usize| joints[f * JOINT_COUNT];
        for f in 0..16 + WINDOW_FRAMES {
            assert!(frame(f).x.abs() < 1e-4 && frame(f).z.abs() < 1e-4, "frame {f}: {}", frame(f));
        }
        // Frame 50 is the first window's frame 50 and the second's frame 34, weighted by sine.
        let (a, b) = (blend_weight(50), blend_weight(34));
        let expected = 0.2 * b / (a + b);
        assert!((frame(50).y - expected).abs() < 1e-5, "{} against {expected}", frame(50).y);
        assert!((frame(70).y - 0.2).abs() < 1e-5, "frames only the second window covers keep its height");
    }

    #[test]
    fn frames_are_given_out_once_in_order() {
        let mut blender = Blender::default();
        blender.add_window(0, 0.0, &standing_at(Vec3::ZERO), &[]);
        let mut joints = Vec::new();
        assert_eq!(blender.emit(10, &mut joints), 0);
        assert_eq!(blender.emit(10, &mut joints), 10);
        assert_eq!(joints.len(), 10 * JOINT_COUNT);
        blender.skip_to(100);
        assert_eq!(blender.next_emit(), 100);
        assert_eq!(blender.emit(usize::MAX, &mut joints), 100);
        assert_eq!(joints.len(), 10 * JOINT_COUNT, "nothing held after a skip");
    }

    #[test]
    fn a_still_stretch_holds_the_whole_body_and_eases_out_of_it() {
        // Two windows, 16 frames apart, whose heights differ by 20 cm: blended, the pelvis would
        // rise across their overlap. Frames 10 to 40 have every device still.
        let still: Vec<bool> = (0..WINDOW_FRAMES + 16).map(|f| (10..=40).contains(&f)).collect();
        let mut blender = Blender::default();
        blender.add_window(0, 0.0, &standing_at(Vec3::ZERO), &still[..WINDOW_FRAMES]);
        blender.add_window(16, 0.0, &standing_at(Vec3::new(0.0, 0.2, 0.0)), &still[16..]);
        let mut joints = Vec::new();
        blender.emit(usize::MAX, &mut joints);
        let frame = |f: usize| &joints[f * JOINT_COUNT..(f + 1) * JOINT_COUNT];
        for f in 11..=40 {
            assert_eq!(frame(f), frame(10), "frame {f} moved while every device was still");
        }
        // Out of the hold, the height eases toward the blend in steps, not at once.
        let heights: Vec<f32> = (40..=48).map(|f| frame(f)[0].y).collect();
        assert!(heights.windows(2).all(|pair| pair[1] >= pair[0] - 1e-6), "{heights:?}");
        assert!(heights[1] - heights[0] < 0.5 * (heights[8] - heights[0]), "{heights:?}");
    }
}
