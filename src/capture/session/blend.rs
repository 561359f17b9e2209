//! Overlapping windows blended into one motion: each captured window is turned back to the
//! heading it was cut at and placed where the motion so far left the body; frames are weighted
//! sums that favour a window's middle, given out once no newer window will touch them.

use std::collections::VecDeque;

use glam::{Quat, Vec3};

use crate::motion::skeleton::JOINT_COUNT;
use crate::motion::window::WINDOW_FRAMES;

/// Window weight of frame `k`: low at a window's ends, where it knows least about the motion.
fn blend_weight(k: usize) -> f32 {
    (std::f32::consts::PI * (k as f32 + 0.5) / WINDOW_FRAMES as f32).sin() + 0.05
}

#[derive(Debug, Default)]
pub(super) struct Blender {
    /// Weighted sums of joints, and their total weight, for frames from `next_emit` on.
    held: VecDeque<([Vec3; JOINT_COUNT], f32)>,
    next_emit: usize,
    /// World roots of the last frames given out, for placing the next window.
    recent_roots: VecDeque<(usize, Vec3)>,
}

impl Blender {
    /// The absolute index of the next frame to give out.
    pub(super) fn next_emit(&self) -> usize {
        self.next_emit
    }

    /// Frames go on from `frame` (after a gap); what is held should have been given out.
    pub(super) fn skip_to(&mut self, frame: usize) {
        self.held.clear();
        self.next_emit = frame;
    }

    /// Adds a captured window (canonical joints, up to `WINDOW_FRAMES x 22`: fewer at the end of a
    /// short recording) at absolute frame `start`, turned to `heading` and placed so its root
    /// continues the motion given out and held so far.
    pub(super) fn add_window(&mut self, start: usize, heading: f32, canonical: &[Vec3]) {
        let frames = (canonical.len() / JOINT_COUNT).min(WINDOW_FRAMES);
        let turn = Quat::from_rotation_y(heading);
        let turned: Vec<Vec3> = canonical.iter().map(|&p| turn * p).collect();
        let root = |k: usize| turned[k * JOINT_COUNT];
        let mut known: Vec<(usize, Vec3)> = self.recent_roots.iter().copied().filter(|(f, _)| *f >= start).collect();
        for (offset, (sum, weight)) in self.held.iter().enumerate() {
            let frame = self.next_emit + offset;
            if frame >= start && *weight > 0.0 {
                known.push((frame, sum[0] / *weight));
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
            self.held.push_back(([Vec3::ZERO; JOINT_COUNT], 0.0));
        }
        for k in 0..frames {
            let frame = start + k;
            if frame < self.next_emit {
                continue;
            }
            let weight = blend_weight(k);
            let (sum, total) = &mut self.held[frame - self.next_emit];
            for (joint, slot) in sum.iter_mut().enumerate() {
                *slot += weight * (turned[k * JOINT_COUNT + joint] + shift);
            }
            *total += weight;
        }
    }

    /// Gives out the held frames before absolute frame `until` onto `joints`; returns the index
    /// of the first frame given out.
    pub(super) fn emit(&mut self, until: usize, joints: &mut Vec<Vec3>) -> usize {
        let first = self.next_emit;
        while self.next_emit < until {
            let Some((sum, weight)) = self.held.pop_front() else { break };
            let frame: Vec<Vec3> = sum.iter().map(|&p| p / weight.max(f32::MIN_POSITIVE)).collect();
            self.recent_roots.push_back((self.next_emit, frame[0]));
            if self.recent_roots.len() > WINDOW_FRAMES {
                self.recent_roots.pop_front();
            }
            joints.extend(frame);
            self.next_emit += 1;
        }
        first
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
        blender.add_window(0, std::f32::consts::FRAC_PI_2, &window);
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
        blender.add_window(0, 0.0, &standing_at(Vec3::ZERO));
        let mut joints = Vec::new();
        blender.emit(48, &mut joints);
        // The next window, 16 frames on, was captured somewhere else entirely: it is moved onto
        // the motion so far horizontally, and keeps its own height.
        blender.add_window(16, 0.0, &standing_at(Vec3::new(5.0, 0.2, -3.0)));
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
        blender.add_window(0, 0.0, &standing_at(Vec3::ZERO));
        let mut joints = Vec::new();
        assert_eq!(blender.emit(10, &mut joints), 0);
        assert_eq!(blender.emit(10, &mut joints), 10);
        assert_eq!(joints.len(), 10 * JOINT_COUNT);
        blender.skip_to(100);
        assert_eq!(blender.next_emit(), 100);
        assert_eq!(blender.emit(usize::MAX, &mut joints), 100);
        assert_eq!(joints.len(), 10 * JOINT_COUNT, "nothing held after a skip");
    }
}
