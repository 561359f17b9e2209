//! SMPL-22 as HumanML3D uses it: joint order, parents, kinematic chains, rest-pose directions and
//! the canonical bone lengths all HumanML3D motion shares.

use glam::Vec3;

pub const JOINT_COUNT: usize = 22;

pub const JOINT_NAMES: [&str; JOINT_COUNT] = [
    "pelvis",
    "left_hip",
    "right_hip",
    "spine1",
    "left_knee",
    "right_knee",
    "spine2",
    "left_ankle",
    "right_ankle",
    "spine3",
    "left_foot",
    "right_foot",
    "neck",
    "left_collar",
    "right_collar",
    "head",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
];

/// Parent of each joint; the pelvis has none.
pub const PARENTS: [Option<usize>; JOINT_COUNT] = [
    None,
    Some(0),
    Some(0),
    Some(0),
    Some(1),
    Some(2),
    Some(3),
    Some(4),
    Some(5),
    Some(6),
    Some(7),
    Some(8),
    Some(9),
    Some(9),
    Some(9),
    Some(12),
    Some(13),
    Some(14),
    Some(16),
    Some(17),
    Some(18),
    Some(19),
];

/// HumanML3D's `t2m_kinematic_chain`, the order inverse kinematics walks the body in.
pub const KINEMATIC_CHAINS: [&[usize]; 5] = [
    &[0, 2, 5, 8, 11],
    &[0, 1, 4, 7, 10],
    &[0, 3, 6, 9, 12, 15],
    &[9, 14, 17, 19, 21],
    &[9, 13, 16, 18, 20],
];

/// HumanML3D's `t2m_raw_offsets`: the rest-pose direction of the bone ending at each joint.
pub const REST_DIRECTIONS: [[f32; 3]; JOINT_COUNT] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0],
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
];

/// Length in metres of the bone ending at each joint in HumanML3D's uniform skeleton, measured
/// on the golden sample (`tests/golden.rs` checks these against it).
pub const CANONICAL_BONE_LENGTHS: [f32; JOINT_COUNT] = [
    0.00000000,
    0.10307395,
    0.10988335,
    0.13156825,
    0.39362317,
    0.39018813,
    0.14319026,
    0.432_433,
    0.42564332,
    0.057_364_7,
    0.14338176,
    0.14941867,
    0.219_36,
    0.13748683,
    0.14338283,
    0.10303927,
    0.13161398,
    0.12298431,
    0.25683984,
    0.26309186,
    0.26601186,
    0.269_876_3,
];

/// Hips and shoulders used to find the facing direction: (right hip, left hip, right shoulder,
/// left shoulder).
pub const FACE_JOINTS: (usize, usize, usize, usize) = (2, 1, 17, 16);
/// Ankle and toe joints for foot contacts, left then right.
pub const LEFT_FOOT_JOINTS: [usize; 2] = [7, 10];
pub const RIGHT_FOOT_JOINTS: [usize; 2] = [8, 11];

/// Each joint's mirror image across the body's sagittal plane.
pub const MIRROR: [usize; JOINT_COUNT] = [
    0, 2, 1, 3, 5, 4, 6, 8, 7, 9, 11, 10, 12, 14, 13, 15, 17, 16, 19, 18, 21, 20,
];

pub fn rest_direction(joint: usize) -> Vec3 {
    Vec3::from_array(REST_DIRECTIONS[joint])
}

/// Bone lengths of one pose: the distance of each joint from its parent (0 for the pelvis).
pub fn bone_lengths(pose: &[Vec3]) -> [f32; JOINT_COUNT] {
    let mut lengths = [0.0; JOINT_COUNT];
    for (joint, parent) in PARENTS.iter().enumerate() {
        if let Some(parent) = parent {
            lengths[joint] = (pose[joint] - pose[*parent]).length();
        }
    }
    lengths
}

/// The rest pose: every bone along its rest direction at the canonical length, pelvis at the
/// origin.
pub fn rest_pose() -> [Vec3; JOINT_COUNT] {
    let mut pose = [Vec3::ZERO; JOINT_COUNT];
    for joint in 1..JOINT_COUNT {
        let parent = PARENTS[joint].expect("only the pelvis has no parent");
        pose[joint] = pose[parent] + rest_direction(joint) * CANONICAL_BONE_LENGTHS[joint];
    }
    pose
}
