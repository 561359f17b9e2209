//! AMC motion (the frames of an ASF skeleton): each frame a number line, then one line per bone
//! with its degrees of freedom in the ASF's `dof` order; forward kinematics to world positions and
//! a joint map onto SMPL-22. AMC files do not store their frame rate (CMU and HDM05 record at
//! 120 fps): the caller says it.

use glam::{Mat3, Vec3};

use super::asf::{Asf, Dof, axis_rotation, finite};
use crate::motion::JointSequence;
use crate::motion::io::joint_map::JointMap;
use crate::motion::skeleton::JOINT_COUNT;
use crate::error::TextFormat;
use crate::{Error, Result};

/// Parsed AMC frames: per frame, every bone's values at its offset in `Asf` bone order.
#[derive(Clone, Debug)]
pub struct Amc {
    values: Vec<f32>,
    values_per_frame: usize,
}

fn error(line: usize, problem: impl Into<String>) -> Error {
    Error::malformed(TextFormat::Amc, line, problem)
}

impl Amc {
    /// Parses AMC text against its skeleton; every bone with degrees of freedom must appear once
    /// in every frame with exactly as many finite values as its `dof` line declares.
    pub fn parse(text: &str, skeleton: &Asf) -> Result<Self> {
        let offsets: Vec<usize> = skeleton
            .bones
            .iter()
            .scan(0, |next, bone| {
                let at = *next;
                *next += bone.dofs.len();
                Some(at)
            })
            .collect();
        let values_per_frame: usize = skeleton.bones.iter().map(|b| b.dofs.len()).sum();
        let mut values: Vec<f32> = Vec::new();
        // Which bones the frame being read has given, and the line it began on.
        let mut frame: Option<(usize, Vec<bool>)> = None;
        let close = |frame: &Option<(usize, Vec<bool>)>, line: usize| -> Result<()> {
            if let Some((number, seen)) = frame
                && let Some(missing) = seen.iter().zip(&skeleton.bones).position(|(seen, b)| !seen && !b.dofs.is_empty())
            {
                return Err(error(line, format!("frame {number} lacks bone '{}'", skeleton.bones[missing].name)));
            }
            Ok(())
        };
        let mut last_line = 0;
        for (index, content) in text.lines().enumerate() {
            let line = index + 1;
            last_line = line;
            let words: Vec<&str> = content.split_whitespace().collect();
            let Some(&first) = words.first() else { continue };
            if first.starts_with('#') || first.starts_with(':') {
                continue;
            }
            if words.len() == 1 && first.bytes().all(|b| b.is_ascii_digit()) {
                close(&frame, line)?;
                let number = first.parse::<usize>().map_err(|_| error(line, format!("frame number '{first}' is too large")))?;
                values.resize(values.len() + values_per_frame, 0.0);
                frame = Some((number, vec![false; skeleton.bones.len()]));
                continue;
            }
            let (number, seen) = frame.as_mut().ok_or_else(|| error(line, format!("'{first}' comes before the first frame number")))?;
            let bone = skeleton
                .bone(first)
                .ok_or_else(|| error(line, format!("bone '{first}' is not in the skeleton")))?;
            let dofs = skeleton.bones[bone].dofs.len();
            if words.len() - 1 != dofs {
                return Err(error(line, format!("bone '{first}' has {} values, its dof line declares {dofs}", words.len() - 1)));
            }
            if std::mem::replace(&mut seen[bone], true) {
                return Err(error(line, format!("frame {number} gives bone '{first}' twice")));
            }
            let start = values.len() - values_per_frame + offsets[bone];
            for (slot, word) in values[start..start + dofs].iter_mut().zip(&words[1..]) {
                *slot = finite(word).ok_or_else(|| error(line, format!("bone '{first}': '{word}' is not a finite number")))?;
            }
        }
        close(&frame, last_line + 1)?;
        if frame.is_none() {
            return Err(error(last_line, "no frames"));
        }
        Ok(Self { values, values_per_frame })
    }

    pub fn frames(&self) -> usize {
        self.values.len().checked_div(self.values_per_frame).unwrap_or(0)
    }

    /// World positions of every bone's end (the root's translation for the root) at `frame`, in
    /// metres, in `Asf` bone order.
    pub fn bone_ends(&self, skeleton: &Asf, frame: usize) -> Vec<Vec3> {
        let mut values = self.values[frame * self.values_per_frame..(frame + 1) * self.values_per_frame].iter();
        let mut rotations: Vec<Mat3> = Vec::with_capacity(skeleton.bones.len());
        let mut ends: Vec<Vec3> = Vec::with_capacity(skeleton.bones.len());
        for bone in &skeleton.bones {
            let mut motion = Mat3::IDENTITY;
            let mut translation = Vec3::ZERO;
            for dof in &bone.dofs {
                let value = *values.next().expect("whole frames");
                match *dof {
                    Dof::Translation(axis) => translation[axis] = value * skeleton.metres_per_unit,
                    // The first listed acts first.
                    Dof::Rotation(axis) => motion = axis_rotation(axis, value * skeleton.radians_per_unit) * motion,
                }
            }
            let local = bone.axis * motion * bone.axis_inverse;
            let (rotation, start) = match bone.parent {
                Some(parent) => (rotations[parent] * local, ends[parent] + translation),
                None => (local, translation),
            };
            rotations.push(rotation);
            ends.push(start + rotation * bone.direction * (bone.length * skeleton.metres_per_unit));
        }
        ends
    }

    /// SMPL-22 joint positions in metres at `fps`, the map naming bone ends.
    pub fn to_joints(&self, skeleton: &Asf, map: &JointMap, fps: f32) -> Result<JointSequence> {
        let names: Vec<&str> = skeleton.bone_names().collect();
        let sources = map.resolve(&names)?;
        let mut positions = Vec::with_capacity(self.frames() * JOINT_COUNT);
        for frame in 0..self.frames() {
            let ends = self.bone_ends(skeleton, frame);
            positions.extend(sources.iter().map(|&(a, b)| (ends[a] + ends[b]) * 0.5));
        }
        JointSequence::new(fps, positions)
    }
}
