//! BVH motion files: any hierarchy, channel order and rotation order the format allows, forward
//! kinematics to world positions, and a joint-name map onto SMPL-22.
//!
//! Conventions: rotations are in degrees and compose in the order the channels are declared
//! (`Zrotation Xrotation Yrotation` means R = Rz * Rx * Ry); a joint's declared position channels
//! replace the matching components of its offset (Bandai's non-root joints repeat their offsets
//! there; a root's carry the global translation). The world is Y up.

use std::collections::HashSet;

use glam::{Mat3, Vec3};

use crate::motion::JointSequence;
use crate::motion::joints::over_frame_limit;
use crate::motion::io::joint_map::JointMap;
use crate::motion::skeleton::JOINT_COUNT;
use crate::error::TextFormat;
use crate::{Error, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Channel {
    Position(usize),
    Rotation(usize),
}

#[derive(Clone, Debug)]
struct BvhJoint {
    name: String,
    parent: Option<usize>,
    offset: Vec3,
    channels: Vec<Channel>,
}

/// A parsed BVH file: its hierarchy and the channel values of every frame.
#[derive(Clone, Debug)]
pub struct Bvh {
    joints: Vec<BvhJoint>,
    frame_time: f32,
    channel_count: usize,
    values: Vec<f32>,
}

/// Length unit of a file's offsets and positions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LengthUnit {
    /// Centimetres when the rest skeleton is taller than 3 units, metres otherwise.
    #[default]
    Auto,
    Centimetres,
    Metres,
    Inches,
}

/// Whitespace-separated words with the line each came from.
struct Words<'a> {
    words: Vec<(usize, &'a str)>,
    at: usize,
}

impl<'a> Words<'a> {
    fn new(text: &'a str) -> Self {
        let words = text
            .lines()
            .enumerate()
            .flat_map(|(line, content)| content.split_whitespace().map(move |w| (line + 1, w)))
            .collect();
        Self { words, at: 0 }
    }

    fn line(&self) -> usize {
        self.words
            .get(self.at)
            .or(self.words.last())
            .map_or(0, |(line, _)| *line)
    }

    fn error(&self, problem: impl Into<String>) -> Error {
        Error::malformed(TextFormat::Bvh, self.line(), problem)
    }

    fn next(&mut self) -> Result<&'a str> {
        let word = self
            .words
            .get(self.at)
            .map(|(_, w)| *w)
            .ok_or_else(|| self.error("the file ends early"))?;
        self.at += 1;
        Ok(word)
    }

    fn remaining(&self) -> usize {
        self.words.len() - self.at
    }

    fn peek(&self) -> Option<&'a str> {
        self.words.get(self.at).map(|(_, w)| *w)
    }

    fn expect(&mut self, wanted: &str) -> Result<()> {
        let word = self.next()?;
        if word == wanted {
            Ok(())
        } else {
            self.at -= 1;
            Err(self.error(format!("expected '{wanted}', found '{word}'")))
        }
    }

    fn number(&mut self) -> Result<f32> {
        let word = self.next()?;
        match word.parse::<f32>() {
            Ok(value) if value.is_finite() => Ok(value),
            _ => {
                self.at -= 1;
                Err(self.error(format!("expected a finite number, found '{word}'")))
            }
        }
    }

    fn count(&mut self) -> Result<usize> {
        let word = self.next()?;
        word.parse::<usize>().map_err(|_| {
            self.at -= 1;
            self.error(format!("expected a count, found '{word}'"))
        })
    }
}

impl Bvh {
    pub fn parse(text: &str) -> Result<Self> {
        let mut words = Words::new(text);
        words.expect("HIERARCHY")?;
        words.expect("ROOT")?;
        let joints = parse_hierarchy(&mut words)?;
        words.expect("MOTION")?;
        words.expect("Frames:")?;
        let frames_line = words.line();
        let frames = words.count()?;
        if let Some(problem) = over_frame_limit(frames) {
            return Err(Error::malformed(TextFormat::Bvh, frames_line, problem));
        }
        words.expect("Frame")?;
        words.expect("Time:")?;
        let frame_time = words.number()?;
        if frame_time <= 0.0 {
            return Err(words.error(format!("frame time {frame_time} is not positive")));
        }
        let channel_count: usize = joints.iter().map(|j| j.channels.len()).sum();
        // The declared count sizes nothing: a file holds at most one value per remaining word.
        let mut values = Vec::with_capacity(frames.saturating_mul(channel_count).min(words.remaining()));
        for frame in 0..frames {
            for _ in 0..channel_count {
                if words.peek().is_none() {
                    return Err(words.error(format!(
                        "truncated: {frames} frames declared, frame {} is incomplete",
                        frame + 1
                    )));
                }
                values.push(words.number()?);
            }
        }
        if let Some(extra) = words.peek() {
            return Err(words.error(format!("unexpected '{extra}' after the last frame")));
        }
        Ok(Self { joints, frame_time, channel_count, values })
    }

    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints.iter().map(|j| j.name.as_str())
    }

    /// The built-in BVH map (Bandai, then CMU's BVH conversion) whose joints all exist here.
    pub fn joint_map(&self) -> Result<JointMap> {
        let names: Vec<&str> = self.joint_names().collect();
        JointMap::detect(&[JointMap::bandai(), JointMap::cmu()], &names)
    }

    pub fn frames(&self) -> usize {
        self.values.len().checked_div(self.channel_count).unwrap_or(0)
    }

    pub fn fps(&self) -> f32 {
        1.0 / self.frame_time
    }

    /// World positions of every joint at `frame`, in the file's order and units.
    pub fn world_positions(&self, frame: usize) -> Result<Vec<Vec3>> {
        if frame >= self.frames() {
            return Err(Error::TooShort { frames: self.frames(), needed: frame + 1 });
        }
        Ok(self.positions_at(Some(frame)))
    }

    /// World positions at `frame`, or of the rest pose (offsets only) for `None`.
    fn positions_at(&self, frame: Option<usize>) -> Vec<Vec3> {
        let mut rotations: Vec<Mat3> = Vec::with_capacity(self.joints.len());
        let mut positions: Vec<Vec3> = Vec::with_capacity(self.joints.len());
        let mut cursor = frame.map(|f| f * self.channel_count);
        for joint in &self.joints {
            let mut translation = joint.offset;
            let mut rotation = Mat3::IDENTITY;
            for channel in &joint.channels {
                let value = match cursor.as_mut() {
                    Some(at) => {
                        *at += 1;
                        self.values[*at - 1]
                    }
                    None => continue,
                };
                match *channel {
                    Channel::Position(axis) => translation[axis] = value,
                    Channel::Rotation(axis) => {
                        let angle = value.to_radians();
                        rotation *= match axis {
                            0 => Mat3::from_rotation_x(angle),
                            1 => Mat3::from_rotation_y(angle),
                            _ => Mat3::from_rotation_z(angle),
                        };
                    }
                }
            }
            let (world_rotation, world_position) = match joint.parent {
                Some(parent) => (
                    rotations[parent] * rotation,
                    positions[parent] + rotations[parent] * translation,
                ),
                None => (rotation, translation),
            };
            rotations.push(world_rotation);
            positions.push(world_position);
        }
        positions
    }

    fn metres_per_unit(&self, unit: LengthUnit) -> f32 {
        match unit {
            LengthUnit::Centimetres => 0.01,
            LengthUnit::Metres => 1.0,
            LengthUnit::Inches => 0.0254,
            LengthUnit::Auto => {
                let rest = self.positions_at(None);
                let (low, high) = rest
                    .iter()
                    .fold((f32::MAX, f32::MIN), |(lo, hi), p| (lo.min(p.y), hi.max(p.y)));
                if high - low > 3.0 { 0.01 } else { 1.0 }
            }
        }
    }

    /// SMPL-22 joint positions in metres at the file's frame rate.
    pub fn to_joints(&self, map: &JointMap, unit: LengthUnit) -> Result<JointSequence> {
        let names: Vec<&str> = self.joint_names().collect();
        let sources = map.resolve(&names)?;
        let scale = self.metres_per_unit(unit);
        let mut positions = Vec::with_capacity(self.frames() * JOINT_COUNT);
        for frame in 0..self.frames() {
            let world = self.positions_at(Some(frame));
            positions.extend(sources.iter().map(|&(a, b)| (world[a] + world[b]) * 0.5 * scale));
        }
        JointSequence::new(self.fps(), positions)
    }
}

/// The most joints a hierarchy may declare (Bandai has 21, a full-hand rig a few hundred): bounds
/// the work of a file that nests joints thousands deep.
const MAX_JOINTS: usize = 1024;

/// The joint hierarchy after `ROOT`, read with a stack of the open joints rather than recursion,
/// so no nesting depth can overflow the call stack.
fn parse_hierarchy(words: &mut Words) -> Result<Vec<BvhJoint>> {
    let mut names = HashSet::new();
    let mut joints = vec![parse_joint_header(words, None, &mut names)?];
    let mut open = vec![0usize];
    while let Some(&parent) = open.last() {
        match words.next()? {
            "JOINT" => {
                if joints.len() == MAX_JOINTS {
                    return Err(words.error(format!("more than {MAX_JOINTS} joints")));
                }
                open.push(joints.len());
                joints.push(parse_joint_header(words, Some(parent), &mut names)?);
            }
            "End" => {
                words.expect("Site")?;
                words.expect("{")?;
                words.expect("OFFSET")?;
                for _ in 0..3 {
                    words.number()?;
                }
                words.expect("}")?;
            }
            "}" => {
                open.pop();
            }
            other => {
                words.at -= 1;
                return Err(words.error(format!("expected JOINT, End Site or '}}', found '{other}'")));
            }
        }
    }
    Ok(joints)
}

/// A joint's name, `{`, offset and channels; its children and `}` follow.
fn parse_joint_header(words: &mut Words, parent: Option<usize>, names: &mut HashSet<String>) -> Result<BvhJoint> {
    let name = words.next()?.to_string();
    if !names.insert(name.clone()) {
        words.at -= 1;
        return Err(words.error(format!("joint '{name}' is declared twice")));
    }
    words.expect("{")?;
    words.expect("OFFSET")?;
    let offset = Vec3::new(words.number()?, words.number()?, words.number()?);
    let mut channels = Vec::new();
    if words.peek() == Some("CHANNELS") {
        words.next()?;
        let count = words.count()?;
        if count > 6 {
            words.at -= 1;
            return Err(words.error(format!("{count} channels; a joint has at most 6")));
        }
        for _ in 0..count {
            let channel = match words.next()? {
                "Xposition" => Channel::Position(0),
                "Yposition" => Channel::Position(1),
                "Zposition" => Channel::Position(2),
                "Xrotation" => Channel::Rotation(0),
                "Yrotation" => Channel::Rotation(1),
                "Zrotation" => Channel::Rotation(2),
                other => {
                    words.at -= 1;
                    return Err(words.error(format!("unknown channel '{other}'")));
                }
            };
            channels.push(channel);
        }
    }
    Ok(BvhJoint { name, parent, offset, channels })
}
