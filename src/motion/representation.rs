//! HumanML3D's 263-dim frame vector and its inverse (`recover_from_ric`), with the published
//! conventions reproduced exactly so data and statistics interchange with HumanML3D.
//!
//! Layout per frame: root yaw velocity (1), root x/z velocity (2), root height (1), joints 1..21
//! root-relative positions "ric" (63), joints 1..21 local rotations as 6D (126), joints 0..21
//! velocities (66), foot contacts (4).

use glam::{Mat3, Quat, Vec3};

use super::JointSequence;
use super::skeleton::{
    CANONICAL_BONE_LENGTHS, FACE_JOINTS, JOINT_COUNT, KINEMATIC_CHAINS, LEFT_FOOT_JOINTS, PARENTS,
    RIGHT_FOOT_JOINTS, rest_direction,
};
use crate::{Error, Result};

pub const FEATURE_DIM: usize = 263;
pub const RIC_START: usize = 4;
pub const ROT_START: usize = 67;
pub const VEL_START: usize = 193;
pub const CONTACT_START: usize = 259;
/// Squared per-frame displacement below which a foot joint counts as in contact.
const CONTACT_THRESHOLD: f32 = 0.002;
/// HumanML3D smooths the inverse-kinematics facing with a Gaussian of this many frames.
const FACING_SMOOTHING_SIGMA: f32 = 20.0;

/// Feature frames, row-major `(frames, 263)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Features {
    pub frames: usize,
    pub values: Vec<f32>,
}

impl Features {
    pub fn new(frames: usize, values: Vec<f32>) -> Result<Self> {
        if values.len() != frames * FEATURE_DIM {
            return Err(Error::Shape(format!(
                "{} values are not {frames} frames of {FEATURE_DIM}",
                values.len()
            )));
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite { frame: index / FEATURE_DIM, joint: index % FEATURE_DIM });
        }
        Ok(Self { frames, values })
    }

    pub fn frame(&self, index: usize) -> &[f32] {
        &self.values[index * FEATURE_DIM..(index + 1) * FEATURE_DIM]
    }
}

/// The rotation taking `from` onto `to` as HumanML3D's `qbetween` computes it; for opposite
/// vectors (where that formula has no answer) a half turn about a perpendicular axis.
pub fn rotation_between(from: Vec3, to: Vec3) -> Quat {
    let axis = from.cross(to);
    let w = (from.length_squared() * to.length_squared()).sqrt() + from.dot(to);
    let q = Quat::from_xyzw(axis.x, axis.y, axis.z, w);
    if q.length_squared() > 1e-12 {
        q.normalize()
    } else {
        Quat::from_axis_angle(from.any_orthonormal_vector(), std::f32::consts::PI)
    }
}

/// scipy's `gaussian_filter1d` with `mode="nearest"` and the default truncation of 4 sigma.
fn gaussian_smooth(values: &[Vec3], sigma: f32) -> Vec<Vec3> {
    let radius = (4.0 * sigma + 0.5) as isize;
    let weights: Vec<f32> = (-radius..=radius)
        .map(|x| (-0.5 * (x as f32 / sigma).powi(2)).exp())
        .collect();
    let total: f32 = weights.iter().sum();
    let last = values.len() as isize - 1;
    (0..values.len() as isize)
        .map(|t| {
            weights.iter().enumerate().fold(Vec3::ZERO, |acc, (k, w)| {
                let source = (t + k as isize - radius).clamp(0, last) as usize;
                acc + values[source] * (*w / total)
            })
        })
        .collect()
}

/// Retargets to HumanML3D's bone lengths, keeping every bone's direction; the root path is
/// scaled by the ratio of leg lengths (right knee + right ankle bones), as HumanML3D does.
pub fn uniform_skeleton(joints: &JointSequence) -> Vec<Vec3> {
    let first = joints.frame(0);
    let source_leg = (first[5] - first[2]).length() + (first[8] - first[5]).length();
    let target_leg = CANONICAL_BONE_LENGTHS[5] + CANONICAL_BONE_LENGTHS[8];
    let root_scale = if source_leg > 1e-6 { target_leg / source_leg } else { 1.0 };
    let mut out = Vec::with_capacity(joints.positions().len());
    for frame in 0..joints.frames() {
        let pose = joints.frame(frame);
        let mut target = [Vec3::ZERO; JOINT_COUNT];
        target[0] = pose[0] * root_scale;
        for joint in 1..JOINT_COUNT {
            let parent = PARENTS[joint].expect("only the pelvis has no parent");
            let direction = (pose[joint] - pose[parent]).normalize_or(rest_direction(joint));
            target[joint] = target[parent] + direction * CANONICAL_BONE_LENGTHS[joint];
        }
        out.extend_from_slice(&target);
    }
    out
}

/// The horizontal direction a pose faces: square to its hips and shoulders (a unit vector, Y 0).
pub fn facing(pose: &[Vec3]) -> Vec3 {
    let (right_hip, left_hip, right_shoulder, left_shoulder) = FACE_JOINTS;
    let across = (pose[right_hip] - pose[left_hip]) + (pose[right_shoulder] - pose[left_shoulder]);
    Vec3::Y.cross(across.normalize()).normalize()
}

/// The horizontal direction square to the hips alone (SMPL: the left hip on +X when facing +Z),
/// for a body whose shoulders may turn from its hips (seated, reaching); `None` when the hips
/// give no horizontal direction.
pub fn hips_facing(pose: &[Vec3]) -> Option<Vec3> {
    ((pose[1] - pose[2]).cross(Vec3::Y) * Vec3::new(1.0, 0.0, 1.0)).try_normalize()
}

/// Puts the motion on the floor, frame 0's pelvis at x = z = 0, frame 0 facing +Z.
fn canonicalise(positions: &mut [Vec3]) {
    let floor = positions.iter().fold(f32::MAX, |low, p| low.min(p.y));
    let origin = Vec3::new(positions[0].x, 0.0, positions[0].z);
    let turn = rotation_between(facing(&positions[..JOINT_COUNT]), Vec3::Z);
    for p in positions.iter_mut() {
        *p = turn * (*p - origin - Vec3::new(0.0, floor, 0.0));
    }
}

/// HumanML3D's inverse kinematics: a root rotation per frame and each joint's rotation relative
/// to its chain, all as quaternions. Its facing uses across = (left hip - right hip) +
/// (right shoulder - left shoulder), the opposite hip sign to [`canonicalise`]: that is the
/// published convention, kept so features match HumanML3D's.
fn inverse_kinematics(positions: &[Vec3], frames: usize) -> Vec<Quat> {
    let (right_hip, left_hip, right_shoulder, left_shoulder) = FACE_JOINTS;
    let forwards: Vec<Vec3> = (0..frames)
        .map(|t| {
            let p = &positions[t * JOINT_COUNT..];
            let across = (p[left_hip] - p[right_hip]) + (p[right_shoulder] - p[left_shoulder]);
            Vec3::Y.cross(across.normalize())
        })
        .collect();
    let forwards = gaussian_smooth(&forwards, FACING_SMOOTHING_SIGMA);
    let mut rotations = vec![Quat::IDENTITY; frames * JOINT_COUNT];
    for t in 0..frames {
        let p = &positions[t * JOINT_COUNT..(t + 1) * JOINT_COUNT];
        // HumanML3D sets the first frame's root rotation to identity.
        let root = if t == 0 { Quat::IDENTITY } else { rotation_between(forwards[t].normalize(), Vec3::Z) };
        rotations[t * JOINT_COUNT] = root;
        for chain in KINEMATIC_CHAINS {
            let mut accumulated = root;
            for pair in chain.windows(2) {
                let (parent, joint) = (pair[0], pair[1]);
                let bone = (p[joint] - p[parent]).normalize_or(rest_direction(joint));
                let local = accumulated.inverse() * rotation_between(rest_direction(joint), bone);
                rotations[t * JOINT_COUNT + joint] = local;
                accumulated *= local;
            }
        }
    }
    rotations
}

fn rotation_6d(q: Quat) -> [f32; 6] {
    let m = Mat3::from_quat(q);
    [m.x_axis.x, m.x_axis.y, m.x_axis.z, m.y_axis.x, m.y_axis.y, m.y_axis.z]
}

/// The motion as the features see it: uniform skeleton, on the floor, frame 0 at the origin
/// facing +Z. [`recover_joints`] of [`extract_features`] returns its first frames - 1 frames.
pub fn canonical_joints(joints: &JointSequence) -> Result<JointSequence> {
    if joints.is_empty() {
        return Err(Error::TooShort { frames: 0, needed: 1 });
    }
    let mut positions = uniform_skeleton(joints);
    canonicalise(&mut positions);
    JointSequence::new(joints.fps, positions)
}

/// The 263-dim features of a motion (at least two frames), as HumanML3D's `process_file`:
/// uniform skeleton, floor, canonical heading, then features. Returns frames - 1 rows.
pub fn extract_features(joints: &JointSequence) -> Result<Features> {
    let frames = joints.frames();
    if frames < 2 {
        return Err(Error::TooShort { frames, needed: 2 });
    }
    let canonical = canonical_joints(joints)?;
    let positions = canonical.positions();
    let rotations = inverse_kinematics(positions, frames);
    let root_rotation = |t: usize| rotations[t * JOINT_COUNT];
    let at = |t: usize, j: usize| positions[t * JOINT_COUNT + j];
    let mut values = Vec::with_capacity((frames - 1) * FEATURE_DIM);
    for t in 0..frames - 1 {
        let r_now = root_rotation(t);
        let r_next = root_rotation(t + 1);
        let yaw_change = r_next * r_now.inverse();
        values.push(yaw_change.y.clamp(-1.0, 1.0).asin());
        let root_velocity = r_next * (at(t + 1, 0) - at(t, 0));
        values.extend([root_velocity.x, root_velocity.z, at(t, 0).y]);
        let root_xz = Vec3::new(at(t, 0).x, 0.0, at(t, 0).z);
        for j in 1..JOINT_COUNT {
            values.extend((r_now * (at(t, j) - root_xz)).to_array());
        }
        for j in 1..JOINT_COUNT {
            values.extend(rotation_6d(rotations[t * JOINT_COUNT + j]));
        }
        for j in 0..JOINT_COUNT {
            values.extend((r_now * (at(t + 1, j) - at(t, j))).to_array());
        }
        for foot in [LEFT_FOOT_JOINTS, RIGHT_FOOT_JOINTS] {
            for j in foot {
                let moved = (at(t + 1, j) - at(t, j)).length_squared();
                values.push(if moved < CONTACT_THRESHOLD { 1.0 } else { 0.0 });
            }
        }
    }
    Features::new(frames - 1, values)
}

/// Root yaw (as a quaternion about Y) and root position per frame, from the velocity dims.
fn recover_root(features: &Features) -> (Vec<Quat>, Vec<Vec3>) {
    let mut yaw = 0.0f32;
    let mut position = Vec3::ZERO;
    let mut rotations = Vec::with_capacity(features.frames);
    let mut positions = Vec::with_capacity(features.frames);
    for t in 0..features.frames {
        let rotation = Quat::from_xyzw(0.0, yaw.sin(), 0.0, yaw.cos());
        if t > 0 {
            let previous = features.frame(t - 1);
            position += rotation.inverse() * Vec3::new(previous[1], 0.0, previous[2]);
        }
        rotations.push(rotation);
        positions.push(Vec3::new(position.x, features.frame(t)[3], position.z));
        yaw += features.frame(t)[0];
    }
    (rotations, positions)
}

/// HumanML3D's `recover_from_ric`: joint positions from the root velocities and "ric" dims.
pub fn recover_joints(features: &Features, fps: f32) -> Result<JointSequence> {
    let (rotations, roots) = recover_root(features);
    let mut positions = Vec::with_capacity(features.frames * JOINT_COUNT);
    for t in 0..features.frames {
        let frame = features.frame(t);
        let inverse = rotations[t].inverse();
        positions.push(roots[t]);
        for j in 1..JOINT_COUNT {
            let ric = Vec3::from_slice(&frame[RIC_START + 3 * (j - 1)..]);
            positions.push(inverse * ric + Vec3::new(roots[t].x, 0.0, roots[t].z));
        }
    }
    JointSequence::new(fps, positions)
}

/// The six body parts of the part-aware VQ-VAE, in the paper's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BodyPart {
    Root,
    HeadSpine,
    LeftArm,
    RightArm,
    LeftLeg,
    RightLeg,
}

impl BodyPart {
    pub const ALL: [BodyPart; 6] = [
        BodyPart::Root,
        BodyPart::HeadSpine,
        BodyPart::LeftArm,
        BodyPart::RightArm,
        BodyPart::LeftLeg,
        BodyPart::RightLeg,
    ];

    pub fn name(self) -> &'static str {
        match self {
            BodyPart::Root => "root",
            BodyPart::HeadSpine => "head_spine",
            BodyPart::LeftArm => "left_arm",
            BodyPart::RightArm => "right_arm",
            BodyPart::LeftLeg => "left_leg",
            BodyPart::RightLeg => "right_leg",
        }
    }

    pub fn joints(self) -> &'static [usize] {
        match self {
            BodyPart::Root => &[0],
            BodyPart::HeadSpine => &[3, 6, 9, 12, 15],
            BodyPart::LeftArm => &[13, 16, 18, 20],
            BodyPart::RightArm => &[14, 17, 19, 21],
            BodyPart::LeftLeg => &[1, 4, 7, 10],
            BodyPart::RightLeg => &[2, 5, 8, 11],
        }
    }

    /// The feature dims of this part (TLControl's split, used by Ego4o).
    pub fn dims(self) -> Vec<usize> {
        let mut dims = Vec::new();
        if self == BodyPart::Root {
            dims.extend([0, 1, 2, 3]);
            dims.extend(VEL_START..VEL_START + 3);
            return dims;
        }
        for &j in self.joints() {
            dims.extend(RIC_START + 3 * (j - 1)..RIC_START + 3 * j);
            dims.extend(ROT_START + 6 * (j - 1)..ROT_START + 6 * j);
            dims.extend(VEL_START + 3 * j..VEL_START + 3 * j + 3);
        }
        match self {
            BodyPart::LeftLeg => dims.extend([CONTACT_START, CONTACT_START + 1]),
            BodyPart::RightLeg => dims.extend([CONTACT_START + 2, CONTACT_START + 3]),
            _ => {}
        }
        dims
    }
}
